"""Signed distance field: analytic sphere, trimesh on the head, caching, lookup."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from photohair.errors import MeshError, ParameterError
from photohair.head import DistanceField, distance_field
from photohair.head.distance import clear_memory_cache

from .conftest import SPHERE_RADIUS_M as R


@pytest.fixture(scope="module")
def sphere_field(sphere):
    return distance_field(sphere, spacing_m=0.004, margin_m=0.1, cache_dir=False)


def test_layout(sphere_field):
    f = sphere_field
    assert f.values.flags.c_contiguous and f.values.dtype == np.float64
    assert f.origin.shape == (3,) and isinstance(f.spacing_m, float)
    # value at node (i, j, k) is the distance at origin + spacing * (i, j, k)
    ijk = np.array([[10, 20, 30], [0, 0, 0], [f.shape[0] - 1, 5, 7]])
    pts = f.origin + f.spacing_m * ijk
    np.testing.assert_allclose(f.sample(pts), f.values[tuple(ijk.T)], atol=1e-12)


def test_sphere_matches_analytic(sphere_field, sphere):
    rng = np.random.default_rng(0)
    p = rng.uniform(-0.2, 0.2, size=(5000, 3))
    exact = np.linalg.norm(p, axis=1) - R
    # the icosphere's faces lie inside the true sphere by up to ~0.3 mm
    err = np.abs(sphere_field.sample(p) - exact)
    assert np.median(err) < 4e-4
    assert err.max() < 2e-3
    inside = exact < -0.005
    assert (sphere_field.sample(p[inside]) < 0).all()


def test_gradient_is_radial(sphere_field):
    rng = np.random.default_rng(2)
    d = rng.normal(size=(500, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    p = d * rng.uniform(0.05, 0.18, size=(500, 1))
    g = sphere_field.gradient(p)
    cos = np.einsum("ij,ij->i", g, d) / np.linalg.norm(g, axis=1)
    assert np.median(cos) > 0.995
    assert np.percentile(cos, 5) > 0.97
    assert np.median(np.abs(np.linalg.norm(g, axis=1) - 1.0)) < 0.02


def test_gradient_matches_finite_differences(sphere_field):
    rng = np.random.default_rng(3)
    p = rng.uniform(-0.15, 0.15, size=(200, 3))
    h = 1e-6
    fd = np.stack(
        [(sphere_field.sample(p + h * e) - sphere_field.sample(p - h * e)) / (2 * h) for e in np.eye(3)],
        axis=1,
    )
    np.testing.assert_allclose(sphere_field.gradient(p), fd, atol=1e-4)


def _newton_reference(field, p, level, iterations, only_below):
    """The moves of DistanceField.push_out / snap written out with sample() and gradient()."""
    p = np.array(p)
    for _ in range(iterations):
        d = field.sample(p)
        move = np.isfinite(d) & ((d < level) if only_below else True)
        g = field.gradient(p[move])
        gn = np.linalg.norm(g, axis=1, keepdims=True)
        g = np.where(gn > 0, g / np.maximum(gn, 1e-12), 0.0)
        p[move] += (level - d[move])[:, None] * g
    return p


def test_push_out_and_snap_move_points_to_their_level(sphere_field):
    rng = np.random.default_rng(7)
    d = rng.normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    p = d * rng.uniform(0.05, 0.16, size=(3000, 1))  # inside, on and outside the sphere
    clearance = 0.004
    out = sphere_field.push_out(p, clearance, iterations=5)
    np.testing.assert_allclose(out, _newton_reference(sphere_field, p, clearance, 5, True),
                               atol=1e-12)
    far = sphere_field.sample(p) >= clearance
    np.testing.assert_array_equal(out[far], p[far])  # clear points are not moved
    assert sphere_field.sample(out).min() > clearance - 1e-4
    # analytic: a pushed point ends on the sphere of radius R + clearance, along its ray
    moved = ~far
    np.testing.assert_allclose(np.linalg.norm(out[moved], axis=1), R + clearance, atol=2e-3)
    cos = np.einsum("ij,ij->i", out[moved], d[moved]) / np.linalg.norm(out[moved], axis=1)
    assert np.percentile(cos, 5) > 0.99
    on = sphere_field.snap(p.reshape(30, 100, 3), iterations=3)
    assert on.shape == (30, 100, 3)
    np.testing.assert_allclose(on.reshape(-1, 3), _newton_reference(sphere_field, p, 0.0, 3,
                                                                    False), atol=1e-12)
    assert np.abs(sphere_field.sample(on)).max() < 1e-4


def test_outside_grid(sphere_field):
    p = np.array([[1.0, 0.0, 0.0]])
    assert sphere_field.sample(p)[0] == pytest.approx(1.0 - R, abs=3e-3)
    np.testing.assert_allclose(sphere_field.gradient(p)[0], (1, 0, 0), atol=1e-9)


def test_head_matches_trimesh(head):
    field = head.distance_field
    m = head.mesh
    rng = np.random.default_rng(5)
    near = m.sample(600, seed=5) + rng.normal(scale=0.01, size=(600, 3))
    far = rng.uniform(m.bounds[0] - 0.2, m.bounds[1] + 0.2, size=(400, 3))
    p = np.vstack([near, far])
    ref = -trimesh.proximity.signed_distance(m, p)  # trimesh: positive inside
    err = np.abs(field.sample(p) - ref)
    assert np.median(err) < 5e-4
    assert np.percentile(err, 95) < 1.5e-3
    assert err.max() < 4e-3
    wrong_sign = np.sign(field.sample(p)) != np.sign(ref)
    assert np.all(np.abs(ref[wrong_sign]) < 2e-3)


def test_disk_cache_round_trip(tmp_path, sphere):
    clear_memory_cache()
    a = distance_field(sphere, spacing_m=0.01, margin_m=0.05, cache_dir=tmp_path)
    files = list(tmp_path.glob("sdf_*.npz"))
    assert len(files) == 1
    clear_memory_cache()
    b = distance_field(sphere, spacing_m=0.01, margin_m=0.05, cache_dir=tmp_path)
    assert b is not a
    np.testing.assert_array_equal(a.values, b.values)
    assert distance_field(sphere, spacing_m=0.01, margin_m=0.05, cache_dir=tmp_path) is b  # memory
    files[0].write_bytes(b"corrupt")
    clear_memory_cache()
    c = distance_field(sphere, spacing_m=0.01, margin_m=0.05, cache_dir=tmp_path)
    np.testing.assert_array_equal(a.values, c.values)


def test_open_mesh_gets_closed(sphere):
    cut = sphere.triangles_center[:, 1] > -0.095
    open_mesh = trimesh.Trimesh(sphere.vertices, sphere.faces[cut])
    assert not open_mesh.is_watertight
    f = distance_field(open_mesh, spacing_m=0.01, margin_m=0.05, cache_dir=False)
    assert f.sample([[0.0, 0.0, 0.0]])[0] == pytest.approx(-R, abs=0.01)
    assert f.sample([[0.0, 0.15, 0.0]])[0] == pytest.approx(0.05, abs=0.005)


def test_unclosable_mesh_raises():
    # three fins sharing one edge: non-manifold, no cap can close it
    fins = trimesh.Trimesh(
        [[0, 0, 0], [0, 0.2, 0], [0.1, 0.1, 0], [-0.1, 0.1, 0], [0, 0.1, 0.1]],
        [[0, 1, 2], [0, 1, 3], [0, 1, 4]],
        process=False,
    )
    with pytest.raises(MeshError, match="watertight"):
        distance_field(fins, spacing_m=0.01, margin_m=0.02, cache_dir=False)


def test_bad_parameters(sphere):
    with pytest.raises(ParameterError):
        distance_field(sphere, spacing_m=0.0, cache_dir=False)
    with pytest.raises(ParameterError):
        DistanceField(origin=np.zeros(2), spacing_m=0.1, values=np.zeros((2, 2, 2)))
