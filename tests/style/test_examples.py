"""One example stroke on the head (photohair.style.solve_example, what the app previews)."""

from pathlib import Path

import numpy as np
import pytest

from photohair.io import load_project
from photohair.style import solve_example
from photohair.style.hairstyle import load_project_head, project_scalp

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


@pytest.fixture(scope="module")
def head_and_scalp():
    project = load_project(SAMPLES / "long_wavy.project.json")
    head = load_project_head(project)
    return project, head, project_scalp(head, project.hairline.points)


def _span_side_view(points_m):
    return float(np.linalg.norm(points_m[-1, 1:] - points_m[0, 1:]))


def test_preview_is_the_strand_whose_span_was_matched(head_and_scalp):
    project, head, scalp = head_and_scalp
    stroke = project.strand_strokes[0].points
    ex = solve_example(head, scalp, stroke)
    np.testing.assert_allclose(ex.points_m[0], ex.root_m, atol=1e-9)
    assert _span_side_view(ex.points_m) == pytest.approx(ex.report.span_simulated_m, rel=1e-6)
    drawn = float(np.linalg.norm(stroke[-1] - stroke[0]))
    assert abs(_span_side_view(ex.points_m) / drawn - 1) < 0.05


@pytest.mark.parametrize("model", ["shape", "paper"])
def test_override_is_solved_in_the_inference_frame(head_and_scalp, model):
    # overriding a parameter with its own value re-solves the same strand: same clamp, same
    # curl side (the default curl normal, toward gravity, would give another shape)
    project, head, scalp = head_and_scalp
    stroke = project.strand_strokes[1].points
    ex = solve_example(head, scalp, stroke, model=model)
    same = solve_example(head, scalp, stroke, model=model,
                         overrides={"curvature_per_m": ex.params.curvature_per_m})
    tips = np.linalg.norm(same.points_m[-1] - ex.points_m[-1])
    assert tips < 0.01 * ex.params.length_m, tips
    if model == "paper":  # the stiffness sets how far the paper's strand sags
        stiffer = solve_example(head, scalp, stroke, model=model,
                                overrides={"young_modulus_pa": 10 * ex.params.young_modulus_pa})
        assert np.linalg.norm(stiffer.points_m[-1] - ex.points_m[-1]) > 0.05 * ex.params.length_m
    else:  # the curl slider scales the rest curvature's deviation from straight
        stroke = project.strand_strokes[3].points  # a wavy one (stroke 1 reads straight here)
        ex = solve_example(head, scalp, stroke, model=model)
        assert ex.params.rest_curvature is not None and ex.params.curvature_per_m > 0
        curlier = solve_example(head, scalp, stroke, model=model,
                                overrides={"curvature_per_m": 2 * ex.params.curvature_per_m})
        twice = 2 * np.array(ex.params.rest_curvature)
        free = np.linalg.norm(twice, axis=1) < 850.0  # rows below the profile bound
        assert free.mean() > 0.8
        assert np.allclose(np.array(curlier.params.rest_curvature)[free], twice[free])
        assert np.linalg.norm(curlier.points_m[-1] - ex.points_m[-1]) > 0.05 * ex.params.length_m
        softer = solve_example(head, scalp, stroke, model=model,
                               overrides={"young_modulus_pa": 0.1 * ex.params.young_modulus_pa})
        assert softer.points_m[-1, 1] < ex.points_m[-1, 1] - 0.02 * ex.params.length_m  # sags


@pytest.mark.parametrize("name", ["long_wavy", "photo_bob_synthetic"])
def test_full_build_hangs_each_example_as_it_was_fitted(name):
    # the build solves the examples (and blends the guides' curl sides) in the frame the sketch
    # fit used; with the default curl side (toward gravity) the bob's hook example came out 20 %
    # short of its fitted span and the long-wavy one 6 %
    from photohair.style import build_hairstyle
    project = load_project(SAMPLES / f"{name}.project.json").with_settings(guides=40, strands=200)
    hs = build_hairstyle(project)
    for ex in hs.examples:
        assert _span_side_view(ex.points_m) == pytest.approx(ex.report.span_simulated_m,
                                                             rel=0.01), ex.stroke_id


def test_shape_model_on_the_head_keeps_the_drawn_waves():
    # long_wavy in the shape model: the wavy examples look like their strokes (side view) and
    # the guides carry waves (curliness of their side views), where the paper's strands hang
    # almost straight
    from photohair.sketch.lift import chamfer_over_length, curliness_by_quarter
    from photohair.style import build_hairstyle
    project = load_project(SAMPLES / "long_wavy.project.json").with_settings(
        guides=40, strands=100, strand_model="shape")
    hs = build_hairstyle(project)
    errs = []
    for st, ex in zip(project.strand_strokes, hs.examples):
        uv = ex.points_m[:, [2, 1]]
        errs.append(chamfer_over_length(uv, st.points, ex.report.drawn_length_m))
        assert ex.params.rest_curvature is not None
    # (on the head the strokes are moved onto the hair volume's hull: above the 0.01 of a free
    # strand, docs/sketch.md)
    assert np.median(errs) < 0.03, errs
    curl = lambda g: np.mean([curliness_by_quarter(x[:, [2, 1]]).mean() for x in g])  # noqa
    paper = build_hairstyle(project.with_settings(strand_model="paper"))
    assert curl(hs.guides_m) > 2 * curl(paper.guides_m)
    assert hs.guide_converged.mean() > 0.9
    dist = hs.head.distance_field
    assert dist.sample(hs.guides_m[:, 2:].reshape(-1, 3)).min() > -0.003
