"""Arc-length resampling of polylines (strokes in side-view metres or photo pixels, strands in 3-D).

One place for what the sketch, scalp, parting, proposal, tail and fit steps all do to a drawn
line: measure its arc length and sample it evenly along it (linear between its points).
"""

from __future__ import annotations

import numpy as np

__all__ = ["arc_lengths", "resample_at", "resample_count", "resample_spacing"]


def arc_lengths(points: np.ndarray) -> np.ndarray:
    """(k,) cumulative arc length of a (k, d) polyline, 0 at its first point."""
    p = np.asarray(points, dtype=np.float64)
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])


def resample_at(points: np.ndarray, s_new: np.ndarray, s: np.ndarray | None = None) -> np.ndarray:
    """(len(s_new), d): the polyline's points at arc lengths ``s_new`` (its own ``s`` if known)."""
    p = np.asarray(points, dtype=np.float64)
    s = arc_lengths(p) if s is None else s
    return np.stack([np.interp(s_new, s, p[:, k]) for k in range(p.shape[1])], axis=1)


def resample_count(points: np.ndarray, n: int) -> np.ndarray:
    """(n, d): the polyline at ``n`` points evenly spaced in arc length, ends kept."""
    s = arc_lengths(points)
    return resample_at(points, np.linspace(0.0, s[-1], n), s)


def resample_spacing(points: np.ndarray, spacing: float, min_points: int = 2) -> np.ndarray:
    """The polyline at even arc-length steps of at most ``spacing`` (at least ``min_points``
    points), ends kept."""
    s = arc_lengths(points)
    n = max(int(np.ceil(s[-1] / spacing)) + 1, min_points)
    return resample_at(points, np.linspace(0.0, s[-1], n), s)
