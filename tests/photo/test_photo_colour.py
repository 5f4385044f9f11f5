"""Hair mask (grabCut seeded by strokes) and hair colour (k-means in CIELAB) (issue 6, part 4)."""

import numpy as np
import pytest
from skimage.color import deltaE_ciede2000, rgb2lab

from photohair.errors import PhotoError, StrokeError
from photohair.photo import HairColour, extract_hair_colour, hair_mask, manual_colour
from photohair.photo.synthetic import textured_hair_image


def _de(a, b):
    return float(deltaE_ciede2000(rgb2lab(np.asarray(a, float)), rgb2lab(np.asarray(b, float))))


@pytest.mark.parametrize("base", [(0.35, 0.2, 0.1), (0.8, 0.65, 0.35), (0.1, 0.08, 0.07), (0.55, 0.15, 0.08)])
def test_base_colour_recovered(base, make_strokes):
    img, truth = textured_hair_image(base, seed=3)
    mask = hair_mask(img, make_strokes(truth, 4, seed=1))
    assert (mask & truth).sum() / (mask | truth).sum() > 0.95
    col = extract_hair_colour(img, mask)
    assert _de(col.base, base) < 3.0
    lab = col.lab
    assert lab[0, 0] < lab[1, 0] < lab[2, 0]  # shadow darker than base darker than highlight
    assert col.source == "photo" and abs(sum(col.fractions) - 1) < 1e-6


@pytest.mark.parametrize("style", ["bob01", "long01", "ponytail01", "short01"])
def test_grabcut_mask_on_side_views(side_views, make_strokes, style):
    rgb, truth = side_views[style]
    mask = hair_mask(rgb, make_strokes(truth, 6, seed=0))
    iou = (mask & truth).sum() / (mask | truth).sum()
    assert iou > 0.9, f"{style}: IoU {iou:.3f}"


def test_full_size_refinement_follows_the_edge(side_views, make_strokes):
    import cv2
    rgb, truth = side_views["bob01"]
    big = cv2.resize(rgb, (1024, 1024), interpolation=cv2.INTER_CUBIC)
    tb = cv2.resize(truth.astype(np.uint8), (1024, 1024), interpolation=cv2.INTER_NEAREST) > 0
    strokes = [s * 2 for s in make_strokes(truth, 6, seed=0)]
    iou = lambda m: (m & tb).sum() / (m | tb).sum()
    coarse = hair_mask(big, strokes, work_long_side_px=256, refine=False)
    fine = hair_mask(big, strokes, work_long_side_px=256, refine=True)
    assert iou(fine) > iou(coarse)


def test_manual_colour_and_dict_round_trip():
    c = manual_colour("#6b4423")
    assert c.source == "manual"
    np.testing.assert_allclose(c.base, np.array([0x6B, 0x44, 0x23]) / 255)
    assert c.lab[0, 0] < c.lab[1, 0] < c.lab[2, 0]
    np.testing.assert_allclose(manual_colour(np.array([107, 68, 35])).base, c.base)
    assert HairColour.from_dict(c.to_dict()) == c
    with pytest.raises(PhotoError, match="0..1"):
        manual_colour((1.5, 0.2, 0.1))
    with pytest.raises(PhotoError):
        manual_colour("#12")


def test_colour_errors():
    img = np.zeros((40, 40, 3), np.uint8)
    with pytest.raises(StrokeError, match="at least one"):
        hair_mask(img, [])
    with pytest.raises(StrokeError, match="inside"):
        hair_mask(img, [np.array([[100.0, 100.0], [120.0, 120.0]])])
    with pytest.raises(PhotoError, match="fewer"):
        extract_hair_colour(img, np.zeros((40, 40), bool))
    with pytest.raises(PhotoError, match="shape"):
        extract_hair_colour(img, np.ones((10, 10), bool))


