"""Contact terms: the head hull (signed distance grid) and the push-back sphere."""

import numpy as np
import pytest

from photohair.errors import ParameterError
from photohair.strand import SignedDistanceObstacle, SphereObstacle, StrandParams, solve_statics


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
    hull = np.minimum(offset, 0.8 * s)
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
