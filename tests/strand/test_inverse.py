"""Rest-curvature profiles, inverse statics and the curve fit, against independent references.

References: finite differences of the solver's energy (the gravity force), Greenhill's critical
load of a heavy upright column (gamma = 7.837), the exact super-helix of a circular helix, and
forward solves from the natural shape (the inverse must make the drawn shape the equilibrium
the solver reaches with its gravity ramp, not warm-started at the target).
"""

import numpy as np
import pytest

from photohair.errors import ParameterError
from photohair.strand import SphereObstacle, StrandParams, solve_statics, strand_energies
from photohair.strand.inverse import (generalized_force, inverse_rest_curvature,
                                     inverse_rest_curvatures)
from photohair.strand.params import resample_profile
from photohair.strand.shape import chain, fit_curve, node_jacobian

GREENHILL = 7.8373


def _frame(curve):
    t0 = curve[1] - curve[0]
    t0 /= np.linalg.norm(t0)
    n = np.array([1.0, 0.0, 0.0]) if abs(t0[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    n -= (n @ t0) * t0
    return t0, n / np.linalg.norm(n)


# --- the model ------------------------------------------------------------------------------
def test_constant_profile_is_the_papers_kappa0():
    p = StrandParams(0.15, curvature_per_m=40.0, ellipticity=0.2)
    prof = p.replace(rest_curvature=np.tile([0.0, 40.0, 0.0], (17, 1)))
    args = (np.zeros((1, 3)), np.array([[0.0, -1.0, 0.0]]), np.array([[0.0, 0.0, 1.0]]))
    a = solve_statics(p, *args, elements=34)
    b = solve_statics(prof, *args, elements=34)
    assert np.abs(a.points - b.points).max() < 1e-9
    assert a.converged[0] and b.converged[0]


@pytest.mark.parametrize("bad", [np.zeros((3, 2)), np.zeros((0, 3)), [[0.0, np.nan, 0.0]],
                                 [[0.0, 5e3, 0.0]], "abc"])
def test_bad_profiles_are_refused(bad):
    with pytest.raises(ParameterError, match="rest_curvature"):
        StrandParams(0.1, rest_curvature=bad)


def test_profile_resampling_keeps_the_integral():
    prof = np.random.default_rng(1).normal(0, 30, (7, 3))
    out = resample_profile(prof, 11)
    assert np.allclose(out.sum(axis=0) / 11, prof.sum(axis=0) / 7)
    assert np.allclose(resample_profile(prof, 7), prof)
    assert np.allclose(resample_profile(prof, 14)[::2], prof)


# --- kinematics and the gravity force ---------------------------------------------------------
def test_node_jacobian_matches_finite_differences():
    rng = np.random.default_rng(0)
    q = rng.normal(0, 20, (12, 3))
    R0 = np.eye(3)
    x0 = np.zeros(3)
    l = 0.01
    J = node_jacobian(*chain(q, l, R0, x0))
    h = 1e-6
    Jf = np.zeros_like(J)
    for i in range(q.size):
        e = np.zeros(q.size)
        e[i] = h
        xp = chain(q + e.reshape(q.shape), l, R0, x0)[0]
        xm = chain(q - e.reshape(q.shape), l, R0, x0)[0]
        Jf[:, i] = ((xp - xm) / (2 * h)).ravel()
    assert np.abs(J - Jf).max() < 1e-6 * np.abs(Jf).max()


def test_gravity_force_matches_finite_differences_of_the_energy():
    rng = np.random.default_rng(2)
    n_el = 20
    q = rng.normal(0, 25, (n_el, 3))
    p = StrandParams(0.2, ellipticity=0.2, rest_curvature=q)  # elastic term flat at q
    root, d, n = np.zeros(3), np.array([0.0, 0.0, 1.0]), np.array([0.0, -1.0, 0.0])
    G = generalized_force(p, root, d, q, n)
    Gf = np.zeros(q.size)
    h = 1e-4
    for i in range(q.size):
        e = np.zeros(q.size)
        e[i] = h
        ep = strand_energies(p, root[None], d[None], (q + e.reshape(q.shape))[None], n[None])[0]
        em = strand_energies(p, root[None], d[None], (q - e.reshape(q.shape))[None], n[None])[0]
        Gf[i] = (ep[0] - em[0]) / (2 * h)
    assert np.abs(G.ravel() - Gf).max() < 1e-6 * np.abs(Gf).max()


# --- stability: Greenhill ---------------------------------------------------------------------
@pytest.mark.parametrize("length_m", [0.1, 0.2])
def test_upright_strand_above_greenhill_is_unstable_and_needs_gamma_over_7_837(length_m):
    p = StrandParams(length_m)
    inv = inverse_rest_curvature(p, np.zeros(3), [0.0, 1.0, 0.0], np.zeros((60, 3)),
                                 [0.0, 0.0, 1.0])
    gamma = p.gravity_parameter
    assert gamma > GREENHILL and not inv.stable
    assert inv.stiffness_factor == pytest.approx(gamma / GREENHILL, rel=2e-3)
    assert np.allclose(inv.rest_curvature, 0.0, atol=1e-9)  # straight up: no moment


def test_short_upright_strand_is_stable():
    p = StrandParams(0.04)
    inv = inverse_rest_curvature(p, np.zeros(3), [0.0, 1.0, 0.0], np.zeros((40, 3)),
                                 [0.0, 0.0, 1.0])
    assert p.gravity_parameter < GREENHILL and inv.stable
    assert inv.stiffness_factor == pytest.approx(p.gravity_parameter / GREENHILL, rel=2e-3)


# --- inverse then forward -------------------------------------------------------------------------
def _wave(L=0.2):
    s = np.linspace(0, 1, 600)
    return np.stack([np.zeros_like(s), -L * 0.95 * s, 0.012 * np.sin(6 * np.pi * s)], 1)


def _helix(L=0.2, R=0.01, c=0.004):
    s = np.linspace(0, L, 600)
    t = s / np.hypot(R, c)
    return np.stack([R * np.sin(t), -c * t, R * (1 - np.cos(t))], 1)


def _hook(L=0.2):
    s = np.linspace(0, L, 600)
    straight = s < 0.7 * L
    y = np.where(straight, -s, 0.0)
    z = np.zeros_like(s)
    a = (s - 0.7 * L) / 0.02  # 2 cm radius at the tip, turning 3 rad
    y[~straight] = -0.7 * L - 0.02 * np.sin(a[~straight])
    z[~straight] = 0.02 * (1 - np.cos(a[~straight]))
    return np.stack([np.zeros_like(s), y, z], 1)


@pytest.mark.parametrize("make", [_wave, _helix, _hook], ids=["wave", "helix", "hook"])
def test_inverse_then_forward_returns_the_shape(make):
    curve = make()
    d, n = _frame(curve)
    fit = fit_curve(curve, d, n, 60)
    assert fit.max_error_m < 1e-3 * fit.length_m
    p = StrandParams(fit.length_m)
    inv = inverse_rest_curvature(p, curve[0], d, fit.curvatures, n)
    held = p.replace(rest_curvature=inv.rest_curvature)
    res = solve_statics(held, curve[0][None], d[None], n[None], elements=60)
    assert res.converged[0]
    assert np.abs(res.points[0] - fit.points_m).max() < 1e-3 * fit.length_m
    # the drawing itself as the rest shape sags far from it
    sag = solve_statics(p.replace(rest_curvature=fit.curvatures), curve[0][None], d[None],
                        n[None], elements=60)
    assert np.abs(sag.points[0] - fit.points_m).max() > 5e-3 * fit.length_m


def test_batched_inverse_holds_each_shape_from_the_natural_shape():
    # three shapes, three strands of different length, weight and clamp, in one call: each
    # forward solve (natural shape, gravity ramp) returns its own shape
    curves = [_wave(0.2), _helix(0.15), _hook(0.2)]
    ps, roots, dirs, normals, fits = [], [], [], [], []
    for k, c in enumerate(curves):
        c = c + [0.05 * k, 0.0, 0.0]
        d, n = _frame(c)
        fit = fit_curve(c, d, n, 60)
        ps.append(StrandParams(fit.length_m, density_kg_m3=1300.0 * (1 + 0.2 * k)))
        roots.append(c[0])
        dirs.append(d)
        normals.append(n)
        fits.append(fit)
    q = np.stack([f.curvatures for f in fits])
    q0 = inverse_rest_curvatures(ps, roots, dirs, q, normals)
    for k in range(3):
        one = inverse_rest_curvature(ps[k], roots[k], dirs[k], q[k], normals[k],
                                     check_stability=False)
        assert np.allclose(q0[k], one.rest_curvature, rtol=1e-12, atol=1e-9)
    held = [p.replace(rest_curvature=r) for p, r in zip(ps, q0)]
    res = solve_statics(held, roots, dirs, normals, elements=60)
    assert res.converged.all()
    for k in range(3):
        assert np.abs(res.points[k] - fits[k].points_m).max() < 1e-3 * ps[k].length_m
    with pytest.raises(ParameterError, match="strands"):
        inverse_rest_curvatures(ps[:2], roots[:2], dirs[:2], q, normals[:2])


def _combed_back(radius):
    """A strand combed over a sphere of ``radius`` at the origin: from the front, over the top,
    down the back; (curve, clamp direction, curl side away from the sphere, 40-element fit)."""
    th = np.deg2rad(np.linspace(-40, 120, 400))
    curve = np.stack([np.zeros_like(th), radius * np.cos(th), -radius * np.sin(th)], 1)
    d, _ = _frame(curve)
    n = curve[0] - (curve[0] @ d) * d
    n /= np.linalg.norm(n)
    return curve, d, n, fit_curve(curve, d, n, 40)


def test_combed_back_over_a_sphere_is_held_by_contact():
    radius = 0.1
    curve, d, n, fit = _combed_back(radius)
    sphere = SphereObstacle(np.zeros(3), radius, stiffness_n_m=10.0)
    p = StrandParams(fit.length_m)
    free = inverse_rest_curvature(p, curve[0], d, fit.curvatures, n)
    inv = inverse_rest_curvature(p, curve[0], d, fit.curvatures, n, obstacles=[sphere])
    assert len(inv.contact_nodes) > 20 and np.all(inv.contact_forces_n >= 0)
    assert inv.contact_forces_n.sum() > 0.5 * p.weight_per_length_n_m * fit.length_m
    # the head holds it: the rest shape stays near the drawn one instead of a root curl
    assert free.max_rest_change_per_m > 100.0 > 10 * inv.max_rest_change_per_m
    # frictionless, a 28 cm strand on a dome slides sideways unless stiffer (styling product)
    assert not inv.stable and inv.stiffness_factor > 1.0
    stiff = p.replace(young_modulus_pa=p.young_modulus_pa * 1.25 * inv.stiffness_factor)
    inv = inverse_rest_curvature(stiff, curve[0], d, fit.curvatures, n, obstacles=[sphere])
    assert inv.stable
    held = stiff.replace(rest_curvature=inv.rest_curvature)
    res = solve_statics(held, curve[0][None], d[None], n[None], elements=40, obstacles=[sphere])
    assert res.converged[0]
    assert np.abs(res.points[0] - fit.points_m).max() < 1e-3 * fit.length_m


@pytest.mark.parametrize("kp, most", [(100.0, 250), (1000.0, 800)])
def test_stiff_contact_penalty_does_not_fake_a_saddle(kp, most):
    # the combed-back strand held on the sphere by a stiff penalty (as the shape model holds
    # an example's pushes on the hull): its nodes sink micrometres, less than the stability
    # check's difference step moves them.  The check must still see the minimum: no escape
    # from a phantom saddle (same iterations as unchecked), stable, and every nearby shape
    # costs more energy (the independent reference)
    radius = 0.1
    curve, d, n, fit = _combed_back(radius)
    sphere = SphereObstacle(np.zeros(3), radius, stiffness_n_m=kp)
    p = StrandParams(fit.length_m)
    inv = inverse_rest_curvature(p, curve[0], d, fit.curvatures, n, obstacles=[sphere])
    stiff = p.replace(young_modulus_pa=p.young_modulus_pa * 1.25 * inv.stiffness_factor)
    inv = inverse_rest_curvature(stiff, curve[0], d, fit.curvatures, n, obstacles=[sphere])
    held = stiff.replace(rest_curvature=inv.rest_curvature)
    args = (held, curve[0][None], d[None], n[None])
    res = solve_statics(*args, elements=40, obstacles=[sphere])
    plain = solve_statics(*args, elements=40, obstacles=[sphere], check_stability=False)
    assert res.converged[0] and res.stable[0] and res.min_curvature[0] > 0.0
    assert res.iterations[0] == plain.iterations[0]
    # the stiff penalties are in the preconditioner (kernel.contact_precond): with the
    # chain's alone plus a diagonal stand-in for them this took 436 and 1303 iterations
    assert res.iterations[0] <= most
    assert np.abs(res.points[0] - fit.points_m).max() < 1e-3 * fit.length_m
    e0 = strand_energies(*args[:3], res.curvatures, args[3], obstacles=[sphere])[0][0]
    rng = np.random.default_rng(3)
    dq = rng.standard_normal((200, 40, 3)) * (1e-3 / res.element_length_m[0])  # ~1 mrad each
    e = strand_energies([held] * 200, np.repeat(curve[0][None], 200, 0),
                        np.repeat(d[None], 200, 0), res.curvatures + dq,
                        np.repeat(n[None], 200, 0), obstacles=[sphere])[0]
    assert np.all(e > e0)


def test_batched_inverse_with_contacts_is_each_strands_own():
    # the sphere test's combed-back shape for two strands of different weight in one batch:
    # each gets the rest curvature (pushes chosen by its own NNLS) of its single inverse
    radius = 0.1
    curve, d, n, fit = _combed_back(radius)
    sphere = SphereObstacle(np.zeros(3), radius, stiffness_n_m=10.0)
    ps = [StrandParams(fit.length_m), StrandParams(fit.length_m, density_kg_m3=2000.0)]
    q0 = inverse_rest_curvatures(ps, [curve[0]] * 2, [d] * 2, np.stack([fit.curvatures] * 2),
                                 [n] * 2, obstacles=[sphere])
    for k, p in enumerate(ps):
        one = inverse_rest_curvature(p, curve[0], d, fit.curvatures, n, obstacles=[sphere],
                                     check_stability=False)
        assert len(one.contact_nodes) > 20
        assert np.allclose(q0[k], one.rest_curvature, rtol=1e-10, atol=1e-9)
    assert not np.allclose(q0[0], q0[1])  # the heavier one needs another rest shape


def test_contact_preconditioner_is_the_chain_plus_the_stiff_pushes():
    # kernel.contact_precond + precond_apply_contacts against a dense reference: the chain
    # matrix (from precond_apply's columns) plus k u u^T for each stiff penalty, u = J_j^T n
    # from node_jacobian; contacts whose stiffness is below the chain's are left out
    from photohair.strand import _kernel
    from photohair.strand.shape import chain_sweep
    rng = np.random.default_rng(5)
    n_el, l = 10, 0.01
    q = rng.standard_normal((n_el, 3)) * 5.0
    kdiag = np.array([2e-10, 2e-10, 1.5e-10])
    tension = np.linspace(1e-4, 1e-5, n_el)
    X, R, DH, AM, _ = chain_sweep(q, l, np.eye(3), np.zeros(3), mass=np.zeros(n_el + 1),
                                  gvec=np.zeros(3), want_grad=True)
    cp, den = np.zeros((3, n_el)), np.zeros((3, n_el))
    _kernel.precond_factor(l, kdiag, tension, cp, den)
    n = 3 * n_el
    minv = np.zeros((n, n))
    for i in range(n):
        _kernel.precond_apply(kdiag, l, cp, den, np.eye(n)[i], minv[:, i])
    m_chain = np.linalg.inv(minv)
    # spheres touching nodes 4 and 7 and, pushing along its tangent, node 1 (a push the
    # chain hardly feels: below the chain's stiffness, left out)
    J = node_jacobian(X, R, DH, AM).reshape(n_el + 1, 3, n)
    nodes, rows, us = (1, 4, 7), [], []
    for j in nodes:
        nrm = rng.standard_normal(3) if j > 1 else X[2] - X[1]
        nrm /= np.linalg.norm(nrm)
        rows.append([*(X[j] - (0.01 - 1e-4) * nrm), 0.01])
        us.append(J[j].T @ nrm)
    spheres = np.array(rows)
    ratio = np.array([u @ minv @ u for u in us])  # per unit penalty stiffness
    kpen = 10.0 * _kernel.STIFF_CONTACT / ratio[1:].min()
    assert kpen * ratio[0] < _kernel.STIFF_CONTACT
    m_full = m_chain + sum(kpen * np.outer(u, u) for u in us[1:])
    cmax = 3 * (n_el + 1)
    U, Z, L = np.zeros((cmax, n)), np.zeros((cmax, n)), np.zeros((cmax, cmax))
    keys = np.zeros(cmax + 1, dtype=np.int64)
    keys[0] = -1
    c = _kernel.contact_precond(X, R, DH, AM, np.zeros((1, 1, 1)), np.zeros(3), 1.0,
                                np.zeros(n_el + 1), kpen, spheres, np.zeros(6), l, kdiag, cp,
                                den, U, Z, L, keys)
    assert c == 2
    v = rng.standard_normal(n)
    out, w = np.zeros(n), np.zeros(cmax)
    _kernel.precond_apply_contacts(kdiag, l, cp, den, c, Z, L, v, out, w)
    ref = np.linalg.solve(m_full, v)
    assert np.abs(out - ref).max() < 1e-8 * np.abs(ref).max()
    # the same penalties acting again: the factorization is kept (-1)
    assert _kernel.contact_precond(X, R, DH, AM, np.zeros((1, 1, 1)), np.zeros(3), 1.0,
                                   np.zeros(n_el + 1), kpen, spheres, np.zeros(6), l, kdiag,
                                   cp, den, U, Z, L, keys) == -1