@pytest.mark.parametrize("base", [(0.35, 0.2, 0.1), (0.8, 0.65, 0.35)])
def test_a_stroke_slipping_off_the_hair_does_not_seed_the_background(base):
    # a strand stroke traced down the hair that runs 25 px past its edge onto the background
    # (as the bob's back stroke of the evaluation set does): the background it covers is not
    # sure hair, so the mask stays the hair's and leaves out the stroke's off-hair part
    img, truth = textured_hair_image(base, seed=5)
    h, w = truth.shape
    cx, cy = w * 0.5, h * 0.5
    inner = np.c_[np.linspace(cx, cx + 0.2 * w, 40), np.linspace(cy - 0.2 * h, cy, 40)]
    right = int(np.nonzero(truth[int(cy)])[0].max())  # the hair's edge on the stroke's row
    off = np.c_[np.linspace(cx + 0.2 * w, right + 25, 30), np.full(30, cy)]
    mask = hair_mask(img, [np.r_[inner, off]])
    iou = (mask & truth).sum() / (mask | truth).sum()
    assert iou > 0.97, iou
    px = np.round(off).astype(int)
    outside = ~truth[px[:, 1], px[:, 0]]
    assert outside.sum() >= 10 and not mask[px[outside, 1], px[outside, 0]].any()


def test_hair_coloured_keeps_highlights_and_drops_the_background():
    from photohair.photo import hair_coloured

    img, truth = textured_hair_image((0.35, 0.2, 0.1), seed=2)
    drawn = np.zeros_like(truth)
    drawn[120, 60:200] = True   # across the hair, its streaks of light and shadow
    drawn[120, 200:230] = True  # and 30 px of it past the hair's edge, on the background
    ok = hair_coloured(img, drawn)
    assert ok[drawn & truth].mean() > 0.99  # the hair's own shading stays hair-coloured
    assert not ok[drawn & ~truth].any()      # the background under the stroke does not


def test_lab_is_the_cie_formula_and_seeds_follow_it_at_the_threshold():
    # one conversion for every colour of photo.colour, the CIE one: published sRGB -> CIELAB
    # (D65) values, to 0.01 (the published ones differ by that with the matrix's rounding)
    from photohair.photo.colour import SEED_MIN_DELTA_E, hair_coloured, lab_to_srgb, srgb_to_lab

    ref = {(1, 0, 0): (53.2408, 80.0925, 67.2032), (0, 1, 0): (87.7347, -86.1827, 83.1793),
           (0, 0, 1): (32.2970, 79.1875, -107.8602), (1, 1, 1): (100.0, 0.0, 0.0)}
    for rgb, lab in ref.items():
        np.testing.assert_allclose(srgb_to_lab(np.array(rgb, float)), lab, atol=0.01)
    x = np.random.default_rng(4).random((50, 3))
    np.testing.assert_allclose(lab_to_srgb(srgb_to_lab(x)), x, atol=1e-9)
    # the L*-only path (the hair mask's texture) is the same conversion: every grey level and
    # 20,000 random colours give srgb_to_lab's L*; white 100, black 0
    from photohair.photo.colour import srgb_lightness
    u8 = np.vstack([np.repeat(np.arange(256, dtype=np.uint8)[:, None], 3, 1),
                    np.random.default_rng(5).integers(0, 256, (20000, 3)).astype(np.uint8)])
    np.testing.assert_allclose(srgb_lightness(u8), srgb_to_lab(u8 / 255.0)[:, 0], atol=1e-4)
    assert srgb_lightness(u8[:1])[0] == 0.0 and abs(srgb_lightness(u8[255:256])[0] - 100.0) < 1e-4
    # the seeds: 4,000 browns around one stroke colour (its spread 0, so the threshold is
    # SEED_MIN_DELTA_E); each pixel 0.05 or more from the threshold is on the side the CIE
    # distance puts it (OpenCV's 8-bit Lab put 148 of them on the other side)
    rng = np.random.default_rng(0)
    c = np.array([92, 61, 38], np.uint8)
    px = np.clip(c + rng.integers(-14, 15, size=(4000, 3)), 0, 255).astype(np.uint8)
    img = np.concatenate([np.repeat(c[None], 64, 0), px])[None]
    drawn = np.zeros(img.shape[:2], bool)
    drawn[0, :64] = True
    de = np.linalg.norm(rgb2lab(img / 255.0) - rgb2lab(c[None, None] / 255.0), axis=2)
    clear = np.abs(de - SEED_MIN_DELTA_E) > 0.05
    assert ((np.abs(de - SEED_MIN_DELTA_E) < 0.6) & clear).sum() > 300  # many near the threshold
    ok = hair_coloured(img, drawn)
    assert np.array_equal(ok[clear], (de <= SEED_MIN_DELTA_E)[clear])
