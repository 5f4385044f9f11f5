"""The stroke-seeded hair mask on hair colour alone cannot separate from what it lies over (issue
12): a synthetic lock of dark strands over a near-black sweater (exact mask), four real photos
against independent annotations (tests/data/photo_hair_annotations: made by eye, not exact), and
the synthetic side views, whose renders keep the colour mask."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from photohair.photo import hair_mask
from photohair.photo.hairmask import GATE_LOG_ENERGY, GATE_NOISE_FREE_SHARE, _noise_free_share, hair_features
from photohair.photo.skin import face_skin_model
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
    # the synthetic side views are renders: most 2x2 blocks near the strokes are exactly flat
    # (0.75-0.92, the gate 0.4), so the mask is the colour one, bit for bit, at its IoU against
    # the exact mask (0.996 / 0.992 / 0.990 / 0.978)
    rgb, truth = side_views[style]
    strokes = make_strokes(truth, 6, seed=0)
    assert _noise_free_share(rgb, strokes) > 1.8 * GATE_NOISE_FREE_SHARE
    m = hair_mask(rgb, strokes)
    assert np.array_equal(m, hair_mask(rgb, strokes, texture=False))
    floor = {"bob01": 0.995, "long01": 0.991, "ponytail01": 0.989, "short01": 0.977}[style]
    assert silhouette_iou(m, truth) > floor


def _photo_case(name):
    ann = json.loads((ANN / f"{name}.annotation.json").read_text())
    path = ANN / ann["image"] if (ANN / ann["image"]).is_file() else ROOT / "samples" / "photos" / ann["image"]
    rgb = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    ref = cv2.imread(str(ANN / f"{name}_hair_reference.png"), cv2.IMREAD_GRAYSCALE) > 127
    return rgb, ref, [np.asarray(s, float) for s in ann["strand_strokes_px"]]


def test_the_dark_hair_over_the_sweater_of_photo_long_wavy():
    # flickr_acani_08 (photo_long_wavy's photo, its four strokes on the lit hair at the left):
    # the colour mask stops where the hair lies over the black sweater, at the left below the
    # shoulder and behind her right shoulder (IoU 0.58, boundary F 0.29 against the annotation);
    # with the texture stage 0.77 / 0.45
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


def test_the_skin_between_the_fringe_strands_and_on_the_neck_stays_out():
    # flickr_acani_20 (black hair with a side fringe over a white lettered backdrop, a black
    # top): without the face's skin the texture stage filled the skin between the fringe
    # strands and the shadowed neck below the chin and ran down it into her black top (IoU 0.80
    # colour only -> 0.76, boundary F 0.46 -> 0.40); with it 0.82 / 0.52, above the colour mask
    rgb, ref, strokes = _photo_case("flickr_acani_20")
    new = hair_mask(rgb, strokes)
    without = hair_mask(rgb, strokes, skin=False)
    assert silhouette_iou(new, ref) > 0.805  # colour only: 0.798
    assert boundary_f_score(new, ref, tolerance_px=2.0).f_score > 0.49  # colour only: 0.460
    # what it takes that the annotation calls not hair in the forehead, face and neck (x 150-450,
    # y 200-700 px: 27,700 px without the skin, 7,100 with it) and in the black top (x 100-400,
    # y 700-960: 12,300 -> 500)
    face, top = np.zeros_like(ref), np.zeros_like(ref)
    face[200:700, 150:450] = True
    top[700:, 100:400] = True
    assert (new & ~ref & face).sum() < 0.4 * (without & ~ref & face).sum()
    assert (new & ~ref & top).sum() < 0.1 * (without & ~ref & top).sum()


def test_the_face_skin_model_reads_the_face_and_refuses_hair_of_its_colour():
    import cv2 as _cv2

    from photohair.photo.colour import srgb_to_lab

    rgb, ref, strokes = _photo_case("flickr_acani_20")
    small = _cv2.resize(rgb, (267, 400), interpolation=_cv2.INTER_AREA)
    lab = srgb_to_lab(small / 255.0)
    seeds = np.zeros((400, 267), bool)
    for st in strokes:
        p = np.round(st * 400 / 960).astype(int)
        seeds[p[:, 1], p[:, 0]] = True
    seeds &= lab[..., 0] < 30  # the strokes' dark pixels: the black hair
    model = face_skin_model(small, lab, seeds)
    assert model is not None
    x, y, w, h = model.face_box
    assert 60 < x + w / 2 < 200 and 100 < y + h / 2 < 300  # her face, not the backdrop's lettering
    skin = model.skin_coloured(lab)
    refs = _cv2.resize(ref.astype(np.uint8), (267, 400), interpolation=_cv2.INTER_NEAREST) > 0
    assert (skin & refs).sum() < 0.05 * skin.sum()       # what it calls skin is not the hair
    assert skin[y + h // 2:y + h, x:x + w].mean() > 0.3   # and it covers the lower face
    assert not skin[seeds].any()
    # the neck in shadow below the chin (x 250-330, y 560-640 px) has the lit skin's chromaticity
    assert skin[int(560 * 400 / 960):int(640 * 400 / 960), int(250 * 400 / 960):int(330 * 400 / 960)].mean() > 0.5
    # hair seeded on the cheek's own colour: the two cannot be told apart, no model
    cheek = np.zeros_like(seeds)
    cheek[y + int(0.6 * h):y + int(0.7 * h), x + int(0.4 * w):x + int(0.6 * w)] = True
    assert face_skin_model(small, lab, cheek) is None
    # no face at all: no model
    assert face_skin_model(np.full((200, 200, 3), 128, np.uint8), np.full((200, 200, 3), 50.0), seeds[:200, :200]) is None


@pytest.mark.parametrize("name,floor", [("skimage_astronaut", 0.925), ("wikimedia_usnavy_sailor_exam_head", 0.91)])
def test_other_photos_against_their_annotations(name, floor):
    # two more photos annotated by eye (session 23): short light-brown hair over a smooth
    # backdrop and a forehead (the astronaut: colour 0.933, both steps 0.935), light-brown hair
    # in a bun over a blue-grey patterned curtain (the sailor: colour 0.894, both steps 0.925)
    rgb, ref, strokes = _photo_case(name)
    m = hair_mask(rgb, strokes)
    assert silhouette_iou(m, ref) > floor


def test_the_gate_reads_a_photograph_and_the_seeds_texture():
    # textured hair (the photo's strokes) passes the energy gate, a flat colour does not
    rgb, _, strokes = _photo_case("flickr_acani_08")
    feats = hair_features(rgb, (400, 267))
    drawn = np.zeros((400, 267), bool)
    for s in strokes:
        p = np.round(s * 400 / 960).astype(int)
        drawn[np.clip(p[:, 1], 0, 399), np.clip(p[:, 0], 0, 266)] = True
    assert np.median(feats[..., 3][drawn]) > GATE_LOG_ENERGY
    flat = np.full((200, 200, 3), 60, np.uint8)
    assert np.allclose(hair_features(flat, (100, 100))[..., 3], np.log(0.05), atol=1e-3)
    # a photograph: near the strokes almost no 2x2 block is exactly flat (0.05-0.14 on the
    # four annotated photos), far below the gate; the renders' 0.75-0.92 far above it
    for name in ("flickr_acani_08", "flickr_acani_20", "skimage_astronaut", "wikimedia_usnavy_sailor_exam_head"):
        rgb, _, strokes = _photo_case(name)
        assert _noise_free_share(rgb, strokes) < GATE_NOISE_FREE_SHARE / 2.5, name
    # the same photo with its noise and detail smoothed away to flat steps reads as a render
    post = (np.round(cv2.GaussianBlur(rgb, (0, 0), 6) / 32) * 32).astype(np.uint8)
    assert _noise_free_share(post, strokes) > GATE_NOISE_FREE_SHARE
