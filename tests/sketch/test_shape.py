"""The shape model: the drawn stroke, lifted to 3-D, is the strand's equilibrium.

Independent references: the stroke itself (side-view chamfer / drawn length and curliness per
quarter), the clean line under hand jitter, the exact side view of a lifted helix, and strands the
forward solver made from known parameters (for the parametric fit).
"""

import numpy as np
import pytest

from photohair.errors import StrokeError
from photohair.sketch import infer_strand, measure_stroke
from photohair.sketch.inverse import parametric_fit
from photohair.sketch.lift import (chamfer_over_length, curliness_by_quarter, lift_depth,
                                   side_view, target_curve)
from photohair.strand import StrandParams, helix_points, solve_statics
from photohair.strand.inverse import generalized_force

from .conftest import hand_jitter, projected_helix

S = np.linspace(0.0, 1.0, 600)


def _hook():
    a = np.linspace(0, 2.5, 100)
    return np.vstack([np.column_stack([0 * S, -0.15 * S]),
                      np.column_stack([0.02 * (1 - np.cos(a)), -0.15 - 0.02 * np.sin(a)])[1:]])


def _lower_half():
    top = np.column_stack([0 * S[:300], -0.1 * S[:300] / S[299]])
    return np.vstack([top, projected_helix(0.008, 0.004, 8)[1:] + [0.0, -0.1]])


CASES = {
    "helix": projected_helix(0.01, 0.005, 10),
    "tight_helix": projected_helix(0.006, 0.003, 14),
    "wave": np.column_stack([0.01 * np.sin(8 * np.pi * S), -0.25 * S]),
    "lower_half_curls": _lower_half(),
    "hook": _hook(),
    "sideways_bow": np.column_stack([0.15 * S, 0.03 * np.sin(np.pi * S) - 0.05 * S ** 2]),
}


def _side(inf, stroke):
    uv = side_view(inf.dense_points_m)
    return uv - uv[0] + stroke[0]


def test_lifted_helix_projects_onto_the_stroke_and_has_its_depth():
    stroke = projected_helix(0.01, 0.005, 10)
    m = measure_stroke(stroke)
    curve = target_curve(m, np.zeros(3))
    length = np.linalg.norm(np.diff(curve, axis=0), axis=1).sum()
    assert chamfer_over_length(side_view(curve), m.stroke.points_m, length) < 0.005
    # the hidden depth of a helix of radius R: x spans about 2 R
    x = lift_depth(m)
    assert np.ptp(x) == pytest.approx(0.02, rel=0.15)
    # and the 3-D length is the helix's (pi sqrt(R^2 + c^2) per half turn)
    assert length == pytest.approx(10 * np.pi * np.hypot(0.01, 0.005), rel=0.05)


@pytest.mark.parametrize("name", list(CASES))
def test_solved_strand_looks_like_the_drawing(name):
    stroke = CASES[name]
    inf = infer_strand(stroke)
    r = inf.report
    assert r.strand_model == "shape" and r.solver_converged
    uv = _side(inf, stroke)
    assert chamfer_over_length(uv, stroke, r.drawn_length_m) < 0.01
    assert np.abs(curliness_by_quarter(uv) - curliness_by_quarter(stroke)).max() < 0.08
    assert inf.params.rest_curvature is not None


def test_points_are_what_solve_statics_gives():
    inf = infer_strand(CASES["helix"])
    r = inf.report
    res = solve_statics(inf.params, inf.points_m[0][None], r.root_direction[None],
                        r.curl_normal[None])
    assert np.array_equal(res.points[0], inf.points_m)
    assert np.allclose(helix_points(res, per_element=4)[0], inf.dense_points_m)


