"""Clamp frames of the strands on the head: where each root leaves the scalp and which way it
first curls (paper Section 3.4: the examples' drawn flow and curl side spread over the guides).

Unit vectors, world frame, one row per strand.
"""

from __future__ import annotations

import numpy as np

from photohair.strand.statics import default_normals


def drawn_direction(points_uv, length_m: float = 0.005) -> np.ndarray:
    """(3,) unit world direction of a stroke's first ``length_m``, on the sagittal plane."""
    p = np.asarray(points_uv, dtype=np.float64)
    d = np.linalg.norm(p - p[0], axis=1)
    j = int(np.argmax(d > length_m)) if np.any(d > length_m) else len(p) - 1
    v = np.array([0.0, p[j, 1] - p[0, 1], p[j, 0] - p[0, 0]])
    n = np.linalg.norm(v)
    return v / n if n > 0 else v


def curl_normals(directions: np.ndarray, curls: np.ndarray, min_norm: float = 0.2) -> np.ndarray:
    """Where each clamped strand's natural curl first turns: ``curls`` (S, 3), e.g. the
    examples' fitted curl sides blended like their parameters, made perpendicular to the clamp
    ``directions`` (S, 3); toward gravity where that leaves less than ``min_norm``."""
    d = np.asarray(directions, dtype=np.float64)
    n = np.asarray(curls, dtype=np.float64)
    n = n - np.sum(n * d, axis=1, keepdims=True) * d
    norm = np.linalg.norm(n, axis=1)
    out = default_normals(d, np.array([0.0, -9.81, 0.0]))
    ok = norm > min_norm
    out[ok] = n[ok] / norm[ok, None]
    return out


def head_frames(normals, directions) -> np.ndarray:
    """(S, 3) unit d1 of each strand's *head frame*: the scalp normal at its root made
    perpendicular to its clamp direction (bending toward d1 is away from the head, toward
    d2 = d3 x d1 along the scalp, sideways).  Where the clamp is along the normal: toward
    gravity."""
    return curl_normals(directions, normals, min_norm=0.05)
