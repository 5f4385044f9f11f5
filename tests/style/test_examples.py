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


def _first_part(p, fraction, n=400):
    """The first ``fraction`` of polyline p (k, d), n points evenly spaced by arc length."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
    t = np.linspace(0.0, fraction * s[-1], n)
    return np.stack([np.interp(t, s, p[:, a]) for a in range(p.shape[1])], axis=1)


@pytest.fixture(scope="module")
def long_wavy_builds():
    from photohair.style import build_hairstyle
    # without the body under the head: an example drawn where the body is drapes over it
    # (photohair.style.hairstyle; tests/head/test_body.py), here they are held as drawn
    from photohair.head.body import BodyPose

    project = load_project(SAMPLES / "long_wavy.project.json").with_settings(
        guides=40, strands=100, strand_model="shape").with_body(BodyPose(enabled=False))
    return project, build_hairstyle(project), build_hairstyle(
        project.with_settings(strand_model="paper"))


def test_shape_model_on_the_head_keeps_the_drawn_waves(long_wavy_builds):
    # long_wavy in the shape model: the wavy examples look like their strokes (side view),
    # although the sample's volume stroke asks for a hull larger than the strokes' clearance
    # from the head (the examples' hulls are capped at that clearance; pushed out onto the
    # volume's hull they were 0.02-0.05 of their length off), and the guides carry waves
    # where the paper's strands hang almost straight
    from photohair.sketch.lift import chamfer_over_length, curliness_by_quarter
    from photohair.style.interpolate import interpolation_weights
    project, hs, paper = long_wavy_builds
    assert project.volume is not None
    strokes = [st.points for st in project.strand_strokes]
    for st, ex in zip(strokes, hs.examples):
        err = chamfer_over_length(ex.points_m[:, [2, 1]], st, ex.report.drawn_length_m)
        assert err <= 0.01, (ex.stroke_id, err)
        assert ex.params.rest_curvature is not None
    # waves where they were drawn: per quarter of the length, the guides' median curliness
    # (1 - chord / arc, side view) is that of the strokes they were blended from (each
    # guide's examples with its interpolation weights, over the part of the strokes that a
    # cut guide kept); the paper's guides hang straight in the middle and gather their curl
    # at the tip
    W = interpolation_weights(np.array([ex.root_uv for ex in hs.examples]),
                              hs.roots.positions_m[:, [2, 1]])
    full = W @ np.array([ex.params.length_m for ex in hs.examples])

    def curliness(build):
        got, want = [], []
        for g, x in enumerate(build.guides_m):
            kept = min(1.0, np.linalg.norm(np.diff(x, axis=0), axis=1).sum() / full[g])
            want.append(W[g] @ [curliness_by_quarter(_first_part(s, kept)) for s in strokes])
            got.append(curliness_by_quarter(x[:, [2, 1]]))
        return np.median(got, axis=0), np.median(want, axis=0)

    got, want = curliness(hs)
    assert np.all(want[1:3] > 0.03), want  # the sample is wavy along its whole length
    assert np.abs(got - want).max() < 0.04, (got, want)
    got_paper, want_paper = curliness(paper)
    assert np.abs(got_paper - want_paper).max() > 0.1, (got_paper, want_paper)
    assert hs.guide_converged.mean() > 0.9
    dist = hs.head.distance_field
    assert dist.sample(hs.guides_m[:, 2:].reshape(-1, 3)).min() > -0.003


@pytest.mark.parametrize("name, clear_example", [("long_wavy", 1), ("curly", 0)])
def test_the_volume_still_lifts_the_guides_of_examples_drawn_clear_of_the_head(
        name, clear_example):
    # the guides' hulls are their layers times the examples' fractions, blended: strands
    # drawn along the head (long_wavy's crown and back, curly's fringe and back) bring their
    # guides close to it; an example drawn clear of the head (long_wavy's fringe, curly's
    # crown curl) keeps the volume's layers for its guides; where those lie on their hulls
    # (curly's crown) they stand farther from the head than built without the volume stroke
    from photohair.io import Project
    from photohair.style import build_hairstyle
    from photohair.style.interpolate import interpolation_weights
    from photohair.style.volume import hull_offsets
    project = load_project(SAMPLES / f"{name}.project.json").with_settings(guides=40,
                                                                          strands=50)
    hs = build_hairstyle(project)
    W = interpolation_weights(np.array([ex.root_uv for ex in hs.examples]),
                              hs.roots.positions_m[:, [2, 1]])
    y = hs.roots.positions_m[:, 1]
    layers = hull_offsets(y, hs.max_offset_m, (y.min(), y.max()))
    clear = W[:, clear_example] > 0.6
    along = (np.delete(W, clear_example, axis=1).sum(axis=1) > 0.9) & (layers > 0.01)
    assert clear.sum() >= 3 and along.sum() >= 5
    assert np.all(hs.hull_offsets_m[clear] >= 0.99 * W[clear, clear_example] * layers[clear])
    assert np.all(hs.hull_offsets_m[along] < 0.5 * layers[along])
    if name != "curly":
        return  # long_wavy's fringe hangs free of the head: its hull does not reach it
    bare = build_hairstyle(Project(project.head_mesh, settings=project.settings, strokes=tuple(
        st for st in project.strokes if st.kind != "volume"), face_sphere=project.face_sphere))
    dist = hs.head.distance_field
    thick = clear & (hs.hull_offsets_m >= 0.012)  # well above the 8 mm default maximum

    def clearance(build):  # each guide's median distance from the head over its first half
        half = build.guides_m.shape[1] // 2
        return np.array([np.median(dist.sample(g[1:half])) for g in build.guides_m[thick]])

    assert thick.sum() >= 3
    assert clearance(hs).mean() > clearance(bare).mean() + 0.004, (clearance(hs),
                                                                   clearance(bare))
