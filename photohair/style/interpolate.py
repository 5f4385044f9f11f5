"""Section 3.4: distributing the examples' parameters over the guide strands.

Guide roots and example roots are projected on the sagittal plane (the side view, (u, v) =
(z, y)).  One example: its parameters everywhere.  Two: linear interpolation along the line
joining the two example roots (guides projected on it, clamped to the segment).  Three or more:
Delaunay triangulation of the example roots (scipy.spatial) and barycentric interpolation inside
it; a guide outside is projected to the nearest edge of the triangulation's hull.  Collinear
examples fall back to the piecewise-linear scheme along their common line.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.spatial import Delaunay, QhullError

from photohair.errors import ParameterError
from photohair.strand import StrandParams

#: Fields interpolated linearly between examples (the material constants follow too).
INTERPOLATED_FIELDS = ("length_m", "curvature_per_m", "ellipticity", "young_modulus_pa",
                       "density_kg_m3", "radius_m", "poisson_ratio")


def _segment_weights(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameter t in [0, 1] of the projection of points p (n, 2) on segment a-b, and the
    squared distance to it."""
    ab = b - a
    denom = float(ab @ ab)
    t = np.zeros(len(p)) if denom == 0 else np.clip((p - a) @ ab / denom, 0.0, 1.0)
    proj = a + t[:, None] * ab
    return t, np.sum((p - proj) ** 2, axis=1)


def _linear_weights(example_uv: np.ndarray, guide_uv: np.ndarray) -> np.ndarray:
    """Piecewise-linear weights along the principal line of (collinear) examples."""
    E = len(example_uv)
    centre = example_uv.mean(axis=0)
    _, _, vt = np.linalg.svd(example_uv - centre)
    axis = vt[0]
    te = (example_uv - centre) @ axis
    tg = (guide_uv - centre) @ axis
    order = np.argsort(te)
    ts = te[order]
    W = np.zeros((len(guide_uv), E))
    if np.ptp(ts) == 0.0:
        W[:] = 1.0 / E
        return W
    tg = np.clip(tg, ts[0], ts[-1])
    k = np.clip(np.searchsorted(ts, tg, side="right") - 1, 0, E - 2)
    span = ts[k + 1] - ts[k]
    frac = np.where(span > 0, (tg - ts[k]) / np.where(span > 0, span, 1.0), 0.0)
    rows = np.arange(len(guide_uv))
    W[rows, order[k]] += 1.0 - frac
    W[rows, order[k + 1]] += frac
    return W


def interpolation_weights(example_uv, guide_uv) -> np.ndarray:
    """Weights (G, E) of the E examples at G guide roots, rows summing to 1 (Section 3.4).

    Parameters
    ----------
    example_uv : (E, 2) array
        Example roots on the sagittal plane, metres.
    guide_uv : (G, 2) array
        Guide roots on the sagittal plane, metres.
    """
    ex = np.asarray(example_uv, dtype=np.float64).reshape(-1, 2)
    gu = np.asarray(guide_uv, dtype=np.float64).reshape(-1, 2)
    E = len(ex)
    if E == 0:
        raise ParameterError("no example strands: draw at least one strand stroke")
    if not (np.all(np.isfinite(ex)) and np.all(np.isfinite(gu))):
        raise ParameterError("example or guide roots contain NaN")
    if E == 1:
        return np.ones((len(gu), 1))
    if E == 2:
        t, _ = _segment_weights(gu, ex[0], ex[1])
        return _at_examples(np.stack([1.0 - t, t], axis=1))
    try:
        tri = Delaunay(ex)
    except QhullError:  # collinear or coincident examples
        return _at_examples(_linear_weights(ex, gu))
    W = np.zeros((len(gu), E))
    simplex = tri.find_simplex(gu)
    inside = simplex >= 0
    if np.any(inside):
        T = tri.transform[simplex[inside]]  # (k, 3, 2)
        b = np.einsum("kij,kj->ki", T[:, :2], gu[inside] - T[:, 2])
        bary = np.c_[b, 1.0 - b.sum(axis=1)]
        verts = tri.simplices[simplex[inside]]
        rows = np.nonzero(inside)[0]
        for c in range(3):
            W[rows, verts[:, c]] += bary[:, c]
    out = np.nonzero(~inside)[0]
    if len(out):
        edges = tri.convex_hull  # (h, 2) example indices
        best_d = np.full(len(out), np.inf)
        best = np.zeros((len(out), 3))
        for i, j in edges:
            t, d2 = _segment_weights(gu[out], ex[i], ex[j])
            better = d2 < best_d
            best_d[better] = d2[better]
            best[better] = np.c_[np.full(better.sum(), i), np.full(better.sum(), j), t[better]]
        ii, jj, t = best[:, 0].astype(int), best[:, 1].astype(int), best[:, 2]
        W[out, ii] += 1.0 - t
        W[out, jj] += t
    return _at_examples(W)


#: A weight this close to 1 is an example's root (barycentric round-off: 1 - 2e-16).
AT_EXAMPLE = 1e-12


def _at_examples(W: np.ndarray) -> np.ndarray:
    """Rows of W within round-off of one example made exactly that example, so that a guide
    rooted at an example's root gets its parameters bit for bit (a soft curly strand is
    multi-stable: 1 ulp on its modulus or curl normal can settle it on another equilibrium)."""
    rows = np.nonzero(W.max(axis=1) >= 1.0 - AT_EXAMPLE)[0]
    if len(rows):
        best = np.argmax(W[rows], axis=1)
        W[rows] = 0.0
        W[rows, best] = 1.0
    return W


def blend_params(weights: np.ndarray, example_params: Sequence[StrandParams]) -> list[StrandParams]:
    """Guide parameters from interpolation weights (G, E) and the E examples' parameters.

    Rest-curvature profiles (shape model) are blended with the same weights, row by row in
    the material frame over normalised arc length, at the finest example's resolution; an
    example without one contributes its constant ``(0, kappa0, 0)``."""
    table = np.array([[getattr(p, f) for f in INTERPOLATED_FIELDS] for p in example_params])
    W = np.asarray(weights)
    values = W @ table
    rows = [len(p.rest_curvature) for p in example_params if p.rest_curvature is not None]
    if not rows:
        return [StrandParams(**dict(zip(INTERPOLATED_FIELDS, row))) for row in values]
    m = max(rows)
    prof = np.stack([p.rest_profile(m) for p in example_params])  # (E, M, 3)
    blended = np.einsum("ge,emc->gmc", W, prof)
    return [StrandParams(**dict(zip(INTERPOLATED_FIELDS, row)), rest_curvature=blended[g])
            for g, row in enumerate(values)]


def interpolate_params(example_uv, example_params: Sequence[StrandParams],
                       guide_uv) -> list[StrandParams]:
    """Parameters of each guide from the examples' (Section 3.4), see
    :func:`interpolation_weights`."""
    if len(example_params) != len(np.asarray(example_uv).reshape(-1, 2)):
        raise ParameterError("one example root per example StrandParams is needed")
    return blend_params(interpolation_weights(example_uv, guide_uv), example_params)
