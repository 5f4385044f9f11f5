"""The stroke-seeded hair mask on hair colour alone cannot separate from what it lies over (issue
12): a synthetic lock of dark strands over a near-black sweater (exact mask), the two bundled
real photos against independent annotations (tests/data/photo_hair_annotations: made by eye,
not exact), and the synthetic side views, whose flat-shaded hair keeps the colour mask."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from photohair.photo import hair_mask
from photohair.photo.hairmask import GATE_LOG_ENERGY, hair_features
from photohair.photo.synthetic import hair_over_cloth_image
from photohair.validate.metrics import boundary_f_score, silhouette_iou

ROOT = Path(__file__).resolve().parents[2]
ANN = ROOT / "tests" / "data" / "photo_hair_annotations"


@pytest.mark.parametrize("ribbed", [True, False])
def test_dark_strands_over_a_dark_sweater_are_recovered(ribbed):
    # strokes down the top third of the lock, over the backdrop: the colour GrabCut loses the
    # lock where it lies over the sweater of its shadows' colour (IoU 0.85-0.97 by seed); the
    # texture stage follows the strands over it (0.99 but one seed: 0.889 ribbed, where it
    # spills along the sweater's edge with the backdrop, still above the colour mask's 0.874)
    old, new = [], []
    for seed in range(3):
        img, truth, strokes = hair_over_cloth_image(ribbed=ribbed, seed=seed)
        old.append(silhouette_iou(hair_mask(img, strokes, texture=False), truth))
        new.append(silhouette_iou(hair_mask(img, strokes), truth))
        assert new[-1] >= old[-1] - 0.005, (seed, old[-1], new[-1])
    assert np.mean(old) < 0.92
    assert np.mean(new) > 0.95 and np.median(new) > 0.985


@pytest.mark.parametrize("style", ["bob01", "long01", "ponytail01", "short01"])
def test_flat_shaded_hair_keeps_the_colour_mask(side_views, make_strokes, style):
    # the synthetic side views' hair cards are flat-shaded: their seeds' fine texture is far
    # below the gate (log energy -2.9 .. -0.6 against 0.75), so the mask is the colour one
    # (photo_ponytail_synthetic's tail strokes pass the energy gate, not the fineness one:
    # tests/validate/test_fit_inputs.py),
    # bit for bit, at its IoU against the exact mask (0.996 / 0.992 / 0.990 / 0.978)
    rgb, truth = side_views[style]
    strokes = make_strokes(truth, 6, seed=0)
    m = hair_mask(rgb, strokes)
    assert np.array_equal(m, hair_mask(rgb, strokes, texture=False))
    floor = {"bob01": 0.995, "long01": 0.991, "ponytail01": 0.989, "short01": 0.977}[style]
    assert silhouette_iou(m, truth) > floor


def _photo_case(name):
    ann = json.loads((ANN / f"{name}.annotation.json").read_text())
    rgb = cv2.cvtColor(cv2.imread(str(ROOT / "samples" / "photos" / ann["image"])), cv2.COLOR_BGR2RGB)
    ref = cv2.imread(str(ANN / f"{name}_hair_reference.png"), cv2.IMREAD_GRAYSCALE) > 127
    if ann["strand_strokes_px"] is not None:
        return rgb, ref, [np.asarray(s, float) for s in ann["strand_strokes_px"]]
    from photohair.io import load_project
    from photohair.photo.turned import side_view_to_photo
    from photohair.style.hairstyle import load_project_head
    from photohair.validate.photo_project import project_registration

    project = load_project(ROOT / "samples" / "photo_long_wavy.project.json")
    head = load_project_head(project)
    reg, _ = project_registration(project, head, rgb.shape[:2])
    return rgb, ref, [side_view_to_photo(s.points, "strand", reg, head) for s in project.strand_strokes]


def test_the_dark_hair_over_the_sweater_of_photo_long_wavy():
    # flickr_acani_08 (photo_long_wavy's photo, its four strokes on the lit hair at the left):
    # the colour mask stops where the hair lies over the black sweater, at the left below the
    # shoulder and behind her right shoulder (IoU 0.58, boundary F 0.27 against the annotation);
    # with the texture stage 0.76 / 0.43
    rgb, ref, strokes = _photo_case("flickr_acani_08")
    old = hair_mask(rgb, strokes, texture=False)
    new = hair_mask(rgb, strokes)
    assert silhouette_iou(old, ref) < 0.62
    assert silhouette_iou(new, ref) > 0.72
    assert boundary_f_score(new, ref, tolerance_px=2.0).f_score > boundary_f_score(old, ref, tolerance_px=2.0).f_score + 0.1
    # the hair it adds is the hair below the shoulder: the left lock under y = 600 px
    low = np.zeros_like(ref)
    low[600:, :200] = True
    assert (new & ref & low).sum() > 2 * (old & ref & low).sum()


def test_black_hair_on_a_white_lettered_backdrop():
    # flickr_acani_20 (black hair, white backdrop with dark lettering, a black top): what the
    # texture stage costs here is bounded.  It recovers the thin strands hanging at the left,
    # but fills the skin between the fringe strands and takes part of the black top:
    # IoU 0.80 -> 0.77, boundary F 0.46 -> 0.40 against the annotation (docs/photo.md)
    rgb, ref, strokes = _photo_case("flickr_acani_20")
    new = hair_mask(rgb, strokes)
    assert silhouette_iou(new, ref) > 0.74
    assert boundary_f_score(new, ref, tolerance_px=2.0).f_score > 0.36
    feats = hair_features(rgb, (400, 267))
    assert feats.shape == (400, 267, 6) and np.isfinite(feats).all()


def test_the_gate_reads_the_seeds_texture():
    # textured hair (the photo's strokes) passes the gate, a flat colour does not
    rgb, _, strokes = _photo_case("flickr_acani_08")
    feats = hair_features(rgb, (400, 267))
    drawn = np.zeros((400, 267), bool)
    for s in strokes:
        p = np.round(s * 400 / 960).astype(int)
        drawn[np.clip(p[:, 1], 0, 399), np.clip(p[:, 0], 0, 266)] = True
    assert np.median(feats[..., 3][drawn]) > GATE_LOG_ENERGY
    flat = np.full((200, 200, 3), 60, np.uint8)
    assert np.allclose(hair_features(flat, (100, 100))[..., 3], np.log(0.05), atol=1e-3)
