"""The side-view outline of a ponytail's tail: its axis, its width along it, and the tail's
guides moved across the axis to fill it.

A tail is drawn as a few strokes leaving the tie (:mod:`photohair.style.tail`); the side view
shows the bundle they span.  :func:`tail_axis` reads that bundle from the drawn strokes: the
middle between the outermost strokes at each fraction of their length, the direction across
it, and the drawn half-width.  The width the built tail takes is the tie's ``tail_width_m``
profile when it has one (side-view widths at evenly spaced fractions of the tail from the tie
to its end: what ``fit`` measures on a photo's hair mask, :mod:`photohair.photo.tail_width`),
else the drawn spread (one stroke: a cone from the tie's diameter to a point).
:func:`fill_outline` moves each guide across the axis (nothing else of its shape) to its
place between the two edges, from the tie's disc at its root to the full width a few tie
radii down the tail, so the render strands, blended between the guides, fill the outline.

Coordinates: side view (u, v) = (z, y) metres (docs/conventions.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from photohair.polyline import resample_count

#: Samples of the axis along the tail.
AXIS_SAMPLES = 64
#: Smoothing (samples) of the drawn strokes' offsets from the axis (a hand's wobble).
OFFSET_SMOOTHING = 1.5
#: Arc length, in tie radii, over which a guide leaves the tie's disc for its place in the
#: tail's width (a bundle fans out just below its band).
WIDTH_FADE_RADII = 2.0
#: A guide's place across the tail follows the drawn strokes' order where they are this far
#: apart (m) or more, and its place on the tie's disc where they meet.
SPREAD_EPS_M = 1e-4


@dataclass(frozen=True, eq=False)
class TailAxis:
    """The middle of a drawn tail in the side view.

    Attributes
    ----------
    points_uv : (n, 2) ndarray
        The middle between the outermost strokes at n even fractions of their length, metres.
    normals_uv : (n, 2) ndarray
        Unit direction across the axis at each point (toward the disc's ``across`` side given
        to :func:`tail_axis`).
    offsets_m : (E, n) ndarray
        Each stroke's offset along the normal from the axis (smoothed), in stroke order.
    half_width_m : (n,) ndarray
        Half the drawn spread (the outermost strokes' offsets are -/+ this).
    """

    points_uv: np.ndarray
    normals_uv: np.ndarray
    offsets_m: np.ndarray
    half_width_m: np.ndarray

    @property
    def fractions(self) -> np.ndarray:
        return np.linspace(0.0, 1.0, len(self.points_uv))

    @property
    def length_m(self) -> float:
        return float(np.linalg.norm(np.diff(self.points_uv, axis=0), axis=1).sum())


def _normals(points: np.ndarray) -> np.ndarray:
    t = np.gradient(points, axis=0)
    t = gaussian_filter1d(t, 2.0, axis=0, mode="nearest")
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    return np.column_stack([-t[:, 1], t[:, 0]])


def tail_axis(strokes_uv, across_uv=(1.0, 0.0), samples: int = AXIS_SAMPLES) -> TailAxis:
    """The axis of a tail drawn as ``strokes_uv`` (a list of (k, 2) side-view polylines, each
    from the tie down), each resampled at ``samples`` even fractions of its length.

    The normals point to the side of ``across_uv`` (the tie disc's across direction in the
    side view)."""
    lines = np.stack([resample_count(np.asarray(s, np.float64).reshape(-1, 2), samples)
                      for s in strokes_uv])
    mean = lines.mean(axis=0)
    nrm = _normals(mean)
    if float(nrm[0] @ np.asarray(across_uv, np.float64)) < 0.0:
        nrm = -nrm
    off = np.einsum("end,nd->en", lines - mean, nrm)
    if samples > 3:
        off = gaussian_filter1d(off, OFFSET_SMOOTHING, axis=1, mode="nearest")
    lo, hi = off.min(axis=0), off.max(axis=0)
    mid = 0.5 * (lo + hi)
    return TailAxis(mean + mid[:, None] * nrm, nrm, off - mid, 0.5 * (hi - lo))


def target_half_widths(axis: TailAxis, tie_radius_m: float, width_m=None) -> np.ndarray:
    """(n,) half-widths (m) the built tail takes along ``axis``: half the ``width_m`` profile
    (k >= 2 widths at even fractions from the tie to the end) where given, else the drawn
    half-width, at least a cone from the tie's radius to 0 at the end."""
    u = axis.fractions
    if width_m is not None:
        w = np.asarray(width_m, np.float64).reshape(-1)
        return 0.5 * np.interp(u, np.linspace(0.0, 1.0, len(w)), w)
    return np.maximum(axis.half_width_m, tie_radius_m * (1.0 - u))


def axis_coordinates(points_uv: np.ndarray, axis: TailAxis) -> tuple[np.ndarray, np.ndarray]:
    """(fractions (m,), offsets (m,)) of side-view points (m, 2): where along the axis each
    lies (its nearest point on the axis polyline, as a fraction of the axis length, clipped to
    0..1) and its signed distance across (along the interpolated normal)."""
    P = np.asarray(points_uv, np.float64).reshape(-1, 2)
    A = axis.points_uv
    a, d = A[:-1], np.diff(A, axis=0)  # segments
    dd = np.maximum(np.einsum("kd,kd->k", d, d), 1e-18)
    f = np.clip(np.einsum("mkd,kd->mk", P[:, None] - a[None], d) / dd, 0.0, 1.0)
    near = a[None] + f[..., None] * d[None]
    k = np.argmin(np.linalg.norm(P[:, None] - near, axis=2), axis=1)
    rows = np.arange(len(P))
    fk = f[rows, k]
    seg = np.linalg.norm(d, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    t = (cum[k] + fk * seg[k]) / max(cum[-1], 1e-12)
    nrm = (1.0 - fk)[:, None] * axis.normals_uv[k] + fk[:, None] * axis.normals_uv[k + 1]
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    return t, np.einsum("md,md->m", P - near[rows, k], nrm)


def normalised_across(disc_across) -> np.ndarray:
    """Guides' across coordinates on the tie's disc (T,) scaled so that the outermost on each
    side are at -1 and 1 (a sunflower's outermost points are a little inside the rim)."""
    a = np.asarray(disc_across, np.float64)
    return np.where(a >= 0, a / max(a.max(), 1e-9), a / max(-a.min(), 1e-9))


def fill_outline(curves_m: np.ndarray, W: np.ndarray, disc_across: np.ndarray, axis: TailAxis,
                 half_m: np.ndarray, fade_m: float) -> np.ndarray:
    """Tail guides (T, n, 3), root first, moved across the tail's axis in the side view to
    their places in the outline of half-width ``half_m`` (along the axis' fractions).

    A guide's place across (-1: the one edge .. 1: the other) is its rank blend ``W`` (T, E;
    made with :func:`normalised_across`, so that the outermost guides follow the outermost
    strokes) of the drawn strokes' offsets over the drawn half-width where the strokes are
    apart, and where they meet its place on the tie's disc (``disc_across`` (T,),
    normalised).  The move grows from 0 at the root over ``fade_m`` of arc length
    (smoothstep); only the side view's across component changes (the depth and the place
    along the axis stay)."""
    C = np.array(curves_m, dtype=np.float64)
    T, n, _ = C.shape
    t, off = axis_coordinates(C[..., [2, 1]].reshape(-1, 2), axis)
    u = axis.fractions
    drawn = np.stack([np.interp(t, u, o) for o in axis.offsets_m], axis=1).reshape(T, n, -1)
    b = np.einsum("tne,te->tn", drawn, W).reshape(-1)
    a = np.repeat(normalised_across(disc_across), n)
    place = np.clip((b + SPREAD_EPS_M * a) / (np.interp(t, u, axis.half_width_m) + SPREAD_EPS_M),
                    -1.0, 1.0)
    nrm = np.stack([np.interp(t, u, axis.normals_uv[:, k]) for k in range(2)], axis=1)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    s = np.concatenate([np.zeros((T, 1)), np.cumsum(np.linalg.norm(np.diff(C, axis=1), axis=2),
                                                    axis=1)], axis=1)
    x = np.clip(s / max(fade_m, 1e-9), 0.0, 1.0).reshape(-1)
    move = (place * np.interp(t, u, half_m) - off) * x * x * (3.0 - 2.0 * x)
    C[..., 2] += (move * nrm[:, 0]).reshape(T, n)
    C[..., 1] += (move * nrm[:, 1]).reshape(T, n)
    return C


__all__ = ["TailAxis", "tail_axis", "target_half_widths", "axis_coordinates", "fill_outline",
           "normalised_across", "AXIS_SAMPLES", "WIDTH_FADE_RADII"]
