"""Tied and braided styles: the full build of a project with ties and braids (issue 16).

``build_updo`` is what :func:`photohair.style.build_hairstyle` runs when a project holds a tie
or a braid stroke.  It builds the loose hair as usual (hairline, scalp examples, volume, cuts:
paper Section 3) and then:

1. places each tie (:func:`photohair.style.ponytail.place_tie`) and gives it the guides of its
   scalp region (:func:`~photohair.style.ponytail.assign_roots`); the loose build only blends
   their hair kind (stiffness, density, curl) from the scalp examples (its ``held``), and they
   are solved held by the tie, tight on the head
   (:func:`~photohair.style.ponytail.solve_tied_guides`);
2. solves each tie's tail from its tail strokes (:mod:`photohair.style.tail`) or the braid that
   starts at it, and each braid (:mod:`photohair.style.braid`);
3. interpolates the render strands with the tied and loose guides kept apart, and continues each
   tied render strand into its tie's tail or braid, so each hair is one curve; each tie gets its
   band (the elastic, wrapped in hair: :func:`~photohair.style.tail.band_shapes`); a braid
   started on the scalp gets render strands of its own.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from photohair.errors import StrokeError
from photohair.strand import SphereObstacle
from photohair.style.braid import braid_shapes, solve_braid
from photohair.style.hairstyle import GUIDE_TOLERANCE, build_loose
from photohair.style.ponytail import (assign_roots, lay_tight, place_tie, solve_tied_guides,
                                      tied_layers)
from photohair.style.partings import parting_lines
from photohair.style.project_head import load_project_head, project_scalp
from photohair.style.strands import interpolate_strands, push_out_of_head, resample_polylines
from photohair.style.tail import (BAND_FRACTION, BAND_RADIUS_FACTOR, BAND_STRANDS_MAX,
                                  BAND_STRANDS_MIN, band_shapes, build_tail,
                                  continue_strands, resample_by_length, tail_shapes)
from photohair.style.volume import all_cut_segments, clip_at_crossings, cut_plane

#: Tail guides per tie: this fraction of its tied guides, within the bounds.
TAIL_GUIDE_FRACTION = 0.5
TAIL_GUIDES_MIN, TAIL_GUIDES_MAX = 12, 48
#: Render strands of a braid started on the scalp: this fraction of the project's strands,
#: within the bounds.
SCALP_BRAID_FRACTION = 0.1
SCALP_BRAID_MIN, SCALP_BRAID_MAX = 200, 3000
#: Points per render strand when a build has ties or braids (a strand runs over the head and
#: down the tail: twice the usual).
UPDO_POINTS_FACTOR = 2


@dataclass(frozen=True, eq=False)
class Updo:
    """What the ties and braids of a build made.

    Attributes
    ----------
    ties : tuple of TiePlacement
    guide_tie : (G,) int ndarray
        The tie holding each guide (index into ``ties``), -1 for loose guides.
    tip_distance_m : (G,) ndarray
        Distance of each tied guide's end to its tie's centre (nan for loose guides).
    tails : dict
        tie stroke id -> Tail.
    braids : tuple of Braid
    strand_tie : (N,) int ndarray
        The tie each render strand runs through (-1: none).
    strand_band : (N,) bool ndarray
        Which render strands are a tie's band (the elastic wrapped in hair,
        :func:`photohair.style.tail.band_shapes`), not hair from the scalp.
    """

    ties: tuple
    guide_tie: np.ndarray
    tip_distance_m: np.ndarray
    tails: dict
    braids: tuple
    strand_tie: np.ndarray
    strand_band: np.ndarray

    def summary(self) -> dict:
        out = {"ties": [], "braids": []}
        for t, tie in enumerate(self.ties):
            held = self.guide_tie == t
            tail = self.tails.get(tie.stroke_id)
            out["ties"].append({
                "stroke_id": tie.stroke_id, "center_m": tie.center_m.tolist(),
                "radius_m": tie.radius_m, "guides": int(held.sum()),
                "max_guide_distance_m": float(np.max(self.tip_distance_m[held]))
                if held.any() else None,
                "all_guides_within_radius": bool(np.all(self.tip_distance_m[held]
                                                        <= tie.radius_m)),
                "band_strands": int(np.sum(self.strand_band & (self.strand_tie == t))),
                "tail_guides": 0 if tail is None else len(tail.guides),
                "tail_converged": None if tail is None else int(tail.converged.sum())})
        for b in self.braids:
            out["braids"].append({"stroke_id": b.stroke_id, "tie_id": b.tie_id,
                                  "length_m": b.length_m, "plait_end_m": b.plait_end_m,
                                  "period_m": b.period_m, "width_m": b.width_m,
                                  "converged": b.converged})
        return out


def _kind(project, kind: str) -> tuple:
    return tuple(s for s in project.strokes if s.kind == kind)


def _tie_id(stroke):
    params = getattr(stroke, "params", None) or {}
    return params.get("tie_id")


def has_updo(project) -> bool:
    """Whether a project holds a tie or a braid stroke (then the build is :func:`build_updo`)."""
    return any(s.kind in ("tie", "braid") for s in project.strokes)


def _checked_strokes(project, ties_by_id):
    """(tail strokes by tie id, braids by tie id) with the cross-stroke rules checked."""
    tails: dict = {}
    for st in project.strand_strokes:
        tid = _tie_id(st)
        if tid is None:
            continue
        if tid not in ties_by_id:
            raise StrokeError(f"strand stroke (id {st.id}) is a tail stroke of tie \"{tid}\", "
                              f"which is not in the project")
        tails.setdefault(tid, []).append(st)
    braided: dict = {}
    for b in _kind(project, "braid"):
        tid = _tie_id(b)
        if tid is None:
            continue
        if tid in braided:
            raise StrokeError(f"tie {tid} has two braids ({braided[tid].id} and {b.id}): one tie "
                              f"holds one braid")
        if tid in tails:
            raise StrokeError(f"tie {tid} has a braid (id {b.id}) and tail strokes "
                              f"({', '.join(s.id for s in tails[tid])}): its hair goes into the "
                              f"braid, so remove the tail strokes or the braid")
        braided[tid] = b
    for tid in ties_by_id:
        if tid not in tails and tid not in braided:
            raise StrokeError(f"tie {tid} has no tail: draw at least one strand stroke from the "
                              f"tie (its tail) or a braid from it")
    return tails, braided


def build_updo(project, *, head=None, progress=None, scalp=None, overrides=None, infer=None):
    """The hairstyle of a project with ties and braids (see the module docstring); same
    parameters and errors as :func:`photohair.style.build_hairstyle`, and StrokeError for a
    tie inside the head, a tail stroke far from its tie, a tie without tail or braid, a braid
    without a root (no tie and not on the scalp)."""
    progress = progress or (lambda stage, fraction: None)
    t_all = time.perf_counter()
    head = head if head is not None else load_project_head(project)
    settings = project.settings
    ties = [place_tie(s, head) for s in _kind(project, "tie")]
    ties_by_id = {t.stroke_id: t for t in ties}
    tail_strokes, braided = _checked_strokes(project, ties_by_id)
    tail_ids = {s.id for group in tail_strokes.values() for s in group}
    base_strokes = tuple(s for s in project.strokes if s.kind not in ("tie", "braid")
                         and s.id not in tail_ids)
    if not any(s.kind == "strand" for s in base_strokes):
        raise StrokeError("a project with a tie or braid still needs one strand stroke on the "
                          "scalp: it gives the hair its kind (stiffness, curl) between the "
                          "scalp and the tie, and the loose hair its shape")
    base_project = dataclasses.replace(project, strokes=base_strokes).with_settings(strands=1)
    if scalp is None and project.hairline is not None:
        scalp = project_scalp(head, project.hairline.points)
    # the guides the ties hold are solved below, held: the loose build only blends their kind
    base = build_loose(base_project, head=head, scalp=scalp, overrides=overrides,
                       infer=infer, progress=lambda s, f: progress(s, 0.6 * f),
                       held=(lambda roots_m: assign_roots(roots_m, ties) >= 0) if ties else None)
    timings = dict(base.timings)
    extra = []
    if project.face_sphere is not None and project.face_sphere.enabled:
        extra.append(SphereObstacle(np.array(project.face_sphere.center_m),
                                    project.face_sphere.radius_m))

    # --- the ties hold their guides ------------------------------------------------------
    t = time.perf_counter()
    progress("ties", 0.6)
    roots = base.roots
    G = len(roots.positions_m)
    group = assign_roots(roots.positions_m, ties) if ties else np.full(G, -1)
    m = base.guides_m.shape[1]
    guides_m = np.array(base.guides_m)
    params = list(base.guide_params)
    converged = base.guide_converged.copy()
    stable = base.guide_stable.copy()
    tip = np.full(G, np.nan)
    blend = np.full(G, -1)  # render strands blend only guides of one tie going one way
    layers = (float(roots.positions_m[:, 1].min()), float(roots.positions_m[:, 1].max()))
    for k, tie in enumerate(ties):
        idx = np.nonzero(group == k)[0]
        if len(idx) == 0:
            continue
        tg = solve_tied_guides(idx, [params[i] for i in idx], roots.positions_m[idx],
                               roots.normals[idx], tie, head, elements=settings.elements,
                               seed=settings.seed, tolerance=GUIDE_TOLERANCE,
                               obstacles_extra=extra, height_range_m=layers,
                               scalp=base.scalp)
        lengths = np.array([p.length_m for p in tg.params])
        guides_m[idx] = resample_polylines(tg.polylines, lengths, m)
        for j, i in enumerate(idx):
            params[i] = tg.params[j]
        converged[idx], stable[idx], tip[idx] = tg.converged, tg.stable, tg.tip_distance_m
        blend[idx] = 3 * k + 1 + tg.route
    timings["ties_s"] = time.perf_counter() - t

    # --- tails and braids ------------------------------------------------------------------
    t = time.perf_counter()
    progress("tails and braids", 0.7)
    model = settings.strand_model
    tails = {}
    for k, tie in enumerate(ties):
        if tie.stroke_id in tail_strokes:
            n_guides = int(np.clip(round(TAIL_GUIDE_FRACTION * np.sum(group == k)),
                                   TAIL_GUIDES_MIN, TAIL_GUIDES_MAX))
            tails[tie.stroke_id] = build_tail(tie, tail_strokes[tie.stroke_id], head,
                                              guides=n_guides, model=model,
                                              elements=settings.elements, seed=settings.seed,
                                              tolerance=GUIDE_TOLERANCE, overrides=overrides,
                                              infer=infer, obstacles_extra=extra)
    braids = tuple(solve_braid(b, head, base.scalp, ties_by_id, model=model,
                               elements=settings.elements, seed=settings.seed,
                               tolerance=GUIDE_TOLERANCE, infer=infer, overrides=overrides,
                               obstacles_extra=extra)
                   for b in _kind(project, "braid"))
    braid_of_tie = {b.tie_id: b for b in braids if b.tie_id is not None}
    timings["tails_braids_s"] = time.perf_counter() - t

    # --- render strands ----------------------------------------------------------------------
    t = time.perf_counter()
    progress("render strands", 0.85)
    M = UPDO_POINTS_FACTOR * m
    dist = head.distance_field
    scalp_braids = [b for b in braids if b.tie_id is None]
    n_scalp_braid = int(np.clip(SCALP_BRAID_FRACTION * settings.strands, SCALP_BRAID_MIN,
                                SCALP_BRAID_MAX)) if scalp_braids else 0
    # each tie's band (the elastic wrapped in hair) takes its share of the render strands
    banded = [k for k in range(len(ties)) if np.any(group == k)]
    n_band = int(np.clip(round(BAND_FRACTION * settings.strands), BAND_STRANDS_MIN,
                         BAND_STRANDS_MAX)) if banded else 0
    n_loose = max(settings.strands - n_scalp_braid * len(scalp_braids) - n_band * len(banded), 1)
    strands, strand_blend = interpolate_strands(
        guides_m, roots.positions_m, roots.triangles, n_loose, distance_field=dist,
        seed=settings.seed, variation=settings.variation, clumping=settings.clumping,
        groups=blend, partings=parting_lines(head, base.scalp, project.partings) or None)
    strand_tie = np.where(strand_blend < 0, -1, strand_blend // 3)
    out = np.zeros((len(strands), M, 3))
    loose = strand_tie < 0
    cut_segments = all_cut_segments(  # the base build's cuts, for the loose hair
        None if project.volume is None else project.volume.points,
        [c.points for c in project.cut_strokes], float(base.scalp.contour_m[:, 1].min()))
    if np.any(loose):
        part = strands[loose]
        if len(cut_segments):
            part, _ = clip_at_crossings(part, cut_segments, plane=cut_plane(project, head))
        out[loose] = resample_by_length(part, M)
    for k, tie in enumerate(ties):
        sel = np.nonzero(strand_tie == k)[0]
        if len(sel) == 0:
            continue
        layer = tied_layers(strands[sel, 0, 1], layers)  # each strand its own root's layer
        scalp_part = lay_tight(strands[sel], dist, tie.center_m, tie.radius_m, layer)
        arrival = scalp_part[:, -1]
        if tie.stroke_id in tails:
            rest = tail_shapes(tails[tie.stroke_id], arrival, M, seed=settings.seed + k,
                               variation=settings.variation)
        else:
            rest = braid_shapes(braid_of_tie[tie.stroke_id], len(sel), M,
                                seed=settings.seed + k, arrival_m=arrival)
        out[sel] = continue_strands(scalp_part, rest, M)
    pieces = [out]
    tie_of = [strand_tie]
    for k, tie in enumerate(ties):  # each tie's band round the hair it gathers
        if k not in banded:
            continue
        axis = (tails[tie.stroke_id].frame[:, 2] if tie.stroke_id in tails
                else braid_of_tie[tie.stroke_id].frame[0][:, 2])
        pieces.append(band_shapes(tie.center_m, axis, BAND_RADIUS_FACTOR * tie.radius_m, n_band,
                                  M, seed=settings.seed + 500 + k))
        tie_of.append(np.full(n_band, k))
    band = np.concatenate([np.zeros(len(out), dtype=bool)]
                          + [np.ones(len(q), dtype=bool) for q in pieces[1:]])
    for j, b in enumerate(scalp_braids):
        pieces.append(braid_shapes(b, n_scalp_braid, M, seed=settings.seed + 1000 + j))
        tie_of.append(np.full(n_scalp_braid, -1))
    band = np.r_[band, np.zeros(n_scalp_braid * len(scalp_braids), dtype=bool)]
    strands_m = np.concatenate(pieces, axis=0)
    strands_m[:, 1:] = push_out_of_head(strands_m[:, 1:], dist)
    tie_of = np.concatenate(tie_of)
    timings["updo_strands_s"] = time.perf_counter() - t

    examples = _examples_in_stroke_order(project, base.examples, tails)
    timings["total_s"] = time.perf_counter() - t_all
    progress("done", 1.0)
    updo = Updo(tuple(ties), group, tip, tails, braids, tie_of, band)
    return dataclasses.replace(
        base, guide_params=tuple(params), guides_m=guides_m, guide_converged=converged,
        guide_stable=stable, strands_m=strands_m,
        strand_widths_m=np.full(len(strands_m), settings.strand_width_m), examples=examples,
        timings=timings, updo=updo)


def _examples_in_stroke_order(project, scalp_examples, tails) -> tuple:
    by_id = {e.stroke_id: e for e in scalp_examples}
    for tail in tails.values():
        by_id.update({e.stroke_id: e for e in tail.examples})
    return tuple(by_id[s.id] for s in project.strand_strokes if s.id in by_id)


__all__ = ["Updo", "build_updo", "has_updo"]
