"""The paper's qualitative cases (Section 2.3-2.4) and hostile strokes (issue 3)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from photohair.errors import PhotohairError, StrokeError
from photohair.sketch import infer_strand as _infer_strand, measure_stroke


def infer_strand(*args, **kw):
    """The paper's strand model (span fit): these tests are its reference checks."""
    return _infer_strand(*args, model="paper", **kw)


def _coil(z_of_t, y_of_t, t):
    return np.column_stack([z_of_t(t), y_of_t(t)])


def test_nearly_straight_stroke_with_jitter_is_straight(jitter):
    line = np.column_stack([np.linspace(0, -0.03, 60), np.linspace(0, -0.35, 60)])
    inf = infer_strand(jitter(line, 1e-3, seed=11))
    assert inf.report.straight
    assert inf.params.curvature_per_m == 0.0
    assert inf.params.length_m == pytest.approx(np.hypot(0.03, 0.35), rel=0.03)
    assert abs(inf.report.span_simulated_m / inf.report.span_drawn_m - 1) < 0.05


def _curls(centres_frac, length=0.3, radius=0.012, c=0.004):
    """A straight vertical stroke with helix-like curls centred around given fractions."""
    y = np.linspace(0, -length, 3000)
    amp = np.zeros_like(y)
    for f in centres_frac:
        amp += np.exp(-0.5 * ((-y / length - f) / 0.06) ** 2)
    amp = radius * np.clip(amp, 0, 1)
    return np.column_stack([amp * np.sin(-y / c), y])


def test_curls_at_the_tip_give_low_ellipticity():
    m = measure_stroke(_curls([0.85, 0.95]))
    assert m.median_inflection_fraction > 0.7
    assert m.ellipticity == pytest.approx(0.0, abs=0.02)


def test_even_curls_give_high_ellipticity(helix_stroke):
    m = measure_stroke(helix_stroke(0.01, 0.005, 20))
    assert m.median_inflection_fraction == pytest.approx(0.5, abs=0.05)
    assert m.ellipticity > 0.25


def test_big_curl_drawn_short_needs_the_mass_fit():
    # Two wide loose curls (8 cm across) packed into a 10 cm span: natural hair that curly
    # would sag far longer, even at 100 GPa (paper Figure 4g).
    t = np.linspace(0, 4 * np.pi, 800)
    pts = np.column_stack([0.08 * np.sin(t), -0.1 / (4 * np.pi) * t])
    inf = infer_strand(pts)
    assert inf.report.fit_method == "mass", inf.report.to_dict()["fit_method"]
    assert inf.params.density_kg_m3 < 1300.0
    assert inf.report.span_relative_error < 0.05


def test_report_is_json_and_consistent(helix_stroke):
    inf = infer_strand(helix_stroke(0.01, 0.006, 9))
    d = json.loads(json.dumps(inf.report.to_dict()))
    assert len(d["inflection_indices"]) == 10
    assert len(d["box_corners_m"]) == 9
    assert d["fit_method"] in ("stiffness", "mass", "none")
    assert d["inferred_length_m"] == pytest.approx(inf.params.length_m)
    assert inf.points_m.shape[1] == 3
    assert np.allclose(inf.points_m[0], [0.0, 0.0, 0.0])
    assert d["span_simulated_m"] == pytest.approx(
        np.linalg.norm(inf.points_m[-1, 1:] - inf.points_m[0, 1:]))


# --- hostile strokes ---------------------------------------------------------------------
@pytest.mark.parametrize("pts", [
    [[0.0, 0.0]], [[0.0, 0.0], [0.01, -0.2]], [[0.1, 0.1]] * 50,
    [[0.0, 0.0], [0.0, -0.1], [np.nan, -0.2]],
])
def test_degenerate_strokes_raise(pts):
    with pytest.raises(StrokeError):
        infer_strand(pts)


def test_circle_raises():
    a = np.linspace(0, 2 * np.pi, 300)
    with pytest.raises(StrokeError, match="root"):
        infer_strand(np.column_stack([0.05 * np.sin(a), 0.05 * np.cos(a) - 0.05]))


def test_zig_zag_gives_a_curly_strand():
    y = np.linspace(0, -0.2, 21)
    z = np.where(np.arange(21) % 2 == 0, 0.0, 0.01)
    inf = infer_strand(np.column_stack([z, y]))
    assert not inf.report.straight
    assert inf.params.curvature_per_m > 50.0
    assert inf.params.length_m > 0.2


