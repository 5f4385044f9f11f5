"""The hull a node meets under a volume envelope (the kernel's ``hull_at``), and strands whose
start passes through a thin part of the head."""

import numpy as np
import pytest

from photohair.strand import HullEnvelope, SignedDistanceObstacle, StrandParams, solve_statics
from photohair.strand import _kernel
from photohair.strand._kernel import HULL_BLEND_M

BASE, TOP = 0.002, 0.06


def _envelope(inner=0.03, outer=0.07, seed=0):
    """An envelope about (u, v) = (0, 0.03) whose thickness wanders 2-52 mm around the head."""
    rng = np.random.default_rng(seed)
    t = BASE + 0.05 * rng.random(180)
    t = np.convolve(np.r_[t[-5:], t, t[:5]], np.ones(5) / 5, "same")[5:-5]
    return HullEnvelope([0.0, 0.03], BASE, TOP, np.clip(t, BASE, TOP), inner, outer)


def _hull(env, h, off, p1, p2):
    return _kernel.hull_at(np.r_[np.zeros(3), env.packed()], h, off, p1, p2)


def test_the_hull_slope_is_its_derivative_and_the_hull_never_rises_above_the_ramp():
    # the penalty's force uses (dH/dy, dH/dz): central differences of the hull itself agree
    # everywhere, across the ramp / envelope switch, the base floor and the blend near the
    # centre; and the hull is never above the ramped offset h (so a node at a distance >= h
    # meets no hull, which the kernel counts on to skip the envelope there)
    env = _envelope()
    rng = np.random.default_rng(1)
    e = 1e-7
    for _ in range(4000):
        p1, p2 = rng.uniform(-0.15, 0.2), rng.uniform(-0.15, 0.15)
        off = rng.uniform(0.0, TOP)
        h = rng.uniform(0.0, off)
        H, hy, hz = _hull(env, h, off, p1, p2)
        assert H <= h + 1e-15
        fy = (_hull(env, h, off, p1 + e, p2)[0] - _hull(env, h, off, p1 - e, p2)[0]) / (2 * e)
        fz = (_hull(env, h, off, p1, p2 + e)[0] - _hull(env, h, off, p1, p2 - e)[0]) / (2 * e)
        assert abs(fy - hy) < 1e-5 * max(1.0, abs(hy)) and abs(fz - hz) < 1e-5 * max(1.0, abs(hz))


def test_the_outer_layer_is_the_table_around_the_head_and_its_mean_beside_it():
    env = _envelope()
    theta = np.deg2rad(np.arange(-180.0, 180.0, 2.0))  # the table's own angles
    for r, want in ((0.12, env.thickness_m), (0.01, np.full(180, np.mean(env.thickness_m)))):
        got = [_hull(env, TOP, TOP, 0.03 + r * np.sin(a), r * np.cos(a))[0] for a in theta]
        # (within the blends into the floor and the ramp: at most HULL_BLEND_M / 4 below)
        assert np.all(np.asarray(got) <= want + 1e-12)
        assert np.all(np.asarray(got) >= want - HULL_BLEND_M / 4 - 1e-12)
    # a layer halfway keeps half the thickness above the base; the base layer and offsets
    # below it (a ramp near its root) are not touched
    half = BASE + 0.5 * (TOP - BASE)
    a = np.deg2rad(40.0)
    t = _hull(env, TOP, TOP, 0.03 + 0.12 * np.sin(a), 0.12 * np.cos(a))[0]
    assert _hull(env, half, half, 0.03 + 0.12 * np.sin(a), 0.12 * np.cos(a))[0] == \
        pytest.approx(BASE + 0.5 * (t - BASE), abs=HULL_BLEND_M / 4)
    assert _hull(env, BASE, BASE, 0.15, 0.0)[0] == BASE
    assert _hull(env, 0.001, TOP, 0.15, 0.0)[0] == 0.001
    # near the centre, where the side-view angle turns fast (its slope grows as 1 / r), the
    # hull's slope stays bounded: none within inner_m, and over the blend at most the table's
    # at outer_m plus the blend's own (smoothstep: 1.5 / (outer - inner) x |T - mean|)
    def slope(r):
        return max(np.hypot(*_hull(env, TOP, TOP, 0.03 + r * np.sin(a), r * np.cos(a))[1:])
                   for a in theta)

    assert slope(0.002) == 0.0 and slope(0.02) == 0.0
    bound = slope(0.07) + 1.5 / 0.04 * np.max(np.abs(env.thickness_m - env.thickness_m.mean()))
    assert max(slope(r) for r in (0.035, 0.045, 0.055, 0.065)) <= bound


def test_a_strand_started_through_a_thin_part_of_the_head_is_solved_from_its_clamp_line(
        monkeypatch):
    # a stiff curl clamped on a 2 cm plate (an eye socket's floor, an ear): its natural
    # circle passes through the plate, and the penalty pushes each node toward its nearest
    # face, so the part past the plate's middle is pushed out below it: the strand settles
    # across the plate, 8 mm inside.  Solved again from its clamp line, the curl ramped in,
    # it lies on top
    import trimesh

    import photohair.strand.statics as statics
    from photohair.head import distance_field

    field = distance_field(trimesh.creation.box(extents=(0.3, 0.02, 0.3)), spacing_m=0.002,
                           margin_m=0.08, cache_dir=False)
    root = np.array([[0.0, 0.01, 0.0]])
    d = np.array([[0.0, 0.3, 1.0]]) / np.hypot(0.3, 1.0)
    n = np.array([[0.0, -1.0, 0.3]])
    n -= (n @ d.T) * d
    n /= np.linalg.norm(n)
    params = StrandParams(length_m=0.16, curvature_per_m=1 / 0.03, young_modulus_pa=4e9,
                          radius_m=4e-5)
    ob = SignedDistanceObstacle.from_field(field, offset_m=0.002, ramp=0.8)

    def deepest(gravity):
        res = solve_statics(params, root, d, n, elements=40, obstacles=[ob], gravity=gravity)
        assert res.converged.all() and res.stable.all()
        return -min(float(field.sample(res.points[0, 1:]).min()), 0.0)

    for g in ((0.0, 0.0, 0.0), (0.0, -9.81, 0.0)):
        assert deepest(g) < 0.002
    monkeypatch.setattr(statics, "TRAPPED_DEPTH_M", np.inf)  # without the second solve
    assert deepest((0.0, 0.0, 0.0)) > 0.005
