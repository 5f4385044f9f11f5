"""The full head of hair (paper Section 3): Project -> Hairstyle.

``build_hairstyle`` runs the paper's steps in order: the scalp from the hairline (3.2), evenly
spread guide roots (3.3), each example stroke's parameters (Section 2) distributed over the guides
(3.4), the clamp directions of all roots (the root tilt, the sketched direction strokes and the
partings of issue 16: photohair.style.directions, photohair.style.partings), the hull offsets and
cuts from the volume and cut strokes and the push-back sphere (3.5), all guides solved physically
with the head as an obstacle, cut guides solved again at their new length, and thousands of render
strands interpolated from the guides (not across a parting).  The app and the CLI call
this same function; ``progress(stage, fraction)`` lets both show progress.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from photohair.errors import ProjectFileError, ScalpError, StrokeError
from photohair.head import Head, load_head, scalp_from_hairline, spread_roots
from photohair.head.roots import Roots
from photohair.head.scalp import Scalp
from photohair.strand import SignedDistanceObstacle, SphereObstacle, helix_points, solve_statics
from photohair.strand.params import NATURAL_YOUNG_MODULUS_PA, clip_profile, resample_profile
from photohair.strand.statics import default_normals
from photohair.style.directions import clamp_directions
from photohair.style.examples import ExampleStrand, apply_overrides, locate_root, scale_curl
from photohair.style.interpolate import blend_params, interpolation_weights
from photohair.style.partings import parting_lines
from photohair.style.strands import interpolate_strands, resample_polylines
from photohair.style.volume import (DEFAULT_MAX_OFFSET_M, MIN_CUT_LENGTH_M,
                                    clip_at_crossings, cutting_segments_from_volume,
                                    distance_to_segments,
                                    first_crossing_lengths,
                                    hull_offsets, max_offset_from_volume, stroke_segments)

#: The shape model clamps each root at least this far from the normal toward the drawn flow
#: (20 degrees above the scalp): a clamp along the normal under a stroke drawn along the head
#: asks the first centimetre for a hairpin the forward solve does not follow.
SHAPE_MIN_TILT_DEG = 70.0
#: Largest stiffness (times natural hair's) a guide of the shape model takes from its examples:
#: a shape held by a stiffer strand at one root sticks out rigidly from another.
GUIDE_MAX_STIFFNESS = 1.0
#: Points per guide and render strand in the output polylines.
POINTS_PER_STRAND = 32
#: The shape model keeps the drawn waves and curls, which 32 points cut corners on.
SHAPE_POINTS_PER_STRAND = 64
#: Solver tolerance for guides: tips within ~0.2 mm of the tight solve, half the iterations.
GUIDE_TOLERANCE = 1e-5
#: Rounds of cut-and-re-solve before what still crosses a cut is trimmed geometrically.
CUT_ROUNDS = 3
#: Default hair colour (sRGB 0..1): a medium brown.
DEFAULT_HAIR_COLOUR = (0.36, 0.23, 0.14)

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
                 **_shape_feedback(e.report)}
                for e in self.examples],
            "timings_s": {k: float(v) for k, v in self.timings.items()},
            **({} if self.updo is None else self.updo.summary()),
        }


def _shape_feedback(report) -> dict:
    """The shape model's numbers of one example (absent in the paper model)."""
    if getattr(report, "strand_model", "paper") != "shape":
        return {"strand_model": "paper"}
    keys = ("shape_error", "stiffness_factor", "stable", "max_rest_change_per_m",
            "contact_force_n", "parametric_curvature_per_m", "parametric_young_modulus_pa",
            "parametric_residual", "elements")
    out = {"strand_model": "shape"}
    for k in keys:
        v = getattr(report, k, None)
        out[k] = None if v is None else (bool(v) if isinstance(v, bool) else float(v))
    return out


