"""The smooth part of curves sampled along their arc length: what the render strands' curl
(:func:`photohair.style.strands.split_curl`, a guide's path) and the shape model's waves
(:func:`photohair.style.shape_model.split_waves`, a curvature profile) are measured from.

A quadratic Savitzky-Golay fit over a window of arc length, applied twice (a ringlet's turns
leave under a tenth of their radius in it), while a straight or gently bent curve is left as it
is (a quadratic fit holds a parabola exactly).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

__all__ = ["smooth_twice"]

#: The fewest samples a window may hold (fewer: the curve is left as it is).
MIN_WINDOW_SAMPLES = 5


def smooth_twice(curves, step_m, window_m: float) -> np.ndarray:
    """Each curve's quadratic Savitzky-Golay fit over ``window_m`` of arc length, applied twice.

    Parameters
    ----------
    curves : (G, m, d) float
        G curves of m samples each (positions, curvatures ...).
    step_m : float or (G,) float
        Arc length between two samples of each curve, metres.
    window_m : float
        The fit's window, metres: ``2 floor(window_m / (2 step_m)) + 1`` samples, at most
        ``m`` (odd); the ends are fitted too (``mode="interp"``).

    Returns
    -------
    (G, m, d) float64
        The smooth curves; a curve whose window holds under 5 samples is returned unchanged.
    """
    curves = np.asarray(curves, dtype=np.float64)
    G, m = curves.shape[:2]
    step = np.broadcast_to(np.asarray(step_m, dtype=np.float64), (G,))
    win = 2 * np.floor(0.5 * window_m / np.maximum(step, 1e-12)).astype(np.int64) + 1
    win = np.minimum(win, m if m % 2 else m - 1)
    out = curves.copy()
    for w in np.unique(win):
        if w >= MIN_WINDOW_SAMPLES:
            idx = np.nonzero(win == w)[0]
            once = savgol_filter(curves[idx], int(w), 2, axis=1, mode="interp")
            out[idx] = savgol_filter(once, int(w), 2, axis=1, mode="interp")
    return out
