"""Rest shapes against closed forms and independent references (PHYSICS.md checks)."""

import numpy as np
import pytest

from photohair.errors import ParameterError
from photohair.strand import StrandParams, helix_points, solve_statics
from photohair.strand.statics import strand_energies
from tests.strand.conftest import heavy_elastica_tip, params_for_gamma


@pytest.mark.parametrize("ellipticity", [0.0, 0.15, 0.3])
@pytest.mark.parametrize("elements", [7, 40])
def test_no_gravity_curl_is_exact_circular_arc(ellipticity, elements):
    kappa, length = 60.0, 0.25
    p = StrandParams(length, kappa, ellipticity)
    t, n = np.array([0.3, 0.4, np.sqrt(1 - 0.25)]), None
    t /= np.linalg.norm(t)
    n = np.cross(t, [1.0, 0.0, 0.0])
    n /= np.linalg.norm(n)
    root = np.array([0.01, 0.02, -0.03])
    r = solve_statics(p, root[None], t[None], n[None], gravity=(0, 0, 0), elements=elements)
    assert r.converged.all()
    s = np.linspace(0, length, elements + 1)[:, None]
    ref = root + np.sin(kappa * s) / kappa * t + (1 - np.cos(kappa * s)) / kappa * n
    np.testing.assert_allclose(r.points[0], ref, atol=1e-12)


def test_no_gravity_straight_strand_stays_straight():
    p = StrandParams(0.3, 0.0, 0.2)
    r = solve_statics(p, [[0, 0, 0]], [[0, 1.0, 0]], gravity=(0, 0, 0))
    s = np.linspace(0, 0.3, r.points.shape[1])
    np.testing.assert_allclose(r.points[0], np.c_[0 * s, s, 0 * s], atol=1e-12)


@pytest.mark.parametrize("gamma", [0.05, 0.5, 2.0, 8.0, 30.0, 100.0, 1000.0])
def test_heavy_elastica_matches_bvp(gamma, horizontal_clamp):
    roots, dirs, normals = horizontal_clamp
    p = params_for_gamma(gamma)
    r = solve_statics(p, roots, dirs, normals, elements=40)
    assert r.converged.all()
    reach, drop = heavy_elastica_tip(gamma)
    tip = r.points[0, -1] / p.length_m
    assert abs(-tip[1] - drop) < 0.005
    assert abs(tip[2] - reach) < 0.005
    assert abs(tip[0]) < 1e-6  # stays in the plane (up to the 1e-6 perturbation)


def test_small_load_tends_to_linear_beam(horizontal_clamp):
    roots, dirs, normals = horizontal_clamp
    for gamma in (1e-3, 1e-2):
        p = params_for_gamma(gamma)
        r = solve_statics(p, roots, dirs, normals)
        drop = -r.points[0, -1, 1] / p.length_m
        assert drop == pytest.approx(gamma / 8.0, rel=0.01)  # q L^4 / (8 E I) over L


@pytest.mark.parametrize("p", [params_for_gamma(300.0, 0.3),
                               StrandParams(0.3, 50.0, 0.1),
                               StrandParams(0.2, 110.0, 0.0)])
def test_doubling_elements_changes_tip_less_than_half_percent(p):
    # a set-up without mirror symmetry (curl plane tilted off the vertical), so that the
    # comparison is not between the two handed twins of a symmetric problem
    tips = []
    normal = [[np.sin(0.5), -np.cos(0.5), 0.0]]
    for n_el in (30, 60):
        r = solve_statics(p, [[0, 0, 0]], [[0, 0, 1.0]], normal, elements=n_el)
        assert r.converged.all()
        tips.append(r.points[0, -1])
    assert np.linalg.norm(tips[0] - tips[1]) < 0.005 * p.length_m


def _upright(gamma):
    p = params_for_gamma(gamma, 0.05)
    return p, solve_statics(p, [[0, 0, 0]], [[0, 1.0, 0]], [[1.0, 0, 0]], elements=40)


def test_greenhill_column_stays_up_below_critical_load():
    p, r = _upright(0.95 * 7.837)
    assert r.converged.all()
    tip = r.points[0, -1]
    assert np.hypot(tip[0], tip[2]) < 1e-6 * p.length_m
    assert r.min_curvature[0] > 0


