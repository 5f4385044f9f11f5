"""The 3-D target of a stroke: the paper's helix reading lifted off the side view.

Section 2.2 reads each half-helical box as half a turn of a circular helix seen from the side:
the secondary coordinate is ``q = q_c + R cos t``.  The hidden depth of that helix is
``x = +-R sin t``, alternating in sign from one half turn to the next (a helix passes the
side-view plane at every peak and trough).  Adding that depth to the drawn (denoised) points
gives a 3-D curve whose side view *is* the stroke, a G1 chain of half helices where the paper
saw them and a planar curve elsewhere (straight parts, bows, hooks, combed-back strokes).  The
end segments next to a half turn are partial half turns of the neighbour's radius, as for the
length (photohair.sketch.helix).  A stroke found straight (Section 2.3) is the strongly smoothed
stroke, so that hand jitter reads straight.  Near a head the depth is the only freedom the side
view leaves: points inside the strand's hull are moved along the view direction until they lie
on it, where the head can hold them (photohair.strand.inverse contacts).

Also the side-view shape metrics the shape path is judged by.  Units: metres.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.signal import savgol_filter
from scipy.spatial import cKDTree

from photohair.polyline import arc_lengths, resample_spacing
from photohair.strand import _kernel
from photohair.strand.obstacles import SignedDistanceObstacle

#: Savitzky-Golay window (samples) smoothing the lifted depth (the arccos amplifies noise at
#: the peaks).
DEPTH_SMOOTHING_SAMPLES = 9
#: Sample spacing of the chamfer metric, metres (its bias is below a tenth of it).
CHAMFER_STEP_M = 5e-4
#: Farthest a point inside the head is moved along the view direction, metres.
PUSH_REACH_M = 0.3
#: Newton steps of the push onto the hull, and the clearance it leaves (the solver's penalty
#: acts inside the hull only), metres.
PUSH_ROUNDS = 8
HULL_CLEARANCE_M = 2e-4
#: Half width (arc length, metres) of the smooth envelope of the pushes onto the hull, and how
#: many times it is refitted after a push of what it left inside.
ENVELOPE_HALF_WIDTH_M = 0.015
ENVELOPE_ROUNDS = 3
#: Polynomial degree of a straight stroke's shape (a sag and a bow).
STRAIGHT_DEGREE = 3


def lift_depth(m, depth_sign: float = -1.0) -> np.ndarray:
    """Depth x (n,) of each stroke sample of a StrokeMeasurement ``m`` (0 at the root),
    ``depth_sign`` the side of the view plane the first half turn bulges to."""
    pts = m.stroke.points_m
    n = len(pts)
    x = np.zeros(n)
    if m.straight.straight or m.helix.curvature_source != "helices":
        return x
    seg = m.segmentation
    infl = seg.inflection_indices
    k = len(infl) - 1
    q = seg.coords_m[:, 1]
    radius = m.helix.radius_m
    helical = m.helix.half_turn.copy()
    if k >= 3:
        helical[0], helical[-1] = helical[1], helical[-2]
    sign = 1.0
    for i in range(k):
        a, b = int(infl[i]), int(infl[i + 1])
        if helical[i]:
            if 0 < i < k - 1:
                r, qc = radius[i], 0.5 * (q[a] + q[b])
            elif i == 0:
                r = radius[1]
                qc = q[b] - r * np.sign(q[b] - q[a])
            else:
                r = radius[k - 2]
                qc = q[a] + r * np.sign(q[b] - q[a])
            if r > 0:
                c = np.clip((q[a:b + 1] - qc) / r, -1.0, 1.0)
                x[a:b + 1] = sign * r * np.sqrt(1.0 - c * c)
        sign = -sign
    if n > DEPTH_SMOOTHING_SAMPLES:
        x = savgol_filter(x, DEPTH_SMOOTHING_SAMPLES, 2, mode="interp")
    return depth_sign * (x - x[0])


def target_curve(m, root_m, *, depth_sign: float = -1.0, denoised_uv=None,
                 obstacles=()) -> np.ndarray:
    """World 3-D target (n, 3) of a stroke: ``(x_root + depth, v, u)`` shifted so it starts at
    ``root_m``; ``denoised_uv`` (n, 2) replaces the stroke samples (the straight reading).

    With a head obstacle, points inside the hull are moved onto it (:func:`push_out_of_hull`)."""
    uv = m.stroke.points_m if denoised_uv is None else np.asarray(denoised_uv)
    x = lift_depth(m, depth_sign) if denoised_uv is None else np.zeros(len(uv))
    curve = np.column_stack([x, uv[:, 1] - uv[0, 1], uv[:, 0] - uv[0, 0]])
    curve += np.asarray(root_m, dtype=np.float64)
    return push_out_of_hull(curve, obstacles, depth_sign)[0]


def clamp_transition(curve: np.ndarray, direction, length_m: float) -> np.ndarray:
    """The target's first ``length_m`` blended from the clamp (root + s * direction) into the
    drawn curve (smoothstep weight), so that a clamp far from the drawn root tangent is a bend
    over that length rather than a kink in the first element."""
    c = np.asarray(curve, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))])
    t = np.clip(s / max(length_m, 1e-9), 0.0, 1.0)
    w = t * t * (3.0 - 2.0 * t)
    line = c[0] + s[:, None] * d
    return w[:, None] * c + (1.0 - w[:, None]) * line


def push_out_of_hull(curve: np.ndarray, obstacles, depth_sign: float = -1.0
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Move target points that lie inside the head's hull out onto it: a point in the hair's
    layer along the distance field's gradient (the hull's normal: up on the crown, where the
    drawing was inside the hair's volume), a point inside the head along the view direction x,
    which the side view does not see.  The shifts are then replaced by a smooth upper envelope
    along the curve (:func:`smooth_envelope`), so the curve bends out over a few centimetres
    instead of kinking at each point that met the hull.  Returns (curve, on_hull (n,) bool)."""
    out = np.array(curve, dtype=np.float64)
    on = np.zeros(len(out), dtype=bool)
    for ob in obstacles:
        if not isinstance(ob, SignedDistanceObstacle):
            continue
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(out, axis=0), axis=1))])
        off = float(np.max(ob.offset_m))
        hull = np.minimum(off, ob.ramped(s)) if ob.envelope is None else \
            ob.envelope.hull(off, out, ob.ramped(s))  # the envelope's layer at each point
        hull = hull + HULL_CLEARANCE_M
        args = (ob.values, np.asarray(ob.origin, dtype=np.float64), 1.0 / ob.spacing_m)
        base = out.copy()
        inside = _push(*args, out, hull, float(depth_sign))
        on |= inside
        if np.any(inside) and len(out) > 2:
            half = max(1, int(round(ENVELOPE_HALF_WIDTH_M / max(s[-1] / (len(s) - 1), 1e-9))))
            for _ in range(ENVELOPE_ROUNDS):
                shift = smooth_envelope(out - base, half)
                shift[0] = 0.0
                out = base + shift
                if not np.any(_push(*args, out, hull, float(depth_sign))):
                    break  # what the smoothing left inside is pushed once more
    return out, on


