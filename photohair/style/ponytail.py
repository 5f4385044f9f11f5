"""Ponytails: a tie gathers the guides of a scalp region, and a tail hangs from it.

The paper's future work (Section 6: "hair styles with some partings and constraints (ponytails,
braids, etc.)").  A tie is a point with a radius on or near the head (a tie stroke of the
project).  Every guide rooted in the tie's scalp region must pass through it: in the static
solve the guide's last node is held inside the tie's ball by a bilateral penalty
(:class:`photohair.strand.tie.Tie`) while the head's hull keeps acting, so the guide lies tight
on the head between its root and the tie.  Each such guide is as long as its path over the
head's thin hull to the tie (:func:`taut_paths`), and its solve starts on that path.

Beyond the tie the hair is the *tail*: a bundle of guides rooted on the tie's disc, across the
tail's direction, which hang physically from it (clamped, with the head as obstacle) and are
shaped by the tail's own example strokes (strand strokes whose ``tie_id`` names the tie), whose
parameters are blended across the bundle in the order the strokes leave the tie.  Render strands
of the tied region are interpolated from the tied guides only, and each continues into the tail
from the point of the disc where it reaches the tie (:func:`continue_strands`).

Coordinates: metres, +Y up, the face toward +Z; side view (u, v) = (z, y), top view
(u, v) = (x, -z) (docs/conventions.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from photohair.errors import StrokeError
from photohair.strand import SignedDistanceObstacle, helix_points, solve_statics
from photohair.strand.shape import fit_curve
from photohair.strand.tie import Tie
from photohair.style.directions import default_vectors, tilt_toward
from photohair.style.tail import cut_polyline, resample_by_length
from photohair.style.volume import BASE_OFFSET_M, hull_offsets

#: Tied guides are held within this fraction of the tie's radius (the penalty lets the load
#: pull them a little further, never past the radius).
TIE_HOLD_FRACTION = 0.6
#: A tied guide is this fraction of the tie's radius shorter than its path to the centre: lying
#: on the path its tip is just inside the held ball, so it reaches the tie only lying tight on
#: the head (a longer guide would have slack to stand off the head, a shorter could not reach).
TIE_SLACK_FRACTION = 0.5
#: Hull offsets of the tied guides (m): tight on the head, layered by root height from the
#: volume's base offset up to this (the hair gathered from higher roots lies on top).
TIED_MAX_OFFSET_M = 0.006
#: Clamp tilt (rad from the normal) of tied guides toward their path: combed flat.
TIED_TILT_RAD = np.deg2rad(75.0)
#: A tie whose centre is farther than this from the skin is refused (m).
MAX_TIE_DISTANCE_M = 0.06
#: Cell (m) of the scalp's side-view silhouette that keeps the paths on the scalp.
SCALP_CELL_M = 0.002
#: Paths may leave the scalp this close to the tie (m); elsewhere off-scalp points are lifted
#: by this step per round (m).
TIE_FREE_ZONE_M = 0.03
LIFT_STEP_M = 0.004
#: Points of the paths over the head.
PATH_POINTS = 40


@dataclass(frozen=True, eq=False)
class TiePlacement:
    """A tie stroke placed in 3-D.

    Attributes
    ----------
    stroke_id : str
    center_m : (3,) ndarray
        Centre, world metres.
    radius_m : float
    region_uv : (k, 2) ndarray or None
        The scalp region (polygon in ``view`` coordinates) whose roots go to this tie; None:
        the whole scalp (shared with the other region-less ties by nearest tie).
    view : str
        "side" or "top".
    tail_width_m : tuple of float or None
        The tail's side-view width (m) at even fractions of its length from the tie to its
        end (the tie stroke's ``tail_width_m``: e.g. measured on a photo by ``fit``); None:
        the drawn tail strokes' spread (:mod:`photohair.style.tail_outline`).
    """

    stroke_id: str
    center_m: np.ndarray
    radius_m: float
    region_uv: np.ndarray | None
    view: str = "side"
    tail_width_m: tuple | None = None


def _params(stroke) -> dict:
    return dict(getattr(stroke, "params", None) or {})


def view_uv(points_m: np.ndarray, view: str) -> np.ndarray:
    """(n, 2) view-plane coordinates of world points (n, 3): side (z, y), top (x, -z)."""
    p = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    if view == "top":
        return np.stack([p[:, 0], -p[:, 2]], axis=1)
    return p[:, [2, 1]].copy()


def place_tie(stroke, head) -> TiePlacement:
    """The 3-D tie of a tie stroke: its one point in its view, at the stroke's depth (side view:
    x, default the sagittal plane; top view: y, default on the head's top surface).

    Raises
    ------
    StrokeError
        The centre is inside the head, or too far from it to hold hair.
    """
    p = _params(stroke)
    view = getattr(stroke, "view", "side") or "side"
    uv = np.asarray(stroke.points, dtype=np.float64)[0]
    radius = float(p.get("radius_m", 0.015))
    depth = p.get("depth_m")
    label = f"tie (id {stroke.id})"
    if view == "top":
        x, z = float(uv[0]), -float(uv[1])
        if depth is None:
            top = _top_surface_y(head, x, z)
            if top is None:
                raise StrokeError(f"{label}: at (u, v) = ({uv[0]:.3f}, {uv[1]:.3f}) m the top view "
                                  f"shows no head below it: place the tie over the head")
            depth = top + radius
        centre = np.array([x, float(depth), z])
    else:
        centre = np.array([0.0 if depth is None else float(depth), float(uv[1]), float(uv[0])])
    d = float(head.distance_field.sample(centre[None])[0])
    if not np.isfinite(d) or d > MAX_TIE_DISTANCE_M:
        raise StrokeError(f"{label}: its centre is {'far' if not np.isfinite(d) else f'{100 * d:.1f} cm'}"
                          f" from the head; a tie holds hair on or near the head: place it within "
                          f"{100 * MAX_TIE_DISTANCE_M:.0f} cm of the scalp")
    if d < 0.0:
        raise StrokeError(f"{label}: its centre is {1000 * -d:.0f} mm inside the head; place the "
                          f"tie on the head's outline or just outside it (a ponytail's tie sits on "
                          f"the hair, outside the skin)")
    region = p.get("region")
    region = None if region is None else np.asarray(region, dtype=np.float64).reshape(-1, 2)
    width = p.get("tail_width_m")
    width = None if width is None else tuple(float(w) for w in width)
    return TiePlacement(stroke.id, centre, radius, region, view, width)


def tie_holding(project, point_uv, view: str = "side", slack: float = 1.5) -> str | None:
    """Id of the tie drawn on ``view`` whose circle (its radius times ``slack``) holds a view
    point, the nearest if several; None if none.  A strand stroke starting there is a tail
    stroke of that tie, a braid starting there is the tie's braid (the app sets their
    ``tie_id`` so)."""
    p = np.asarray(point_uv, dtype=np.float64).reshape(2)
    best, best_d = None, np.inf
    for s in project.ties:
        if (getattr(s, "view", "side") or "side") != view:
            continue
        d = float(np.linalg.norm(np.asarray(s.points, dtype=np.float64)[0] - p))
        if d <= slack * float(_params(s).get("radius_m", 0.015)) and d < best_d:
            best, best_d = s.id, d
    return best


def _top_surface_y(head, x: float, z: float) -> float | None:
    """Height (m) of the head's top surface over (x, z), by a ray cast downward."""
    top = float(head.mesh.bounds[1, 1]) + 0.1
    locs, _, _ = head.mesh.ray.intersects_location(np.array([[x, top, z]]),
                                                  np.array([[0.0, -1.0, 0.0]]))
    return float(locs[:, 1].max()) if len(locs) else None


