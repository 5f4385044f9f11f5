"""Snapping strokes traced over a photo to the hair it shows (paper Section 4; issue 6, part 3).

A user traces strands, a hairline and the volume silhouette over a photograph by hand; this
module moves each traced stroke a little, within a corridor of ``corridor_px`` around what was
drawn (so the user's intent wins), onto the image evidence:

* a ``"strand"`` stroke onto the local hair flow and a strand ridge (a bright thin line);
* a ``"hairline"`` or ``"volume"`` stroke onto the strongest nearby edge.

Method: the stroke is resampled every ``step_px`` along its arc length; each sample may move by
an offset in [-corridor, corridor] along its normal.  The unary cost of (sample, offset) is
``w_orient * orientation + w_evidence * (1 - ridge or edge) + w_prior * (offset / corridor)^2``
where orientation = coherence * (1 - |cos(field angle - stroke tangent)|) + (1 - coherence) / 2
(an incoherent field is neutral), the field being a structure tensor over the stroke's region of
interest (``mode="interactive"``) or a Gabor bank (``mode="quality"``); ridge is a Hessian ridge
measure (Sato's filter in quality mode) and edge the gradient magnitude along the normal.  A
Viterbi dynamic programme over samples, vectorised over offsets, adds a smoothness cost
``w_smooth * ((o_i - o_{i-1}) / step)^2`` and returns the best offset sequence.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.ndimage import gaussian_filter1d
from skimage.feature import hessian_matrix, hessian_matrix_eigvals
from skimage.filters import sato

from photohair.errors import PhotoError, StrokeError
from photohair.photo.orientation import orientation_field, to_grey_float
from photohair.polyline import arc_lengths, resample_spacing

__all__ = ["snap_stroke", "STROKE_KINDS"]

STROKE_KINDS = ("strand", "hairline", "volume")


def _sample(arr: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Bilinear samples of a 2D float array at (..., 2) pixel positions (border replicated)."""
    shp = xy.shape[:-1]
    mx = np.ascontiguousarray(xy[..., 0].reshape(-1, 1), dtype=np.float32)
    my = np.ascontiguousarray(xy[..., 1].reshape(-1, 1), dtype=np.float32)
    out = cv2.remap(np.ascontiguousarray(arr, dtype=np.float32), mx, my, cv2.INTER_LINEAR,
                    borderMode=cv2.BORDER_REPLICATE)
    return out.reshape(shp)


def _normalise(a: np.ndarray) -> np.ndarray:
    top = float(np.percentile(a, 99.5)) if a.size else 0.0
    if top <= 1e-12:
        return np.zeros_like(a, dtype=np.float32)
    return np.clip(a / top, 0, 1).astype(np.float32)


def _viterbi(unary: np.ndarray, pair: np.ndarray) -> np.ndarray:
    """Min-sum Viterbi on a chain: unary (n, K), pair (K, K) -> best label per node (n,)."""
    n, k = unary.shape
    back = np.empty((n, k), np.int32)
    acc = unary[0].copy()
    for i in range(1, n):
        tot = acc[:, None] + pair  # (from, to)
        back[i] = np.argmin(tot, axis=0)
        acc = tot[back[i], np.arange(k)] + unary[i]
    lab = np.empty(n, np.int64)
    lab[-1] = int(np.argmin(acc))
    for i in range(n - 1, 0, -1):
        lab[i - 1] = back[i, lab[i]]
    return lab


