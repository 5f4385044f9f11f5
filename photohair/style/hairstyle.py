"""The full head of hair (paper Section 3): the Hairstyle type and the plain build.

``build_loose`` (what :func:`photohair.style.build_hairstyle` runs for a project without ties
or braids, and :mod:`photohair.style.updo` for the loose hair of one with them) runs the
paper's steps in order: the scalp from the hairline (3.2), evenly spread guide roots (3.3), each
example stroke's parameters (Section 2) distributed over the guides (3.4), the clamp directions
of all roots (the root tilt, the sketched direction strokes and the partings of issue 16:
photohair.style.directions, photohair.style.partings), the hull offsets and cuts from the volume
and cut strokes and the push-back sphere (3.5), all guides solved physically with the head as
an obstacle, cut guides solved again at their new length, and thousands of render strands
interpolated from the guides (not across a parting).  ``progress(stage, fraction)`` lets the
app and the CLI show progress.
"""

from __future__ import annotations

import time
import zlib
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from photohair.errors import ScalpError, StrokeError
from photohair.head import Head, spread_roots
from photohair.head.body import body_for_head, collision_field
from photohair.head.roots import Roots
from photohair.head.scalp import Scalp
from photohair.strand import SignedDistanceObstacle, SphereObstacle, helix_points, solve_statics
from photohair.strand.params import resample_profile
from photohair.style.clamps import curl_normals, drawn_direction
from photohair.style.directions import clamp_directions
from photohair.style.examples import ExampleStrand, apply_overrides, locate_root
from photohair.style.project_head import hair_colour, load_project_head, project_scalp
from photohair.style.shape_model import (SHAPE_MIN_TILT_DEG, cut_params, example_points,
                                         hold_blended_shapes, shape_feedback, shape_nodes,
                                         stiffen_until_held)
from photohair.style.interpolate import blend_params, interpolation_weights
from photohair.style.partings import parting_lines
from photohair.style.strands import interpolate_strands, resample_polylines
from photohair.sketch.lift import HULL_CLEARANCE_M
from photohair.style.volume import (BASE_OFFSET_M, DEFAULT_MAX_OFFSET_M, MIN_CUT_LENGTH_M,
                                    all_cut_segments, clip_at_crossings, cut_plane, distance_to_segments,
                                    drawn_clearance, example_hull_ratio, first_crossing_lengths,
                                    hull_offsets, max_offset_from_volume)

#: Points per guide and render strand in the output polylines.
POINTS_PER_STRAND = 32
#: The shape model keeps the drawn waves and curls, which 32 points cut corners on.
SHAPE_POINTS_PER_STRAND = 64
#: Solver tolerance for guides: tips within ~0.2 mm of the tight solve, half the iterations.
GUIDE_TOLERANCE = 1e-5
#: Rounds of cut-and-re-solve before what still crosses a cut is trimmed geometrically.
CUT_ROUNDS = 3

Progress = Callable[[str, float], None]


