"""``converged`` is true only when the solver did the work (issue 14, items 5 and 11).

The convergence test is the preconditioned gradient relative to a scale that does not grow
with the load (natural curvature or 1/L), after at least one accepted step.  A property test
checks the flag against physics: every strand reported converged is a local minimum, i.e. no
small perturbation of its curvatures lowers the energy.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from photohair.errors import ParameterError
from photohair.strand import SphereObstacle, StrandParams, solve_statics, strand_energies

from .conftest import heavy_elastica_tip


def test_limp_strand_is_not_converged_at_its_start_shape():
    # reproducer: gamma ~ 3e9; main said converged after 0 iterations with the tip 26 % down
    p = StrandParams(length_m=1.0, young_modulus_pa=1e4)
    r = solve_statics(p, [[0, 0, 0]], [[0, 0, 1.0]])
    assert r.iterations[0] > 0
    if r.converged[0]:
        drop = -r.tips[0, 1]
        assert drop > 0.98  # a limp 1 m strand hangs nearly straight down
        assert r.stable[0]


@pytest.mark.parametrize("young_modulus_pa", [1e2, 1e3])
def test_very_heavy_cantilever_hangs_down(young_modulus_pa, horizontal_clamp):
    roots, dirs, normals = horizontal_clamp
    p = StrandParams(0.3, young_modulus_pa=young_modulus_pa)
    assert p.gravity_parameter > 8e8
    r = solve_statics(p, roots, dirs, normals)
    assert r.converged[0] and r.iterations[0] > 0
    assert -r.tips[0, 1] / 0.3 > 0.97


def test_zero_load_needs_one_accepted_step():
    # no gravity, no perturbation: the start is the exact equilibrium; one step confirms it
    r = solve_statics(StrandParams(0.2, 30.0), [[0, 0, 0]], [[0, 0, 1.0]],
                      gravity=(0.0, 0.0, 0.0), perturbation=0.0)
    assert r.converged[0] and r.iterations[0] >= 1


def test_moderate_load_still_matches_the_elastica(horizontal_clamp):
    roots, dirs, normals = horizontal_clamp
    from .conftest import params_for_gamma
    r = solve_statics(params_for_gamma(30.0), roots, dirs, normals, elements=60)
    reach, drop = heavy_elastica_tip(30.0)
    assert r.converged[0]
    np.testing.assert_allclose(-r.tips[0, 1] / 0.2, drop, atol=4e-3)


def _no_descent(p, root, d, normal, r, obstacles, rng, trials=6):
    """Energy never drops by more than round-off along random small curvature changes."""
    om = r.curvatures
    kscale = max(p.curvature_per_m, 1.0 / p.length_m)
    e0 = float(r.energy[0])
    # the elastic energy scale of a curvature change kscale over the strand: EI k^2 L
    unit = p.stiffness_nm2[0] * kscale ** 2 * p.length_m
    for _ in range(trials):
        v = rng.standard_normal(om.shape)
        for sign in (1.0, -1.0):
            trial = om + sign * 1e-4 * kscale * v
            e, _ = strand_energies(p, root, d, trial, normal, obstacles=obstacles)
            assert e[0] >= e0 - 1e-9 * unit - 1e-12 * abs(e0), (
                f"a converged strand is not a minimum: dE = {e[0] - e0:.3g} J "
                f"(scale {unit:.3g} J)")


strand_params = st.builds(
    StrandParams,
    length_m=st.floats(0.02, 1.0),
    curvature_per_m=st.one_of(st.just(0.0), st.floats(1.0, 150.0)),
    ellipticity=st.floats(0.0, 0.3),
    young_modulus_pa=st.floats(1e3, 1e10).map(lambda x: float(10 ** np.log10(x))),
    density_kg_m3=st.floats(100.0, 3000.0),
    radius_m=st.floats(2e-5, 8e-5),
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(p=strand_params, theta=st.floats(-np.pi, np.pi), phi=st.floats(0.05, np.pi - 0.05),
       sphere=st.booleans(), seed=st.integers(0, 2 ** 31 - 2))
@example(p=StrandParams(length_m=1.0, young_modulus_pa=1e4), theta=0.0, phi=np.pi / 2,
         sphere=False, seed=0)
@example(p=StrandParams(length_m=0.6, young_modulus_pa=3e4, curvature_per_m=40.0), theta=0.3,
         phi=1.2, sphere=False, seed=1)
def test_every_converged_strand_is_a_local_minimum(p, theta, phi, sphere, seed):
    d = np.array([[np.sin(phi) * np.cos(theta), np.cos(phi), np.sin(phi) * np.sin(theta)]])
    root = np.zeros((1, 3))
    obstacles = (SphereObstacle((0.0, -0.1, 0.0), 0.09),) if sphere else ()
    r = solve_statics(p, root, d, obstacles=obstacles, seed=seed)
    assert np.all(np.isfinite(r.points)) and np.isfinite(r.energy[0])
    if not r.converged[0]:
        return  # honest: not claimed
    assert r.iterations[0] > 0
    normal = None
    _no_descent(p, root, d, normal, r, obstacles, np.random.default_rng(seed))


@pytest.mark.parametrize("kw, msg", [
    ({"seed": -1}, "seed"), ({"seed": 2 ** 70}, "seed"), ({"seed": "x"}, "seed"),
    ({"seed": 1.5}, "seed"), ({"elements": "x"}, "elements"), ({"elements": 2.5}, "elements"),
    ({"gravity": (0.0, -1e200, 0.0)}, "gravity"), ({"gravity": (0.0, float("nan"), 0.0)}, "gravity"),
    ({"perturbation": float("nan")}, "perturbation"), ({"perturbation": -1.0}, "perturbation"),
    ({"tolerance": 0.0}, "tolerance"), ({"tolerance": "x"}, "tolerance"),
    ({"max_iterations": 0}, "max_iterations"), ({"max_iterations": "many"}, "max_iterations"),
    ({"check_stability": "yes"}, "check_stability"),
])
def test_bad_solver_options_raise_parameter_errors(kw, msg):
    with pytest.raises(ParameterError, match=msg):
        solve_statics(StrandParams(0.1), [[0, 0, 0]], [[0, 0, 1.0]], **kw)


@pytest.mark.parametrize("field, value", [
    ("length_m", 1e300), ("length_m", 1e-300), ("young_modulus_pa", 1e300),
    ("young_modulus_pa", 1e-300), ("density_kg_m3", 1e300), ("density_kg_m3", 1e-300),
    ("radius_m", 1e300), ("radius_m", 1e-300), ("curvature_per_m", 1e300),
])
def test_absurd_strand_params_are_refused_naming_the_field(field, value):
    with pytest.raises(ParameterError, match=f"StrandParams.{field}"):
        StrandParams(**{"length_m": 0.1, field: value})
