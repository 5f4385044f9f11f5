"""Braids (issue 16): a three-strand plait around a physically solved centre line."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from photohair.errors import StrokeError
from photohair.io import load_project
from photohair.style.braid import (BUNDLE_RADIUS_FRACTION, PERIOD_WANDER, WIDTH_WANDER,
                                   braid_shapes, last_crossing, plait_offsets, plait_wander,
                                   solve_braid)
from photohair.style.hairstyle import load_project_head, project_scalp
from photohair.style.ponytail import place_tie

SAMPLES = Path(__file__).resolve().parents[2] / "photohair" / "samples"


def _crossings(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Indices where a - b changes sign."""
    d = np.sign(a - b)
    return np.nonzero(d[1:] * d[:-1] < 0)[0]


def test_plait_pairs_cross_once_per_half_period():
    P = 0.04
    s = np.linspace(0.0, 10 * P, 20001)
    off = plait_offsets(s, P, np.full(s.shape, 0.03))
    for i, j in ((0, 1), (1, 2), (0, 2)):
        at = s[_crossings(off[i, :, 0], off[j, :, 0])]
        assert len(at) == 20  # ten periods: once per half period
        np.testing.assert_allclose(np.diff(at), P / 2, atol=2 * (s[1] - s[0]))  # the sampling
        # a plait: at a crossing one bundle is over the other, and always the same one
        k = _crossings(off[i, :, 0], off[j, :, 0])
        dz = off[i, k, 1] - off[j, k, 1]
        assert np.all(np.abs(dz) > 0.4 * 0.3 * 0.03)
        assert np.all(np.sign(dz) == np.sign(dz[0]))
    # some crossing every sixth of a period, the first at P / 12
    assert last_crossing(10 * P, P) == pytest.approx(P / 12 + np.floor((9 * P - P / 12) /
                                                                      (P / 6)) * P / 6)


@pytest.fixture(scope="module")
def head_scalp():
    project = load_project(SAMPLES / "photo_bob_synthetic.project.json")
    head = load_project_head(project)
    return head, project_scalp(head, project.hairline.points)


def _braid_stroke(points, tie_id=None, period=0.035, width=0.03):
    return SimpleNamespace(kind="braid", id="b1", points=np.asarray(points, float), view="side",
                           params={"tie_id": tie_id, "period_m": period, "width_m": width})


def _arc(p):
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


@pytest.mark.parametrize("model", ["paper", "shape"])
def test_braid_from_a_tie(head_scalp, model):
    head, scalp = head_scalp
    tie_stroke = SimpleNamespace(kind="tie", id="tie1", points=np.array([[-0.113, 0.068]]),
                                 view="side", params={"radius_m": 0.015})
    tie = place_tie(tie_stroke, head)
    c = tie.center_m
    pts = np.array([[c[2], c[1]], [c[2] - 0.03, c[1] - 0.05], [c[2] - 0.04, c[1] - 0.12],
                    [c[2] - 0.035, c[1] - 0.22], [c[2] - 0.03, c[1] - 0.3]])
    braid = solve_braid(_braid_stroke(pts, "tie1"), head, scalp, {"tie1": tie}, model=model,
                        elements=40)
    assert braid.converged
    np.testing.assert_allclose(braid.centre_m[0], c, atol=1e-9)
    # the centre line is as long as the stroke
    assert braid.length_m == pytest.approx(_arc(pts), rel=0.03)
    # ...and hangs like it (side view): its end near the stroke's end
    assert np.linalg.norm(braid.centre_m[-1, [2, 1]] - pts[-1]) < 0.1 * _arc(pts)
    # the three bundles cross each other once per half period down to the last crossing
    across = np.einsum("bkd,kd->bk", braid.bundles_m - braid.centre_m[None],
                       braid.frame[:, :, 0])
    plaited = braid.arc_m <= braid.plait_end_m + 1e-9
    half_periods = braid.plait_end_m / (braid.period_m / 2)
    for i, j in ((0, 1), (1, 2), (0, 2)):
        n = len(_crossings(across[i, plaited], across[j, plaited]))
        assert abs(n - half_periods) <= 1, (n, half_periods)
    # a loose end below the last crossing: at least a period or a fifth of the braid
    assert braid.length_m - braid.plait_end_m >= min(braid.period_m, 0.2 * braid.length_m) - 1e-9
    below = braid.arc_m > braid.plait_end_m + 0.02
    for i, j in ((0, 1), (1, 2), (0, 2)):
        assert len(_crossings(across[i, below], across[j, below])) == 0
    # no bundle enters the head (a thick rod: its hull is half the width)
    dist = head.distance_field
    assert dist.sample(braid.bundles_m.reshape(-1, 3)).min() > 0.0
    # render strands stay inside their bundles down to the band
    strands = braid_shapes(braid, 300, 200, seed=1)
    assert strands.shape == (300, 200, 3)
    k = np.searchsorted(braid.arc_m, 0.5 * braid.plait_end_m)
    r = BUNDLE_RADIUS_FRACTION * braid.width_at(braid.arc_m[k])
    which = np.arange(300) % 3
    centre_pts = braid.bundles_m[which, k]
    near = np.linalg.norm(strands - centre_pts[:, None, :], axis=2).min(axis=1)
    step = braid.length_m / 100
    assert np.all(near <= r + step)