@dataclass(frozen=True, eq=False)
class Hairstyle:
    """A solved head of hair.

    Attributes
    ----------
    head : Head
    scalp : Scalp
    roots : Roots
        Guide roots on the scalp, with their triangulation.
    guide_params : tuple of StrandParams
        Parameters of each guide (after cutting: the cut length).
    guides_m : (G, m, 3) ndarray
        Guide polylines, metres, root first, m = POINTS_PER_STRAND (SHAPE_POINTS_PER_STRAND
        in the shape model).
    guide_converged : (G,) bool ndarray
    guide_stable : (G,) bool ndarray
        Converged and confirmed a minimum by the solver's Hessian check.
    hull_offsets_m : (G,) ndarray
        Collision offset of each guide (Section 3.5.1).
    cut : (G,) bool ndarray
        Which guides a volume or cut stroke trimmed.
    strands_m : (N, m, 3) ndarray
        Render strands, metres.
    strand_widths_m : (N,) ndarray
        Render-strand widths (diameters), metres.
    colour : (3,) tuple
        Base hair colour, sRGB 0..1.
    examples : tuple of ExampleStrand
        The user's example strands, solved on the head.
    max_offset_m : float
        The layered hulls' maximum offset.
    timings : dict
        Seconds per stage.
    updo : photohair.style.updo.Updo or None
        The ties, tails and braids of a tied or braided style (issue 16), else None.
    body : photohair.head.body.Body or None
        The body the strands rest on (and that hides hair in a comparison render), or None.
    """

    head: Head
    scalp: Scalp
    roots: Roots
    guide_params: tuple
    guides_m: np.ndarray
    guide_converged: np.ndarray
    guide_stable: np.ndarray
    hull_offsets_m: np.ndarray
    cut: np.ndarray
    strands_m: np.ndarray
    strand_widths_m: np.ndarray
    colour: tuple
    examples: tuple
    max_offset_m: float
    timings: dict = field(default_factory=dict)
    updo: object = None
    body: object = None

    def summary(self) -> dict:
        """JSON-able numbers about the build (what the CLI writes as summary.json)."""
        lengths = np.array([p.length_m for p in self.guide_params])
        curv = np.array([p.curvature_per_m for p in self.guide_params])
        return {
            "guides": int(len(self.guide_params)),
            "guides_converged": int(self.guide_converged.sum()),
            "guides_stable": int(self.guide_stable.sum()),
            "guides_cut": int(self.cut.sum()),
            # per guide, in root order: honest flags (converged = the solver's gradient test
            # after at least one step; stable = converged and no negative Hessian curvature)
            "guide_converged": [bool(c) for c in self.guide_converged],
            "guide_stable": [bool(c) for c in self.guide_stable],
            "strands": int(len(self.strands_m)),
            "points_per_strand": int(self.guides_m.shape[1]),
            "scalp_area_m2": float(self.scalp.interior_area_m2),
            "root_spacing_cv": float(self.roots.spacing_cv),
            "max_hull_offset_m": float(self.max_offset_m),
            "guide_length_m": {"min": float(lengths.min()), "max": float(lengths.max()),
                               "mean": float(lengths.mean())},
            "guide_curvature_per_m": {"min": float(curv.min()), "max": float(curv.max())},
            "colour_srgb": [float(c) for c in self.colour],
            "examples": [
                {"stroke_id": e.stroke_id, "root_m": e.root_m.tolist(),
                 "params": {k: float(getattr(e.params, k)) for k in (
                     "length_m", "curvature_per_m", "ellipticity", "young_modulus_pa",
                     "density_kg_m3", "radius_m", "poisson_ratio")},
                 "fit": getattr(e.report, "fit_method", None),
                 "straight": bool(getattr(e.report, "straight", False)),
                 **shape_feedback(e.report)}
                for e in self.examples],
            "timings_s": {k: float(v) for k, v in self.timings.items()},
            **({} if self.updo is None else self.updo.summary()),
        }


def _noop(stage: str, fraction: float) -> None:
    return None


def root_seeds(seed: int, roots_m: np.ndarray) -> np.ndarray:
    """(S,) int64 solver seeds, one per strand, from the project seed and the root position
    (to the micrometre): a guide rooted where an example is gets the example's seed, so the
    same strand settles the same way.  Python ints reduced mod 2**63 (int64 overflowed for
    seeds > ~9.2e13)."""
    keys = np.round(np.asarray(roots_m, dtype=np.float64) * 1e6).astype(np.int64)
    return np.array([(int(seed) * 100003 + zlib.crc32(k.tobytes())) % 2 ** 63 for k in keys],
                    dtype=np.int64)