def smooth_envelope(shift: np.ndarray, half: int) -> np.ndarray:
    """A smooth curve of shifts (n, 3) at least as large as ``shift`` along each axis and
    sign: each signed part is dilated over ``half`` samples (running maximum), then averaged
    with a Hann window of the same half width, which keeps it above the original (every
    sample of the window lies within the dilation)."""
    from scipy.ndimage import convolve1d, maximum_filter1d

    w = np.hanning(2 * half + 3)[1:-1]
    w /= w.sum()
    out = np.zeros_like(shift)
    for sign in (1.0, -1.0):
        part = np.maximum(sign * shift, 0.0)
        if np.any(part > 0):
            wide = maximum_filter1d(part, size=2 * half + 1, axis=0, mode="nearest")
            out += sign * convolve1d(wide, w, axis=0, mode="nearest")
    return out


@njit(cache=True)
def _push(values, origin, inv_h, pts, hull, sign):
    """In place: each point inside its hull moved onto the hull: along the gradient when it is
    only in the hair's layer, along the view direction x (toward ``sign``, by bisection) when
    it is inside the head itself (the gradient there may point to the far side)."""
    n = pts.shape[0]
    inside = np.zeros(n, dtype=np.bool_)
    for j in range(1, n):
        phi = _kernel._sdf_lookup(values, origin, inv_h, pts[j, 0], pts[j, 1], pts[j, 2],
                                  hull[j] + 1.0)[0]
        if not (phi < hull[j]):
            continue
        inside[j] = True
        if phi < 0.0:
            lo = 0.0
            hi = 0.005
            while hi < PUSH_REACH_M:
                ph = _kernel._sdf_lookup(values, origin, inv_h, pts[j, 0] + sign * hi,
                                         pts[j, 1], pts[j, 2], hull[j] + 1.0)[0]
                if ph >= hull[j]:
                    break
                lo = hi
                hi *= 2.0
            for _ in range(20):
                mid = 0.5 * (lo + hi)
                ph = _kernel._sdf_lookup(values, origin, inv_h, pts[j, 0] + sign * mid,
                                         pts[j, 1], pts[j, 2], hull[j] + 1.0)[0]
                if ph >= hull[j]:
                    hi = mid
                else:
                    lo = mid
            pts[j, 0] += sign * hi
            continue
        for _ in range(PUSH_ROUNDS):
            phi, g0, g1, g2 = _kernel._sdf_lookup(values, origin, inv_h, pts[j, 0], pts[j, 1],
                                                  pts[j, 2], hull[j] + 1.0)
            pen = hull[j] - phi
            gn2 = g0 * g0 + g1 * g1 + g2 * g2
            if not (pen > 1e-6) or gn2 < 1e-18:
                break
            pts[j, 0] += pen * g0 / gn2
            pts[j, 1] += pen * g1 / gn2
            pts[j, 2] += pen * g2 / gn2
    return inside


