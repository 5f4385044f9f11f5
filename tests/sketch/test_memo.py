"""InferenceMemo: an inference is reused exactly when every input it reads is the same."""

import numpy as np
import pytest

from photohair.sketch.memo import InferenceMemo
from photohair.strand import SignedDistanceObstacle, SphereObstacle


class Counting:
    def __init__(self):
        self.calls = 0

    def __call__(self, points, **kw):
        self.calls += 1
        return ("inference", self.calls)


def _grid(bump=0.0):
    v = np.linspace(-0.1, 0.1, 20)
    x, y, z = np.meshgrid(v, v, v, indexing="ij")
    values = np.sqrt(x * x + y * y + z * z) - 0.05
    values[0, 0, 0] += bump  # on the digest's sample lattice
    return values


STROKE = np.c_[np.zeros(20), -np.linspace(0, 0.2, 20)]
BASE = dict(root_direction=np.array([0.0, -1.0, 0.0]), root_m=np.array([0.0, 0.1, 0.0]),
            elements=None, model="shape")


@pytest.fixture
def digests(monkeypatch):
    """The grid digests the memo takes (one entry each)."""
    import photohair.sketch.memo as memo_module

    taken = []
    real = memo_module._grid_fingerprint
    monkeypatch.setattr(memo_module, "_grid_fingerprint", lambda v: taken.append(1) or real(v))
    return taken


def _obstacles(offset=0.01, ramp=0.8, radius=0.03, grid=None):
    g = _grid() if grid is None else grid
    return [SignedDistanceObstacle(np.full(3, -0.1), 0.2 / 19, g, offset, ramp=ramp),
            SphereObstacle(np.array([0.0, 0.0, 0.1]), radius)]


def test_same_inputs_reuse_and_each_input_counts():
    f = Counting()
    memo = InferenceMemo(f)
    grid = _grid()
    first = memo(STROKE, obstacles=_obstacles(grid=grid), **BASE)
    # equal inputs in new objects: reused
    again = memo(STROKE.copy(), obstacles=_obstacles(grid=grid.copy()), **BASE)
    assert again is first and f.calls == 1 and (memo.hits, memo.misses) == (1, 1)
    changed = [
        dict(points=STROKE + [0.0, 1e-9]),
        dict(obstacles=_obstacles(offset=0.0101)),
        dict(obstacles=_obstacles(ramp=0.7)),
        dict(obstacles=_obstacles(radius=0.031)),
        dict(obstacles=_obstacles(grid=_grid(bump=1e-6))),
        dict(obstacles=_obstacles()[:1]),
        dict(root_m=BASE["root_m"] + 1e-9),
        dict(root_direction=np.array([0.0, -1.0, 1e-9])),
        dict(elements=40),
        dict(model="paper"),
    ]
    for k, change in enumerate(changed):
        kw = {**BASE, "obstacles": _obstacles(grid=grid), **change}
        pts = kw.pop("points", STROKE)
        assert memo(pts, **kw) == ("inference", k + 2), change
    assert f.calls == 1 + len(changed) and memo.hits == 1


def test_least_recently_used_are_dropped():
    f = Counting()
    memo = InferenceMemo(f, maxsize=2)
    strokes = [STROKE + [0.0, 0.01 * i] for i in range(3)]
    for s in strokes:
        memo(s, **BASE)
    memo(strokes[2], **BASE)
    memo(strokes[1], **BASE)
    assert f.calls == 3
    memo(strokes[0], **BASE)  # dropped: inferred again
    assert f.calls == 4
    memo.clear()
    memo(strokes[1], **BASE)
    assert f.calls == 5


def test_a_failed_inference_is_not_remembered():
    calls = []

    def failing(points, **kw):
        calls.append(1)
        raise ValueError("bad stroke")

    memo = InferenceMemo(failing)
    for _ in range(2):
        with pytest.raises(ValueError):
            memo(STROKE, **BASE)
    assert len(calls) == 2


def test_any_changed_grid_value_infers_again_and_a_frozen_grid_is_digested_once(digests):
    from photohair.head.distance import DistanceField

    f = Counting()
    memo = InferenceMemo(f)
    # a head's grid (DistanceField owns its read-only memory, even from a view of np.load's)
    big = np.zeros((21, 20, 20))
    big[:20] = _grid()
    head = DistanceField(np.full(3, -0.1), 0.2 / 19, big[:20])
    assert head.values.base is None and not head.values.flags.writeable
    for _ in range(3):
        memo(STROKE, obstacles=_obstacles(grid=head.values), **BASE)
    assert f.calls == 1 and len(digests) == 1  # digested once, not at each call
    # one node off every sampling lattice (an obstacle moved there): not the same grid
    moved = _grid()
    moved[1, 2, 3] += 1e-6
    assert memo(STROKE, obstacles=_obstacles(grid=moved), **BASE) == ("inference", 2)


@pytest.mark.parametrize("as_view", [False, True])
def test_a_writeable_grid_is_digested_once_and_a_later_write_gives_no_stale_inference(
        digests, as_view):
    # a grid the caller can still write (its own array, or a read-only view of one): the
    # obstacle holds a read-only copy, so its digest is taken once (it was taken at every call,
    # 20-35 ms for a head's grid), and a write into the caller's grid afterwards changes
    # neither what the solve reads nor the memo's answer, while an obstacle made from the
    # written grid infers again
    f = Counting()
    memo = InferenceMemo(f)
    grid = _grid()
    given = grid
    if as_view:
        given = grid.view()
        given.flags.writeable = False
    obstacles = _obstacles(grid=given)
    assert grid.flags.writeable  # the caller's array is left as it was
    for _ in range(3):
        assert memo(STROKE, obstacles=obstacles, **BASE) == ("inference", 1)
    assert len(digests) == 1
    held = obstacles[0].values.copy()
    grid[7, 8, 9] -= 1e-3
    np.testing.assert_array_equal(obstacles[0].values, held)  # the solve reads the old grid
    assert memo(STROKE, obstacles=obstacles, **BASE) == ("inference", 1)  # and so did it
    with pytest.raises(ValueError):
        obstacles[0].values[7, 8, 9] = 0.0
    assert memo(STROKE, obstacles=_obstacles(grid=given), **BASE) == ("inference", 2)
    assert obstacles[0].values[7, 8, 9] != grid[7, 8, 9]