def test_ten_thousand_point_stroke(helix_stroke):
    pts = helix_stroke(0.01, 0.005, 12, n=10_000)
    inf = infer_strand(pts)
    assert inf.report.samples_m.shape[0] <= 400
    assert inf.params.length_m == pytest.approx(12 * np.pi * np.hypot(0.01, 0.005), rel=0.05)


def test_bad_root_direction_raises():
    from photohair.errors import ParameterError
    line = np.column_stack([np.zeros(10), np.linspace(0, -0.1, 10)])
    with pytest.raises(ParameterError, match="root_direction"):
        infer_strand(line, root_direction=[np.nan, 0, 1])
    with pytest.raises(ParameterError, match="non-zero"):
        infer_strand(line, root_direction=[0, 0])


_coord = st.one_of(st.floats(-0.3, 0.3), st.just(float("nan")), st.just(float("inf")),
                   st.floats(-1e-3, 1e-3))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(_coord, _coord), min_size=0, max_size=40))
def test_random_strokes_only_raise_stroke_error(pts):
    arr = np.array(pts, dtype=float).reshape(-1, 2)
    try:
        measure_stroke(arr)
    except StrokeError:
        pass


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10_000), st.floats(0.005, 0.05), st.floats(0.0, 0.05))
def test_random_walk_strokes_infer_or_raise_stroke_error(seed, step, wobble):
    rng = np.random.default_rng(seed)
    d = np.column_stack([wobble * rng.standard_normal(30), -step * np.ones(30)])
    pts = np.vstack([[0.0, 0.0], np.cumsum(d, axis=0)])
    try:
        inf = infer_strand(pts)
    except StrokeError:
        return
    except PhotohairError as exc:  # any other package error is a bug
        raise AssertionError(f"unexpected {type(exc).__name__}: {exc}")
    assert np.all(np.isfinite(inf.points_m))
    assert inf.params.length_m > 0


def test_freely_hanging_straight_strand_keeps_natural_stiffness():
    # Its span does not depend on E: the penalty must leave E exactly natural (paper 2.4).
    line = np.column_stack([np.zeros(50), -np.linspace(0, 0.2, 50)])
    inf = infer_strand(line)
    assert inf.report.fit_method == "none"
    assert inf.params.young_modulus_pa == 2.0e9
    assert inf.params.density_kg_m3 == 1300.0
    assert inf.report.span_simulated_m == pytest.approx(0.2, rel=1e-3)


def test_stiff_strand_sticking_out_gets_a_stiffer_modulus():
    # A straight 10 cm strand drawn sagging only a little from a horizontal root (toward -Z,
    # the back of the head): natural hair would droop more, so E must go up.
    s = np.linspace(0, 0.1, 100)
    pts = np.column_stack([-s, -0.3 * s ** 2 / 0.1])
    inf = infer_strand(pts, root_direction=[0.0, 0.0, -1.0])
    assert inf.report.straight
    assert inf.params.young_modulus_pa > 2.0e9
    assert inf.report.span_relative_error < 0.02


def test_wide_curls_on_a_short_strand_use_the_chord_axis(jitter):
    # 10 cm wide curls over a 12 cm span: PCA sees an almost round cloud (variance ratio ~0.9);
    # the root-tip chord is the axis, and only lighter hair holds such curls (Figure 4g).
    t = np.linspace(0, 6 * np.pi, 900)
    pts = jitter(np.column_stack([0.05 * (np.cos(t) - 1), -0.12 / (6 * np.pi) * t]), 5e-4, 7)
    inf = infer_strand(pts)
    assert abs(inf.report.principal_axis @ np.array([0.0, -1.0])) > 0.99
    assert len(inf.report.inflection_indices) == 7  # 6 half turns, crest to crest
    assert inf.params.curvature_per_m == pytest.approx(20.0, rel=0.1)  # 1 / R, R = 5 cm
    assert inf.report.fit_method == "mass"
    assert inf.report.span_relative_error < 0.02


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_tip_hook_turns_to_the_drawn_side(side):
    s = np.linspace(0, 0.25, 250)
    a = np.linspace(0, 0.7 * np.pi, 120)[1:]
    hook = np.column_stack([side * (0.025 - 0.025 * np.cos(a)), -0.25 - 0.025 * np.sin(a)])
    inf = infer_strand(np.vstack([np.column_stack([0 * s, -s]), hook]))
    assert inf.report.curvature_source == "tip_hook"
    # the simulated tip lies on the drawn side (world z = side-view u)
    assert np.sign(inf.points_m[-1, 2]) == side
    assert inf.params.curvature_per_m == pytest.approx(40.0, rel=0.35)