def denoise_straight(points_uv, samples: int = 200,
                     degree: int = STRAIGHT_DEGREE) -> tuple[np.ndarray, float]:
    """A stroke found straight, without its jitter: the secondary coordinate as a polynomial
    of degree ``degree`` (no constant term: the root is kept) of the principal one, by least
    squares over all drawn points; (samples, 2) side-view metres.  White jitter and smooth
    wobbles of a millimetre average out over the stroke; a sagging or bowed straight strand is
    a low-degree curve and stays.  Returns (curve, RMS distance of the points from it across
    the principal axis, metres)."""
    uv = np.asarray(points_uv, dtype=np.float64)
    root = uv[0]
    d = uv - root
    chord = d[-1]
    cn = float(np.linalg.norm(chord))
    w, v = np.linalg.eigh(np.cov((uv - uv.mean(axis=0)).T))
    a1 = v[:, 1] if cn == 0 or abs(v[:, 1] @ chord) > 0.3 * cn else chord / cn
    if a1 @ chord < 0:
        a1 = -a1
    a2 = np.array([-a1[1], a1[0]])
    p, q = d @ a1, d @ a2
    span = float(p.max())
    if span <= 0:
        return uv.copy(), float("inf")
    x = p / span
    A = np.column_stack([x ** k for k in range(1, degree + 1)])
    coef, *_ = np.linalg.lstsq(A, q, rcond=None)
    xs = np.linspace(0.0, 1.0, samples)
    qs = np.column_stack([xs ** k for k in range(1, degree + 1)]) @ coef
    rms = float(np.sqrt(np.mean((A @ coef - q) ** 2)))
    return root + (xs * span)[:, None] * a1 + qs[:, None] * a2, rms


def side_view(points_m: np.ndarray) -> np.ndarray:
    """World (..., 3) -> side view (u, v) = (z, y)."""
    p = np.asarray(points_m)
    return np.stack([p[..., 2], p[..., 1]], axis=-1)


def chamfer_over_length(uv_a: np.ndarray, uv_b: np.ndarray, length_m: float) -> float:
    """Symmetric mean closest distance between two 2-D polylines (densified to CHAMFER_STEP_M),
    divided by ``length_m``."""
    a = resample_spacing(np.asarray(uv_a, dtype=np.float64), CHAMFER_STEP_M)
    b = resample_spacing(np.asarray(uv_b, dtype=np.float64), CHAMFER_STEP_M)
    da = cKDTree(b).query(a)[0].mean()
    db = cKDTree(a).query(b)[0].mean()
    return float(0.5 * (da + db) / length_m)


def curliness_by_quarter(uv: np.ndarray) -> np.ndarray:
    """(4,) 1 - chord / arc of each quarter (by arc length) of a 2-D polyline."""
    uv = np.asarray(uv, dtype=np.float64)
    length = arc_lengths(uv)[-1]
    out = np.zeros(4)
    if length <= 0:
        return out
    p = resample_spacing(uv, min(2.5e-4, length / 64))  # at least 16 steps a quarter on short curves
    s = arc_lengths(p)
    # the quarter boundaries are points of the polyline too, so that every quarter has its two
    # end points however short the curve is (a sub-millimetre curve has fewer dense points
    # than quarters)
    s_all = np.union1d(s, s[-1] * np.arange(5) / 4)
    p = np.column_stack([np.interp(s_all, s, p[:, k]) for k in range(p.shape[1])])
    for i in range(4):
        sel = (s_all >= s[-1] * i / 4) & (s_all <= s[-1] * (i + 1) / 4)
        q = p[sel]
        arc = np.sum(np.linalg.norm(np.diff(q, axis=0), axis=1))
        out[i] = 0.0 if arc <= 0 else 1.0 - np.linalg.norm(q[-1] - q[0]) / arc
    return out
