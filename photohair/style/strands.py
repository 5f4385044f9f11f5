"""Render strands: thousands of strands interpolated from the solved guides over the scalp.

Each render strand is rooted at a random point of a triangle of the guide-root triangulation
(chosen with probability proportional to its area). Its root is pushed onto the skin with the
distance field. Its shape is the barycentric blend of the three guides' smooth paths relative to
their roots, plus the curl of one of them (picked with probability its weight, turned with the
path): blending the curls too cancels them where neighbouring guides curl out of phase, and
curly hair became a frizzy mass instead of ringlets (:func:`split_curl`). Strands then get a small random variation (length and a lateral offset growing toward the
tip) and optional clumping toward the nearest guide. Finally, points that the blend put inside the
head are pushed back out along the distance field's gradient. Reproducible with a seed.
The random draws are vectorised over strands; the per-point work is one compiled pass per
strand (numba), and so is the push out of the head.  Partings (issue 16) split the blend: a strand
drops the guides across a parting and none is rooted on the parting's bare strip.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from photohair.style.smoothing import smooth_twice

#: Clearance (m) that interpolated strands keep from the skin.
SKIN_CLEARANCE_M = 0.0015
#: Window (arc length, m) of the local quadratic fit that is a guide's smooth path; what is
#: left (waves and curls shorter than about this) is its curl, which a render strand takes
#: from one guide instead of blending it.  The samples' waves and curls are 1.5-5 cm long.
CURL_WINDOW_M = 0.06
#: Ringlets: strands that take a guide's curl gather toward that guide (a ringlet is a lock
#: of hairs curling together), by RINGLET_GATHER of their distance from it, reached over the
#: first RINGLET_RAMP of their length; a guide whose curl (RMS offset from its smooth path)
#: is RINGLET_CURL_M or more gathers fully, one under RINGLET_MIN_CURL_M (straight, bent or
#: gently waved hair) not at all.
RINGLET_GATHER = 0.7
RINGLET_RAMP = 0.2
RINGLET_CURL_M = 0.004
RINGLET_MIN_CURL_M = 0.001


def split_curl(shapes: np.ndarray, window_m: float = CURL_WINDOW_M):
    """A guide's smooth path and its curl: shapes (G, m, 3) (relative to their roots) ->
    (smooth (G, m, 3), curl (G, m, 3), unit tangents of the smooth paths (G, m, 3)), with
    smooth + curl = shapes.  The smooth path is :func:`photohair.style.smoothing.smooth_twice`
    over ``window_m`` along the smooth path (a ringlet's turns leave under a tenth of their
    radius in it), so straight and gently bent guides have no curl and their strands are
    blended exactly as before."""
    shapes = np.asarray(shapes, dtype=np.float64)
    m = shapes.shape[1]
    smooth = shapes
    for _ in range(2):  # the window along the smooth path (a ringlet's arc is 2-3x its path)
        seg = np.linalg.norm(np.diff(smooth, axis=1), axis=2).sum(axis=1) / max(m - 1, 1)
        smooth = smooth_twice(shapes, seg, window_m)  # under 5 points a window: no curl
    smooth[:, 0] = shapes[:, 0]
    tangent = np.gradient(smooth, axis=1)
    norm = np.linalg.norm(tangent, axis=2, keepdims=True)
    tangent = np.divide(tangent, norm, out=np.zeros_like(tangent), where=norm > 1e-15)
    return smooth, shapes - smooth, tangent


def resample_polylines(polylines, lengths_m: np.ndarray, points: int) -> np.ndarray:
    """Resample polylines to ``points`` points evenly spaced in arc length, each up to its own
    length (m) (shorter than the polyline for cut strands).  Returns (S, points, 3)."""
    out = np.zeros((len(polylines), points, 3))
    for i, pl in enumerate(polylines):
        pl = np.ascontiguousarray(pl, dtype=np.float64)
        seg = np.linalg.norm(np.diff(pl, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        target = np.linspace(0.0, min(float(lengths_m[i]), cum[-1]), points)
        _interp_polyline(pl, cum, target, out[i])
    return out


def push_out_of_head(points: np.ndarray, distance_field, clearance_m: float = SKIN_CLEARANCE_M,
                     iterations: int = 5) -> np.ndarray:
    """Move points closer than ``clearance_m`` to the head (or inside it) out along the
    distance gradient (``DistanceField.push_out``, compiled).  points (..., 3) -> same shape."""
    return distance_field.push_out(points, clearance_m, iterations)


def snap_to_skin(points: np.ndarray, distance_field, iterations: int = 3) -> np.ndarray:
    """Move points onto the head surface (signed distance 0) along the distance gradient, from
    inside or outside (``DistanceField.snap``).  Interpolated roots lie on chords between
    guide roots, up to a few mm off a curved scalp; snapped, they sit on the mesh (to the
    field's accuracy, ~0.1 mm).  points (..., 3) -> same shape."""
    return distance_field.snap(points, iterations)


def interpolate_strands(guides_m: np.ndarray, guide_roots_m: np.ndarray, triangles: np.ndarray,
                        n_strands: int, *, distance_field=None, seed: int = 0,
                        variation: float = 0.05, clumping: float = 0.0, groups=None,
                        partings=None):
    """Render strands (N, m, 3) from guides (G, m, 3) over the root triangulation (T, 3).

    Parameters
    ----------
    guides_m : (G, m, 3) array
        Guide polylines resampled to m points each (root first), metres.
    guide_roots_m : (G, 3) array
        Guide roots (= guides_m[:, 0]).
    triangles : (T, 3) int array
        Triangulation of the guide roots over the scalp.
    n_strands : int
        How many strands to make.
    distance_field : DistanceField, optional
        Snaps roots onto the skin (:func:`snap_to_skin`) and pushes strands out of the head.
    seed : int
        Random seed (same seed, same strands).
    variation : float
        Relative random variation: length shortened by up to this fraction, and a lateral
        offset of up to this fraction of the local guide spacing, growing toward the tip.
    clumping : float
        0..1, how far each strand moves toward its nearest guide along its length.
    groups : (G,) int array, optional
        Guides that must not be blended across (e.g. those a ponytail's tie holds and the
        others): a strand takes the group of its triangle's vertex of largest weight and blends
        only that group's guides.  It keeps its root where it was drawn on the triangle (so
        the triangles between groups are covered, not left bare), and the offset of that root
        from its group's blended root fades out along it, so it ends where its group's guides
        lead (at their tie).  Given, the result is ``(strands, strand_groups (N,))``.
    partings : photohair.style.partings.Partings, optional
        Lines the blend does not cross: a strand drops the guides on the other side of a
        parting, and no strand is rooted in a parting's bare strip (more roots are drawn so
        that ``n_strands`` remain where the strips leave room).
    """
    G, m, _ = guides_m.shape
    if n_strands <= 0:
        empty = np.zeros((0, m, 3))
        return empty if groups is None else (empty, np.zeros(0, dtype=np.int64))
    n_wanted = n_strands
    if partings is not None:
        n_strands = int(n_strands * 1.25) + 16
    rng = np.random.default_rng(seed)
    tri = np.asarray(triangles, dtype=np.int64)
    if len(tri) == 0:
        # degenerate scalp: scatter strands around random guides
        idx = rng.integers(0, G, n_strands)
        w = np.zeros((n_strands, 3))
        w[:, 0] = 1.0
        verts = np.stack([idx, idx, idx], axis=1)
    else:
        a, b, c = (guide_roots_m[tri[:, k]] for k in range(3))
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
        prob = area / area.sum() if area.sum() > 0 else None
        pick = rng.choice(len(tri), size=n_strands, p=prob)
        r1, r2 = rng.random(n_strands), rng.random(n_strands)
        s = np.sqrt(r1)
        w = np.stack([1.0 - s, s * (1.0 - r2), s * r2], axis=1)  # uniform on the triangle
        verts = tri[pick]
    strand_groups = None
    root = np.einsum("nk,nkd->nd", w, guide_roots_m[verts])  # where it was drawn
    if groups is not None:
        groups = np.asarray(groups)
        strand_groups = groups[verts[np.arange(n_strands), np.argmax(w, axis=1)]]
        w = np.where(groups[verts] == strand_groups[:, None], w, 0.0)
        w /= w.sum(axis=1, keepdims=True)
    shapes = guides_m - guide_roots_m[:, None, :]  # (G, m, 3) relative shapes
    if distance_field is not None:
        root = snap_to_skin(root, distance_field)
    if partings is not None:
        w, keep = partings.split_weights(root, guide_roots_m[verts], w)
        idx = np.flatnonzero(keep)[:n_wanted]
        w, verts, root = w[idx], verts[idx], root[idx]
        if strand_groups is not None:
            strand_groups = strand_groups[idx]
        n_strands = len(idx)
    nearest = verts[np.arange(n_strands), np.argmax(w, axis=1)]
    smooth, curl, tangent = split_curl(shapes)
    curliness = np.sqrt(np.mean(np.sum(curl ** 2, axis=2), axis=1))  # (G,) RMS, metres
    # strands between guides that all curl less than RINGLET_MIN_CURL_M blend their curls too
    # (straight and gently waved hair is blended as before, exactly)
    pick = (curliness[verts] >= RINGLET_MIN_CURL_M).any(axis=1)
    drift = np.zeros((n_strands, 3))
    if groups is not None:  # from its own root to where its group's guides end
        drift = np.einsum("nk,nkd->nd", w, guide_roots_m[verts]) - root
    amp, keep = np.zeros(n_strands), np.ones(n_strands)
    phase = freq = np.zeros((n_strands, 3))
    if variation > 0:
        # lateral wander: a smooth random offset perpendicular-ish to the strand, growing to
        # the tip; then a length variation (shortened by up to `variation`, resampled)
        edge = np.linalg.norm(guide_roots_m[verts[:, 0]] - guide_roots_m[verts[:, 1]], axis=1)
        amp = variation * np.maximum(edge, 1e-3) * 2.0
        phase = rng.uniform(0, 2 * np.pi, (n_strands, 1, 3))[:, 0]
        freq = rng.uniform(0.25, 0.75, (n_strands, 1, 3))[:, 0]
        keep = 1.0 - variation * rng.random(n_strands)
    # the guide whose curl each strand takes, with probability its weight (drawn
    # after the other draws: the same seed gives the same roots and variation as before)
    cum = np.cumsum(w, axis=1)
    k = np.minimum((rng.random(n_strands)[:, None] * cum[:, -1:] > cum).sum(axis=1), 2)
    curl_of = verts[np.arange(n_strands), k]
    gather = RINGLET_GATHER * np.clip(
        (curliness - RINGLET_MIN_CURL_M) / (RINGLET_CURL_M - RINGLET_MIN_CURL_M), 0.0, 1.0)[curl_of]
    strands = np.empty((n_strands, m, 3))
    _blend_strands(np.ascontiguousarray(shapes), smooth, curl, tangent,
                   np.ascontiguousarray(curl_of), pick, gather,
                   np.ascontiguousarray(guide_roots_m, dtype=np.float64),
                   np.ascontiguousarray(verts), np.ascontiguousarray(w),
                   np.ascontiguousarray(root), drift,
                   np.ascontiguousarray(nearest), float(clumping), variation > 0,
                   amp, np.ascontiguousarray(phase), np.ascontiguousarray(freq), keep, strands)
    if distance_field is not None:
        strands[:, 1:] = push_out_of_head(strands[:, 1:], distance_field)
    return strands if groups is None else (strands, strand_groups)


@njit(cache=True, parallel=True)
def _blend_strands(shapes, smooth, curl, tangent, curl_of, pick, gather, guide_roots, verts, w, root,
                   drift, nearest, clumping, vary, amp, phase, freq, keep, out):
    """The render strands (N, m, 3) into ``out``: per strand, the blend of its three guides'
    smooth relative paths (G, m, 3) with weights w (N, 3) at its root (N, 3), plus u ``drift``
    (N, 3) (u = 0 at the root, 1 at the tip: to the blended root of its group); where
    ``pick`` (N,) is False, plus the three guides' curls blended with w; else gathered toward
    guide ``curl_of`` (N,)'s smooth path (roots ``guide_roots``) by ``gather`` (N,) (reached at
    u = RINGLET_RAMP), plus the curl (G, m, 3) of that guide turned at each point by the least rotation from that
    guide's smooth tangent (G, m, 3) to the strand's; pulled toward its nearest guide's shape by
    ``clumping`` u^0.7; with ``vary``, the lateral wander amp u sin(2 pi freq u + phase) and the
    shortening to ``keep`` of its length (the points resampled linearly along it)."""
    n_str, m = out.shape[0], out.shape[1]
    for n in prange(n_str):
        path = np.empty((m, 3))
        buf = np.empty((m, 3))
        c = curl_of[n]
        for j in range(m):
            u = j / (m - 1)
            for d in range(3):
                x = root[n, d] + u * drift[n, d] + (
                    w[n, 0] * smooth[verts[n, 0], j, d] + w[n, 1] * smooth[verts[n, 1], j, d]
                    + w[n, 2] * smooth[verts[n, 2], j, d])
                g = gather[n] * min(u / RINGLET_RAMP, 1.0)
                path[j, d] = x + g * (guide_roots[c, d] + smooth[c, j, d] - x)
        for j in range(m):
            u = j / (m - 1)
            a, b = max(j - 1, 0), min(j + 1, m - 1)
            t0 = path[b, 0] - path[a, 0]
            t1 = path[b, 1] - path[a, 1]
            t2 = path[b, 2] - path[a, 2]
            tn = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            if not pick[n]:  # the three guides' curls blended, as their shapes are
                for d in range(3):
                    x = path[j, d] + (w[n, 0] * curl[verts[n, 0], j, d] + w[n, 1] * curl[
                        verts[n, 1], j, d] + w[n, 2] * curl[verts[n, 2], j, d])
                    if clumping > 0:
                        x += clumping * u ** 0.7 * (shapes[nearest[n], j, d] + root[n, d] - x)
                    if vary:
                        x += amp[n] * u * math.sin(2 * math.pi * freq[n, d] * u + phase[n, d])
                    buf[j, d] = x
                continue
            v0, v1, v2 = curl[c, j, 0], curl[c, j, 1], curl[c, j, 2]
            g0, g1, g2 = tangent[c, j, 0], tangent[c, j, 1], tangent[c, j, 2]
            if tn > 1e-15 and g0 * g0 + g1 * g1 + g2 * g2 > 0.5:
                t0, t1, t2 = t0 / tn, t1 / tn, t2 / tn
                cs = g0 * t0 + g1 * t1 + g2 * t2
                if cs > -0.99:  # least rotation g -> t: v cs + k x v + k (k.v) / (1 + cs)
                    k0, k1, k2 = g1 * t2 - g2 * t1, g2 * t0 - g0 * t2, g0 * t1 - g1 * t0
                    kv = (k0 * v0 + k1 * v1 + k2 * v2) / (1.0 + cs)
                    v0, v1, v2 = (v0 * cs + (k1 * v2 - k2 * v1) + k0 * kv,
                                  v1 * cs + (k2 * v0 - k0 * v2) + k1 * kv,
                                  v2 * cs + (k0 * v1 - k1 * v0) + k2 * kv)
            for d in range(3):
                x = path[j, d] + (v0 if d == 0 else (v1 if d == 1 else v2))
                if clumping > 0:
                    x += clumping * u ** 0.7 * (shapes[nearest[n], j, d] + root[n, d] - x)
                if vary:
                    x += amp[n] * u * math.sin(2 * math.pi * freq[n, d] * u + phase[n, d])
                buf[j, d] = x
        for j in range(m):
            if vary:
                t = j / (m - 1) * keep[n] * (m - 1)
                i0 = min(max(int(math.floor(t)), 0), m - 2)
                f = t - i0
                for d in range(3):
                    out[n, j, d] = buf[i0, d] * (1 - f) + buf[i0 + 1, d] * f
            else:
                for d in range(3):
                    out[n, j, d] = buf[j, d]


@njit(cache=True)
def _interp_polyline(pl, cum, target, out):
    """``np.interp(target, cum, pl[:, a])`` for a = 0, 1, 2 into ``out`` (len(target), 3):
    numpy's own rule, written out (cum non-decreasing, from 0)."""
    n = cum.shape[0]
    for t in range(target.shape[0]):
        x = target[t]
        if math.isnan(x):
            for a in range(3):
                out[t, a] = x
            continue
        if x > cum[n - 1]:
            j = n
        elif x < cum[0]:
            j = -1
        else:
            j = np.searchsorted(cum, x, side="right") - 1  # the last j with cum[j] <= x
        for a in range(3):
            if j == -1:
                out[t, a] = pl[0, a]
            elif j >= n - 1:
                out[t, a] = pl[n - 1, a]
            elif cum[j] == x:
                out[t, a] = pl[j, a]
            else:
                slope = (pl[j + 1, a] - pl[j, a]) / (cum[j + 1] - cum[j])
                v = slope * (x - cum[j]) + pl[j, a]
                if math.isnan(v):
                    v = slope * (x - cum[j + 1]) + pl[j + 1, a]
                    if math.isnan(v) and pl[j, a] == pl[j + 1, a]:
                        v = pl[j, a]
                out[t, a] = v
