"""Braids: a standard three-strand plait around a physically solved centre line.

The paper's future work (Section 6: "... constraints (ponytails, braids, etc.)").  A braid stroke
starts at a tie (its ``tie_id``) or on the scalp and is read like an example strand (Section 2):
its centre line is a thick rod, rooted at the tie or the scalp, clamped along the drawn
direction, with the head's hull offset by half the braid's width (a rod that thick cannot come
closer), solved physically so that it hangs like the drawing (``infer_strand`` fits its
stiffness to the drawn span).

Around the centre line three bundles are interleaved as in a standard plait: with s the arc
length, P the period and w(s) the width (tapering to 70 % at the end), bundle k = 0, 1, 2 sits at

    across(s) = a w(s) sin(phi),   depth(s) = a w(s) / 2 sin(2 phi),   phi = 2 pi s / P + 2 pi k / 3

in the frame (across, depth, tangent) of the centre line, depth pointing away from the head; as a
hand-made plait, its local period and spread wander a little along it (:func:`plait_wander`).
Each pair of bundles crosses (equal ``across``) once every half period, always the same one
over the other (the left strand goes over the middle, then the right one does, as a hairdresser
plaits).  The plait stops at the last crossing a loose end's length above the end; there the
bundles close to the centre over a band (the elastic) and the hair below is loose, spreading.
Render strands are spread inside each bundle (a disc of radius ``BUNDLE_RADIUS_FRACTION * w``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from photohair.errors import StrokeError
from photohair.strand import SignedDistanceObstacle, helix_points, solve_statics
from photohair.style.tail import fill_disc, infer_rooted, resample_by_length

#: Lateral amplitude of the bundles, times the width.
ACROSS_AMPLITUDE = 0.3
#: Bundle radius, times the width (3 bundles of this radius at this amplitude span the width).
BUNDLE_RADIUS_FRACTION = 0.2
#: The width at the braid's end, times the width at its root.
END_TAPER = 0.7
#: Loose end below the last crossing: this many periods, at most this fraction of the length.
LOOSE_PERIODS, LOOSE_MAX_FRACTION = 1.0, 0.3
#: Length of the band where the bundles close to the centre (the elastic), metres.
BAND_M = 0.01
#: Points per period along the centre line (at least CENTRE_POINTS_MIN in all).
POINTS_PER_PERIOD, CENTRE_POINTS_MIN = 16, 96
#: A hand-made plait is not regular: its local period wanders by up to this fraction (the phase
#: warped smoothly over the plait, its crossings' count and the last crossing kept) and the
#: bundles' spread by up to this fraction, over WANDER_MODES slow modes (seeded).
PERIOD_WANDER, WIDTH_WANDER, WANDER_MODES = 0.12, 0.08, 5
#: Clamp tilt (rad from the normal) of a braid rooted on the scalp toward its drawn direction.
SCALP_BRAID_TILT_RAD = np.deg2rad(60.0)


@dataclass(frozen=True, eq=False)
class Braid:
    """A solved braid.

    Attributes
    ----------
    stroke_id : str
    tie_id : str or None
    root_m : (3,) ndarray
    centre_m : (K, 3) ndarray
        The centre line, evenly spaced in arc length, root first.
    arc_m : (K,) ndarray
        Arc length of each centre point.
    frame : (K, 3, 3) ndarray
        Columns (across, depth, tangent) at each centre point; depth points away from the head.
    bundles_m : (3, K, 3) ndarray
        Centres of the three bundles.
    width_m, period_m : float
    plait_end_m : float
        Arc length of the last crossing; below it the loose end.
    params : StrandParams
        The centre line's rod.
    converged, stable : bool
    """

    stroke_id: str
    tie_id: str | None
    root_m: np.ndarray
    centre_m: np.ndarray
    arc_m: np.ndarray
    frame: np.ndarray
    bundles_m: np.ndarray
    width_m: float
    period_m: float
    plait_end_m: float
    params: object
    converged: bool
    stable: bool

    @property
    def length_m(self) -> float:
        return float(self.arc_m[-1])

    def width_at(self, s: np.ndarray) -> np.ndarray:
        """Width (m) at arc lengths s."""
        return self.width_m * (1.0 - (1.0 - END_TAPER) * np.asarray(s) / self.length_m)


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def braid_root(stroke, head, scalp, ties: dict):
    """(root (3,), clamp direction (3,)) of a braid stroke: the tie's centre (its ``tie_id``) or
    the stroke's first point on the scalp.  StrokeError ("without a root") otherwise."""
    from photohair.style.examples import locate_root
    from photohair.style.clamps import drawn_direction
    from photohair.style.directions import default_vectors, tilt_toward

    params = dict(getattr(stroke, "params", None) or {})
    tie_id = params.get("tie_id")
    flow = drawn_direction(stroke.points)
    label = f"braid stroke (id {stroke.id})"
    if tie_id is not None:
        if tie_id not in ties:
            raise StrokeError(f"{label} names tie \"{tie_id}\", which is not in the project: "
                              f"draw the tie first or start the braid on the scalp")
        return ties[tie_id].center_m.copy(), flow
    if scalp is None:
        raise StrokeError(f"{label} has no root: it names no tie and the project has no scalp "
                          f"(hairline) to start it on")
    try:
        root, normal, _face = locate_root(head, scalp, stroke.points, label)
    except StrokeError as exc:
        err = StrokeError(f"{label} has no root: it names no tie, so it must start on the scalp"
                          f" ({exc})")
        for k in ("point_uv", "nearest_uv"):
            if hasattr(exc, k):
                setattr(err, k, getattr(exc, k))
        raise err from None
    return root, tilt_toward(normal[None], default_vectors(normal[None], flow[None],
                                                          SCALP_BRAID_TILT_RAD))[0]


