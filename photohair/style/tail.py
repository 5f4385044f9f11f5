"""A ponytail's tail: a bundle of guides rooted on the tie's disc, hanging physically from it.

The tail's example strokes (strand strokes whose ``tie_id`` names the tie) are read like any
example (paper Section 2: ``photohair.sketch.infer_strand``), rooted where they leave the tie
and clamped along their drawn direction.  The bundle's guides are spread evenly over the disc
of the tie's radius across the tail's direction (a sunflower pattern, triangulated for the render
strands); their parameters (and, in the shape model, drawn shapes) are blended from the
examples across the bundle, in the order the strokes leave the tie (one example: everywhere; the
front-most stroke gives the front of the tail), and each is solved clamped at its root with the
head and neck as obstacle (Section 3.5), splayed a little at the rim as a bundle leaves a tie.

Render strands do not start here: a tied render strand reaches the tie over the head and
continues into the tail from the point of the disc where it arrives (:func:`continue_strands`),
so each hair is one curve from the scalp to the tail's end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import Delaunay

from photohair.errors import StrokeError
from photohair.strand import SignedDistanceObstacle, helix_points, solve_statics
from photohair.strand.params import resample_profile
from photohair.style.examples import ExampleStrand, apply_overrides
from photohair.style.interpolate import blend_params
from photohair.style.strands import push_out_of_head
from photohair.style.tail_outline import (WIDTH_FADE_RADII, fill_outline, normalised_across,
                                          tail_axis, target_half_widths)

#: Hull offset (m) of the tail's guides against the head and neck.
TAIL_OFFSET_M = 0.004
#: Tail strokes must start within this many tie radii of the tie's centre (in the side view).
TAIL_START_RADII = 2.0
#: Lateral splay (rad) of the guides at the disc's rim (a bundle leaves a tie slightly fanned).
TAIL_SPLAY_RAD = np.deg2rad(12.0)
#: Fraction of a tail guide's length over which its root joins the blended strokes' start.
ROOT_FADE = 0.25
#: Samples of the examples' shapes blended by the shape model.
SHAPE_SAMPLES = 64
#: Render strands fill the tie's disc to this fraction of its radius (those beyond the tail
#: guides' rim, the outermost sunflower points, follow the rim's blend: the render strands'
#: outline is the guides', the tail's side-view outline).
RENDER_DISC_FRACTION = 1.0
#: The tie's band (the elastic, wrapped in hair): its width (m), the turns of each of its
#: strands, its radius over the tie's (the gathered hair fills the tie's disc), and its share of
#: the project's render strands (within the bounds).
BAND_WIDTH_M = 0.01
BAND_TURNS = 2.0
BAND_RADIUS_FACTOR = 1.12
BAND_FRACTION, BAND_STRANDS_MIN, BAND_STRANDS_MAX = 0.03, 16, 200
#: The golden angle, for the sunflower spread of roots on the disc.
GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


@dataclass(frozen=True, eq=False)
class Tail:
    """The solved tail of one tie.

    Attributes
    ----------
    tie : TiePlacement
    roots_m : (T, 3) ndarray
        Guide roots on the disc.
    disc_uv : (T, 2) ndarray
        The roots in the disc's frame, units of the tie radius.
    triangles : (K, 3) int ndarray
        Delaunay triangulation of ``disc_uv``.
    frame : (3, 3) ndarray
        Columns: across (in the side view), lateral, the tail's axis.
    guides : list of (n, 3) ndarray
        Solved guide polylines, root first.
    params : list of StrandParams
    converged, stable : (T,) bool ndarray
    examples : tuple of ExampleStrand
        The tail strokes' own strands, in stroke order.
    """

    tie: object
    roots_m: np.ndarray
    disc_uv: np.ndarray
    triangles: np.ndarray
    frame: np.ndarray
    guides: list
    params: list
    converged: np.ndarray
    stable: np.ndarray
    examples: tuple


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def disc_frame(axis: np.ndarray) -> np.ndarray:
    """(3, 3) columns (across, lateral, axis): across lies in the sagittal plane (what the side
    view shows of the disc), lateral along x (or any perpendicular for an axis along x)."""
    a = _unit(axis)
    across = np.cross(a, [1.0, 0.0, 0.0])
    if np.linalg.norm(across) < 1e-6:
        across = np.cross(a, [0.0, 1.0, 0.0])
    across = _unit(across)
    return np.stack([across, np.cross(a, across), a], axis=1)


def sunflower(n: int) -> np.ndarray:
    """(n, 2) points spread evenly over the unit disc (Vogel's spiral)."""
    i = np.arange(n) + 0.5
    r = np.sqrt(i / n)
    th = i * GOLDEN_ANGLE
    return np.stack([r * np.cos(th), r * np.sin(th)], axis=1)


def rank_weights(example_across: np.ndarray, across: np.ndarray) -> np.ndarray:
    """(T, E) weights: the E examples, sorted by where they leave the tie across it, stand at
    even places from -1 to 1; each point's across coordinate (-1..1) is interpolated linearly
    between its two neighbours (one example: 1 everywhere)."""
    E = len(example_across)
    W = np.zeros((len(across), E))
    if E == 1:
        W[:, 0] = 1.0
        return W
    order = np.argsort(np.asarray(example_across), kind="stable")
    pos = np.linspace(-1.0, 1.0, E)
    t = np.clip(np.asarray(across), -1.0, 1.0)
    k = np.clip(np.searchsorted(pos, t, side="right") - 1, 0, E - 2)
    frac = (t - pos[k]) / (pos[k + 1] - pos[k])
    rows = np.arange(len(t))
    W[rows, order[k]] += 1.0 - frac
    W[rows, order[k + 1]] += frac
    return W


def tail_root(tie, points_uv, label: str) -> np.ndarray:
    """(3,) the root of a tail stroke: its first point on the tie's sagittal slice (x of the
    tie), within the tie's radius of the centre.  StrokeError when it starts far from the tie."""
    uv0 = np.asarray(points_uv, dtype=np.float64)[0]
    c = tie.center_m
    off = np.array([0.0, uv0[1] - c[1], uv0[0] - c[2]])
    d = float(np.linalg.norm(off))
    if d > TAIL_START_RADII * tie.radius_m:
        raise StrokeError(
            f"{label} belongs to the tail of tie {tie.stroke_id} but starts {100 * d:.1f} cm from "
            f"the tie's centre (its radius is {100 * tie.radius_m:.1f} cm): start tail strokes "
            f"at the tie")
    if d > tie.radius_m:
        off *= tie.radius_m / d
    return c + off


def infer_rooted(stroke, label: str, root_m, direction, obstacles, *, model: str,
                 elements: int, infer=None, overrides: dict | None = None):
    """A stroke read as a strand rooted at ``root_m`` and clamped along ``direction`` (paper
    Section 2): (the inference, its parameters after the user's overrides)."""
    from photohair.sketch import infer_strand

    infer = infer or infer_strand
    try:
        inf = infer(stroke.points, root_direction=direction, root_m=root_m, obstacles=obstacles,
                    model=model, elements=elements)
    except StrokeError as exc:
        raise StrokeError(f"{label}: {exc}") from None
    params = inf.params
    if overrides and overrides.get(stroke.id):
        params = apply_overrides(params, overrides[stroke.id])
    return inf, params


def build_tail(tie, strokes, head, *, guides: int, model: str, elements: int, seed: int = 0,
               tolerance: float | None = 1e-5, overrides: dict | None = None, infer=None,
               obstacles_extra=()) -> Tail:
    """Solve the tail of ``tie`` from its example ``strokes`` (at least one): ``guides`` guides
    on the tie's disc, with ``model`` ("shape" or "paper") and ``elements`` per guide."""
    from photohair.style.clamps import curl_normals, drawn_direction

    dist = head.distance_field
    obstacle = SignedDistanceObstacle.from_field(dist, offset_m=TAIL_OFFSET_M)
    obstacles = [obstacle, *obstacles_extra]
    ex_roots, ex_dirs, ex_params, ex_inferred, ex_reports, ex_curls = [], [], [], [], [], []
    ex_shapes = []
    for st in strokes:
        label = f"strand stroke (id {st.id})"
        root = tail_root(tie, st.points, label)
        flow = drawn_direction(st.points)
        inf, params = infer_rooted(st, label, root, flow, obstacles, model=model,
                                   elements=elements, infer=infer, overrides=overrides)
        ex_roots.append(root)
        ex_dirs.append(flow)
        ex_params.append(params)
        ex_inferred.append(inf.params)
        ex_reports.append(inf.report)
        ex_curls.append(inf.report.curl_normal)
        shape = inf.dense_points_m if inf.dense_points_m is not None else inf.points_m
        ex_shapes.append(resample_by_length(np.asarray(shape)[None], SHAPE_SAMPLES)[0] - root)
    ex_roots, ex_dirs = np.array(ex_roots), np.array(ex_dirs)
    frame = disc_frame(ex_dirs.sum(axis=0))
    disc = sunflower(int(guides))
    roots = tie.center_m + tie.radius_m * (disc[:, :1] * frame[:, 0] + disc[:, 1:] * frame[:, 1])
    ex_across = (ex_roots - tie.center_m) @ frame[:, 0]
    W = rank_weights(ex_across, disc[:, 0])
    params = blend_params(W, ex_params)
    # the fan is lateral: across (what the side view shows) the strokes set the tail's width
    radial = np.sign(disc[:, 1:]) * frame[:, 1]
    rim = np.abs(disc[:, 1:])
    targets = None
    if model == "shape":
        outline = tail_axis([st.points for st in strokes], frame[[2, 1], 0])
        half = target_half_widths(outline, tie.radius_m, getattr(tie, "tail_width_m", None))
        W_edge = rank_weights(ex_across, normalised_across(disc[:, 0]))
        params, dirs, curls, targets = _hold_blended_curves(
            params, W, ex_shapes, ex_roots, roots, rim * TAIL_SPLAY_RAD, radial, dist, obstacles,
            lambda c: fill_outline(c, W_edge, disc[:, 0], outline, half,
                                   WIDTH_FADE_RADII * tie.radius_m))
    else:
        dirs = _unit(W @ ex_dirs)
        dirs = _unit(np.cos(rim * TAIL_SPLAY_RAD) * dirs + np.sin(rim * TAIL_SPLAY_RAD) * radial)
        curls = curl_normals(dirs, W @ np.array(ex_curls))
    all_params = list(params) + list(ex_params)
    all_roots = np.r_[roots, ex_roots]
    all_dirs = np.r_[dirs, ex_dirs]
    all_curls = np.r_[curls, curl_normals(ex_dirs, np.array(ex_curls))]
    n_el = max([elements, *(len(p.rest_curvature) for p in all_params
                            if p.rest_curvature is not None)])
    seeds = np.array([(seed * 100019 + k) % 2 ** 63 for k in range(len(all_params))],
                     dtype=np.int64)
    initial = None
    if targets is not None:  # the guides start at their held shape, the examples natural
        initial = np.stack([resample_profile(q, n_el) for q in targets]
                           + [p.rest_profile(n_el) for p in ex_params])
    res = solve_statics(all_params, all_roots, all_dirs, all_curls, elements=n_el,
                        obstacles=obstacles, seed=seeds, tolerance=tolerance, initial=initial)
    dense = helix_points(res, per_element=2)
    T = len(params)
    examples = tuple(
        ExampleStrand(stroke_id=st.id, params=ex_params[k], report=ex_reports[k],
                      root_m=ex_roots[k], normal=ex_dirs[k], face_id=-1, points_m=dense[T + k])
        for k, st in enumerate(strokes))
    tri = Delaunay(disc).simplices.astype(np.int64)
    return Tail(tie, roots, disc, tri, frame, [d for d in dense[:T]], list(params),
                res.converged[:T].copy(), res.stable[:T].copy(), examples)


def _hold_blended_curves(params, W, ex_shapes, ex_roots, roots, splay_rad, radial,
                         distance_field, obstacles, outline):
    """The shape model's tail guides: the examples' solved (= drawn) 3-D shapes, relative to
    their roots over normalised arc length, blended with the weights in world space (the tail
    strokes leave the tie in different directions, so their material-frame curvatures do not
    blend), fanned by ``splay_rad`` toward ``radial``, moved across the tail by ``outline``
    ((T, n, 3) curves -> the same, filling the tail's side-view outline:
    :func:`photohair.style.tail_outline.fill_outline`), each made its guide's stable
    equilibrium by inverse statics (stiffened where natural hair cannot hold it).  Returns (params, clamp directions, curl normals, target curvatures
    (T, m, 3)) (the solve starts there: the held equilibrium, not another one grown from
    the natural shape)."""
    from photohair.sketch.inverse import MAX_STIFFNESS_FACTOR, STIFFNESS_MARGIN
    from photohair.strand.inverse import inverse_rest_curvature
    from photohair.strand.params import clip_profile
    from photohair.strand.shape import fit_curve

    blended = np.einsum("ge,end->gnd", W, np.stack(ex_shapes))  # (T, n, 3)
    n = blended.shape[1]
    u = np.linspace(0.0, 1.0, n)[None, :, None]
    curves = []
    for g, p in enumerate(params):
        arc = np.linalg.norm(np.diff(blended[g], axis=0), axis=1).sum()
        curve = blended[g] * (p.length_m / max(arc, 1e-9))
        curve = curve + np.sin(splay_rad[g]) * p.length_m * u[0] * radial[g]
        start = W[g] @ ex_roots
        curves.append(start + curve + (roots[g] - start) * np.clip(1.0 - u[0] / ROOT_FADE, 0.0, 1.0))
    out_p, dirs, curls, targets = [], [], [], []
    for g, (p, curve) in enumerate(zip(params, outline(np.stack(curves)))):
        curve[1:] = push_out_of_head(curve[1:], distance_field, TAIL_OFFSET_M)  # a blend may cut the neck
        d = _unit(curve[1] - curve[0])
        side = np.cross(d, [1.0, 0.0, 0.0])
        side = side if np.linalg.norm(side) > 1e-6 else np.cross(d, [0.0, 1.0, 0.0])
        normal = _unit(np.cross(side, d))
        m = len(p.rest_curvature) if p.rest_curvature is not None else 40
        q = fit_curve(curve, d, normal, m).curvatures
        p = p.replace(length_m=float(np.linalg.norm(np.diff(curve, axis=0), axis=1).sum()))
        inv = inverse_rest_curvature(p, roots[g], d, q, normal, obstacles=obstacles)
        # a shape natural hair cannot hold (a bulge held out, a lock splayed sideways) would
        # fall to another equilibrium in the solve: the least stiffer hair holds it, as for
        # the examples (photohair.sketch.inverse.fit_shape; q0 - q* scales as 1 / stiffness)
        scale = 1.0
        if inv.stiffness_factor > 1.0:
            scale = min(STIFFNESS_MARGIN * inv.stiffness_factor, MAX_STIFFNESS_FACTOR)
        out_p.append(p.replace(young_modulus_pa=p.young_modulus_pa * scale,
                               rest_curvature=clip_profile(q + (inv.rest_curvature - q) / scale)))
        dirs.append(d)
        curls.append(normal)
        targets.append(q)
    return out_p, np.array(dirs), np.array(curls), targets


def _barycentric(tri: Delaunay, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and weights (n, 3) of points q (n, 2) in a triangulation; points
    outside its hull take the weights of their nearest point on the hull (so a render strand
    rooted a little outside the tail guides' rim follows the rim's blend there, not one
    guide, which would carry its root's offset from that guide down the whole tail)."""
    s = tri.find_simplex(q)
    verts = np.zeros((len(q), 3), dtype=np.int64)
    w = np.zeros((len(q), 3))
    inside = s >= 0
    T = tri.transform[s[inside]]
    b = np.einsum("nij,nj->ni", T[:, :2], q[inside] - T[:, 2])
    w[inside] = np.c_[b, 1.0 - b.sum(axis=1)]
    verts[inside] = tri.simplices[s[inside]]
    out = ~inside
    if np.any(out):
        e = tri.convex_hull  # (h, 2) vertex ids of the hull's edges
        a, b = tri.points[e[:, 0]], tri.points[e[:, 1]]
        ab = b - a
        f = np.clip(np.einsum("nhd,hd->nh", q[out, None, :] - a[None], ab)
                    / np.maximum(np.einsum("hd,hd->h", ab, ab), 1e-18), 0.0, 1.0)
        d = np.linalg.norm(q[out, None, :] - (a[None] + f[..., None] * ab[None]), axis=2)
        k = np.argmin(d, axis=1)
        fk = f[np.arange(len(k)), k]
        verts[out] = np.stack([e[k, 0], e[k, 1], e[k, 0]], axis=1)
        w[out] = np.stack([1.0 - fk, fk, np.zeros_like(fk)], axis=1)
    return verts, w


def resample_by_length(polylines: np.ndarray, points: int) -> np.ndarray:
    """(n, k, 3) polylines -> (n, points, 3), evenly spaced in arc length."""
    P = np.asarray(polylines, dtype=np.float64)
    seg = np.linalg.norm(np.diff(P, axis=1), axis=2)
    cum = np.concatenate([np.zeros((len(P), 1)), np.cumsum(seg, axis=1)], axis=1)
    total = cum[:, -1:]
    target = np.linspace(0.0, 1.0, points)[None, :] * total
    idx = np.clip(np.array([np.searchsorted(c, t, side="right") - 1
                            for c, t in zip(cum, target)]), 0, P.shape[1] - 2)
    rows = np.arange(len(P))[:, None]
    c0, c1 = cum[rows, idx], cum[rows, idx + 1]
    f = np.where(c1 > c0, (target - c0) / np.where(c1 > c0, c1 - c0, 1.0), 0.0)[..., None]
    return P[rows, idx] * (1.0 - f) + P[rows, idx + 1] * f


def fill_disc(points_uv: np.ndarray) -> np.ndarray:
    """(n, 2) points -> (n, 2) points spread evenly over the unit disc, in the same order along
    both axes: the i-th of the points by the first coordinate goes where the i-th of n evenly
    spread points would (the disc's area to the left of ``a`` is
    ``(a sqrt(1 - a^2) + arcsin a) / pi + 1/2``), and within strips of about sqrt(n) neighbours
    in that order, the second coordinate's order spreads them along the chord.  What a tie does
    to the hair it gathers: wherever in the tie each hair ends, the band packs them all into its
    disc, keeping front in front and left on the left."""
    p = np.asarray(points_uv, dtype=np.float64).reshape(-1, 2)
    n = len(p)
    out = np.zeros((n, 2))
    if n == 0:
        return out
    order = np.argsort(p[:, 0], kind="stable")
    table = np.linspace(-1.0, 1.0, 513)
    area = (table * np.sqrt(1.0 - table ** 2) + np.arcsin(table)) / np.pi + 0.5
    out[order, 0] = np.interp((np.arange(n) + 0.5) / n, area, table)
    for strip in np.array_split(order, max(1, int(round(np.sqrt(n))))):
        o = strip[np.argsort(p[strip, 1], kind="stable")]
        v = (np.arange(len(o)) + 0.5) / len(o)
        out[o, 1] = (2.0 * v - 1.0) * np.sqrt(np.maximum(1.0 - out[o, 0] ** 2, 0.0))
    return out


def tail_shapes(tail: Tail, arrival_m: np.ndarray, points: int, *, seed: int = 0,
                variation: float = 0.05) -> np.ndarray:
    """(n, points, 3): the tails of the render strands arriving at the tie at ``arrival_m``
    (n, 3).  The tie packs the hair it gathers into its disc: the arrival points (all on the
    side the hair comes from, within the held radius) are spread over the whole disc in their
    order (:func:`fill_disc`), so the render strands fill the bundle the tail guides span, as
    the tail strokes drew it; each is rooted at its place on the disc and follows the
    barycentric blend of the tail guides there (a root beyond the guides' rim joins the rim's
    blend as the bundle fans out below the tie), with a small lateral wander to the tip."""
    guides = resample_by_length(np.stack([cut_polyline(g, p.length_m) for g, p in
                                          zip(tail.guides, tail.params)]), points)
    c = tail.tie.center_m
    rel = RENDER_DISC_FRACTION * fill_disc((np.asarray(arrival_m) - c) @ tail.frame[:, :2])
    tri = Delaunay(tail.disc_uv)
    verts, w = _barycentric(tri, rel)
    root = c + tail.tie.radius_m * (rel[:, :1] * tail.frame[:, 0] + rel[:, 1:] * tail.frame[:, 1])
    # the root's offset from the blend of the guides' roots (0 inside the rim) fades out
    off = root - np.einsum("nk,nkd->nd", w, tail.roots_m[verts])
    length = float(np.mean([p.length_m for p in tail.params]))
    x = np.clip(np.linspace(0.0, length, points) / (WIDTH_FADE_RADII * tail.tie.radius_m),
                0.0, 1.0)
    keep = (1.0 - x * x * (3.0 - 2.0 * x))[None, :, None]
    shape = np.einsum("nk,nkmd->nmd", w, guides[verts]) + keep * off[:, None, :]
    if variation > 0:
        rng = np.random.default_rng(seed)
        u = np.linspace(0.0, 1.0, points)[None, :, None]
        amp = variation * 2.0 * tail.tie.radius_m
        phase = rng.uniform(0, 2 * np.pi, (len(shape), 1, 3))
        freq = rng.uniform(0.25, 0.75, (len(shape), 1, 3))
        shape = shape + amp * u * np.sin(2 * np.pi * freq * u + phase)
    return shape


def band_shapes(center_m: np.ndarray, axis: np.ndarray, radius_m: float, n: int, points: int,
                *, width_m: float = BAND_WIDTH_M, turns: float = BAND_TURNS,
                seed: int = 0) -> np.ndarray:
    """(n, points, 3): the band of a tie, as a hairdresser hides the elastic: a lock wrapped
    round the gathered hair.  Each strand winds ``turns`` times round ``axis`` (the tail's
    direction) through ``center_m`` at ``radius_m`` (a little more per layer), over a band
    ``width_m`` wide centred on the tie, each at its own start angle and height."""
    rng = np.random.default_rng(seed)
    a = _unit(axis)
    u = np.cross(a, [1.0, 0.0, 0.0])
    u = _unit(u if np.linalg.norm(u) > 1e-6 else np.cross(a, [0.0, 1.0, 0.0]))
    v = np.cross(a, u)
    t = np.linspace(0.0, 1.0, points)[None, :]
    angle = rng.uniform(0.0, 2.0 * np.pi, (n, 1)) + 2.0 * np.pi * turns * t
    height = width_m * (rng.uniform(-0.4, 0.4, (n, 1)) + 0.15 * (t - 0.5))
    r = radius_m * (1.0 + 0.08 * rng.random((n, 1)))
    ring = (r * np.cos(angle))[..., None] * u + (r * np.sin(angle))[..., None] * v
    return np.asarray(center_m)[None, None, :] + ring + height[..., None] * a


def cut_polyline(polyline: np.ndarray, length_m: float) -> np.ndarray:
    """The first ``length_m`` of a polyline (n, 3), resampled to n points."""
    seg = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.linspace(0.0, min(length_m, cum[-1]), len(polyline))
    return np.stack([np.interp(s, cum, polyline[:, k]) for k in range(3)], axis=1)


def continue_strands(scalp_part: np.ndarray, tail_part: np.ndarray, points: int) -> np.ndarray:
    """(n, points, 3): each scalp part (n, a, 3), ending at the tie, joined to its tail part
    (n, b, 3), starting on the tie's disc, resampled evenly in arc length."""
    return resample_by_length(np.concatenate([scalp_part, tail_part], axis=1), points)


__all__ = ["Tail", "build_tail", "tail_shapes", "continue_strands", "disc_frame", "sunflower",
           "rank_weights", "fill_disc", "band_shapes", "tail_root", "resample_by_length", "cut_polyline", "infer_rooted"]
