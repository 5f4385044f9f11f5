"""Stroke preparation: validation, arc-length resampling and light smoothing (before Section 2.1).

Wither et al. (2007), Section 2 reads a freehand stroke drawn root first over the side view.
Before the stroke is cut into half-helical segments (Section 2.1) it is checked (finite values,
at least three distinct points, long enough, with a principal axis: not a closed loop nor a
scribble that doubles back on itself), resampled uniformly by arc length so that the later steps
do not depend on how fast the pen moved, and smoothed lightly (a Savitzky-Golay filter a few
millimetres wide, which removes pen noise but keeps curls of a few millimetres radius).
The root is the first drawn point and is kept exactly.

Points are side-view coordinates ``(u, v) = (z, y)`` in metres (docs/conventions.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_filter

from photohair.errors import StrokeError
from photohair.polyline import arc_lengths, resample_at

#: Shortest accepted stroke, metres of drawn arc length: shorter than this is a click, not a hair.
MIN_STROKE_LENGTH_M = 5e-3
#: Target spacing of the resampled stroke, metres (about the width of a pen line).
SAMPLE_SPACING_M = 1e-3
#: Bounds on the number of samples: enough to resolve a tight kink on a short stroke, few enough
#: to keep the inference fast on a long one.
MIN_SAMPLES = 200
MAX_SAMPLES = 400
#: Width of the smoothing window, metres of arc length.  Hand jitter has a wavelength of a few
#: millimetres; the tightest natural curl (kappa0 ~ 150 /m) is ~ 40 mm around, so a 3 mm window
#: (cubic Savitzky-Golay) leaves curls intact.
SMOOTHING_WINDOW_M = 3e-3
#: Two input points closer than this (metres) count as the same point.
DUPLICATE_TOLERANCE_M = 1e-6
#: A stroke whose tip returns closer than this fraction of its drawn length to the root is a
#: closed loop or a back-and-forth scribble: no root-to-tip axis exists.  (The tightest coil a
#: hanging strand shows in side view still advances ~ 10% of its drawn length.)
CLOSED_LOOP_FRACTION = 0.05
#: Largest ratio of the two PCA variances (secondary / principal) for which PCA alone gives a
#: principal axis.  A circle or a round scribble has ~1; most hair strokes stay below ~0.5.  A
#: rounder stroke is still accepted when its tip is its far end (span >= MIN_SPAN_OF_REACH times
#: the largest root distance): short strands with wide curls (paper Figure 4g) are that round,
#: and their axis is then the root-tip chord (see segments.principal_axes).
MAX_AXIS_VARIANCE_RATIO = 0.7
MIN_SPAN_OF_REACH = 0.5


@dataclass(frozen=True)
class PreparedStroke:
    """A validated stroke, resampled by arc length and smoothed.

    Attributes
    ----------
    points_m : ndarray, shape (n, 2), float64
        Side-view points ``(u, v)`` in metres, root first, equally spaced in arc length of the
        input polyline; ``points_m[0]`` is the drawn root exactly.
    arc_length_m : ndarray, shape (n,), float64
        Cumulative arc length of the smoothed samples, metres (0 at the root).  Smoothing removes
        the extra length that pen jitter adds to the drawn polyline.
    length_m : float
        Arc length of the smoothed samples, metres (``arc_length_m[-1]``).
    drawn_length_m : float
        Arc length of the drawn (input) polyline, metres.
    input_count : int
        Number of points that were drawn.
    """

    points_m: np.ndarray
    arc_length_m: np.ndarray
    length_m: float
    drawn_length_m: float
    input_count: int


def validate_points(points) -> np.ndarray:
    """Check a drawn stroke and return it as an (n, 2) float64 array without repeated points.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Side-view points in metres, root first.

    Returns
    -------
    ndarray, shape (m, 2)
        The points with consecutive duplicates removed (m >= 3).

    Raises
    ------
    StrokeError
        If the array has the wrong shape, contains NaN or inf, has fewer than 3 distinct points
        or is shorter than ``MIN_STROKE_LENGTH_M``.
    """
    try:
        pts = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise StrokeError(f"stroke points must be numbers, got {type(points).__name__}: {exc}") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise StrokeError(
            f"stroke points must be an (n, 2) array of side-view (u, v) metres, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        bad = int(np.count_nonzero(~np.all(np.isfinite(pts), axis=1)))
        raise StrokeError(f"stroke has {bad} point(s) with NaN or inf coordinates; remove them")
    if len(pts) == 0:
        raise StrokeError("stroke is empty: draw at least 3 distinct points")
    pts = pts[_distinct(pts, DUPLICATE_TOLERANCE_M)]
    if len(pts) < 3:
        raise StrokeError(
            f"stroke has only {len(pts)} distinct point(s); at least 3 are needed to read a hair")
    length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    if length < MIN_STROKE_LENGTH_M:
        raise StrokeError(
            f"stroke is too short: {length * 1e3:.2f} mm drawn, at least "
            f"{MIN_STROKE_LENGTH_M * 1e3:.0f} mm needed")
    return pts


def _distinct(pts: np.ndarray, tol_m: float) -> np.ndarray:
    """Indices of the points kept when each must lie more than ``tol_m`` of arc length past the
    last kept one (not merely past its raw neighbour: a stroke sampled every 0.3 um is a
    stroke, not one point), the first always kept."""
    step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if len(step) == 0 or np.all(step > tol_m):
        return np.arange(len(pts))
    arc = np.concatenate(([0.0], np.cumsum(step)))
    keep = [0]
    i = 0
    while True:
        j = int(np.searchsorted(arc, arc[i] + tol_m, side="right"))
        if j >= len(arc):
            break
        keep.append(j)
        i = j
    return np.asarray(keep)


def _check_axis(pts: np.ndarray, length: float) -> None:
    """Raise StrokeError if the stroke has no root-to-tip principal axis."""
    centred = pts - pts.mean(axis=0)
    var = np.linalg.eigvalsh(centred.T @ centred / len(pts))  # ascending
    ratio = float(var[0] / var[1]) if var[1] > 0 else 1.0
    span = float(np.linalg.norm(pts[-1] - pts[0]))
    if span < CLOSED_LOOP_FRACTION * length:
        raise StrokeError(
            f"stroke returns to its root (a closed loop or a back-and-forth scribble): its tip ends {span * 1e3:.1f} mm from the root after "
            f"{length * 1e3:.0f} mm of drawing; draw a hair from root to tip")
    reach = float(np.max(np.linalg.norm(pts - pts[0], axis=1)))
    if ratio > MAX_AXIS_VARIANCE_RATIO and span < MIN_SPAN_OF_REACH * reach:
        raise StrokeError(
            f"stroke doubles back on itself so much that it has no principal axis "
            f"(PCA variance ratio {ratio:.2f} > {MAX_AXIS_VARIANCE_RATIO} and the tip ends "
            f"{span * 1e3:.0f} mm from the root, nearer than its far side at "
            f"{reach * 1e3:.0f} mm); draw the hair along a roughly straight line from root to tip")


def prepare_stroke(points, *, spacing_m: float = SAMPLE_SPACING_M,
                   smoothing_window_m: float = SMOOTHING_WINDOW_M) -> PreparedStroke:
    """Validate, resample by arc length and smooth a drawn stroke.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Side-view points ``(u, v)`` in metres, root first.
    spacing_m : float
        Target arc-length spacing of the samples, metres; the count is clamped to
        [MIN_SAMPLES, MAX_SAMPLES].
    smoothing_window_m : float
        Width of the cubic Savitzky-Golay smoothing window, metres of arc length (0: none).

    Returns
    -------
    PreparedStroke

    Raises
    ------
    StrokeError
        If the stroke is unusable (see :func:`validate_points`), or is a closed loop or a
        scribble without principal axis.
    """
    pts = validate_points(points)
    s_in = arc_lengths(pts)
    length = float(s_in[-1])
    _check_axis(pts, length)
    n = int(np.clip(np.ceil(length / spacing_m) + 1, MIN_SAMPLES, MAX_SAMPLES))
    res = resample_at(pts, np.linspace(0.0, length, n), s_in)
    ds = length / (n - 1)
    window = int(round(smoothing_window_m / ds)) | 1  # odd
    window = min(window, n if n % 2 else n - 1)
    if window >= 5:
        res = savgol_filter(res, window, 3, axis=0, mode="interp")
    res[0] = pts[0]  # the root is where the pen went down; the tip stays smoothed
    arc = arc_lengths(res)
    return PreparedStroke(points_m=res, arc_length_m=arc, length_m=float(arc[-1]),
                          drawn_length_m=length, input_count=len(points))