def plait_offsets(s: np.ndarray, period_m: float, width: np.ndarray) -> np.ndarray:
    """(3, n, 2) (across, depth) offsets of the three bundles at arc lengths s (n,), metres."""
    k = np.arange(3)[:, None]
    phi = 2.0 * np.pi * np.asarray(s)[None, :] / period_m + 2.0 * np.pi * k / 3.0
    a = ACROSS_AMPLITUDE * np.asarray(width)[None, :]
    return np.stack([a * np.sin(phi), 0.5 * a * np.sin(2.0 * phi)], axis=-1)


def plait_wander(s: np.ndarray, end_m: float, period_m: float, rng, *,
                 period_wander: float = PERIOD_WANDER, width_wander: float = WIDTH_WANDER,
                 modes: int = WANDER_MODES) -> tuple[np.ndarray, np.ndarray]:
    """(warped arc lengths (n,), width factors (n,)) of a hand-made plait at arc lengths s in
    [0, end_m]: ``s + sum_k a_k sin(pi k s / end)`` (0 at the root and at the last crossing,
    slope within 1 +- ``period_wander``: the local period wanders, the crossings stay as many)
    and ``1 + width_wander * (smooth modes over a few periods, within +-1)``."""
    s = np.asarray(s, dtype=np.float64)
    k = np.arange(1, modes + 1)
    warp = np.zeros_like(s)
    if end_m > 0:
        a = rng.uniform(-1.0, 1.0, modes) * period_wander * end_m / (np.pi * k * modes)
        warp = np.sin(np.pi * np.clip(s, 0.0, end_m)[:, None] * k[None] / end_m) @ a
    wave = rng.uniform(1.0, 3.0, modes) * period_m
    phase = rng.uniform(0.0, 2.0 * np.pi, modes)
    b = rng.uniform(-1.0, 1.0, modes) / modes
    width = 1.0 + width_wander * (np.sin(2.0 * np.pi * s[:, None] / wave[None] + phase[None]) @ b)
    return s + warp, width


def last_crossing(length_m: float, period_m: float) -> float:
    """Arc length of the last crossing (every P / 6, the first at P / 12) a loose end's length
    above the end; 0 when the braid is too short to cross at all."""
    loose = min(LOOSE_PERIODS * period_m, LOOSE_MAX_FRACTION * length_m)
    step = period_m / 6.0
    usable = length_m - loose - step / 2.0
    if usable < 0:
        return 0.0
    return step / 2.0 + np.floor(usable / step) * step


def _frames(centre: np.ndarray, distance_field) -> np.ndarray:
    """(K, 3, 3) columns (across, depth, tangent): depth is the distance gradient (away from
    the head) made normal to the tangent and smoothed along the line."""
    t = _unit(np.gradient(centre, axis=0))
    g = distance_field.gradient(centre)
    g = np.where(np.isfinite(g), g, 0.0)
    ok = np.linalg.norm(g, axis=1) > 1e-9
    if not ok.any():
        g[:] = [0.0, 0.0, -1.0]
    else:
        g[~ok] = g[ok][np.argmin(np.abs(np.arange(len(g))[~ok, None]
                                        - np.nonzero(ok)[0][None]), axis=1)]
    kernel = np.ones(9) / 9.0
    g = np.stack([np.convolve(np.pad(g[:, a], 4, mode="edge"), kernel, "valid")
                  for a in range(3)], axis=1)
    d = g - np.sum(g * t, axis=1, keepdims=True) * t
    bad = np.linalg.norm(d, axis=1) < 1e-6
    d[bad] = np.cross(t[bad], [1.0, 0.0, 0.0])
    d = _unit(d)
    return np.stack([np.cross(d, t), d, t], axis=2)


