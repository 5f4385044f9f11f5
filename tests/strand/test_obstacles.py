"""Contact terms: the head hull (signed distance grid) and the push-back sphere."""

import numpy as np
import pytest

from photohair.errors import ParameterError
from photohair.strand import SignedDistanceObstacle, SphereObstacle, StrandParams, solve_statics
from photohair.strand.obstacles import HULL_RAMP


def sphere_grid(radius=0.1, h=0.004, half=0.5):
    xs = np.arange(-half, half + h / 2, h)
    X, Y, Z = np.meshgrid(xs, xs, xs, indexing="ij")
    return np.array([-half] * 3), h, np.sqrt(X ** 2 + Y ** 2 + Z ** 2) - radius


@pytest.fixture(scope="module")
def ball():
    return sphere_grid()


def test_strands_drape_over_the_head_outside_their_hull(ball):
    origin, h, values = ball
    # roots around the top of a 10 cm ball, clamped along the normal; 30 cm hair drapes over
    a = np.linspace(-1.0, 1.0, 5)
    n = np.stack([np.sin(a), np.cos(a), 0 * a], axis=1)
    roots = 0.1 * n
    offset = 0.01
    ob = SignedDistanceObstacle(origin, h, values, offset_m=offset)
    p = StrandParams(0.3, 20.0)
    free = solve_statics([p] * 5, roots, n)
    r = solve_statics([p] * 5, roots, n, obstacles=[ob])
    assert r.converged.all()
    d = np.linalg.norm(r.points, axis=2) - 0.1
    s = np.linspace(0, 0.3, r.points.shape[1])
    hull = np.minimum(offset, HULL_RAMP * s)  # a root along the normal: its ray rises as s
    # within the penalty's sag (a few mm) of the hull, never inside the ball
    assert np.all(d[:, 1:] > hull[1:] - 0.003)
    assert np.all(d > -1e-9)
    # without the obstacle the same strands pass through the ball
    assert (np.linalg.norm(free.points, axis=2) - 0.1).min() < -0.02


def test_push_back_sphere_keeps_hair_out(ball):
    p = StrandParams(0.25, 0.0)
    root = np.array([[0.0, 0.1, 0.05]])
    sphere = SphereObstacle([0.0, -0.02, 0.12], 0.08)
    free = solve_statics(p, root, [[0.0, 0.3, 0.95]])
    pushed = solve_statics(p, root, [[0.0, 0.3, 0.95]], obstacles=[sphere])
    dist = lambda pts: np.linalg.norm(pts - sphere.center_m, axis=-1)  # noqa: E731
    assert dist(free.points[0]).min() < 0.06  # the free strand falls through the sphere
    assert dist(pushed.points[0]).min() > 0.08 - 0.004


def test_obstacle_validation():
    with pytest.raises(ParameterError, match="values"):
        SignedDistanceObstacle(np.zeros(3), 0.01, np.zeros((1, 5, 5)))
    with pytest.raises(ParameterError, match="spacing_m"):
        SignedDistanceObstacle(np.zeros(3), -1.0, np.zeros((3, 3, 3)))
    with pytest.raises(ParameterError, match="radius_m"):
        SphereObstacle([0, 0, 0], 0.0)


def test_the_hull_rises_as_the_roots_straight_continuation_clears_the_head(ball):
    # a root on top of the 10 cm ball leaving at angle a from the normal: its ray is
    # sqrt(R^2 + 2 R s cos a + s^2) - R above the ball (analytic), and the hull is
    # min(offset, ramp * that); a root tangent to the ball (a = 90 deg) still gets a hull
    # (rising as s^2 / 2R), where a linear ramp below cos(a) would give it none
    origin, h, values = ball
    R, offset = 0.1, 0.03
    a = np.deg2rad([0.0, 45.0, 70.0, 90.0])
    dirs = np.stack([np.sin(a), np.cos(a), 0 * a], axis=1)
    roots = np.tile([0.0, R, 0.0], (4, 1))
    s = np.linspace(0.0, 0.15, 31)
    ob = SignedDistanceObstacle(origin, h, values, offset_m=offset, ramp=0.9)
    got = ob.hull_m(roots, dirs, s)
    ray = np.sqrt(R ** 2 + 2 * R * s[None] * np.cos(a)[:, None] + s[None] ** 2) - R
    np.testing.assert_allclose(got, np.minimum(offset, 0.9 * ray), atol=3e-4)
    assert got[3, -1] == pytest.approx(offset) and got[3, 5] > 0.0
    # per strand offsets, and arc lengths per strand
    two = SignedDistanceObstacle(origin, h, values, offset_m=np.array([0.01, 0.02]))
    g2 = two.hull_m(roots[:2], dirs[:2], np.tile(s, (2, 1)))
    assert g2[0].max() == pytest.approx(0.01) and g2[1].max() == pytest.approx(0.02)


def test_tilted_roots_stand_on_their_layer(ball):
    # roots round the top of the ball, tilted 70 deg from the normal toward the back (the
    # shape model's least tilt) stand on their 2 cm layer where their ray clears it, within
    # the penalty's sag, never inside the ball
    origin, h, values = ball
    t = np.linspace(-0.6, 0.6, 5)
    n = np.stack([np.sin(t), np.cos(t), 0 * t], axis=1)
    tang = np.stack([np.cos(t), -np.sin(t), 0 * t], axis=1)
    tilt = np.deg2rad(70.0)
    dirs = np.cos(tilt) * n + np.sin(tilt) * tang
    roots = 0.1 * n
    offset = 0.02
    ob = SignedDistanceObstacle(origin, h, values, offset_m=offset)
    r = solve_statics([StrandParams(0.25, 25.0)] * 5, roots, dirs, obstacles=[ob])
    assert r.converged.all()
    d = np.linalg.norm(r.points, axis=2) - 0.1
    s = np.linspace(0, 0.25, r.points.shape[1])
    hull = ob.hull_m(roots, dirs, np.tile(s, (5, 1)))
    assert np.all(d[:, 1:] > hull[:, 1:] - 0.003)
    full = hull >= offset - 1e-9
    assert full[:, -1].all() and np.all(d[full] > offset - 0.003)
    # ... from 4.4 cm of the root on (0.9 of the 70 deg ray reaches 2 cm there; the linear
    # ramp 0.9 cos(70 deg) that keeps the same root clear reaches it at 6.5 cm)
    assert np.all(s[np.argmax(full, axis=1)] < 0.055)  # (nodes 5 mm apart)