def _hold_blended_shapes(guide_params, weights, ex_params, ex_reports, ex_inferred, roots_m,
                         dirs, curls):
    """The shape model's guides: the examples' drawn shapes (their q*, in the material frame
    over normalised arc length, the curl slider applied) blended with the interpolation
    weights, each made the equilibrium of its guide, at its own root, clamp and weight, by
    inverse statics.  (Blending the examples' rest curvatures instead would carry each
    example's compensation of its own weight and orientation to roots where it is wrong.)"""
    from photohair.strand.inverse import inverse_rest_curvature

    m = len(guide_params[0].rest_curvature)
    targets = []
    for p, rep, inferred in zip(ex_params, ex_reports, ex_inferred):
        q = getattr(rep, "target_curvature", None)
        q = p.rest_profile(m) if q is None else resample_profile(np.asarray(q), m)
        if p.curvature_per_m != inferred.curvature_per_m:  # the curl slider
            q = scale_curl(q, inferred.curvature_per_m, p.curvature_per_m)
        targets.append(q)
    blended = np.einsum("ge,emc->gmc", np.asarray(weights), np.stack(targets))
    out = []
    for g, p in enumerate(guide_params):
        p = p.replace(young_modulus_pa=min(p.young_modulus_pa,
                                           GUIDE_MAX_STIFFNESS * NATURAL_YOUNG_MODULUS_PA))
        inv = inverse_rest_curvature(p, roots_m[g], dirs[g], blended[g], curls[g],
                                     check_stability=False)
        out.append(p.replace(rest_curvature=clip_profile(inv.rest_curvature)))
    return out


def _example_points(batch, inferred, shape: bool, overridden: bool):
    """An example's strand: in the shape model the one its inference solved (same parameters,
    clamp and hull, solved at the inference's tolerance and seed, so what the user saw while
    drawing), unless sliders changed it; else the batch's."""
    return inferred if shape and not overridden and inferred is not None else batch


def _cut_params(params, length_m, curvatures, root, direction, curl, shape):
    """A guide cut to ``length_m``.  The paper model: the same parameters, shorter.  The shape
    model: the part of the solved (uncut) guide that remains is made the equilibrium of the
    shorter, lighter strand by inverse statics, so a cut does not make the hair spring up."""
    cut = params.truncated(length_m)
    if not shape or params.rest_curvature is None or length_m >= params.length_m:
        return cut
    from photohair.strand.inverse import inverse_rest_curvature

    q = np.asarray(curvatures)
    n = len(q)
    u = (length_m / params.length_m) * (np.arange(n) + 0.5) / n
    q_cut = q[np.minimum((u * n).astype(int), n - 1)]
    inv = inverse_rest_curvature(cut, root, direction, q_cut, curl, check_stability=False)
    return cut.replace(rest_curvature=clip_profile(inv.rest_curvature))


def _noop(stage: str, fraction: float) -> None:
    return None


def drawn_direction(points_uv, length_m: float = 0.005) -> np.ndarray:
    """(3,) unit world direction of a stroke's first ``length_m``, on the sagittal plane."""
    p = np.asarray(points_uv, dtype=np.float64)
    d = np.linalg.norm(p - p[0], axis=1)
    j = int(np.argmax(d > length_m)) if np.any(d > length_m) else len(p) - 1
    v = np.array([0.0, p[j, 1] - p[0, 1], p[j, 0] - p[0, 0]])
    n = np.linalg.norm(v)
    return v / n if n > 0 else v


#: Heads and scalps of recent builds, so that repeated builds of one project (the app's
#: updates, benchmarks, reports) skip re-reading the mesh and re-walking the hairline.
_HEADS: "OrderedDict[tuple, Head]" = OrderedDict()
_SCALPS: "OrderedDict[tuple, Scalp]" = OrderedDict()
_CACHE_SIZE = 4


def curl_normals(directions: np.ndarray, curls: np.ndarray) -> np.ndarray:
    """Where each clamped strand's natural curl first turns: ``curls`` (S, 3), e.g. the
    examples' fitted curl sides blended like their parameters, made perpendicular to the clamp
    ``directions`` (S, 3); toward gravity where that leaves (almost) nothing."""
    d = np.asarray(directions, dtype=np.float64)
    n = np.asarray(curls, dtype=np.float64)
    n = n - np.sum(n * d, axis=1, keepdims=True) * d
    norm = np.linalg.norm(n, axis=1)
    out = default_normals(d, np.array([0.0, -9.81, 0.0]))
    ok = norm > 0.2
    out[ok] = n[ok] / norm[ok, None]
    return out


def _remember(cache: OrderedDict, key, make):
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    value = make()
    cache[key] = value
    while len(cache) > _CACHE_SIZE:
        cache.popitem(last=False)
    return value