def snap_stroke(image, points_px, kind: str, *, corridor_px: float = 6.0, mode: str = "interactive",
                step_px: float = 1.5, offset_step_px: float = 0.5, w_orient: float = 1.0,
                w_evidence: float = 1.5, w_prior: float = 0.15, w_smooth: float = 1.0,
                ridge_sigma_px: float = 1.5, dark_ridges: bool = False,
                allowed_mask=None) -> np.ndarray:
    """Snap a traced stroke to the hair flow / ridges (strands) or the strongest edge (hairline, volume).

    Parameters
    ----------
    image : Photo or (H, W[, 3]) array
    points_px : (n, 2) array
        The traced stroke in photo pixels (x, y), n >= 2.
    kind : {"strand", "hairline", "volume"}
    corridor_px : float
        Largest move along the stroke normal, pixels (default 6).
    mode : {"interactive", "quality"}
        Structure tensor + Hessian ridge (fast) or Gabor bank + Sato ridge (slower).
    step_px : float
        Resampling step along the stroke for the dynamic programme.
    offset_step_px : float
        Spacing of the candidate offsets across the corridor.
    w_orient, w_evidence, w_prior, w_smooth : float
        Weights of the orientation, ridge/edge, stay-close and smoothness costs.
    ridge_sigma_px : float
        Scale of the ridge (about the strand half-width) or of the edge gradient.
    dark_ridges : bool
        Snap strands to dark lines instead of bright ones.
    allowed_mask : (H, W) bool, optional
        Where the stroke may be moved to (e.g. a hairline: the head's silhouette without the
        ear, :func:`photohair.photo.headmask.hairline_allowed_px`); a point is never moved
        onto a pixel outside it (it keeps its drawn place instead).

    Returns
    -------
    (n, 2) float64
        The snapped stroke, **same count as the input**: each input point moved along the
        stroke normal by the optimal offset at its arc length.

    Raises
    ------
    StrokeError
        If the stroke has NaNs, fewer than 2 points or (almost) no length.
    PhotoError
        On a bad image, kind or mode.
    """
    if kind not in STROKE_KINDS:
        raise PhotoError(f"stroke kind must be one of {STROKE_KINDS}, got {kind!r}")
    if mode not in ("interactive", "quality"):
        raise PhotoError(f"snap mode must be 'interactive' or 'quality', got {mode!r}")
    if not (corridor_px > 0 and step_px > 0 and offset_step_px > 0):
        raise PhotoError(f"corridor_px, step_px and offset_step_px must be > 0, got {corridor_px}, {step_px}, {offset_step_px}")
    pts = np.asarray(points_px, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise StrokeError(f"stroke must be an (n, 2) array with n >= 2, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise StrokeError("stroke contains NaN or inf points")
    g = to_grey_float(image)
    h, w = g.shape
    samples = resample_spacing(pts, step_px, min_points=3)
    s_in = arc_lengths(pts)
    s_samp = np.linspace(0.0, s_in[-1], len(samples))
    if s_in[-1] < 2 * step_px:
        raise StrokeError(f"stroke is too short to snap ({s_in[-1]:.2f} px); draw at least {2 * step_px:.0f} px")
    sm = gaussian_filter1d(samples, sigma=max(2.0, 3.0 / step_px), axis=0, mode="nearest")
    tang = np.gradient(sm, axis=0)
    tang /= np.linalg.norm(tang, axis=1, keepdims=True) + 1e-12
    normal = np.column_stack([-tang[:, 1], tang[:, 0]])
    offsets = np.arange(-corridor_px, corridor_px + 1e-9, offset_step_px)
    cand = samples[:, None, :] + offsets[None, :, None] * normal[:, None, :]  # (n, K, 2)
    # region of interest around the corridor
    pad = corridor_px + 4 * ridge_sigma_px + 4
    x0 = int(max(np.floor(cand[..., 0].min() - pad), 0))
    y0 = int(max(np.floor(cand[..., 1].min() - pad), 0))
    x1 = int(min(np.ceil(cand[..., 0].max() + pad) + 1, w))
    y1 = int(min(np.ceil(cand[..., 1].max() + pad) + 1, h))
    if x1 - x0 < 3 or y1 - y0 < 3:
        raise StrokeError(f"stroke lies outside the {w}x{h} image")
    roi = g[y0:y1, x0:x1]
    local = cand - np.array([x0, y0], dtype=np.float64)
    if mode == "interactive":
        field = orientation_field(g, method="structure_tensor", sigma_px=2.0, roi=(x0, y0, x1, y1))
    else:
        field = orientation_field(g, method="gabor", roi=(x0, y0, x1, y1), n_orientations=12,
                                  wavelength_px=max(4.0, 2.5 * ridge_sigma_px))
    c2 = _sample(field.coherence * np.cos(2 * field.angle_rad), local)
    s2 = _sample(field.coherence * np.sin(2 * field.angle_rad), local)
    coh = np.clip(np.hypot(c2, s2), 0, 1)
    ang = 0.5 * np.arctan2(s2, c2)
    tang_ang = np.arctan2(tang[:, 1], tang[:, 0])[:, None]
    c_orient = coh * (1 - np.abs(np.cos(ang - tang_ang))) + (1 - coh) * 0.5
    if kind == "strand":
        if mode == "interactive":
            hrr, hrc, hcc = hessian_matrix(roi, sigma=ridge_sigma_px, order="rc", use_gaussian_derivatives=False)
            l1, l2 = hessian_matrix_eigvals([hrr, hrc, hcc])  # l1 >= l2
            ridge = np.maximum(l1, 0) if dark_ridges else np.maximum(-l2, 0)
        else:
            ridge = sato(roi, sigmas=(ridge_sigma_px * 0.75, ridge_sigma_px * 1.5), black_ridges=dark_ridges)
        evidence = _sample(_normalise(ridge), local)
    else:
        sm_roi = cv2.GaussianBlur(roi, (0, 0), ridge_sigma_px)
        gx = cv2.Sobel(sm_roi, cv2.CV_32F, 1, 0, ksize=3) / 8.0
        gy = cv2.Sobel(sm_roi, cv2.CV_32F, 0, 1, ksize=3) / 8.0
        top = float(np.percentile(np.hypot(gx, gy), 99.5))
        gn = np.abs(_sample(gx, local) * normal[:, None, 0] + _sample(gy, local) * normal[:, None, 1])
        evidence = np.clip(gn / top, 0, 1) if top > 1e-12 else np.zeros_like(gn)
    unary = (w_orient * c_orient + w_evidence * (1 - evidence)
             + w_prior * (offsets[None, :] / corridor_px) ** 2)
    allowed = None
    if allowed_mask is not None:
        allowed = np.asarray(allowed_mask, bool)
        if allowed.shape != (h, w):
            raise PhotoError(f"allowed_mask is {allowed.shape} but the image is {(h, w)}")
        ix = np.clip(np.round(cand).astype(int), 0, [w - 1, h - 1])
        ok = allowed[ix[..., 1], ix[..., 0]]
        ok[:, np.argmin(np.abs(offsets))] = True  # staying put is always allowed
        unary = np.where(ok, unary, unary + 1e6)
    ds = s_samp[1] - s_samp[0]
    pair = w_smooth * ((offsets[:, None] - offsets[None, :]) / ds) ** 2
    lab = _viterbi(unary.astype(np.float64), pair)
    off = offsets[lab]
    # map back to the input points: offset and normal interpolated at each input arc length
    off_in = np.interp(s_in, s_samp, off)
    nx = np.interp(s_in, s_samp, normal[:, 0])
    ny = np.interp(s_in, s_samp, normal[:, 1])
    nn = np.hypot(nx, ny) + 1e-12
    out = pts + off_in[:, None] * np.column_stack([nx / nn, ny / nn])
    if allowed is not None:  # points between samples: never onto a pixel outside the mask
        ix = np.clip(np.round(out).astype(int), 0, [w - 1, h - 1])
        bad = ~allowed[ix[:, 1], ix[:, 0]]
        out[bad] = pts[bad]
    return out
