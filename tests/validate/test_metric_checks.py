"""How the photo metrics were checked (issue 12, item 5): each metric measures what it says.

* Orientation agreement on synthetic strand images whose direction is known: two different
  sets of strands that follow the same flow agree within 5 deg; unrelated flows give about 45.
* Boundary F on the closed silhouette: a mask made of separate strands has the outline of the
  solid region it fills (F near 1), and the score falls when the outline moves by more than the
  tolerance.  Against an independent measure (scikit-image's sub-pixel contours, distances
  between densely resampled contour points) on discs and random blobs of known offset.
* Outline offsets: a disc grown or shrunk by a known radius is reported beyond or short by it.
"""

import cv2
import numpy as np
import pytest

from photohair.photo.orientation import orientation_field
from photohair.photo.synthetic import flow_strand_image
from photohair.validate.metrics import (boundary_f_score, boundary_f_scores, closed_silhouette,
                                        orientation_agreement_deg, orientation_agreement_images, outline_offsets)


def _flow(x, y):
    return 1.2 + 0.6 * np.sin(x / 60.0) + 0.3 * np.cos(y / 45.0)


_CELLS = np.random.default_rng(5).uniform(0, np.pi, (8, 8))


def _random_flow(x, y):
    return _CELLS[min(int(y // 32), 7), min(int(x // 32), 7)]


@pytest.fixture(scope="module")
def flows():
    a, truth = flow_strand_image(_flow, seed=1)
    b, _ = flow_strand_image(_flow, seed=2)
    c, _ = flow_strand_image(_random_flow, seed=3)
    m = np.zeros(a.shape, bool)
    m[8:-8, 8:-8] = True
    return a, b, c, truth, m


def test_orientation_field_matches_the_known_direction(flows):
    a, _, _, truth, m = flows
    f = orientation_field(a, method="structure_tensor", sigma_px=3.0)
    assert orientation_agreement_deg(f.angle_rad, truth, m) < 5.0


def test_orientation_agreement_same_flow_under_5_deg_unrelated_about_45(flows):
    a, b, c, _, m = flows
    assert orientation_agreement_images(a, m, a, m) == 0.0
    same = orientation_agreement_images(a, m, b, m)  # other strands, same directions
    assert same < 5.0
    unrelated = orientation_agreement_images(a, m, c, m)
    assert 38.0 < unrelated < 52.0


def _strand_mask(shape, blob, spacing=4, seed=0):
    """A mask of separate 2-px strands (gaps between them) filling ``blob``, plus 3 flyaways."""
    strands = np.zeros(shape, np.uint8)
    for x in range(0, shape[1], spacing):
        cv2.line(strands, (x, 0), (x + 20, shape[0]), 1, 2)
    m = (strands > 0) & blob
    rng = np.random.default_rng(seed)
    ys, xs = np.nonzero(blob)
    for _ in range(3):  # flyaways: single 1-px strands leaving the outline
        i = rng.integers(len(xs))
        cv2.line(strands, (int(xs[i]), int(ys[i])), (int(xs[i]) + 25, int(ys[i]) - 25), 2, 1)
    return m | (strands == 2)


def test_boundary_f_measures_the_outline_not_the_strands():
    shape = (200, 200)
    blob = np.zeros(shape, np.uint8)
    cv2.ellipse(blob, (100, 110), (60, 75), 0, 0, 360, 1, -1)
    blob = blob > 0
    render = _strand_mask(shape, blob)
    # the raw strand edges are not an outline: F near 0 against the solid region
    assert boundary_f_score(render, blob, closing_px=0).f_score < 0.3
    # the closed silhouette is the region's outline
    assert boundary_f_score(render, blob, tolerance_px=2).f_score > 0.9
    sil = closed_silhouette(render)
    assert abs(int(sil.sum()) - int(blob.sum())) < 0.03 * blob.sum()
    # moving the outline by more than the tolerance is seen
    fs = [boundary_f_score(np.roll(render, d, axis=1), blob, tolerance_px=2).f_score for d in (0, 1, 3, 6)]
    assert fs[0] >= fs[1] > fs[2] > fs[3]
    assert fs[1] > 0.85 and fs[3] < 0.5


def _contour_points(mask):
    """Sub-pixel outline (skimage, level 0.5), resampled every 0.25 px."""
    from skimage.measure import find_contours

    out = []
    for c in find_contours(np.pad(mask.astype(float), 1), 0.5):
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))]
        si = np.arange(0.0, s[-1], 0.25)
        out.append(np.column_stack([np.interp(si, s, c[:, 0]), np.interp(si, s, c[:, 1])]))
    return np.vstack(out)


def _independent_f(pred, true, tol):
    from scipy.spatial import cKDTree

    a, b = _contour_points(pred), _contour_points(true)
    p = np.mean(cKDTree(b).query(a)[0] <= tol)
    r = np.mean(cKDTree(a).query(b)[0] <= tol)
    return 0.0 if p + r == 0 else 2 * p * r / (p + r)


def _disc(cx, cy, r, shape=(256, 256)):
    yy, xx = np.mgrid[:shape[0], :shape[1]]
    return (xx - cx) ** 2 + (yy - cy) ** 2 <= r * r


