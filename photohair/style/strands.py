"""Render strands: thousands of strands interpolated from the solved guides over the scalp.

Each render strand is rooted at a random point of a triangle of the guide-root triangulation
(chosen with probability proportional to its area). Its root is pushed onto the skin with the
distance field. Its shape is the barycentric blend of the three guides' shapes relative to their
roots. Strands then get a small random variation (length and a lateral offset growing toward the
tip) and optional clumping toward the nearest guide. Finally, points that the blend put inside the
head are pushed back out along the distance field's gradient. Reproducible with a seed.
Everything is vectorised over strands and points.  Partings (issue 16) split the blend: a strand
drops the guides across a parting and none is rooted on the parting's bare strip.
"""

from __future__ import annotations

import numpy as np

#: Clearance (m) that interpolated strands keep from the skin.
SKIN_CLEARANCE_M = 0.0015


def resample_polylines(polylines, lengths_m: np.ndarray, points: int) -> np.ndarray:
    """Resample polylines to ``points`` points evenly spaced in arc length, each up to its own
    length (m) (shorter than the polyline for cut strands).  Returns (S, points, 3)."""
    out = np.zeros((len(polylines), points, 3))
    for i, pl in enumerate(polylines):
        pl = np.asarray(pl, dtype=np.float64)
        seg = np.linalg.norm(np.diff(pl, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        target = np.linspace(0.0, min(float(lengths_m[i]), cum[-1]), points)
        for a in range(3):
            out[i, :, a] = np.interp(target, cum, pl[:, a])
    return out


def push_out_of_head(points: np.ndarray, distance_field, clearance_m: float = SKIN_CLEARANCE_M,
                     iterations: int = 5) -> np.ndarray:
    """Move points closer than ``clearance_m`` to the head (or inside it) out along the
    distance gradient.  points (..., 3) -> same shape."""
    p = np.array(points, dtype=np.float64)
    flat = p.reshape(-1, 3)
    for _ in range(iterations):
        d = distance_field.sample(flat)
        bad = np.isfinite(d) & (d < clearance_m)
        if not np.any(bad):
            break
        g = distance_field.gradient(flat[bad])
        gn = np.linalg.norm(g, axis=1, keepdims=True)
        g = np.where(gn > 0, g / np.maximum(gn, 1e-12), 0.0)
        flat[bad] += (clearance_m - d[bad])[:, None] * g
    return flat.reshape(p.shape)


def snap_to_skin(points: np.ndarray, distance_field, iterations: int = 3) -> np.ndarray:
    """Move points onto the head surface (signed distance 0) along the distance gradient, from
    inside or outside.  Interpolated roots lie on chords between guide roots, up to a few mm off
    a curved scalp; snapped, they sit on the mesh (to the field's accuracy, ~0.1 mm).
    points (..., 3) -> same shape."""
    p = np.array(points, dtype=np.float64)
    flat = p.reshape(-1, 3)
    for _ in range(iterations):
        d = distance_field.sample(flat)
        ok = np.isfinite(d)
        if not np.any(ok):
            break
        g = distance_field.gradient(flat[ok])
        gn = np.linalg.norm(g, axis=1, keepdims=True)
        g = np.where(gn > 0, g / np.maximum(gn, 1e-12), 0.0)
        flat[ok] -= d[ok][:, None] * g
    return flat.reshape(p.shape)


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
    rel = np.einsum("nk,nkmd->nmd", w, shapes[verts])
    strands = root[:, None, :] + rel
    u = np.linspace(0.0, 1.0, m)[None, :, None]
    if groups is not None:  # from its own root to where its group's guides end
        group_root = np.einsum("nk,nkd->nd", w, guide_roots_m[verts])
        strands += u * (group_root - root)[:, None, :]
    if clumping > 0:
        nearest = verts[np.arange(n_strands), np.argmax(w, axis=1)]
        target = guides_m[nearest] - guide_roots_m[nearest][:, None, :] + root[:, None, :]
        strands += clumping * u ** 0.7 * (target - strands)
    if variation > 0:
        # lateral wander: a smooth random offset perpendicular-ish to the strand, growing to the tip
        edge = np.linalg.norm(guide_roots_m[verts[:, 0]] - guide_roots_m[verts[:, 1]], axis=1)
        amp = variation * np.maximum(edge, 1e-3)[:, None, None] * 2.0
        phase = rng.uniform(0, 2 * np.pi, (n_strands, 1, 3))
        freq = rng.uniform(0.25, 0.75, (n_strands, 1, 3))
        strands += amp * u * np.sin(2 * np.pi * freq * u + phase)
        # length variation: shorten by up to `variation`, resampling along the strand
        keep = 1.0 - variation * rng.random(n_strands)
        t = np.linspace(0.0, 1.0, m)[None, :] * keep[:, None] * (m - 1)
        i0 = np.clip(np.floor(t).astype(int), 0, m - 2)
        f = (t - i0)[..., None]
        rows = np.arange(n_strands)[:, None]
        strands = strands[rows, i0] * (1 - f) + strands[rows, i0 + 1] * f
    if distance_field is not None:
        strands[:, 1:] = push_out_of_head(strands[:, 1:], distance_field)
    return strands if groups is None else (strands, strand_groups)