@pytest.mark.parametrize("kind", ["wobble", "white"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_millimetre_of_jitter_reads_straight(kind, seed):
    clean = np.column_stack([0.03 * S, -0.2 * S])
    if kind == "wobble":
        stroke = hand_jitter(clean, 1e-3, seed=seed)
    else:
        stroke = clean + np.random.default_rng(seed).normal(0, 1e-3, clean.shape)
        stroke[0] = clean[0]
    inf = infer_strand(stroke)
    assert inf.report.straight and inf.params.curvature_per_m == 0.0
    uv = _side(inf, clean)
    assert chamfer_over_length(uv, clean, 0.2) < 0.005
    assert curliness_by_quarter(uv).max() < 0.01
    # the rest shape is the clean line's (its sag compensation), without kinks
    ref = infer_strand(clean, elements=len(inf.params.rest_curvature))
    q0 = np.array(inf.params.rest_curvature)
    ref_q0 = np.array(ref.params.rest_curvature)  # (the curl side may differ: magnitudes)
    assert np.abs(np.linalg.norm(q0, axis=1) - np.linalg.norm(ref_q0, axis=1)).max() < 10.0


@pytest.mark.parametrize("kappa0,young", [(15.0, 2e9), (40.0, 4e9), (80.0, 1.5e9)])
def test_parametric_fit_recovers_solver_strands(kappa0, young):
    p = StrandParams(0.2, curvature_per_m=kappa0, young_modulus_pa=young)
    root, d, n = np.zeros(3), np.array([0.0, 0.0, 1.0]), np.array([0.0, -1.0, 0.0])
    res = solve_statics(p, root[None], d[None], n[None], elements=40)
    q = res.curvatures[0]
    g = generalized_force(p, root, d, q, n)
    k_fit, e_fit, resid = parametric_fit(p, q, g)
    assert k_fit == pytest.approx(kappa0, rel=1e-3)
    assert e_fit == pytest.approx(young, rel=1e-3)
    assert resid < 1e-3


def test_parametric_residual_says_a_planar_wave_is_not_natural():
    inf = infer_strand(CASES["wave"])
    assert inf.report.parametric_residual > 0.3


def test_report_is_json_with_the_shape_numbers():
    import json
    d = json.loads(json.dumps(infer_strand(CASES["hook"]).report.to_dict()))
    for key in ("shape_error", "stiffness_factor", "stable", "parametric_residual",
                "parametric_curvature_per_m", "max_rest_change_per_m", "elements"):
        assert d[key] is not None, key
    assert d["strand_model"] == "shape"


def test_paper_model_is_still_available():
    inf = infer_strand(CASES["helix"], model="paper")
    assert inf.params.rest_curvature is None and inf.report.strand_model == "paper"
    with pytest.raises(Exception, match="model"):
        infer_strand(CASES["helix"], model="nope")


def test_few_elements_follow_the_drawing():
    # a super-helix element is a helix: a drawing needs a few per half turn (the fewest whose
    # chain follows the target are used), and the solved strand still looks like the stroke
    from photohair.sketch.inverse import FIT_TOLERANCE, chain_error, fit_target
    for name in ("helix", "tight_helix", "wave", "lower_half_curls"):
        inf = infer_strand(CASES[name])
        assert inf.report.elements <= 45, (name, inf.report.elements)
        assert chamfer_over_length(_side(inf, CASES[name]), CASES[name],
                                   inf.report.drawn_length_m) < 0.01
    # the fit alone: its chain follows the lifted target within the tolerance, on few elements
    m = measure_stroke(CASES["tight_helix"])
    curve = target_curve(m, np.zeros(3))
    d = curve[3] - curve[0]
    d /= np.linalg.norm(d)
    n = np.cross(d, [1.0, 0.0, 0.0])
    n /= np.linalg.norm(n)
    fit = fit_target(curve, d, n)
    assert chain_error(fit, curve)[0] <= FIT_TOLERANCE
    assert len(fit.curvatures) < 60


def test_side_view_error_is_the_chamfer_metric():
    # the shape path's cached side-view error against one target equals the benchmark's metric
    from photohair.sketch.inverse import SideViewError
    curve = np.column_stack([0.01 * np.sin(8 * np.pi * S), -0.25 * S, 0.02 * S])
    other = curve + [0.0, 0.002, 0.001] * np.cos(3 * S)[:, None]
    L = np.linalg.norm(np.diff(curve, axis=0), axis=1).sum()
    err, curl = SideViewError(curve, L)(other)
    assert err == pytest.approx(chamfer_over_length(side_view(other), side_view(curve), L),
                                rel=1e-12)
    assert curl == pytest.approx(np.abs(curliness_by_quarter(side_view(other))
                                        - curliness_by_quarter(side_view(curve))).max())
    assert err > 1e-4


def test_a_fringe_held_up_by_the_head_needs_no_styling_product():
    # the long_wavy sample's fringe, swept forward over the forehead on the bundled head (5 mm
    # hull): the forehead's push holds it up (inverse statics' NNLS), and the forward solve's
    # hull penalty carries that push at a fraction of a millimetre (the solver's default,
    # tuned to the strand's own weight, let the pushed node sink centimetres: the strand fell
    # off its drawing and the inference stiffened it 64x to stand on its own)
    from pathlib import Path

    from photohair.io import load_project
    from photohair.style.examples import head_obstacle, locate_root
    from photohair.style.hairstyle import load_project_head, project_scalp
    project = load_project(Path(__file__).resolve().parents[2] / "samples"
                           / "long_wavy.project.json")
    head = load_project_head(project)
    scalp = project_scalp(head, project.hairline.points)
    fringe = project.strand_strokes[1].points
    root, _, _ = locate_root(head, scalp, fringe)
    inf = infer_strand(fringe, root_m=root, obstacles=(head_obstacle(head, 0.005),))
    rep = inf.report
    assert rep.contact_force_n > 10 * inf.params.weight_per_length_n_m * inf.params.length_m
    assert rep.stiffness_factor <= 4.0, rep.stiffness_factor
    assert rep.shape_error <= 0.004  # the reach tolerance of the shape path
    assert chamfer_over_length(_side(inf, fringe), fringe, rep.drawn_length_m) < 0.01


def test_curliness_by_quarter_of_a_short_curve():
    """Every quarter of a curve shorter than the densifying step still has its end points and
    enough steps: a semicircle of radius 0.2 mm (each quarter a 45 deg arc: 1 - chord/arc =
    1 - sin(pi/8) / (pi/8)) and a straight 0.1 mm segment (0); the fuzz found an IndexError
    here."""
    t = np.linspace(0.0, np.pi, 400)
    arc = np.column_stack([2e-4 * np.cos(t), 2e-4 * np.sin(t)])
    q = np.pi / 8
    assert np.allclose(curliness_by_quarter(arc), 1.0 - np.sin(q) / q, atol=1e-3)
    assert np.allclose(curliness_by_quarter(np.array([[0.0, 0.0], [1e-4, 0.0]])), 0.0, atol=1e-12)


def test_a_jittered_click_is_refused_with_its_length():
    """A 25 um zig-zag that moves 0.5 mm (the fuzz's seed 620): 9 mm of ink, but under 1 mm of
    hair once the jitter is removed, so the shape model refuses it and says why."""
    y = -np.linspace(0.0, 5e-4, 367)
    x = np.where(np.arange(367) % 2 == 0, -1.25e-5, 1.25e-5)
    with pytest.raises(StrokeError, match=r"too short: 0\.\d+ mm of hair once its"):
        infer_strand(np.column_stack([x, y]))