def solve_braid(stroke, head, scalp, ties: dict, *, model: str, elements: int, seed: int = 0,
                tolerance: float | None = 1e-5, infer=None, overrides: dict | None = None,
                obstacles_extra=()) -> Braid:
    """The braid of a braid stroke: its centre line solved as a rod and the plait around it."""
    params = dict(getattr(stroke, "params", None) or {})
    width = float(params.get("width_m", 0.03))
    period = float(params.get("period_m", 0.04))
    root, clamp = braid_root(stroke, head, scalp, ties)
    dist = head.distance_field
    obstacles = [SignedDistanceObstacle.from_field(dist, offset_m=0.5 * width), *obstacles_extra]
    _inf, p = infer_rooted(stroke, f"braid stroke (id {stroke.id})", root, clamp, obstacles,
                           model=model, elements=elements, infer=infer, overrides=overrides)
    n_el = max(elements, len(p.rest_curvature)) if p.rest_curvature is not None else elements
    res = solve_statics([p], root[None], clamp[None], elements=n_el, obstacles=obstacles,
                        seed=seed, tolerance=tolerance)
    dense = helix_points(res, per_element=4)[0]
    K = max(CENTRE_POINTS_MIN, int(np.ceil(p.length_m / period * POINTS_PER_PERIOD)))
    centre = resample_by_length(dense[None], K)[0]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(centre, axis=0), axis=1))])
    frame = _frames(centre, dist)
    length = float(arc[-1])
    w = width * (1.0 - (1.0 - END_TAPER) * arc / length)
    end = last_crossing(length, period)
    s_plait, spread = plait_wander(np.minimum(arc, end), end, period,
                                   np.random.default_rng(seed))
    off = plait_offsets(s_plait, period, w * spread)  # frozen at the last crossing below it
    close = np.clip((arc - end) / BAND_M, 0.0, 1.0)  # the band closes the bundles
    off = off * (1.0 - 0.8 * close)[None, :, None]
    bundles = centre[None] + off[..., :1] * frame[None, :, :, 0] + off[..., 1:] * frame[None, :, :, 1]
    return Braid(stroke.id, params.get("tie_id"), root, centre, arc, frame, bundles, width,
                 period, float(end), p, bool(res.converged[0]), bool(res.stable[0]))


def braid_shapes(braid: Braid, n: int, points: int, *, seed: int = 0,
                 arrival_m: np.ndarray | None = None) -> np.ndarray:
    """(n, points, 3) render strands of a braid: strand i in bundle i mod 3 (or, with
    ``arrival_m`` (n, 3), the bundle of the third of the tie's disc its arrival point takes
    when the tie packs them all into it: a third of the hair each), at a random place
    inside the bundle's disc; below the band they spread into the loose end."""
    rng = np.random.default_rng(seed)
    if arrival_m is not None:  # the tie packs the hair into its disc (tail.fill_disc)
        spread = fill_disc((np.asarray(arrival_m) - braid.root_m) @ braid.frame[0][:, :2])
        ang = np.arctan2(spread[:, 1], spread[:, 0])
        which = np.floor((ang + np.pi) / (2.0 * np.pi / 3.0)).astype(int) % 3
    else:
        which = np.arange(n) % 3
    r = BUNDLE_RADIUS_FRACTION * braid.width_at(braid.arc_m)  # (K,)
    rho = np.sqrt(rng.random(n))
    th = rng.uniform(0.0, 2.0 * np.pi, n)
    # below the band the hair spreads: up to 3x the bundle radius at the end, around the centre
    loose = np.clip((braid.arc_m - braid.plait_end_m - BAND_M)
                    / max(braid.length_m - braid.plait_end_m - BAND_M, 1e-6), 0.0, 1.0)
    spread = r * (1.0 + 2.0 * loose)
    ca = rho[:, None] * np.cos(th)[:, None] * spread[None]
    cd = rho[:, None] * np.sin(th)[:, None] * spread[None]
    base = braid.bundles_m[which]  # (n, K, 3)
    strands = (base + ca[..., None] * braid.frame[None, :, :, 0]
               + cd[..., None] * braid.frame[None, :, :, 1])
    out = resample_by_length(strands, points)
    # a ragged end: each strand up to a third of the loose end shorter
    loose_frac = 1.0 - braid.plait_end_m / braid.length_m
    return _shorten(out, 1.0 - loose_frac * 0.33 * rng.random(n))


def _shorten(polylines: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Each polyline cut to the fraction ``keep`` of its length, same point count."""
    P = polylines
    m = P.shape[1]
    t = np.linspace(0.0, 1.0, m)[None, :] * keep[:, None] * (m - 1)
    i0 = np.clip(np.floor(t).astype(int), 0, m - 2)
    f = (t - i0)[..., None]
    rows = np.arange(len(P))[:, None]
    return P[rows, i0] * (1.0 - f) + P[rows, i0 + 1] * f


__all__ = ["Braid", "solve_braid", "braid_shapes", "braid_root", "plait_offsets", "plait_wander",
           "last_crossing"]
