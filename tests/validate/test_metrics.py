"""Image metrics: perfect for identical inputs, monotone as one input is shifted, rotated or
recoloured (issue 6, part 5)."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from photohair.validate import (boundary_f_score, chamfer_distance_px, colour_difference_ciede2000,
                                orientation_agreement_deg, orientation_agreement_images, silhouette_iou,
                                ssim_in_bbox)

DATA = Path(__file__).resolve().parents[1] / "data" / "synthetic_side_views"
SHIFTS = (1, 2, 4, 8)
ANGLES = (2, 5, 10)


@pytest.fixture(scope="module")
def view():
    rgb = cv2.cvtColor(cv2.imread(str(DATA / "bob01_side_rgb.png")), cv2.COLOR_BGR2RGB)
    mask = cv2.imread(str(DATA / "bob01_side_hairmask.png"), cv2.IMREAD_GRAYSCALE) > 127
    return rgb, mask


def _shift(a, dx):
    m = np.float32([[1, 0, dx], [0, 1, 0]])
    return cv2.warpAffine(a, m, (a.shape[1], a.shape[0]), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)


def _rotate(a, deg, centre, interp=cv2.INTER_LINEAR):
    m = cv2.getRotationMatrix2D(centre, deg, 1.0)
    return cv2.warpAffine(a, m, (a.shape[1], a.shape[0]), flags=interp, borderMode=cv2.BORDER_REPLICATE)


def _decreasing(xs):
    return all(b <= a + 1e-12 for a, b in zip(xs, xs[1:])) and xs[-1] < xs[0]


def _increasing(xs):
    return _decreasing([-x for x in xs])


def test_iou(view):
    _, m = view
    assert silhouette_iou(m, m) == 1.0
    vals = [silhouette_iou(m, _shift(m.astype(np.uint8), d) > 0) for d in (0,) + SHIFTS]
    assert vals[0] == 1.0 and all(a > b for a, b in zip(vals, vals[1:]))
    # analytic: two unit squares offset by d: IoU = (n - d) / (n + d)
    sq = np.zeros((50, 60), bool)
    sq[10:30, 10:30] = True
    assert silhouette_iou(sq, np.roll(sq, 4, axis=1)) == pytest.approx(16 / 24)
    assert silhouette_iou(np.zeros((4, 4)), np.zeros((4, 4))) == 1.0


def test_boundary_f(view):
    _, m = view
    s = boundary_f_score(m, m)
    assert s.precision == s.recall == s.f_score == 1.0
    fs = [boundary_f_score(_shift(m.astype(np.uint8), d) > 0, m, tolerance_px=1.0).f_score for d in (0,) + SHIFTS]
    assert _decreasing(fs) and fs[-1] < 0.5
    rs = [boundary_f_score(_rotate(m.astype(np.uint8), a, (256, 256), cv2.INTER_NEAREST) > 0, m).f_score
          for a in (0,) + ANGLES]
    assert _decreasing(rs)


def test_orientation_agreement(view):
    rgb, m = view
    a = np.random.default_rng(0).uniform(0, np.pi, m.shape)
    assert orientation_agreement_deg(a, a, m) == 0.0
    # analytic: a constant offset of d degrees gives d; 180 deg is the same orientation
    for d in (3.0, 30.0, 89.0):
        assert orientation_agreement_deg(a, np.mod(a + np.radians(d), np.pi), m) == pytest.approx(d, abs=1e-6)
    assert orientation_agreement_deg(a, a + np.pi, m) == pytest.approx(0.0, abs=1e-9)
    assert orientation_agreement_images(rgb, m, rgb, m) == 0.0
    inner = cv2.erode(m.astype(np.uint8), np.ones((25, 25), np.uint8)) > 0
    rot = [orientation_agreement_images(rgb, inner, _rotate(rgb, ang, (256, 256)), inner) for ang in (0,) + ANGLES]
    assert _increasing(rot)
    # on straight stripes (direction independent of position) a rotation by d gives ~d degrees
    yy, xx = np.mgrid[0:128, 0:128].astype(np.float64)
    stripes = (127 + 100 * np.cos(2 * np.pi * (yy + 0.3 * xx) / 5.0)).astype(np.uint8)
    full = np.zeros(stripes.shape, bool)
    full[32:96, 32:96] = True
    for ang in ANGLES:
        rot_img = _rotate(stripes, ang, (64, 64))
        d_st = orientation_agreement_images(stripes, full, rot_img, full, method="structure_tensor")
        assert d_st == pytest.approx(ang, abs=1.0)
        # the 12-orientation Gabor bank (15 deg bins, parabolic refinement) is coarser
        d_g = orientation_agreement_images(stripes, full, rot_img, full, method="gabor", wavelength_px=5.0)
        assert d_g == pytest.approx(ang, abs=3.0)
    sh = [orientation_agreement_images(rgb, inner, _shift(rgb, d), inner) for d in (0,) + SHIFTS]
    assert _increasing(sh)


def test_colour_difference(view):
    rgb, m = view
    assert colour_difference_ciede2000(rgb, m, rgb, m) == 0.0
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    des = []
    for dh in (0, 3, 6, 12):  # OpenCV hue units (2 deg)
        h2 = hsv.copy()
        h2[:, :, 0] = (h2[:, :, 0].astype(int) + dh) % 180
        des.append(colour_difference_ciede2000(rgb, m, cv2.cvtColor(h2, cv2.COLOR_HSV2RGB), m))
    assert _increasing(des) and des[-1] > 3
    dark = [colour_difference_ciede2000(rgb, m, (rgb * f).astype(np.uint8), m) for f in (1.0, 0.9, 0.8, 0.6)]
    assert _increasing(dark)


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32])
def test_median_colour_is_the_median_of_every_pixel(view, dtype):
    """The hair's median CIELAB colour (taken once per distinct colour, weighted by count)
    equals the median of every masked pixel converted on its own, for odd and even counts."""
    from photohair.photo.colour import srgb_to_lab
    from photohair.validate.metrics import _median_lab

    rgb, m = (a[::3, ::3] for a in view)  # the photo's colours, a ninth of its pixels
    top = {np.uint8: 255, np.uint16: 65535, np.float32: 1.0}[dtype]
    rng = np.random.default_rng(3)
    noisy = np.clip(rgb.astype(np.float64) / 255 + rng.normal(0, 0.02, rgb.shape), 0, 1) * top
    images = [(rgb * (top / 255)).astype(dtype), noisy.astype(dtype),
              rng.integers(0, 3, rgb.shape).astype(dtype)]  # few colours: many ties at the middle
    for image in images:
        for mask in (m, m & (rng.random(m.shape) < 0.5)):
            for k in (0, 1):  # an even and an odd number of pixels
                mk = mask.copy()
                mk.flat[np.flatnonzero(mk)[:k]] = False
                px = image[mk].astype(np.float32) / np.float32(1.0 if dtype == np.float32 else top)
                every = np.median(srgb_to_lab(px), axis=0)
                np.testing.assert_allclose(_median_lab(image, mk), every, rtol=0, atol=1e-9)


def test_chamfer():
    t = np.linspace(0, 2 * np.pi, 200)
    curve = np.column_stack([100 + 50 * t, 80 + 20 * np.sin(t)])
    assert chamfer_distance_px(curve, curve) == 0.0
    vals = [chamfer_distance_px([curve], [curve + [0, d]]) for d in (0,) + SHIFTS]
    assert _increasing(vals)
    # analytic: two parallel horizontal segments d apart (long compared with d): CD ~ d
    seg = np.array([[0.0, 0.0], [1000.0, 0.0]])
    assert chamfer_distance_px(seg, seg + [0, 5]) == pytest.approx(5.0, rel=0.01)
    c = curve.mean(0)
    rot = []
    for ang in (0,) + ANGLES:
        r = np.radians(ang)
        R = np.array([[np.cos(r), -np.sin(r)], [np.sin(r), np.cos(r)]])
        rot.append(chamfer_distance_px(curve, (curve - c) @ R.T + c))
    assert _increasing(rot)


def test_ssim(view):
    rgb, m = view
    assert ssim_in_bbox(rgb, rgb, m) == pytest.approx(1.0)
    vals = [ssim_in_bbox(rgb, _shift(rgb, d), m) for d in (0,) + SHIFTS]
    assert _decreasing(vals)
    rot = [ssim_in_bbox(rgb, _rotate(rgb, a, (256, 256)), m) for a in (0,) + ANGLES]
    assert _decreasing(rot)
    # the caveat in the docstring: a blurred copy can outscore a crisp copy shifted by 2 px
    blur = cv2.GaussianBlur(rgb, (0, 0), 2.0)
    assert ssim_in_bbox(rgb, blur, m) > ssim_in_bbox(rgb, _shift(rgb, 2), m)
