"""The full head of hair on the bundled head: the paper's Section 3 checks on real builds."""

import json
from pathlib import Path

import numpy as np
import pytest

from photohair.cli import main
from photohair.errors import StrokeError
from photohair.io import Stroke, load_project
from photohair.style import build_hairstyle
from photohair.style.volume import cutting_segments_from_volume, first_crossing_lengths

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
SKETCH_SAMPLES = ["short_straight", "long_wavy", "curly"]


@pytest.fixture(scope="module", params=["shape", "paper"])
def curly_build(request):
    project = load_project(SAMPLES / "curly.project.json").with_settings(
        guides=60, strands=800, strand_model=request.param)
    return project, build_hairstyle(project)


def test_guides_root_on_the_scalp_and_stay_out_of_the_head(curly_build):
    project, hs = curly_build
    dist = hs.head.distance_field
    assert hs.scalp.face_mask[hs.roots.face_ids].all()
    np.testing.assert_allclose(hs.guides_m[:, 0], hs.roots.positions_m, atol=1e-9)
    assert hs.guide_converged.mean() > 0.9
    # no guide or render strand passes through the head (beyond the 1-2 mm penalty sag)
    assert dist.sample(hs.guides_m[:, 2:].reshape(-1, 3)).min() > -0.002
    assert dist.sample(hs.strands_m[:, 1:].reshape(-1, 3)).min() > -0.002


def test_silhouette_follows_the_volume_stroke(curly_build):
    project, hs = curly_build
    vol = project.volume.points
    top_drawn = vol[:, 1].max()
    top_hair = hs.guides_m[..., 1].max()
    head_top = hs.head.bounds_m[1, 1]
    # the hull offset lifts the crown hair to about the drawn silhouette height
    tol = 0.4 * (top_drawn - head_top)
    if project.settings.strand_model == "shape":
        # the shape model lays the crown hair along the drawn flow (clamps tilted toward
        # it): flatter than the paper's; it still stays inside the drawn volume
        tops = hs.guides_m[..., 1].max(axis=1)
        assert np.mean(tops > top_drawn + tol) <= 0.05
        assert top_hair > head_top
        return
    assert top_hair > head_top + 0.5 * hs.max_offset_m
    assert abs(top_hair - top_drawn) < tol


def test_cut_guides_end_at_the_volume_stroke(curly_build):
    project, hs = curly_build
    low = float(hs.scalp.contour_m[:, 1].min())
    segs = cutting_segments_from_volume(project.volume.points, low)
    at = first_crossing_lengths(hs.guides_m, segs)
    lengths = np.linalg.norm(np.diff(hs.guides_m, axis=1), axis=2).sum(1)
    # after cutting and re-solving, guides do not reach past the cut line by more than a few mm
    assert np.all(~np.isfinite(at) | (at > lengths - 0.01))


def test_example_outside_the_scalp_is_refused_naming_the_stroke():
    project = load_project(SAMPLES / "short_straight.project.json").with_settings(guides=20,
                                                                                strands=10)
    stroke = Stroke("strand", [[0.09, -0.03], [0.12, -0.06], [0.13, -0.1]])
    bad = project.with_stroke(stroke)
    with pytest.raises(StrokeError, match="outside the scalp|not over the head") as info:
        build_hairstyle(bad)
    assert stroke.id in str(info.value)  # the message names the stroke to fix


@pytest.mark.parametrize("name", SKETCH_SAMPLES)
def test_build_command_on_each_sample(name, tmp_path):
    rc = main(["build", str(SAMPLES / f"{name}.project.json"), "-o", str(tmp_path),
               "--guides", "40", "--strands", "300", "--quiet"])
    assert rc == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["guides"] == 40 and summary["strands"] == 300
    assert summary["guides_converged"] >= 36
    for ext in ("usdc", "hair", "ply", "obj"):
        assert (tmp_path / f"hair.{ext}").stat().st_size > 0
    from photohair.io import read_hair_file

    data = read_hair_file(tmp_path / "hair.hair")
    assert len(data.counts) == 300


def test_build_command_reports_errors_cleanly(tmp_path, capsys):
    rc = main(["build", str(tmp_path / "missing.project.json"), "-o", str(tmp_path)])
    assert rc == 2
    assert "error" in capsys.readouterr().err


def test_root_tilt_leans_clamps_toward_the_drawn_flow():
    from photohair.style.directions import default_vectors, tilt_toward
    from photohair.style.hairstyle import drawn_direction

    n = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    flow = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])  # second: along its normal
    d = tilt_toward(n, default_vectors(n, flow, np.deg2rad(60)))
    np.testing.assert_allclose(d[0], [0.0, 0.5, -np.sqrt(3) / 2], atol=1e-12)
    np.testing.assert_allclose(d[1], n[1])  # nothing to lean toward
    np.testing.assert_allclose(drawn_direction([[0, 0], [-0.01, -0.01], [-0.02, -0.02]]),
                               [0, -np.sqrt(0.5), -np.sqrt(0.5)])
    # on a build, tilted guides lie flatter: tips end lower than with normal clamping
    # (the paper model: the shape model clamps at least SHAPE_MIN_TILT_DEG toward the flow)
    project = load_project(SAMPLES / "short_straight.project.json").with_settings(
        guides=40, strands=10, strand_model="paper")
    flat = build_hairstyle(project.with_settings(root_tilt_deg=60.0))
    up = build_hairstyle(project.with_settings(root_tilt_deg=0.0))
    dist = flat.head.distance_field
    mean_d = lambda hs: dist.sample(hs.guides_m[:, 1:].reshape(-1, 3)).mean()  # noqa: E731
    assert mean_d(flat) < mean_d(up)


def test_parameter_overrides_reach_the_guides():
    project = load_project(SAMPLES / "short_straight.project.json").with_settings(guides=30,
                                                                                strands=10)
    sid = project.strand_strokes[0].id
    base = build_hairstyle(project)
    over = build_hairstyle(project, overrides={sid: {"curvature_per_m": 60.0}})
    assert over.examples[0].params.curvature_per_m == 60.0
    k_base = np.array([p.curvature_per_m for p in base.guide_params])
    k_over = np.array([p.curvature_per_m for p in over.guide_params])
    assert k_over.max() > k_base.max() + 10.0
    with pytest.raises(StrokeError, match="override"):
        build_hairstyle(project, overrides={sid: {"length_m": -1.0}})