def load_project_head(project) -> Head:
    """The project's head mesh, loaded and centred (photohair.head.load_head); cached by
    path, size and modification time."""
    path = Path(project.head_mesh)
    if not path.exists():
        raise ProjectFileError(f"$.head.mesh: head mesh file not found: {path}")
    st = path.stat()
    return _remember(_HEADS, (str(path.resolve()), st.st_size, st.st_mtime_ns),
                     lambda: load_head(path))


def project_scalp(head: Head, hairline_uv: np.ndarray) -> Scalp:
    """The scalp of a hairline on a head (Section 3.2), cached by mesh and stroke."""
    uv = np.ascontiguousarray(hairline_uv, dtype=np.float64)
    return _remember(_SCALPS, (head.mesh_hash, uv.tobytes()),
                     lambda: scalp_from_hairline(head, uv))


def hair_colour(project) -> tuple:
    """Base colour: the manual setting, else the photo's sampled colour, else the default."""
    if project.settings.hair_colour is not None:
        return tuple(float(c) for c in project.settings.hair_colour)
    photo = project.photo
    if photo is not None and photo.hair_colour:
        base = photo.hair_colour.get("base") if isinstance(photo.hair_colour, dict) else None
        if base is not None:
            return tuple(float(c) for c in base)
    return DEFAULT_HAIR_COLOUR


