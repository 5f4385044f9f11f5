"""Image metrics comparing a render of the hair with the photograph it was traced from
(paper Section 4: "it also enables visual validation of the resulting model"; issue 6, part 5).

Each metric is a plain function on arrays, with its definition and range in its docstring:
silhouette IoU, boundary F-score, orientation agreement (HairStep's HairSale: mean angle
between two orientation fields over their common mask), CIEDE2000 between median hair colours,
the chamfer distance between traced strokes and projected strands, and SSIM inside the hair's
bounding box (for reference only: SSIM rewards blur on hair).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.ndimage import binary_fill_holes
from scipy.spatial import cKDTree
from skimage.color import deltaE_ciede2000
from skimage.metrics import structural_similarity

from photohair.errors import PhotoError
from photohair.photo.colour import srgb_to_lab
from photohair.photo.orientation import orientation_field, to_grey_float

__all__ = ["silhouette_iou", "BoundaryScore", "boundary_f_score", "boundary_f_scores", "closed_silhouette",
           "OutlineOffsets", "outline_offsets", "orientation_agreement_deg",
           "orientation_agreement_images", "colour_difference_ciede2000", "chamfer_distance_px",
           "ssim_in_bbox"]


def _masks(a, b):
    ma, mb = np.asarray(a).astype(bool), np.asarray(b).astype(bool)
    if ma.shape != mb.shape or ma.ndim != 2:
        raise PhotoError(f"masks must be 2D of the same shape, got {ma.shape} and {mb.shape}")
    return ma, mb


def silhouette_iou(mask_a, mask_b) -> float:
    """Intersection over union of two hair masks.

    IoU = |A & B| / |A | B|, in [0, 1]; 1 for identical masks (also when both are empty).
    """
    ma, mb = _masks(mask_a, mask_b)
    union = np.count_nonzero(ma | mb)
    return 1.0 if union == 0 else float(np.count_nonzero(ma & mb) / union)


@dataclass(frozen=True)
class BoundaryScore:
    """Boundary precision, recall and F-score (each in [0, 1], 1 is perfect)."""

    precision: float
    recall: float
    f_score: float
    tolerance_px: float


def _boundary(m: np.ndarray) -> np.ndarray:
    er = cv2.erode(m.astype(np.uint8), np.ones((3, 3), np.uint8), borderType=cv2.BORDER_REPLICATE)
    return m & ~er.astype(bool)


def _disk(radius_px: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius_px + 1, 2 * radius_px + 1))


def closed_silhouette(mask, radius_px: int = 3, *, min_area_frac: float = 0.01) -> np.ndarray:
    """The hair's silhouette as a closed region: what an outline is drawn around.

    A hair mask (a render's above all) is full of gaps between strands and of single flyaway
    strands; their edges are not the outline.  This closes gaps narrower than ``2 radius_px``
    (morphological closing with a disk), fills the holes, removes the strands thinner than
    ``2 radius_px`` that stick out (opening with the same disk) and drops pieces smaller than
    ``min_area_frac`` of the largest.  ``radius_px=0`` returns the mask unchanged.
    """
    m = np.asarray(mask).astype(bool)
    r = int(round(radius_px))
    if r <= 0 or not m.any():
        return m.copy()
    pad = 2 * r + 1
    u8 = np.pad(m.astype(np.uint8), pad)
    u8 = cv2.morphologyEx(u8, cv2.MORPH_CLOSE, _disk(r))
    u8 = binary_fill_holes(u8).astype(np.uint8)
    u8 = cv2.morphologyEx(u8, cv2.MORPH_OPEN, _disk(r))
    n, lab, stats, _ = cv2.connectedComponentsWithStats(u8, connectivity=8)
    if n > 2:
        area = stats[1:, cv2.CC_STAT_AREA]
        keep = np.r_[False, area >= min_area_frac * area.max()]
        u8 = keep[lab].astype(np.uint8)
    return u8[pad:-pad, pad:-pad].astype(bool)


def _outlines(mask_pred, mask_true, closing_px: int):
    """Closed silhouettes and their outline pixels: (sil_p, sil_t, outline_p, outline_t)."""
    mp, mt = _masks(mask_pred, mask_true)
    mp, mt = closed_silhouette(mp, closing_px), closed_silhouette(mt, closing_px)
    return mp, mt, _boundary(mp), _boundary(mt)


def _distance_to(outline: np.ndarray) -> np.ndarray:
    """Euclidean distance (px) of every pixel to the nearest pixel of ``outline``."""
    return cv2.distanceTransform((~outline).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)


def boundary_f_scores(mask_pred, mask_true, tolerances_px=(2.0,), *, closing_px: int = 3) -> list:
    """:func:`boundary_f_score` at several tolerances, from one pair of distance transforms.

    Returns
    -------
    list of BoundaryScore
        One per tolerance, in the order given.
    """
    _, _, bp, bt = _outlines(mask_pred, mask_true, closing_px)
    np_, nt = np.count_nonzero(bp), np.count_nonzero(bt)
    if np_ == 0 or nt == 0:
        v = 1.0 if np_ == nt else 0.0
        return [BoundaryScore(v, v, v, float(t)) for t in tolerances_px]
    d_to_t, d_to_p = _distance_to(bt)[bp], _distance_to(bp)[bt]
    out = []
    for tol in tolerances_px:
        p = float(np.count_nonzero(d_to_t <= tol) / np_)
        r = float(np.count_nonzero(d_to_p <= tol) / nt)
        out.append(BoundaryScore(p, r, 0.0 if p + r == 0 else 2 * p * r / (p + r), float(tol)))
    return out


def boundary_f_score(mask_pred, mask_true, *, tolerance_px: float = 2.0,
                     closing_px: int = 3) -> BoundaryScore:
    """Boundary F-score of a predicted mask (the render's) against a reference (the photo's).

    Both masks are first turned into their closed silhouettes (:func:`closed_silhouette` with
    ``closing_px``; 0 keeps the raw masks, where every strand edge counts as boundary).  The
    boundary of a silhouette is its pixels with an 8-neighbour outside it.  Precision is the
    fraction of predicted boundary pixels within ``tolerance_px`` (Euclidean) of a reference
    boundary pixel, recall the converse, F = 2PR / (P + R).  All in [0, 1]; 1 when the
    outlines agree within the tolerance (and when both masks are empty).

    Checked against an independent measure (scikit-image's sub-pixel contours at level 0.5,
    distances between densely resampled contour points; tests/validate/test_metric_checks.py):
    a disc shifted by 1 or 2 px scores 1, by 3 px the analytic share of its outline that
    moved by at most 2 px (0.47) within 0.15, grown by 3 px below 0.1; on pixel outlines the
    score reads distances up to about half a pixel more generously than the sub-pixel one.
    """
    return boundary_f_scores(mask_pred, mask_true, (tolerance_px,), closing_px=closing_px)[0]


@dataclass(frozen=True)
class OutlineOffsets:
    """Where two outlines differ: each reference outline pixel's signed distance to the other.

    ``offsets_px`` holds, for every outline pixel of the reference's closed silhouette, its
    distance to the predicted outline, positive where the prediction reaches beyond it (the
    pixel lies inside the predicted silhouette), negative where the prediction falls short.
    The shares split the reference outline into: within the tolerance, off by up to
    ``near_px`` (beyond / short), and farther (beyond / short); ``median_near_px`` is the
    median offset of the pixels within ``near_px`` (a systematic offset of the parts that
    nearly agree: registration, the render's width or threshold); ``median_px`` of all.
    """

    offsets_px: np.ndarray
    tolerance_px: float
    near_px: float
    within: float
    beyond_near: float
    short_near: float
    beyond_far: float
    short_far: float
    median_near_px: float
    median_px: float

    def to_dict(self) -> dict:
        return {k: float(getattr(self, k)) for k in ("tolerance_px", "near_px", "within", "beyond_near",
                                                        "short_near", "beyond_far", "short_far",
                                                        "median_near_px", "median_px")}


def outline_offsets(mask_pred, mask_true, *, tolerance_px: float = 2.0, near_px: float = 6.0,
                    closing_px: int = 3) -> OutlineOffsets:
    """Signed offsets of the predicted outline along the reference outline (a diagnosis of
    :func:`boundary_f_score`'s recall: what share of the outline misses, by how much, which way).

    Returns
    -------
    OutlineOffsets
        All shares 0 and medians NaN when the reference has no outline.
    """
    sp, _, bp, bt = _outlines(mask_pred, mask_true, closing_px)
    nan = float("nan")
    if not bt.any():
        return OutlineOffsets(np.zeros(0), tolerance_px, near_px, 0.0, 0.0, 0.0, 0.0, 0.0, nan, nan)
    d = _distance_to(bp)[bt] if bp.any() else np.full(np.count_nonzero(bt), np.inf)
    off = np.where(sp[bt], d, -d)
    a = np.abs(off)
    near = a <= near_px
    share = (lambda m: float(np.count_nonzero(m) / len(off)))
    return OutlineOffsets(off, float(tolerance_px), float(near_px), share(a <= tolerance_px),
                          share((off > tolerance_px) & near), share((off < -tolerance_px) & near),
                          share(off > near_px), share(off < -near_px),
                          float(np.median(off[near])) if near.any() else nan,
                          float(np.median(off[np.isfinite(off)])) if np.isfinite(off).any() else nan)


def orientation_agreement_deg(angle_a_rad, angle_b_rad, mask) -> float:
    """Mean absolute angle between two undirected orientation fields over a mask.

    For each pixel of ``mask`` the difference of the two directions is folded to [0, 90]
    degrees (orientations are undirected, so 0 and 180 agree); the result is its mean, in
    [0, 90]: 0 for identical fields, 45 for unrelated ones (HairStep's HairSale).
    NaN when the mask is empty.
    """
    a = np.asarray(angle_a_rad, dtype=np.float64)
    b = np.asarray(angle_b_rad, dtype=np.float64)
    m = np.asarray(mask).astype(bool)
    if a.shape != b.shape or a.shape != m.shape:
        raise PhotoError(f"orientation fields and mask must share a shape, got {a.shape}, {b.shape}, {m.shape}")
    if not m.any():
        return float("nan")
    d = np.abs(np.mod(a[m] - b[m] + np.pi / 2, np.pi) - np.pi / 2)
    return float(np.degrees(d.mean()))


def orientation_agreement_images(image_a, mask_a, image_b, mask_b, *, method: str = "structure_tensor",
                                 min_coherence: float = 0.0, **field_kwargs) -> float:
    """Orientation agreement (degrees, [0, 90], 0 is perfect) between two hair images.

    Both orientation fields come from :func:`photohair.photo.orientation_field` with the same
    ``method`` and keywords (the structure tensor at ``sigma_px=3`` unless told: on synthetic
    strands of known direction it is within 3-4 deg of the truth), and are compared with :func:`orientation_agreement_deg` over the
    common mask ``mask_a & mask_b`` (restricted to pixels where both coherences are at least
    ``min_coherence``).
    """
    ma, mb = _masks(mask_a, mask_b)
    if method == "structure_tensor":
        field_kwargs.setdefault("sigma_px", 3.0)
    fa = orientation_field(image_a, method=method, **field_kwargs)
    fb = orientation_field(image_b, method=method, **field_kwargs)
    if fa.angle_rad.shape != ma.shape or fb.angle_rad.shape != mb.shape:
        raise PhotoError("images and masks must have the same size")
    common = ma & mb & (fa.coherence >= min_coherence) & (fb.coherence >= min_coherence)
    return orientation_agreement_deg(fa.angle_rad, fb.angle_rad, common)


def _weighted_median(values: np.ndarray, counts: np.ndarray) -> float:
    """``np.median`` of ``values`` each repeated ``counts`` times (the mean of the two middle
    values for an even total), without the repeats."""
    order = np.argsort(values, kind="stable")
    v, cum = values[order], np.cumsum(counts[order])
    n = int(cum[-1])
    lo, hi = v[np.searchsorted(cum, (n - 1) // 2, side="right")], v[np.searchsorted(cum, n // 2, side="right")]
    return float(lo) if n % 2 else float(np.mean([lo, hi]))


def _median_lab(image, mask) -> np.ndarray:
    """The per-channel CIELAB median of ``image``'s pixels under ``mask``.

    An integer image holds far fewer distinct colours than hair pixels (a camera-sized photo:
    millions of pixels, some ten thousand colours), so each distinct colour is converted once
    and the median weighted by its count: the same numbers as converting every pixel, at a
    fraction of the cost."""
    a = image.rgb if hasattr(image, "rgb") else np.asarray(image)
    m = np.asarray(mask).astype(bool)
    if a.ndim != 3 or a.shape[:2] != m.shape:
        raise PhotoError(f"image {a.shape} and mask {m.shape} do not match")
    if not m.any():
        raise PhotoError("colour difference needs a non-empty hair mask")
    px = a[m][:, :3]
    if a.dtype not in (np.uint8, np.uint16):
        return np.median(srgb_to_lab(px.astype(np.float32)), axis=0)
    bits = 8 * a.dtype.itemsize
    key = ((px[:, 0].astype(np.int64) << (2 * bits)) | (px[:, 1].astype(np.int64) << bits)
           | px[:, 2].astype(np.int64))
    key, counts = np.unique(key, return_counts=True)
    mask_c = (1 << bits) - 1
    colours = np.column_stack([(key >> (2 * bits)) & mask_c, (key >> bits) & mask_c, key & mask_c])
    lab = srgb_to_lab(colours.astype(np.float32) / float(mask_c))
    return np.array([_weighted_median(lab[:, c], counts) for c in range(3)])


def colour_difference_ciede2000(image_a, mask_a, image_b, mask_b) -> float:
    """CIEDE2000 colour difference between the median hair colours of two images.

    The median is taken per CIELAB channel over each image's mask.  Range [0, ~100+]: 0 for
    identical colours, about 1 just noticeable, below 3 hard to tell apart side by side.
    """
    return float(deltaE_ciede2000(_median_lab(image_a, mask_a), _median_lab(image_b, mask_b)))


def _points(x, densify_px):
    if isinstance(x, np.ndarray) and x.ndim == 2:
        x = [x]
    out = []
    for p in x:
        p = np.asarray(p, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or not np.all(np.isfinite(p)):
            raise PhotoError(f"chamfer_distance_px needs finite (n, 2) point arrays, got shape {p.shape}")
        if densify_px and len(p) > 1:
            seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
            s = np.concatenate([[0], np.cumsum(seg)])
            si = np.linspace(0, s[-1], max(int(np.ceil(s[-1] / densify_px)) + 1, 2))
            p = np.column_stack([np.interp(si, s, p[:, 0]), np.interp(si, s, p[:, 1])])
        out.append(p)
    pts = np.vstack(out) if out else np.zeros((0, 2))
    if len(pts) == 0:
        raise PhotoError("chamfer_distance_px needs at least one point on each side")
    return pts


def chamfer_distance_px(curves_a, curves_b, *, densify_px: float | None = 0.5) -> float:
    """Mean symmetric chamfer distance between two sets of 2D polylines (or point sets), pixels.

    CD = (mean_{a in A} min_{b in B} |a - b| + mean_{b in B} min_{a in A} |a - b|) / 2, >= 0,
    0 for identical sets.  Polylines are densified every ``densify_px`` along their length
    first so that the distance is between curves, not vertices (``None``: use the points as
    given).  Typically A = traced strokes, B = the projected guide strands.
    """
    a, b = _points(curves_a, densify_px), _points(curves_b, densify_px)
    da = cKDTree(b).query(a)[0]
    db = cKDTree(a).query(b)[0]
    return float(0.5 * (da.mean() + db.mean()))


def ssim_in_bbox(image_a, image_b, mask, *, pad_px: int = 4) -> float:
    """Structural similarity (grey SSIM, skimage) inside the bounding box of the hair mask.

    Range [-1, 1], 1 for identical images.  For reference only: SSIM rewards smooth, blurred
    hair over sharp strands that do not align one-to-one, so a blurry render can score higher
    than a crisp, plausible one.
    """
    ga, gb = to_grey_float(image_a), to_grey_float(image_b)
    m = np.asarray(mask).astype(bool)
    if ga.shape != gb.shape or ga.shape != m.shape:
        raise PhotoError(f"images and mask must share a size, got {ga.shape}, {gb.shape}, {m.shape}")
    if not m.any():
        raise PhotoError("SSIM needs a non-empty hair mask")
    ys, xs = np.nonzero(m)
    y0, y1 = max(ys.min() - pad_px, 0), min(ys.max() + pad_px + 1, m.shape[0])
    x0, x1 = max(xs.min() - pad_px, 0), min(xs.max() + pad_px + 1, m.shape[1])
    a, b = ga[y0:y1, x0:x1], gb[y0:y1, x0:x1]
    win = min(7, (min(a.shape) // 2) * 2 - 1)
    if win < 3:
        raise PhotoError("hair region is too small for SSIM (needs at least 3x3 pixels)")
    return float(structural_similarity(a, b, data_range=1.0, win_size=win))