def build_loose(project, *, head: Head | None = None, progress: Progress | None = None,
                scalp: Scalp | None = None, overrides: dict | None = None,
                infer: Callable | None = None, held: Callable | None = None) -> Hairstyle:
    """Build the full head of hair of a project without ties or braids (paper Section 3).

    :func:`photohair.style.build_hairstyle` calls it for such a project, and
    :func:`photohair.style.updo.build_updo` for the loose hair of a tied or braided one; the
    parameters and errors are :func:`~photohair.style.build_hairstyle`'s, and

    held : callable(roots_m (G, 3)) -> (G,) bool, optional
        The guides another stage solves (a tied build's: those its ties hold).  They get
        their blended parameters (stiffness, density, curl) but are not shaped, solved or cut
        here: their polylines are their clamp lines and their flags False until that stage
        replaces them.
    """
    progress = progress or _noop
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    settings = project.settings

    t = time.perf_counter()
    progress("head", 0.0)
    head = head if head is not None else load_project_head(project)
    dist = head.distance_field
    body = body_for_head(head, project.body)
    collider = collision_field(head, body)  # the strands rest on the head and the body
    timings["head_s"] = time.perf_counter() - t

    t = time.perf_counter()
    progress("scalp", 0.05)
    if project.hairline is None:
        raise ScalpError("the project has no hairline stroke: draw the hairline first "
                         "(hairline mode)")
    if scalp is None:
        scalp = project_scalp(head, project.hairline.points)
    roots = spread_roots(head, scalp, settings.guides, seed=settings.seed)
    partings = parting_lines(head, scalp, project.partings)
    free = (np.ones(len(roots.positions_m), dtype=bool) if held is None
            else ~np.asarray(held(roots.positions_m), dtype=bool))
    F = np.nonzero(free)[0]  # the guides solved here
    timings["scalp_roots_s"] = time.perf_counter() - t

    # --- volume, cut and push-back sphere (Section 3.5) --------------------------------
    t = time.perf_counter()
    scalp_low_v = float(scalp.contour_m[:, 1].min())
    volume = project.volume
    max_offset = (DEFAULT_MAX_OFFSET_M if volume is None else
                  max_offset_from_volume(dist, volume.points, scalp_low_v))
    cut_segments = all_cut_segments(None if volume is None else volume.points,
                                    [c.points for c in project.cut_strokes], scalp_low_v)
    plane = cut_plane(project, head)  # the side view, or a turned photo's view of the head
    layer_range = (float(roots.positions_m[:, 1].min()), float(roots.positions_m[:, 1].max()))
    offsets = hull_offsets(roots.positions_m[:, 1], max_offset, layer_range)
    obstacles_extra = []
    sphere = project.face_sphere
    if sphere is not None and sphere.enabled:
        obstacles_extra.append(SphereObstacle(np.array(sphere.center_m), sphere.radius_m))
    timings["volume_s"] = time.perf_counter() - t

    # --- examples: roots on the scalp and inferred parameters (Section 2) -------------
    # each example is fitted as it will hang: on the head, in its hull layer, clamped as the
    # guides are (photohair.style.directions: the root tilt, direction strokes, partings)
    t = time.perf_counter()
    progress("examples", 0.15)
    strokes = project.strand_strokes
    if not strokes:
        raise StrokeError("the project has no strand stroke: draw at least one example strand "
                          "starting on the scalp")
    from photohair.sketch import infer_strand, plan_strand

    infer_strand = infer or infer_strand
    plan_strand = getattr(infer, "plan", plan_strand)
    shape = settings.strand_model == "shape"

    labels = [f"strand stroke {i + 1} (id {st.id})" for i, st in enumerate(strokes)]
    located = [locate_root(head, scalp, st.points, label) for st, label in zip(strokes, labels)]
    ex_roots = np.array([r for r, _, _ in located])
    ex_normals = np.array([n for _, n, _ in located])
    ex_faces = [f for _, _, f in located]
    ex_flows = np.array([drawn_direction(st.points) for st in strokes])
    weights = interpolation_weights(ex_roots[:, [2, 1]], roots.positions_m[:, [2, 1]])
    guide_dirs, ex_dirs = clamp_directions(
        head, roots, ex_roots, ex_normals, ex_flows, weights,
        tilt_rad=np.deg2rad(settings.root_tilt_deg),
        min_tilt_rad=np.deg2rad(SHAPE_MIN_TILT_DEG) if shape else 0.0,
        direction_strokes=project.direction_strokes, partings=partings)
    tilt = float(np.arccos(np.clip(np.min(np.r_[
        np.sum(guide_dirs * roots.normals, axis=1), np.sum(ex_dirs * ex_normals, axis=1)]),
        -1.0, 1.0)))
    hull_ramp = min(0.8, 0.9 * float(np.cos(tilt)))  # tilted roots start clear of their hull

    ex_offsets = hull_offsets(ex_roots[:, 1], max_offset, layer_range)
    if shape and project.photo is None:  # the drawing is where the user wants the hair (the
        # paper's Figure 4): an example's hull is at most its stroke's clearance from the
        # head, and the guides keep the examples' fractions of their layers' offsets, blended
        # (photohair.style.volume).  Strokes traced over a photo follow the hair's flow
        # anywhere inside its silhouette, and the traced volume is its measured outline: there
        # the volume's layers stand
        cap = np.array([drawn_clearance(dist, st.points, r, hull_ramp, HULL_CLEARANCE_M)
                        for st, r in zip(strokes, ex_roots)])
        layers = ex_offsets
        ex_offsets = np.minimum(layers, np.maximum(cap, BASE_OFFSET_M))
        ratio = example_hull_ratio(ex_offsets / layers, weights)
        offsets = np.maximum(offsets * ratio, np.minimum(offsets, BASE_OFFSET_M))
    ex_params, ex_reports = [], []
    ex_curls, ex_obstacles, ex_inferred, ex_dense = [], [], [], []
    # the examples' inverse statics (and the guides' laying and holding below) on the head's
    # hulls: a strand held to a drawing the body is in the way of, laid weightless against the
    # body, leaves it in a straight line sideways and is held so (a flare over the shoulders);
    # the statics drape what the head holds over the body
    for i, st in enumerate(strokes):
        offset = float(ex_offsets[i])
        obstacles = [SignedDistanceObstacle.from_field(dist, offset_m=offset, ramp=hull_ramp)]
        ex_obstacles.append(obstacles + obstacles_extra)
    plans, elements = [{}] * len(strokes), settings.elements
    if shape:  # one resolution for every profile: the finest any example's drawing asks
        plans = []
        for i, st in enumerate(strokes):
            try:
                plans.append({"plan": plan_strand(st.points, root_direction=ex_dirs[i],
                                                  root_m=ex_roots[i],
                                                  obstacles=ex_obstacles[i])})
            except StrokeError as exc:
                raise StrokeError(f"{labels[i]}: {exc}") from None
        elements = max(p["plan"].elements for p in plans)
    for i, st in enumerate(strokes):
        try:
            inference = infer_strand(st.points, root_direction=ex_dirs[i], root_m=ex_roots[i],
                                     obstacles=ex_obstacles[i], model=settings.strand_model,
                                     elements=elements, **plans[i])
        except StrokeError as exc:
            raise StrokeError(f"{labels[i]}: {exc}") from None
        params = inference.params
        ex_inferred.append(params)
        if overrides and overrides.get(st.id):
            try:
                params = apply_overrides(params, overrides[st.id])
            except (TypeError, ValueError) as exc:
                raise StrokeError(f"{labels[i]}: bad parameter override: {exc}") from None
        ex_params.append(params)
        ex_curls.append(inference.report.curl_normal)
        ex_reports.append(inference.report)
        ex_dense.append(inference.dense_points_m)
    timings["examples_s"] = time.perf_counter() - t

    # --- guide parameters (Section 3.4) ------------------------------------------------
    t = time.perf_counter()
    progress("parameters", 0.25)
    guide_params = blend_params(weights, ex_params)
    G = len(guide_params)
    seeds = root_seeds(settings.seed, np.r_[roots.positions_m, ex_roots])
    # the shape model's profiles set the resolution (their curls would average out on fewer)
    # (the examples' own resolution: at another one a guide rooted where an example is would
    # hold a resampled profile, not the example's)
    n_el = settings.elements
    profiles = [len(p.rest_curvature) for p in ex_params if p.rest_curvature is not None]
    if shape and profiles:
        n_el = max(profiles)

    def solve(params, roots_m, dirs, curls, offs, sds, gravity=(0.0, -9.81, 0.0), initial=None,
              check=True, field=collider):
        obstacles = [SignedDistanceObstacle.from_field(field, offset_m=offs, ramp=hull_ramp)]
        obstacles += obstacles_extra
        return solve_statics(params, roots_m, dirs, curls, elements=n_el, gravity=gravity,
                             obstacles=obstacles, seed=sds, tolerance=GUIDE_TOLERANCE,
                             initial=initial, check_stability=check)

    guide_curls = curl_normals(guide_dirs, weights @ np.array(ex_curls))
    laid = np.zeros((0, n_el, 3))
    if shape and len(F):
        def lay_on_head(params, curls):  # the blended shapes, weightless, on the head's hulls
            return solve(params, roots.positions_m[F], guide_dirs[F], curls, offsets[F],
                         seeds[F], gravity=(0.0, 0.0, 0.0), check=False, field=dist).curvatures

        held_params, held_curls, laid = hold_blended_shapes(
            [guide_params[i] for i in F], weights[F], ex_params, ex_reports, ex_inferred,
            ex_roots, ex_normals, ex_dirs, np.array(ex_curls), roots.positions_m[F],
            roots.normals[F], guide_dirs[F], lay_on_head,
            [SignedDistanceObstacle.from_field(dist, offset_m=offsets[F], ramp=hull_ramp),
             *obstacles_extra])
        for j, i in enumerate(F):
            guide_params[i] = held_params[j]
        guide_curls[F] = held_curls
    if shape and len(F) < G:  # held guides: the shape model's stiffness blend (geometric)
        e = np.exp(weights[~free] @ np.log([p.young_modulus_pa for p in ex_params]))
        for j, i in enumerate(np.nonzero(~free)[0]):
            guide_params[i] = guide_params[i].replace(young_modulus_pa=float(e[j]))
    timings["parameters_s"] = time.perf_counter() - t

    # --- physics: guides and examples in one batch ---------------------------------------
    t = time.perf_counter()
    progress("solve guides", 0.3)
    solved = np.r_[F, G + np.arange(len(strokes))]  # free guides and examples, in one batch
    all_params = list(guide_params) + list(ex_params)
    all_roots = np.r_[roots.positions_m, ex_roots]
    all_dirs = np.r_[guide_dirs, ex_dirs]
    all_curls = np.r_[guide_curls, curl_normals(ex_dirs, np.array(ex_curls))]
    all_offsets = np.r_[offsets, ex_offsets]
    initial = None
    if shape:  # the shape model's strands start at the shapes they hold (the equilibrium
        # nearest it, checked as from the natural shape; from there a guide of marginal
        # stiffness could settle on another one than its example did)
        initial = np.concatenate([laid, [p.rest_profile(n_el) if r.target_curvature is None
                                         else resample_profile(np.asarray(r.target_curvature),
                                                               n_el)
                                         for p, r in zip(ex_params, ex_reports)]])
    res = solve([all_params[i] for i in solved], all_roots[solved], all_dirs[solved],
                all_curls[solved], all_offsets[solved], seeds[solved], initial=initial)
    if shape and len(F):  # guides that slid off the shapes they hold: stiffer, as an example
        # would be (not those the stiffness slider softened: they are meant to sag)
        softened = [bool(overrides and "young_modulus_pa" in overrides.get(st.id, {}))
                    for st in strokes]

        def resolve_guides(idx, params):  # idx: rows of F
            k = F[idx]
            return solve(params, roots.positions_m[k], guide_dirs[k], guide_curls[k],
                         offsets[k], seeds[k], initial=laid[idx])

        held_params, res = stiffen_until_held(
            [guide_params[i] for i in F], laid, res,
            shape_nodes([guide_params[i] for i in F], roots.positions_m[F], guide_dirs[F],
                        guide_curls[F], laid),
            resolve_guides, free=weights[F][:, softened].sum(axis=1) < 1e-9)
        for j, i in enumerate(F):
            guide_params[i] = held_params[j]
        all_params = list(guide_params) + list(ex_params)
    lengths = np.array([p.length_m for p in all_params])
    # held guides: their clamp lines, unsolved (the stage that holds them replaces them)
    s_arc = np.linspace(0.0, 1.0, 2 * n_el + 1)[None, :, None]
    dense = all_roots[:, None] + s_arc * (lengths[:, None, None] * all_dirs[:, None])
    dense[solved] = helix_points(res, per_element=2)
    curvatures = np.zeros((len(all_params), n_el, 3))
    curvatures[solved] = res.curvatures
    converged = np.zeros(len(all_params), dtype=bool)
    stable = np.zeros(len(all_params), dtype=bool)
    converged[solved], stable[solved] = res.converged, res.stable
    timings["solve_s"] = time.perf_counter() - t

    # --- cutting: trim the guides crossing a cut, solve them again at the new length ----
    # a guide re-solved shorter hangs differently and may cross again: cut it again (a few
    # rounds), then trim what still crosses geometrically, so that the cut holds
    t = time.perf_counter()
    progress("cut", 0.7)
    cut = np.zeros(G, dtype=bool)
    full_len = lengths[:G].copy()
    full_params = list(guide_params)  # a cut keeps the part of the rest profile that remains

    def resolve(idx, new_len):
        new_params, start = cut_params([full_params[i] for i in idx], new_len,
                                       curvatures[idx], roots.positions_m[idx],
                                       guide_dirs[idx], guide_curls[idx], shape)
        r2 = solve(new_params, roots.positions_m[idx], guide_dirs[idx], guide_curls[idx],
                   offsets[idx], seeds[idx], initial=start if shape else None)
        dense[idx] = helix_points(r2, per_element=2)
        for j, i in enumerate(idx):
            guide_params[i] = new_params[j]
        lengths[idx] = new_len
        converged[idx] = r2.converged
        stable[idx] = r2.stable

    todo = F
    for _round in range(CUT_ROUNDS if len(cut_segments) else 0):
        at = first_crossing_lengths(dense[todo], cut_segments, plane)
        hit = np.isfinite(at) & (at < lengths[todo] - 1e-4)
        if not np.any(hit):
            break
        idx = todo[hit]
        resolve(idx, np.maximum(at[hit], MIN_CUT_LENGTH_M))
        cut[idx] = True
        todo = idx
        if _round == 0:
            # a shorter strand is lighter and springs up, ending short of the line: give
            # back the gap (tip to the cut line) once, the crossing rounds trim any excess
            gap = distance_to_segments(dense[idx, -1] @ plane.T, cut_segments)
            longer = np.minimum(lengths[idx] + gap, full_len[idx])
            more = longer > lengths[idx] + 1e-3
            if np.any(more):
                resolve(idx[more], longer[more])
    timings["cut_s"] = time.perf_counter() - t

    # --- resample, examples, render strands ----------------------------------------------
    t = time.perf_counter()
    progress("render strands", 0.8)
    polylines = [np.asarray(d) for d in dense]
    guides_m = resample_polylines(polylines[:G], lengths[:G],
                                  SHAPE_POINTS_PER_STRAND if shape else POINTS_PER_STRAND)
    if len(cut_segments):
        trimmed = np.zeros(G, dtype=bool)
        guides_m[F], trimmed[F] = clip_at_crossings(guides_m[F], cut_segments, plane=plane)
        cut |= trimmed
        trimmed_len = np.linalg.norm(np.diff(guides_m, axis=1), axis=2).sum(axis=1)
        for i in np.nonzero(trimmed)[0]:
            guide_params[i] = full_params[i].truncated(float(trimmed_len[i]))
    examples = tuple(
        ExampleStrand(stroke_id=st.id, params=ex_params[k], report=ex_reports[k],
                      root_m=ex_roots[k], normal=ex_dirs[k], face_id=ex_faces[k],
                      points_m=example_points(polylines[G + k], ex_dense[k], shape,
                                               bool(overrides and overrides.get(st.id))))
        for k, st in enumerate(strokes))
    strands = interpolate_strands(guides_m, roots.positions_m, roots.triangles,
                                  settings.strands, distance_field=collider, seed=settings.seed,
                                  variation=settings.variation, clumping=settings.clumping,
                                  partings=partings if partings else None)
    if len(cut_segments):  # blended strands can cross where no guide does
        strands, _ = clip_at_crossings(strands, cut_segments, plane=plane)
    widths = np.full(len(strands), settings.strand_width_m)
    timings["strands_s"] = time.perf_counter() - t
    timings["total_s"] = time.perf_counter() - t_all
    progress("done", 1.0)
    return Hairstyle(head=head, scalp=scalp, roots=roots, guide_params=tuple(guide_params),
                     guides_m=guides_m, guide_converged=converged[:G],
                     guide_stable=stable[:G], hull_offsets_m=offsets,
                     cut=cut, strands_m=strands, strand_widths_m=widths,
                     colour=hair_colour(project), examples=examples, max_offset_m=max_offset,
                     timings=timings, body=body)


__all__ = ["Hairstyle", "build_loose", "hair_colour", "load_project_head", "project_scalp"]