def build_hairstyle(project, *, head: Head | None = None, progress: Progress | None = None,
                    scalp: Scalp | None = None, overrides: dict | None = None,
                    infer: Callable | None = None) -> Hairstyle:
    """Build the full head of hair of a project (paper Section 3).

    Parameters
    ----------
    project : photohair.io.Project
        Strokes in side-view metres: one hairline, 1+ strand strokes, optional volume and cut
        strokes; optional face sphere; settings (guides, strands, seed, ...).
    head : Head, optional
        The project's head if already loaded (else loaded from ``project.head_mesh``).
    progress : callable(stage, fraction), optional
    scalp : Scalp, optional
        A scalp already computed from this project's hairline (the app caches it).
    overrides : dict, optional
        ``{stroke_id: {StrandParams field: value}}``: parameters the user set after the
        inference (the app's sliders, "dry/wet, smooth/curly"), applied to those examples.
    infer : callable, optional
        Replaces :func:`photohair.sketch.infer_strand` (same signature), e.g. a memo of it
        when only settings change between builds (``photohair.validate.fit``).

    Raises
    ------
    ScalpError, StrokeError
        With a message naming the stroke and the problem (e.g. a parting off the scalp, a
        direction stroke off the head); nothing is modified.
    """
    from photohair.style.updo import build_updo, has_updo

    if has_updo(project):  # ties and braids (issue 16): the loose hair is built below
        return build_updo(project, head=head, progress=progress, scalp=scalp,
                          overrides=overrides, infer=infer)
    progress = progress or _noop
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    settings = project.settings

    t = time.perf_counter()
    progress("head", 0.0)
    head = head if head is not None else load_project_head(project)
    dist = head.distance_field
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
    timings["scalp_roots_s"] = time.perf_counter() - t

    # --- volume, cut and push-back sphere (Section 3.5) --------------------------------
    t = time.perf_counter()
    scalp_low_v = float(scalp.contour_m[:, 1].min())
    volume = project.volume
    if volume is not None:
        max_offset = max_offset_from_volume(dist, volume.points, scalp_low_v)
        cut_segments = [cutting_segments_from_volume(volume.points, scalp_low_v)]
    else:
        max_offset = DEFAULT_MAX_OFFSET_M
        cut_segments = []
    cut_segments += [stroke_segments(c.points) for c in project.cut_strokes]
    cut_segments = (np.concatenate(cut_segments, axis=0) if cut_segments
                    else np.zeros((0, 2, 2)))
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
    from photohair.sketch import infer_strand

    infer_strand = infer or infer_strand
    shape = settings.strand_model == "shape"

    labels = [f"strand stroke {i + 1} (id {st.id})" for i, st in enumerate(strokes)]
    located = [locate_root(head, scalp, st.points, label) for st, label in zip(strokes, labels)]
    ex_roots = np.array([r for r, _, _ in located])
    ex_faces = [f for _, _, f in located]
    ex_flows = np.array([drawn_direction(st.points) for st in strokes])
    weights = interpolation_weights(ex_roots[:, [2, 1]], roots.positions_m[:, [2, 1]])
    guide_dirs, ex_dirs = clamp_directions(
        head, roots, ex_roots, np.array([n for _, n, _ in located]), ex_flows, weights,
        tilt_rad=np.deg2rad(settings.root_tilt_deg),
        min_tilt_rad=np.deg2rad(SHAPE_MIN_TILT_DEG) if shape else 0.0,
        direction_strokes=project.direction_strokes, partings=partings)
    tilt = float(np.arccos(np.clip(np.min(np.r_[
        np.sum(guide_dirs * roots.normals, axis=1),
        [d @ n for d, (_, n, _) in zip(ex_dirs, located)]]), -1.0, 1.0)))
    hull_ramp = min(0.8, 0.9 * float(np.cos(tilt)))  # tilted roots start clear of their hull

    ex_params, ex_reports, ex_offsets = [], [], []
    ex_curls, ex_obstacles, ex_inferred, ex_dense = [], [], [], []
    for i, st in enumerate(strokes):
        label, root, clamp = labels[i], ex_roots[i], ex_dirs[i]
        offset = float(hull_offsets(np.array([root[1]]), max_offset, layer_range)[0])
        obstacles = [SignedDistanceObstacle.from_field(dist, offset_m=offset, ramp=hull_ramp)]
        obstacles += obstacles_extra
        try:
            inference = infer_strand(st.points, root_direction=clamp, root_m=root,
                                     obstacles=obstacles, model=settings.strand_model,
                                     elements=None if shape else settings.elements)
        except StrokeError as exc:
            raise StrokeError(f"{label}: {exc}") from None
        ex_obstacles.append(obstacles)
        params = inference.params
        ex_inferred.append(params)
        if overrides and overrides.get(st.id):
            try:
                params = apply_overrides(params, overrides[st.id])
            except (TypeError, ValueError) as exc:
                raise StrokeError(f"{label}: bad parameter override: {exc}") from None
        ex_params.append(params)
        ex_curls.append(inference.report.curl_normal)
        ex_reports.append(inference.report)
        ex_dense.append(inference.dense_points_m)
        ex_offsets.append(offset)
    if shape:  # one resolution for every profile: examples solved at another are redone
        n_shape = max(len(p.rest_curvature) for p in ex_params if p.rest_curvature is not None)
        for k, st in enumerate(strokes):
            if ex_params[k].rest_curvature is not None and len(ex_params[k].rest_curvature) \
                    != n_shape:
                inference = infer_strand(st.points, root_direction=ex_dirs[k],
                                         root_m=ex_roots[k], obstacles=ex_obstacles[k],
                                         model="shape", elements=n_shape)
                params = inference.params
                ex_inferred[k] = params
                if overrides and overrides.get(st.id):
                    params = apply_overrides(params, overrides[st.id])
                ex_params[k] = params
                ex_reports[k] = inference.report
                ex_dense[k] = inference.dense_points_m
    ex_offsets = np.array(ex_offsets)
    timings["examples_s"] = time.perf_counter() - t

    # --- guide parameters (Section 3.4) ------------------------------------------------
    t = time.perf_counter()
    progress("parameters", 0.25)
    guide_params = blend_params(weights, ex_params)
    G = len(guide_params)
    guide_curls = curl_normals(guide_dirs, weights @ np.array(ex_curls))
    if shape:
        guide_params = _hold_blended_shapes(guide_params, weights, ex_params, ex_reports,
                                            ex_inferred, roots.positions_m, guide_dirs,
                                            guide_curls)
    timings["parameters_s"] = time.perf_counter() - t

    # --- physics: guides and examples in one batch ---------------------------------------
    t = time.perf_counter()
    progress("solve guides", 0.3)
    all_params = list(guide_params) + list(ex_params)
    all_roots = np.r_[roots.positions_m, ex_roots]
    all_dirs = np.r_[guide_dirs, ex_dirs]
    all_curls = np.r_[guide_curls, curl_normals(ex_dirs, np.array(ex_curls))]
    all_offsets = np.r_[offsets, ex_offsets]
    # per-strand seeds: Python ints reduced mod 2**63 (int64 overflowed for seeds > ~9.2e13)
    seeds = np.array([(settings.seed * 100003 + k) % 2 ** 63 for k in range(len(all_params))],
                     dtype=np.int64)

    def solve(params, roots_m, dirs, curls, offs, sds):
        obstacles = [SignedDistanceObstacle.from_field(dist, offset_m=offs, ramp=hull_ramp)]
        obstacles += obstacles_extra
        return solve_statics(params, roots_m, dirs, curls, elements=n_el,
                             obstacles=obstacles, seed=sds, tolerance=GUIDE_TOLERANCE)

    # the shape model's profiles set the resolution (their curls would average out on fewer)
    n_el = settings.elements
    if shape:
        n_el = max([n_el, *(len(p.rest_curvature) for p in all_params
                            if p.rest_curvature is not None)])
    res = solve(all_params, all_roots, all_dirs, all_curls, all_offsets, seeds)
    dense = helix_points(res, per_element=2)
    lengths = np.array([p.length_m for p in all_params])
    converged = res.converged.copy()
    stable = res.stable.copy()
    timings["solve_s"] = time.perf_counter() - t

    # --- cutting: trim the guides crossing a cut, solve them again at the new length ----
    # a guide re-solved shorter hangs differently and may cross again: cut it again (a few
    # rounds), then trim what still crosses geometrically, so that the cut holds
    t = time.perf_counter()
    progress("cut", 0.7)
    cut = np.zeros(G, dtype=bool)
    dense = np.array(dense)
    full_len = lengths[:G].copy()
    full_params = list(guide_params)  # a cut keeps the part of the rest profile that remains

    def resolve(idx, new_len):
        cut_params = [_cut_params(full_params[i], float(L), res.curvatures[i],
                                  roots.positions_m[i], guide_dirs[i], guide_curls[i], shape)
                      for i, L in zip(idx, new_len)]
        r2 = solve(cut_params, roots.positions_m[idx], guide_dirs[idx], guide_curls[idx],
                   offsets[idx], seeds[idx])
        dense[idx] = helix_points(r2, per_element=2)
        for j, i in enumerate(idx):
            guide_params[i] = cut_params[j]
        lengths[idx] = new_len
        converged[idx] = r2.converged
        stable[idx] = r2.stable

    todo = np.arange(G)
    for _round in range(CUT_ROUNDS if len(cut_segments) else 0):
        at = first_crossing_lengths(dense[todo], cut_segments)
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
            gap = distance_to_segments(dense[idx, -1][:, [2, 1]], cut_segments)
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
        guides_m, trimmed = clip_at_crossings(guides_m, cut_segments)
        cut |= trimmed
        trimmed_len = np.linalg.norm(np.diff(guides_m, axis=1), axis=2).sum(axis=1)
        for i in np.nonzero(trimmed)[0]:
            guide_params[i] = full_params[i].truncated(float(trimmed_len[i]))
    examples = tuple(
        ExampleStrand(stroke_id=st.id, params=ex_params[k], report=ex_reports[k],
                      root_m=ex_roots[k], normal=ex_dirs[k], face_id=ex_faces[k],
                      points_m=_example_points(polylines[G + k], ex_dense[k], shape,
                                               bool(overrides and overrides.get(st.id))))
        for k, st in enumerate(strokes))
    strands = interpolate_strands(guides_m, roots.positions_m, roots.triangles,
                                  settings.strands, distance_field=dist, seed=settings.seed,
                                  variation=settings.variation, clumping=settings.clumping,
                                  partings=partings if partings else None)
    if len(cut_segments):  # blended strands can cross where no guide does
        strands, _ = clip_at_crossings(strands, cut_segments)
    widths = np.full(len(strands), settings.strand_width_m)
    timings["strands_s"] = time.perf_counter() - t
    timings["total_s"] = time.perf_counter() - t_all
    progress("done", 1.0)
    return Hairstyle(head=head, scalp=scalp, roots=roots, guide_params=tuple(guide_params),
                     guides_m=guides_m, guide_converged=converged[:G],
                     guide_stable=stable[:G], hull_offsets_m=offsets,
                     cut=cut, strands_m=strands, strand_widths_m=widths,
                     colour=hair_colour(project), examples=examples, max_offset_m=max_offset,
                     timings=timings)


__all__ = ["Hairstyle", "build_hairstyle", "hair_colour", "load_project_head", "project_scalp"]