def _inside_polygon(points_uv: np.ndarray, poly: np.ndarray) -> np.ndarray:
    from skimage.measure import points_in_poly

    return points_in_poly(points_uv, poly)


def assign_roots(roots_m: np.ndarray, ties) -> np.ndarray:
    """(G,) int: index of the tie each root goes to, -1 for none.  A root inside a tie's region
    goes to the first such tie; region-less ties share the other roots, each the nearest."""
    roots_m = np.asarray(roots_m, dtype=np.float64)
    group = np.full(len(roots_m), -1, dtype=np.int64)
    for t, tie in enumerate(ties):
        if tie.region_uv is not None:
            inside = _inside_polygon(view_uv(roots_m, tie.view), tie.region_uv)
            group[(group < 0) & inside] = t
    open_ties = [t for t, tie in enumerate(ties) if tie.region_uv is None]
    if open_ties:
        free = group < 0
        d = np.stack([np.linalg.norm(roots_m[free] - ties[t].center_m, axis=1) for t in open_ties])
        group[free] = np.array(open_ties)[np.argmin(d, axis=0)]
    return group


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, 1e-12)


def _slerp(u0: np.ndarray, u1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(G, len(t), 3) unit directions along the great arcs from u0 to u1 (G, 3)."""
    ang = np.arccos(np.clip(np.sum(u0 * u1, axis=1), -1.0, 1.0))[:, None]
    t = np.asarray(t)[None, :]
    sin = np.maximum(np.sin(ang), 1e-9)
    w0 = np.where(ang > 1e-6, np.sin((1.0 - t) * ang) / sin, 1.0 - t)
    w1 = np.where(ang > 1e-6, np.sin(t * ang) / sin, t)
    return _unit(w0[..., None] * u0[:, None] + w1[..., None] * u1[:, None])


def scalp_side_mask(head, scalp, cell_m: float = SCALP_CELL_M, margin_m: float = 0.01):
    """A lookup ``inside(points (n, 3)) -> (n,) bool``: whether a point's side-view projection
    (z, y) falls on the scalp's side-view silhouette (its triangles rasterised on a
    ``cell_m`` grid, grown by ``margin_m``)."""
    import cv2

    tri = head.mesh.triangles[scalp.face_ids][:, :, [2, 1]]  # (k, 3, 2) side view
    lo = tri.reshape(-1, 2).min(axis=0) - 2 * margin_m
    hi = tri.reshape(-1, 2).max(axis=0) + 2 * margin_m
    shape = np.ceil((hi - lo) / cell_m).astype(int) + 1
    grid = np.zeros((shape[1], shape[0]), np.uint8)
    px = np.round((tri - lo) / cell_m).astype(np.int32)
    cv2.fillPoly(grid, list(px), 1)
    k = max(1, int(round(margin_m / cell_m)))
    grid = cv2.dilate(grid, np.ones((2 * k + 1, 2 * k + 1), np.uint8))

    def inside(points):
        q = np.round((np.asarray(points)[:, [2, 1]] - lo) / cell_m).astype(int)
        ok = (q[:, 0] >= 0) & (q[:, 1] >= 0) & (q[:, 0] < shape[0]) & (q[:, 1] < shape[1])
        out = np.zeros(len(q), dtype=bool)
        out[ok] = grid[q[ok, 1], q[ok, 0]] > 0
        return out

    return inside


def taut_paths(roots_m: np.ndarray, center_m: np.ndarray, hub_m: np.ndarray, distance_field,
               offset_m=BASE_OFFSET_M, points: int = PATH_POINTS,
               iterations: int = 15, over_scalp=None) -> tuple[np.ndarray, np.ndarray]:
    """Paths over the head from each root to a tie, lying on the hull of ``offset_m`` (one,
    or one per root).

    Start: the arc around ``hub_m`` (the head's centre) from the root over the top of the head
    to the tie, snapped onto the hull; then ``iterations`` rounds of shortening (each point toward the mean of its
    neighbours) and snapping back onto the hull: a string pulled tight over the head.  With
    ``over_scalp`` (:func:`scalp_side_mask`) points that leave the scalp (down the face, over the
    cheek), away from the tie, are lifted (combed hair stays on the scalp).
    Returns (paths (G, points, 3), lengths (G,)) in metres."""
    roots = np.asarray(roots_m, dtype=np.float64)
    a = roots - hub_m
    b = np.broadcast_to(np.asarray(center_m, dtype=np.float64) - hub_m, a.shape)
    ra, rb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    ua, ub = a / ra[:, None], b / rb[:, None]
    # the arc passes over the top of the head: through the mid-direction lifted by how far apart
    # root and tie are (a root opposite the tie would otherwise go down the face)
    cos = np.clip(np.sum(ua * ub, axis=1), -1.0, 1.0)
    mid = _unit(ua + ub + (1.0 - cos)[:, None] * np.array([0.0, 1.0, 0.0]))
    half = points // 2 + 1
    t1 = np.linspace(0.0, 1.0, half)
    t2 = np.linspace(0.0, 1.0, points - half + 1)[1:]
    dirs = np.concatenate([_slerp(ua, mid, t1), _slerp(mid, ub, t2)], axis=1)
    t = np.linspace(0.0, 1.0, points)[None, :]
    rad = (1.0 - t) * ra[:, None] + t * rb[:, None]
    P = hub_m + dirs * rad[..., None]
    P[:, 0], P[:, -1] = roots, center_m

    off = np.broadcast_to(np.asarray(offset_m, dtype=np.float64), (len(roots),))
    off = np.repeat(off, points - 2)

    def snap(Q, both):
        flat = Q[:, 1:-1].reshape(-1, 3)
        for _ in range(3):
            d = distance_field.sample(flat)
            move = np.isfinite(d) & ((d < off) | (both & (d > off)))
            if not np.any(move):
                break
            g = _unit(distance_field.gradient(flat[move]))
            flat[move] += (off[move] - d[move])[:, None] * g
        Q[:, 1:-1] = flat.reshape(Q[:, 1:-1].shape)

    snap(P, True)  # the arc onto the hull
    for _ in range(iterations):
        P[:, 1:-1] = 0.5 * P[:, 1:-1] + 0.25 * (P[:, :-2] + P[:, 2:])
        if over_scalp is not None:
            flat = P[:, 1:-1].reshape(-1, 3)
            away = np.linalg.norm(flat - center_m, axis=1) > TIE_FREE_ZONE_M
            off_scalp = away & ~over_scalp(flat)
            flat[off_scalp, 1] += LIFT_STEP_M
            P[:, 1:-1] = flat.reshape(P[:, 1:-1].shape)
        snap(P, True)
    lengths = np.linalg.norm(np.diff(P, axis=1), axis=2).sum(axis=1)
    return P, lengths


#: Render strands of tied hair lie in their own layer away from the tie (:func:`lay_tight`):
#: where their guides would lie tight, capped softly over this width (m), in this many rounds.
LAY_TIGHT_KNEE_M = 0.002
LAY_TIGHT_ROUNDS = 8
LAY_TIGHT_STRETCH = 1.5
#: The gathered hair rises off its layer only in the tie's stalk: the bundle, as wide as the
#: tie, between the tie and the scalp under it, whose base flares into the layer over a
#: concave fillet of this many tie radii (a quarter circle).
STALK_FILLET_RADII = 1.0


def tie_foot(center_m: np.ndarray, distance_field) -> np.ndarray:
    """(3,) the skin point under a tie's centre (along the distance gradient)."""
    c = np.asarray(center_m, dtype=np.float64).reshape(1, 3)
    d = float(distance_field.sample(c)[0])
    if not np.isfinite(d) or d <= 0.0:
        return c[0].copy()
    return c[0] - d * _unit(distance_field.gradient(c))[0]


def stalk_allowance(points_m: np.ndarray, center_m: np.ndarray, foot_m: np.ndarray,
                    radius_m: float, layer_m,
                    fillet_m: float | None = None) -> np.ndarray:
    """(n,) how far from the skin (m) tied hair may stand at points (n, 3): its ``layer_m``,
    but in the tie's stalk (within ``radius_m`` of the segment from the tie's ``foot_m`` on
    the scalp to its ``center_m``) anything (inf), and around the stalk's base the concave
    quarter-circle fillet of radius ``fillet_m`` (default STALK_FILLET_RADII tie radii) from
    ``layer_m + fillet_m`` at the stalk's wall down to ``layer_m`` a fillet's width out: the
    hair leaves its layer where the tie gathers it, as a bundle leaves the scalp under its
    band, not along a straight line from afar."""
    p = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    c, f = np.asarray(center_m, np.float64), np.asarray(foot_m, np.float64)
    rf = STALK_FILLET_RADII * radius_m if fillet_m is None else float(fillet_m)
    seg = c - f
    L2 = float(seg @ seg)
    t = np.clip((p - f) @ seg / L2, 0.0, 1.0) if L2 > 1e-18 else np.zeros(len(p))
    rho = np.linalg.norm(p - (f + t[:, None] * seg), axis=1)
    x = np.clip(rho - radius_m, 0.0, rf)
    fillet = rf - np.sqrt(np.maximum(rf ** 2 - (rf - x) ** 2, 0.0))
    return np.where(rho <= radius_m, np.inf, layer_m + fillet)


def tied_layers(root_heights_m: np.ndarray, height_range_m=None) -> np.ndarray:
    """(n,) hull offsets (m) of tied hair by root height: tight on the head, from the volume's
    base offset up to TIED_MAX_OFFSET_M over ``height_range_m`` (default the roots' own range;
    the hair gathered from higher roots lies on top)."""
    return hull_offsets(np.asarray(root_heights_m, np.float64), TIED_MAX_OFFSET_M, height_range_m)


def lay_tight(points_m: np.ndarray, distance_field, center_m: np.ndarray, radius_m: float,
              max_offset_m=TIED_MAX_OFFSET_M, iterations: int = 3) -> np.ndarray:
    """Tied render strands (n, k, 3) with the points farther from the skin than they may be
    moved in along the distance gradient: gathered hair lies tight on the head, as its guides
    do, each strand in its layer ``max_offset_m`` (one, or (n,) one per strand: its
    :func:`tied_layers` offset, the hull its guides lie on; a guide pulled taut to the tie
    bridges the hollow of the neck and stands off the head near the tie, which combed hair
    pressed by the hair over it does not), and rises to the tie (centre
    ``center_m``, radius ``radius_m``) only in its stalk (:func:`stalk_allowance`: a guide
    pulled taut to the tie would leave the head a few centimetres before it, bridging to the
    tie's centre).  A point's distance d to the skin is capped softly at the allowance ``a``
    (beyond ``a - k``, with k = LAY_TIGHT_KNEE_M, it becomes ``a - k + k tanh((d - a + k) / k)``:
    no crease where the cap begins).  A strand standing out from the head is pressed down
    point by point, which bunches its points where it rose and stretches a chord where it comes
    back (a chord over a hollow, behind the ear, stands off it): a strand whose longest segment
    is then more than LAY_TIGHT_STRETCH times its mean is resampled evenly along its length and
    pressed again, at most LAY_TIGHT_ROUNDS times in all."""
    p = np.array(points_m, dtype=np.float64)
    foot = tie_foot(center_m, distance_field)
    layer = np.broadcast_to(np.asarray(max_offset_m, np.float64).reshape(-1, 1), p.shape[:2])
    todo = np.arange(len(p))
    for r in range(LAY_TIGHT_ROUNDS if p.shape[1] > 2 else 1):
        if r:
            seg = np.linalg.norm(np.diff(p[todo], axis=1), axis=2)
            todo = todo[seg.max(axis=1) > LAY_TIGHT_STRETCH * np.maximum(seg.mean(axis=1), 1e-12)]
            if not len(todo):
                break
            p[todo] = resample_by_length(p[todo], p.shape[1])
        p[todo] = _press(p[todo], distance_field, center_m, foot, radius_m, layer[todo].reshape(-1),
                         iterations)
    return p


def _press(p, distance_field, center_m, foot, radius_m, layer, iterations):
    flat = p.reshape(-1, 3).copy()
    allowed = stalk_allowance(flat, center_m, foot, radius_m, layer)
    knee = allowed - LAY_TIGHT_KNEE_M
    d = distance_field.sample(flat)
    with np.errstate(invalid="ignore"):
        target = np.where(d <= knee, d,
                          knee + LAY_TIGHT_KNEE_M * np.tanh((d - knee) / LAY_TIGHT_KNEE_M))
    for _ in range(iterations):
        move = np.isfinite(d) & (d > target + 1e-4)
        if not np.any(move):
            break
        g = _unit(distance_field.gradient(flat[move]))
        flat[move] -= (d[move] - target[move])[:, None] * g
        d = distance_field.sample(flat)
    return flat.reshape(p.shape)


#: A tied guide whose middle is within this of the tie's sagittal slice goes "over the middle".
ROUTE_MIDDLE_M = 0.015


def route_sides(polylines, center_m: np.ndarray) -> np.ndarray:
    """(g,) -1 / 0 / +1: the side of the tie's x each polyline's middle lies on (0 within
    ROUTE_MIDDLE_M)."""
    mid = np.array([p[len(p) // 2, 0] for p in polylines]) - center_m[0]
    return np.where(np.abs(mid) <= ROUTE_MIDDLE_M, 0, np.sign(mid)).astype(np.int64)


@dataclass(frozen=True, eq=False)
class TiedGuides:
    """Guides held by one tie.

    Attributes
    ----------
    index : (g,) int ndarray
        Which of the hairstyle's guides.
    polylines : list of (n, 3) ndarray
        Solved shapes, root first, metres.
    params : list of StrandParams
    converged, stable : (g,) bool ndarray
    tip_distance_m : (g,) ndarray
        Distance of each guide's last node to the tie's centre.
    offsets_m : (g,) ndarray
        Hull offset of each guide (its layer on the head).
    route : (g,) int ndarray
        Which way each goes to the tie: -1 / +1 around the -x / +x side of the head, 0 over
        the middle (render strands do not blend guides that go opposite ways: their average
        would cut through the head).
    """

    index: np.ndarray
    polylines: list
    params: list
    converged: np.ndarray
    stable: np.ndarray
    tip_distance_m: np.ndarray
    offsets_m: np.ndarray
    route: np.ndarray


def solve_tied_guides(index, params, roots_m, normals, tie: TiePlacement, head, *,
                      elements: int, seed: int = 0, tolerance: float | None = 1e-5,
                      obstacles_extra=(), height_range_m=None, scalp=None) -> TiedGuides:
    """Solve the guides ``index`` (their ``params``, ``roots_m`` (g, 3), scalp ``normals``
    (g, 3)) held by ``tie``: each as long as its taut path over the head to the tie less a
    little slack, clamped tilted toward the path, started on the path, its tip held in the
    tie's ball (``TIE_HOLD_FRACTION`` of the radius) and the head's thin hull acting (layered
    by root height over ``height_range_m``, default the roots' own range); with the ``scalp``
    the paths stay over it."""
    dist = head.distance_field
    hub = np.asarray(head.mesh.bounds.mean(axis=0))
    offsets = tied_layers(np.asarray(roots_m)[:, 1], height_range_m)
    over = None if scalp is None else scalp_side_mask(head, scalp)
    paths, lengths = taut_paths(roots_m, tie.center_m, hub, dist, offsets, over_scalp=over)
    L = np.maximum(lengths - TIE_SLACK_FRACTION * tie.radius_m, 0.01)
    k5 = max(1, int(round(0.005 / np.maximum(lengths.mean(), 1e-3) * (paths.shape[1] - 1))))
    flows = paths[:, min(k5, paths.shape[1] - 1)] - paths[:, 0]
    n = np.asarray(normals, np.float64)
    clamps = tilt_toward(n, default_vectors(n, flows, TIED_TILT_RAD))
    curls = _unit(np.cross(clamps, np.cross(-np.asarray(normals, np.float64), clamps)))
    bad = np.linalg.norm(np.cross(clamps, -np.asarray(normals)), axis=1) < 1e-6
    curls[bad] = _unit(np.cross(clamps[bad], [1.0, 0.0, 0.0]))
    plist = [p.replace(length_m=float(L[i]), rest_curvature=None) for i, p in enumerate(params)]
    init = np.stack([fit_curve(cut_polyline(paths[i], L[i]), clamps[i], curls[i], elements).curvatures
                     for i in range(len(plist))])
    ramp = min(0.8, 0.9 * float(np.cos(TIED_TILT_RAD)))
    obstacles = [SignedDistanceObstacle.from_field(dist, offset_m=offsets, ramp=ramp),
                 *obstacles_extra]
    hold = Tie(tie.center_m, TIE_HOLD_FRACTION * tie.radius_m)
    res = solve_statics(plist, roots_m, clamps, curls, elements=elements, obstacles=obstacles,
                        seed=seed, tolerance=tolerance, ties=[hold] * len(plist),
                        initial=init)
    dense = helix_points(res, per_element=2)
    tip = np.linalg.norm(res.points[:, -1] - tie.center_m, axis=1)
    return TiedGuides(np.asarray(index), [d for d in dense], plist, res.converged.copy(),
                      res.stable.copy(), tip, offsets, route_sides(dense, tie.center_m))


__all__ = ["TiePlacement", "TiedGuides", "place_tie", "assign_roots", "taut_paths",
           "solve_tied_guides", "view_uv", "route_sides", "scalp_side_mask", "lay_tight",
           "stalk_allowance", "tie_foot", "tied_layers",
           "tie_holding"]
