"""Section 3.5: hair volume from the volume stroke (layered hulls) and cutting.

* Volume (3.5.1, Lee & Ko 2001): a strand rooted higher on the head collides with a larger offset
  of the head.  The offset grows linearly with the root's height over the scalp, from
  ``BASE_OFFSET_M`` at the lowest root to the maximum offset at the highest.  The volume stroke is
  projected on the sagittal plane x = 0. Its points above the lowest point of the scalp are
  measured with the head's distance field, and the largest distance becomes the maximum offset.
* The examples' own hulls (issue 11, the shape model): an example stroke drawn inside the volume
  is where the user wants that strand, so its hull offset is at most the clearance its drawing
  has from the head (:func:`drawn_clearance`), and the guides take the examples' fractions of
  their layers' offsets blended with the interpolation weights, as their other parameters
  (:func:`example_hull_ratio`): a guide's hull is the one its blended shape was drawn on.  An
  example drawn clear of the head (on the volume's outline) keeps the volume's layer.  (Not for
  strokes traced over a photo: they follow the flow inside the silhouette, whose outline the
  traced volume measures.)
* Cutting by the volume stroke (3.5.2): the stroke's segments, in drawing order, get normals that
  a vote turns to the interior side. A segment below the scalp whose interior normal points up
  (within 90 deg of +Y) trims every strand whose side-view projection crosses it.
* Cut strokes: any guide whose side-view projection crosses a cut stroke is cut back to the
  crossing.
* Cuts that hold: a guide re-solved at its cut length hangs differently (lighter, it springs
  up or swings), so it can cross the line again; and render strands are blended from several
  guides, so they can cross where no guide does.  :func:`clip_at_crossings` trims any polyline
  geometrically at its first crossing, so that after a build no strand reaches past a cut.
All of it is 2-D geometry in the side view (u, v) = (z, y): the cutting planes are the strokes
extruded along X, as in the paper.  Over a photo of a turned head (a registration with a yaw) the
cut and volume strokes are lines traced on that photo: they cut along the camera's view direction
instead (``plane``: photohair.head.sideview.outline_plane, :func:`cut_plane`), so hair that
stands out sideways beyond the outline the photo shows is cut too, not only hair beyond it in the
side view.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from photohair.errors import StrokeError

#: Offset of the lowest roots' hull above the skin (m): the hair's own thickness there.
BASE_OFFSET_M = 0.002
#: Maximum hull offset without a volume stroke (m): hair that lies close to the head.
DEFAULT_MAX_OFFSET_M = 0.008
#: Largest accepted maximum offset (m): beyond this the stroke is not a hair silhouette.
MAX_OFFSET_LIMIT_M = 0.15
#: Shortest length a cut leaves (m).
MIN_CUT_LENGTH_M = 0.01
#: Fraction of an example stroke's points that may dip inside its hull (and be moved out onto
#: it): a hand-drawn line wavers by a millimetre or two over the head.
CLEARANCE_QUANTILE = 0.02
#: How far (m) a point of an example's drawing may be moved out onto its hull: about the
#: accuracy of a hand-drawn line.
CLEARANCE_TOLERANCE_M = 5e-4


def side_view_to_sagittal(uv: np.ndarray) -> np.ndarray:
    """(n, 2) side-view points -> (n, 3) points on the sagittal plane x = 0."""
    uv = np.asarray(uv, dtype=np.float64)
    return np.stack([np.zeros(len(uv)), uv[:, 1], uv[:, 0]], axis=1)


def max_offset_from_volume(distance_field, volume_uv, scalp_low_v: float) -> float:
    """Maximum hull offset (m) from a volume stroke (Section 3.5.1).

    Parameters
    ----------
    distance_field : photohair.head.DistanceField
    volume_uv : (n, 2) array
        The volume stroke, side-view metres.
    scalp_low_v : float
        Height (v = y) of the lowest point of the scalp, metres.
    """
    uv = np.asarray(volume_uv, dtype=np.float64)
    above = uv[uv[:, 1] > scalp_low_v]
    if len(above) == 0:
        raise StrokeError("the volume stroke has no point above the scalp: draw it along the "
                          "hair's outline over the top of the head")
    d = distance_field.sample(side_view_to_sagittal(above))
    d = d[np.isfinite(d)]
    if len(d) == 0 or d.max() <= 0:
        raise StrokeError("the volume stroke lies inside the head: draw it outside, along the "
                          "hair's outline")
    if d.max() > MAX_OFFSET_LIMIT_M:
        raise StrokeError(f"the volume stroke is {100 * d.max():.0f} cm from the head (more "
                          f"than {100 * MAX_OFFSET_LIMIT_M:.0f} cm): draw it closer")
    return float(max(d.max(), BASE_OFFSET_M))


def hull_offsets(root_heights_m: np.ndarray, max_offset_m: float,
                 height_range_m: tuple[float, float] | None = None) -> np.ndarray:
    """Per-strand hull offsets (m) growing linearly with root height (Lee & Ko layers).

    ``height_range_m`` (lowest, highest root) defaults to the range of ``root_heights_m``;
    give the guides' range to place other strands (the examples) in the same layers.
    """
    y = np.asarray(root_heights_m, dtype=np.float64)
    lo, hi = (float(y.min()), float(y.max())) if height_range_m is None else height_range_m
    span = hi - lo
    t = np.clip((y - lo) / span, 0.0, 1.0) if span > 0 else np.ones_like(y)
    return BASE_OFFSET_M + (max(max_offset_m, BASE_OFFSET_M) - BASE_OFFSET_M) * t


def drawn_clearance(distance_field, points_uv, root_m, ramp: float,
                    clearance_m: float = 0.0) -> float:
    """Largest hull offset (m) that moves an example's drawing by at most
    CLEARANCE_TOLERANCE_M, but for CLEARANCE_QUANTILE of its points; +inf when nothing of it
    is near the head.

    The stroke is placed as its strand's target is (photohair.sketch.lift): in the side-view
    plane through its root ``root_m``, root at the root.  Its points in the hair layer (outside
    the head, signed distance ``phi`` >= 0) where the hull's ramp from the root,
    ``min(offset, ramp s)``, reaches past their clearance are the ones a larger offset would
    push off the drawing (a point rising from the root more steeply than the ramp is never
    pushed); points inside the head are moved along the view direction, which the
    side view does not see, and do not count.  ``clearance_m`` is kept between the drawing and
    the hull.

    Parameters
    ----------
    distance_field : photohair.head.DistanceField
    points_uv : (n, 2) array
        The stroke, side-view metres, root first.
    root_m : (3,) array
        Its root on the scalp, metres.
    ramp : float
        The hull obstacle's ramp (photohair.strand.SignedDistanceObstacle).
    """
    uv = np.asarray(points_uv, dtype=np.float64)
    root = np.asarray(root_m, dtype=np.float64)
    pts = np.column_stack([np.full(len(uv), root[0]), uv[:, 1] - uv[0, 1] + root[1],
                           uv[:, 0] - uv[0, 0] + root[2]])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(uv, axis=0), axis=1))])
    phi = distance_field.sample(pts)
    # a hull of offset h moves a point by min(h, ramp s) - phi: more than the tolerance only
    # where the ramp reaches past it, and then exactly when h > phi + tolerance
    bound = phi + CLEARANCE_TOLERANCE_M
    near = np.isfinite(phi) & (phi >= 0.0) & (ramp * s > bound)
    # the largest offset leaving at most CLEARANCE_QUANTILE of all the points moved more
    k = int(CLEARANCE_QUANTILE * len(uv))
    if k >= np.count_nonzero(near):
        return float("inf")
    return float(np.sort(bound[near])[k] - clearance_m)


def example_hull_ratio(example_ratio, weights) -> np.ndarray:
    """(G,) fraction of its layer's hull offset each guide keeps: the examples' fractions
    ``example_ratio`` (E,) (an example's own offset over its layer's, <= 1) blended with the
    interpolation weights (G, E), as the guides' other parameters are.

    The guides hold the examples' drawn shapes blended with the same weights, so each is laid
    on the hull those shapes were drawn on: a guide given the shape of a strand drawn close to
    the head on a hull five times larger was pushed out and kept the drawn curvature from
    there, sticking out of the volume (a third of the curly sample's back guides when an
    example's cap faded into the volume's layers with the distance from it)."""
    return np.asarray(weights, dtype=np.float64) @ np.asarray(example_ratio, dtype=np.float64)


def cutting_segments_from_volume(volume_uv, scalp_low_v: float) -> np.ndarray:
    """Segments (k, 2, 2) of the volume stroke that cut hair (Section 3.5.2).

    Normals are the segment tangents turned by +90 deg; each segment votes to flip them all
    when its normal points away from the centre of the stroke's bounding box; the majority
    wins, so every normal points to the interior.  A segment cuts when its interior normal
    points up (positive v component) and it lies below the scalp's lowest point.
    """
    uv = np.asarray(volume_uv, dtype=np.float64)
    if len(uv) < 2:
        return np.zeros((0, 2, 2))
    a, b = uv[:-1], uv[1:]
    t = b - a
    keep = np.linalg.norm(t, axis=1) > 0
    a, b, t = a[keep], b[keep], t[keep]
    n = np.stack([-t[:, 1], t[:, 0]], axis=1)
    centre = 0.5 * (uv.min(axis=0) + uv.max(axis=0))
    mid = 0.5 * (a + b)
    votes = np.sum(n * (mid - centre), axis=1) > 0
    if votes.sum() > len(votes) / 2:
        n = -n
    cut = (n[:, 1] > 0) & (np.maximum(a[:, 1], b[:, 1]) < scalp_low_v)
    return np.stack([a[cut], b[cut]], axis=1)


def stroke_segments(uv) -> np.ndarray:
    """Segments (k, 2, 2) of a polyline stroke."""
    uv = np.asarray(uv, dtype=np.float64)
    return np.stack([uv[:-1], uv[1:]], axis=1) if len(uv) >= 2 else np.zeros((0, 2, 2))


def all_cut_segments(volume_uv, cut_strokes_uv, scalp_low_v: float) -> np.ndarray:
    """Every segment (k, 2, 2) that cuts hair (Section 3.5.2): the volume stroke's cutting
    segments (:func:`cutting_segments_from_volume`; ``volume_uv`` None without a volume
    stroke) and those of each cut stroke in ``cut_strokes_uv`` (a sequence of (n, 2) arrays)."""
    segs = [] if volume_uv is None else [cutting_segments_from_volume(volume_uv, scalp_low_v)]
    segs += [stroke_segments(c) for c in cut_strokes_uv]
    return np.concatenate(segs, axis=0) if segs else np.zeros((0, 2, 2))


def cut_plane(project, head) -> np.ndarray:
    """(2, 3) the map from head points to the plane a project's cut and volume strokes cut in:
    the side view, or over a photo of a turned head the camera's view of it in the strokes'
    coordinates (photohair.head.sideview.outline_plane)."""
    from photohair.head.sideview import SIDE_VIEW_PLANE, outline_plane

    reg = None if project.photo is None else project.photo.registration
    yaw = 0.0 if not reg else float(reg.get("yaw_rad", 0.0))
    if yaw == 0.0:
        return np.array(SIDE_VIEW_PLANE)
    return outline_plane(yaw, bool(reg.get("mirror", False)), getattr(head, "mesh", head))


def _plane(plane) -> np.ndarray:
    from photohair.head.sideview import SIDE_VIEW_PLANE

    return np.ascontiguousarray(SIDE_VIEW_PLANE if plane is None else plane, dtype=np.float64).reshape(2, 3)


def first_crossing_lengths(strands_m: np.ndarray, segments_uv: np.ndarray, plane=None) -> np.ndarray:
    """Arc length (m) at which each strand's side-view projection first crosses any of the
    segments; +inf for strands that cross none.

    Parameters
    ----------
    strands_m : (S, n, 3) array
        Strand polylines, metres, root first.
    segments_uv : (k, 2, 2) array
        Cutting segments in the side view.
    plane : (2, 3) array, optional
        The projection the crossings are found in, ``(u, v) = plane @ (x, y, z)``
        (:func:`cut_plane`); the side view when None.  Arc lengths are the strands' own (3-D).
    """
    P = np.asarray(strands_m, dtype=np.float64)
    S, n, _ = P.shape
    out = np.full(S, np.inf)
    seg = np.asarray(segments_uv, dtype=np.float64).reshape(-1, 2, 2)
    if len(seg) == 0 or n < 2 or S == 0:
        return out
    # (the kernel skips the strand segments outside the cut segments' bounding boxes)
    return _first_crossings(np.ascontiguousarray(P), np.ascontiguousarray(seg), _plane(plane))


@njit(cache=True, parallel=True)
def _first_crossings(P: np.ndarray, seg: np.ndarray, A: np.ndarray) -> np.ndarray:
    """First crossing arc length (S,) of each strand (S, n, 3) with the segments (k, 2, 2) in
    the plane (u, v) = A @ p: the strand's segments walked root first, stopping at the first one
    that crosses."""
    S, n = P.shape[0], P.shape[1]
    out = np.full(S, np.inf)
    # bounding boxes of the cut segments (a little grown: a crossing lies inside both boxes)
    eps = 1e-9
    lo = np.empty((seg.shape[0], 2))
    hi = np.empty((seg.shape[0], 2))
    for k in range(seg.shape[0]):
        for c in range(2):
            lo[k, c] = min(seg[k, 0, c], seg[k, 1, c]) - eps
            hi[k, c] = max(seg[k, 0, c], seg[k, 1, c]) + eps
    all_lo0, all_lo1 = lo[:, 0].min(), lo[:, 1].min()
    all_hi0, all_hi1 = hi[:, 0].max(), hi[:, 1].max()
    for s in prange(S):
        cum = 0.0
        for i in range(n - 1):
            x, y, z = P[s, i, 0], P[s, i, 1], P[s, i, 2]
            dx, dy, dz = P[s, i + 1, 0] - x, P[s, i + 1, 1] - y, P[s, i + 1, 2] - z
            p0 = A[0, 0] * x + A[0, 1] * y + A[0, 2] * z  # (u, v) in the cut plane (the side
            p1 = A[1, 0] * x + A[1, 1] * y + A[1, 2] * z  # view: (z, y))
            r0 = A[0, 0] * dx + A[0, 1] * dy + A[0, 2] * dz
            r1 = A[1, 0] * dx + A[1, 1] * dy + A[1, 2] * dz
            seg_len = math.sqrt(dx * dx + dy * dy + dz * dz)
            u_lo, u_hi = min(p0, p0 + r0), max(p0, p0 + r0)
            v_lo, v_hi = min(p1, p1 + r1), max(p1, p1 + r1)
            if u_hi < all_lo0 or u_lo > all_hi0 or v_hi < all_lo1 or v_lo > all_hi1:
                cum += seg_len
                continue
            best = np.inf
            for k in range(seg.shape[0]):
                if u_hi < lo[k, 0] or u_lo > hi[k, 0] or v_hi < lo[k, 1] or v_lo > hi[k, 1]:
                    continue
                q0, q1 = seg[k, 0, 0], seg[k, 0, 1]
                s0, s1 = seg[k, 1, 0] - q0, seg[k, 1, 1] - q1
                rxs = r0 * s1 - r1 * s0
                if abs(rxs) <= 1e-15:
                    continue
                w0, w1 = q0 - p0, q1 - p1
                tt = (w0 * s1 - w1 * s0) / rxs
                uu = (w0 * r1 - w1 * r0) / rxs
                if 0.0 <= tt <= 1.0 and 0.0 <= uu <= 1.0 and tt < best:
                    best = tt
            if best < np.inf:
                out[s] = cum + best * seg_len
                break
            cum += seg_len
    return out


def distance_to_segments(points_uv: np.ndarray, segments_uv: np.ndarray) -> np.ndarray:
    """(P,) side-view distance (m) from each point (P, 2) to the nearest segment (k, 2, 2)."""
    x = np.asarray(points_uv, dtype=np.float64)[:, None, :]
    seg = np.asarray(segments_uv, dtype=np.float64).reshape(-1, 2, 2)
    if len(seg) == 0:
        return np.full(len(x), np.inf)
    a, d = seg[None, :, 0], (seg[:, 1] - seg[:, 0])[None]
    t = np.clip(np.sum((x - a) * d, axis=2) / np.maximum(np.sum(d * d, axis=2), 1e-300), 0, 1)
    return np.linalg.norm(x - (a + t[..., None] * d), axis=2).min(axis=1)


def clip_at_crossings(strands_m: np.ndarray, segments_uv: np.ndarray,
                      margin_m: float = 0.0, plane=None) -> tuple[np.ndarray, np.ndarray]:
    """Trim each strand at its first side-view crossing of a cut segment.

    A crossing strand keeps its shape up to ``at - margin_m`` of arc length (never less than a
    tenth of its length) and is resampled there to the same number of points, so its tip lies on
    the cut line; the others are returned unchanged.

    Parameters
    ----------
    strands_m : (S, n, 3) array
        Polylines, metres, root first.
    segments_uv : (k, 2, 2) array
        Cut segments in the side view.
    margin_m : float
        How far before the crossing to end (m).
    plane : (2, 3) array, optional
        The projection the crossings are found in (:func:`first_crossing_lengths`).

    Returns
    -------
    strands : (S, n, 3) ndarray
    clipped : (S,) bool ndarray
        Which strands were trimmed.
    """
    P = np.array(strands_m, dtype=np.float64)
    at = first_crossing_lengths(P, segments_uv, plane)
    clipped = np.isfinite(at)
    if not np.any(clipped):
        return P, clipped
    idx = np.nonzero(clipped)[0]
    Q = P[idx]
    seg_len = np.linalg.norm(np.diff(Q, axis=1), axis=2)
    cum = np.concatenate([np.zeros((len(Q), 1)), np.cumsum(seg_len, axis=1)], axis=1)
    total = cum[:, -1]
    new_len = np.clip(at[idx] - margin_m, 0.1 * total, total)
    m = Q.shape[1]
    target = np.linspace(0.0, 1.0, m)[None, :] * new_len[:, None]  # (c, m)
    P[idx] = _resample_at(Q, cum, target)
    return P, clipped


@njit(cache=True)
def _resample_at(Q: np.ndarray, cum: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Polylines Q (c, m, 3) with cumulative arc lengths cum (c, m) sampled at the arc
    lengths target (c, k), linearly within the segment holding each (the last segment whose
    start is <= it, clipped to the first and last)."""
    c, m = Q.shape[0], Q.shape[1]
    out = np.empty((c, target.shape[1], 3))
    for r in range(c):
        for t in range(target.shape[1]):
            x = target[r, t]
            j = np.searchsorted(cum[r], x, side="right") - 1
            j = min(max(j, 0), m - 2)
            c0, c1 = cum[r, j], cum[r, j + 1]
            f = (x - c0) / max(c1 - c0, 1e-300) if c1 > c0 else 0.0
            for d in range(3):
                out[r, t, d] = Q[r, j, d] * (1.0 - f) + Q[r, j + 1, d] * f
    return out