def _blob(seed, shape=(256, 256)):
    rng = np.random.default_rng(seed)
    th = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    r = 70 + sum(rng.normal(0, 8 / k) * np.cos(k * th + rng.uniform(0, 2 * np.pi)) for k in range(2, 7))
    m = np.zeros(shape, np.uint8)
    cv2.fillPoly(m, [np.round(np.column_stack([128 + r * np.cos(th), 128 + r * np.sin(th)]) * 16).astype(np.int32)],
                 1, shift=4)
    return m > 0


def test_boundary_f_against_subpixel_contours_and_analytic_offsets():
    base = _disc(128.3, 127.6, 70)
    # shifted by 1 or 2 px: every outline point moved by at most the tolerance
    for d in (1, 2):
        assert boundary_f_score(_disc(128.3 + d, 127.6, 70), base).f_score == 1.0
    # shifted by 3 px: the outline moved by 3 |cos t|, within 2 px where |cos t| <= 2/3
    analytic = 1 - 2 * np.arccos(2 / 3) / np.pi  # 0.465
    assert boundary_f_score(_disc(131.3, 127.6, 70), base).f_score == pytest.approx(analytic, abs=0.15)
    # grown by 3 px: no outline point within 2 px
    assert boundary_f_score(_disc(128.3, 127.6, 73), base).f_score < 0.1
    # pixel outlines read distances up to half a pixel more generously than sub-pixel contours:
    # F at 2 px lies between the independent F at 2 and at 2.5 px, on discs and random blobs
    cases = [(_disc(128.3 + d, 127.6, 70), base) for d in (3, 4, 6)]
    cases += [(_disc(128.3, 127.6, 70 + g), base) for g in (2, 3)]
    for seed in range(2):
        b = _blob(seed)
        cases += [(np.roll(b, d, axis=1), b) for d in (3, 5)]
        cases.append((_blob(seed + 1), b))
        cases.append((cv2.dilate(b.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))) > 0, b))
    for pred, true in cases:
        f = boundary_f_score(pred, true).f_score
        assert _independent_f(pred, true, 2.0) - 0.01 <= f <= _independent_f(pred, true, 2.5) + 0.01


def test_boundary_f_scores_one_call_many_tolerances():
    base = _blob(0)
    pred = np.roll(base, 4, axis=1)
    many = boundary_f_scores(pred, base, (1.0, 2.0, 5.0))
    for s, tol in zip(many, (1.0, 2.0, 5.0)):
        one = boundary_f_score(pred, base, tolerance_px=tol)
        assert (s.precision, s.recall, s.f_score, s.tolerance_px) == (one.precision, one.recall, one.f_score, tol)
    assert many[0].f_score < many[1].f_score < many[2].f_score == 1.0


def test_outline_offsets_known_radius():
    base = _disc(128.3, 127.6, 60)
    grown = outline_offsets(_disc(128.3, 127.6, 64), base)  # the prediction 4 px beyond everywhere
    assert grown.within == 0.0 and grown.beyond_near == 1.0 and grown.short_near == grown.short_far == 0.0
    assert grown.median_near_px == pytest.approx(4.0, abs=0.6)
    short = outline_offsets(_disc(128.3, 127.6, 50), base)  # 10 px short everywhere
    assert short.short_far == 1.0 and short.median_px == pytest.approx(-10.0, abs=0.6)
    same = outline_offsets(base, base)
    assert same.within == 1.0 and same.median_px == 0.0
    # shifted right by 8 px: the outline moves by about 8 |cos t|: beyond by more than 6 px on the
    # right (|t| < acos(3/4): a share of 0.23), as much short on the left, within 2 px at the
    # top and bottom (|cos t| < 1/4: 0.16)
    sh = outline_offsets(np.roll(base, 8, axis=1), base)
    far, within = np.arccos(0.75) / np.pi, 1 - 2 * np.arccos(0.25) / np.pi
    assert sh.beyond_far == pytest.approx(far, abs=0.07) and sh.short_far == pytest.approx(far, abs=0.07)
    assert sh.within == pytest.approx(within, abs=0.07)
    assert abs(sh.median_px) < 1.0
    assert sum(getattr(sh, k) for k in ("within", "beyond_near", "short_near", "beyond_far", "short_far")) \
        == pytest.approx(1.0)


def test_outline_agreement_image_colours_the_misses():
    from photohair.validate.report_images import OUTLINE_RGB, outline_agreement_image

    base = _disc(128.3, 127.6, 60)
    photo = np.full(base.shape + (3,), 100, np.uint8)

    def count(img, key):
        return int(np.count_nonzero(np.all(img == OUTLINE_RGB[key], axis=-1)))

    img = outline_agreement_image(photo, base, _disc(128.3, 127.6, 64), scale=1)
    assert count(img, "photo_missed") > 300 and count(img, "render_missed") > 300
    assert count(img, "photo_matched") == count(img, "render_matched") == 0
    img = outline_agreement_image(photo, base, _disc(129.3, 127.6, 60), scale=2)  # 1 px off: all matched
    assert img.shape == (512, 512, 3)
    assert count(img, "photo_missed") == count(img, "render_missed") == 0 and count(img, "render_matched") > 1000