def test_greenhill_column_droops_above_critical_load():
    p, r = _upright(1.1 * 7.837)
    assert r.converged.all()
    tip = r.points[0, -1]
    assert np.hypot(tip[0], tip[2]) > 0.1 * p.length_m
    # lower energy than the straight column (whose energy is m g L / 2 up)
    straight = np.zeros_like(r.curvatures)
    e_straight, _ = strand_energies(p, [[0, 0, 0]], [[0, 1.0, 0]], straight, [[1.0, 0, 0]])
    assert r.energy[0] < e_straight[0]


def test_stiffer_hangs_less_heavier_hangs_more(horizontal_clamp):
    roots, dirs, normals = horizontal_clamp
    base = StrandParams(0.15, 0.0)
    ps = [base, base.replace(young_modulus_pa=4e9), base.replace(density_kg_m3=2600.0)]
    r = solve_statics(ps, np.repeat(roots, 3, 0), np.repeat(dirs, 3, 0))
    drop = -r.points[:, -1, 1]
    assert drop[1] < drop[0] < drop[2]


def test_energy_below_natural_and_stable_under_perturbation():
    rng = np.random.default_rng(3)
    ps = [StrandParams(0.3, 40.0, 0.1), StrandParams(0.1, 0.0), StrandParams(0.5, 80.0, 0.2)]
    dirs = np.array([[0, 0.6, 0.8], [0, 0, 1.0], [0.5, 0.5, np.sqrt(0.5)]])
    roots = np.zeros((3, 3))
    r = solve_statics(ps, roots, dirs)
    assert r.converged.all() and np.all(r.min_curvature > 0)
    natural = np.zeros_like(r.curvatures)
    natural[:, :, 1] = [[p.curvature_per_m] for p in ps]
    e_nat, _ = strand_energies(ps, roots, dirs, natural)
    assert np.all(r.energy < e_nat)
    e_back, _ = strand_energies(ps, roots, dirs, r.curvatures)
    np.testing.assert_allclose(e_back, r.energy, rtol=1e-12, atol=1e-18)
    for _ in range(20):
        scale = 1e-3 * np.maximum(natural[:, :1, 1:2], 1.0)
        trial = r.curvatures + scale * rng.standard_normal(r.curvatures.shape)
        e_trial, _ = strand_energies(ps, roots, dirs, trial)
        assert np.all(e_trial >= r.energy - 1e-15)


def test_curl_plane_containing_gravity_leaves_the_planar_saddle():
    # horizontal clamp, curl toward gravity: the planar solution exists by symmetry; at this
    # curliness it is unstable (at 40 1/m the planar curl is still a minimum)
    p = StrandParams(0.3, 80.0, 0.0)
    args = ([[0, 0, 0]], [[0, 0, 1.0]], [[0, -1.0, 0]])
    planar = solve_statics(p, *args, perturbation=0.0, check_stability=False)
    assert np.abs(planar.points[0, :, 0]).max() < 1e-9  # symmetric branch stays planar
    r = solve_statics(p, *args)
    assert r.converged.all() and r.min_curvature[0] > 0
    assert np.abs(r.points[0, :, 0]).max() > 0.01  # a 3-D helix
    assert r.energy[0] < planar.energy[0]
    # and the planar shape really is a saddle: the solver's own check finds it unstable
    checked = solve_statics(p, *args, perturbation=0.0, check_stability=True)
    assert checked.energy[0] < planar.energy[0] - 1e-12


def test_equilibrium_moment_balance():
    """Independent check: at a rest shape, the internal moment at the middle of element k,
    R K (Omega - Omega0), balances the moment of the weight beyond that point."""
    p = StrandParams(0.25, 30.0, 0.1)
    r = solve_statics(p, [[0, 0, 0]], [[0, 0.5, np.sqrt(0.75)]], elements=60)
    pts, frames, om = r.points[0], r.frames[0], r.curvatures[0]
    n_el = om.shape[0]
    l = p.length_m / n_el
    K = np.array(p.stiffness_nm2)
    w = p.weight_per_length_n_m
    m_int, m_ext = [], []
    for k in range(5, n_el - 5, 5):
        mid = 0.5 * (pts[k] + pts[k + 1])
        internal = frames[k] @ (K * (om[k] - [0, p.curvature_per_m, 0]))
        # moment of the weight beyond the element (lumped as in the model) about its midpoint,
    # which the distal part exerts on the proximal part: the internal moment m(s)
        masses = np.full(n_el + 1, w * l)
        masses[-1] *= 0.5
        arm = pts[k + 1:] - mid
        force = masses[k + 1:, None] * np.array([0, -1.0, 0])
        ext = np.cross(arm, force).sum(0)
        m_int.append(internal)
        m_ext.append(ext)
    m_int, m_ext = np.array(m_int), np.array(m_ext)
    scale = np.abs(m_ext).max()
    # the balance holds to the discretisation order (half an element of weight)
    assert np.abs(m_int - m_ext).max() < 0.02 * scale