def test_braid_from_the_scalp_and_without_a_root(head_scalp):
    head, scalp = head_scalp
    # starts on the back of the head (the bob's strand stroke 3 starts there)
    project = load_project(SAMPLES / "photo_bob_synthetic.project.json")
    start = project.strand_strokes[2].points[0]
    pts = np.array([start, start + [-0.03, -0.08], start + [-0.03, -0.2]])
    braid = solve_braid(_braid_stroke(pts), head, scalp, {}, model="paper", elements=40)
    assert braid.converged and braid.length_m == pytest.approx(_arc(pts), rel=0.03)
    assert head.distance_field.sample(braid.root_m[None])[0] == pytest.approx(0.0, abs=1e-3)
    with pytest.raises(StrokeError, match="has no root"):
        solve_braid(_braid_stroke(pts + [-0.3, 0.0]), head, scalp, {}, model="paper",
                    elements=40)
    with pytest.raises(StrokeError, match="not in the project"):
        solve_braid(_braid_stroke(pts, "nope"), head, scalp, {}, model="paper", elements=40)


def test_a_hand_made_plait_wanders_but_keeps_its_crossings():
    P, end = 0.035, 0.3
    s = np.linspace(0.0, end, 6001)
    warped, spread = plait_wander(s, end, P, np.random.default_rng(4))
    assert warped[0] == pytest.approx(0.0, abs=1e-12) and warped[-1] == pytest.approx(end)
    slope = np.diff(warped) / np.diff(s)
    assert slope.min() >= 1 - PERIOD_WANDER - 1e-9 and slope.max() <= 1 + PERIOD_WANDER + 1e-9
    assert np.all(np.abs(spread - 1.0) <= WIDTH_WANDER + 1e-12)
    off = plait_offsets(warped, P, 0.03 * spread)
    regular = plait_offsets(s, P, np.full(s.shape, 0.03))
    for i, j in ((0, 1), (1, 2), (0, 2)):
        at = s[_crossings(off[i, :, 0], off[j, :, 0])]
        assert len(at) == len(_crossings(regular[i, :, 0], regular[j, :, 0]))  # as many
        gaps = np.diff(at)
        assert gaps.std() > 0.02 * P / 2  # not regular any more...
        assert np.all(np.abs(gaps - P / 2) < 0.2 * P / 2)  # ...but a plait of that period
    # seeded: the same seed gives the same plait
    np.testing.assert_array_equal(plait_wander(s, end, P, np.random.default_rng(4))[0], warped)