def test_batch_equals_individual_solves():
    ps = [StrandParams(0.2, 20.0), StrandParams(0.35, 60.0, 0.2), StrandParams(0.08)]
    dirs = np.array([[0, 1.0, 0], [0, 0, 1.0], [1.0, 0, 0]])
    batch = solve_statics(ps, np.zeros((3, 3)), dirs, elements=40)
    for i, p in enumerate(ps):
        one = solve_statics(p, [[0, 0, 0]], dirs[i:i + 1], elements=40, seed=0)
        assert np.linalg.norm(one.points[0, -1] - batch.points[i, -1]) < 1e-3 * p.length_m


def test_bad_inputs_are_named():
    p = StrandParams(0.2)
    with pytest.raises(ParameterError, match="directions"):
        solve_statics(p, [[0, 0, 0]], [[0, 0, 0]])
    with pytest.raises(ParameterError, match="roots"):
        solve_statics(p, [[0, np.nan, 0]], [[0, 1, 0]])
    with pytest.raises(ParameterError, match="normals"):
        solve_statics(p, [[0, 0, 0]], [[0, 1, 0]], [[0, 2.0, 0]])
    with pytest.raises(ParameterError, match="roots"):
        solve_statics([p, p], [[0, 0, 0]] * 3, [[0, 1, 0]] * 2)


def test_helix_points_follow_the_exact_arc():
    kappa, length = 80.0, 0.2
    r = solve_statics(StrandParams(length, kappa), [[0, 0, 0]], [[0, 0, 1.0]], [[0, 1.0, 0]],
                      gravity=(0, 0, 0), elements=10)
    dense = helix_points(r, per_element=5)
    assert dense.shape == (1, 51, 3)
    s = np.linspace(0, length, 51)
    ref = np.c_[0 * s, (1 - np.cos(kappa * s)) / kappa, np.sin(kappa * s) / kappa]
    np.testing.assert_allclose(dense[0], ref, atol=1e-12)
    np.testing.assert_allclose(dense[0, ::5], r.points[0], atol=1e-15)


# --- warm starts ------------------------------------------------------------------------------
def test_warm_start_at_the_equilibrium_returns_it_in_few_steps(horizontal_clamp):
    # started at the shape the cold solve (natural shape, gravity ramp) found, the solve ends
    # there again, checked, in a fraction of the iterations
    roots, dirs, normals = horizontal_clamp
    p = StrandParams(0.2, 60.0, 0.2)
    cold = solve_statics(p, roots, dirs, normals, elements=40)
    warm = solve_statics(p, roots, dirs, normals, elements=40, initial=cold.curvatures)
    assert cold.converged[0] and warm.converged[0] and warm.stable[0]
    assert np.abs(warm.points - cold.points).max() < 1e-4 * p.length_m
    assert 1 <= warm.iterations[0] < 0.2 * cold.iterations[0]


def test_warm_start_on_an_unstable_equilibrium_is_not_reported_stable():
    # a heavy column started exactly upright (an equilibrium, a saddle above Greenhill's load):
    # the check finds the negative curvature and the strand droops, as from the natural shape
    p = params_for_gamma(1.1 * 7.837, 0.05)
    r = solve_statics(p, [[0, 0, 0]], [[0, 1.0, 0]], [[1.0, 0, 0]], elements=40,
                      initial=np.zeros((1, 40, 3)))
    tip = r.points[0, -1]
    assert r.converged[0] and r.stable[0]
    assert np.hypot(tip[0], tip[2]) > 0.1 * p.length_m


def test_warm_start_shape_is_checked():
    with pytest.raises(ParameterError, match="initial"):
        solve_statics(StrandParams(0.1), [[0, 0, 0]], [[0, -1.0, 0]], elements=20,
                      initial=np.zeros((1, 19, 3)))
    with pytest.raises(ParameterError, match="initial"):
        solve_statics(StrandParams(0.1), [[0, 0, 0]], [[0, -1.0, 0]], elements=20,
                      initial=np.full((1, 20, 3), np.nan))
