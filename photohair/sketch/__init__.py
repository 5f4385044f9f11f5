"""Strand from a sketch: infer a physically-based hair strand from one 2D stroke (paper Section 2).

Wither, Bertails & Cani (SMI 2007), Section 2.  A stroke drawn root first over the side view is
read as an *example* of the look the user wants, not fitted point by point:

* :mod:`~photohair.sketch.stroke`   validation, arc-length resampling, light smoothing;
* :mod:`~photohair.sketch.segments` Section 2.1, PCA axes, inflection points, half-helical boxes;
* :mod:`~photohair.sketch.helix`    Section 2.2, half-helix per box -> 3D length, kappa0;
* :mod:`~photohair.sketch.straight` Section 2.3, straight-stroke tests;
* :mod:`~photohair.sketch.fit`      Section 2.4, ellipticity; stiffness and mass by span matching;

then one inverse step, the default ("shape") model:

* :mod:`~photohair.sketch.lift`     the stroke's helix reading lifted to a 3-D target curve;
* :mod:`~photohair.sketch.inverse`  inverse statics: the target made the stable equilibrium.

The paper's own model ("paper": constant kappa0, E fitted to the drawn span, with a reading of
tip hooks, :mod:`~photohair.sketch.hook`) is :mod:`~photohair.sketch.paper`.

``infer_strand(points)`` runs them and returns the :class:`StrandParams` with a
:class:`SketchReport` of everything measured (for the app to show).  Coordinates:
side-view ``(u, v) = (z, y)`` metres; the strand is solved in the sagittal plane x = 0.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import asdict, dataclass

import numpy as np

from photohair.errors import ParameterError, StrokeError
from photohair.sketch.fit import SpanFit, embed_side_view, fit_span, infer_ellipticity
from photohair.sketch.helix import HelixFit, fit_half_helices
from photohair.sketch.inverse import fit_shape, shape_target
from photohair.sketch.lift import denoise_straight, side_view
from photohair.sketch.paper import fit_paper
from photohair.sketch.segments import Segmentation, segment_stroke
from photohair.sketch.straight import StraightTest, detect_straight
from photohair.sketch.stroke import MIN_STROKE_LENGTH_M, PreparedStroke, prepare_stroke
from photohair.strand.params import StrandParams

__all__ = [
    "infer_strand", "plan_strand", "StrandPlan", "SketchInference", "SketchReport",
    "measure_stroke", "StrokeMeasurement",
    "prepare_stroke", "segment_stroke", "fit_half_helices", "detect_straight", "fit_span",
    "infer_ellipticity", "embed_side_view", "PreparedStroke", "Segmentation", "HelixFit",
    "StraightTest", "SpanFit",
]

#: Smoothing window (metres) used to measure the length of a stroke found straight.
STRAIGHT_SMOOTHING_WINDOW_M = 15e-3
#: Arc length over which the default root direction (the initial tangent) is measured, metres.
ROOT_TANGENT_LENGTH_M = 3e-3
#: RMS distance (m) of a stroke from its smooth low-degree fit below which the shape model
#: reads it as straight hair with hand jitter (the issue's 1 mm, white or a slow wobble).
JITTER_RMS_M = 1.2e-3
#: The strand models: inverse statics of the drawn shape, or the paper's span fit.
STRAND_MODELS = ("shape", "paper")


@dataclass(frozen=True)
class StrokeMeasurement:
    """The purely geometric part of the inference (Sections 2.1-2.3 and the ellipticity).

    Attributes
    ----------
    stroke : PreparedStroke
    segmentation : Segmentation
    helix : HelixFit
    straight : StraightTest
    length_m : float
        Inferred 3D length (the 2D arc length if straight), metres.
    curvature_per_m : float
        Inferred kappa0 (0 if straight), 1/m.
    median_inflection_fraction : float or None
        Position of the median interior inflection point along the principal extent (0..1),
        None if straight or without interior inflection points.
    ellipticity : float
    """

    stroke: PreparedStroke
    segmentation: Segmentation
    helix: HelixFit
    straight: StraightTest
    length_m: float
    curvature_per_m: float
    median_inflection_fraction: float | None
    ellipticity: float


@dataclass(frozen=True)
class SketchReport:
    """What the inference measured on a stroke (JSON-able through :meth:`to_dict`).

    Lengths in metres, side-view coordinates ``(u, v)``; arrays are numpy arrays.
    """

    samples_m: np.ndarray            # (n, 2) resampled, smoothed stroke
    principal_axis: np.ndarray       # (2,) unit, root -> tip
    secondary_axis: np.ndarray       # (2,) unit
    inflection_indices: np.ndarray   # (k,) sample indices, first and last included
    inflection_points_m: np.ndarray  # (k, 2)
    box_corners_m: np.ndarray        # (k - 1, 4, 2)
    box_length_m: np.ndarray         # (k - 1,) extent along the principal axis (pi c)
    box_width_m: np.ndarray          # (k - 1,) extent across (2 R)
    segment_radius_m: np.ndarray     # (k - 1,) R
    segment_pitch_m: np.ndarray      # (k - 1,) c
    segment_arc_length_m: np.ndarray  # (k - 1,) 3D half-turn lengths
    drawn_length_m: float
    inferred_length_m: float
    measured_curvature_per_m: float  # 1/max(R), or the tip circle, before any hook correction
    curvature_source: str            # "helices", "tip_hook" or "none" (photohair.sketch.helix)
    straight: bool
    straight_reasons: tuple
    sse_normalised: float
    length_width_ratio: float
    median_inflection_fraction: float | None
    root_direction: np.ndarray       # (3,) world clamp direction used
    curl_normal: np.ndarray          # (3,) world normal used
    span_drawn_m: float
    span_simulated_m: float
    span_relative_error: float
    fit_method: str                  # "stiffness", "mass" or "none"
    solves: int
    solver_iterations: int
    solver_converged: bool
    geometry_s: float
    search_s: float
    final_solve_s: float
    total_s: float
    hook_reading: str = ""           # tip hooks: "circle" or "grid" (sketch.paper)
    hook_mismatch: float | None = None  # tip hooks: side-view mismatch (photohair.sketch.hook)
    strand_model: str = "paper"      # "shape" (inverse statics) or "paper" (span fit)
    shape_error: float | None = None  # side-view chamfer / length of the solved strand
    stiffness_factor: float | None = None  # least stiffness factor holding the shape (shape)
    stable: bool | None = None       # the solved strand is a confirmed minimum
    max_rest_change_per_m: float | None = None  # max |q0 - q*|: the styling the shape takes
    contact_force_n: float | None = None  # total push of the head on the drawn shape, N
    parametric_curvature_per_m: float | None = None  # constant-kappa0 rod closest to holding it
    parametric_young_modulus_pa: float | None = None
    parametric_residual: float | None = None  # 0: natural hair holds the drawing; ~1: it cannot
    elements: int | None = None      # super-helix elements of the solved strand
    target_curvature: np.ndarray | None = None  # (N, 3) q* of the drawn shape (shape model)

    def to_dict(self) -> dict:
        """Plain-Python (JSON-serialisable) dictionary of the report."""
        out = {}
        for key, value in asdict(self).items():
            if isinstance(value, np.ndarray):
                value = value.tolist()
            elif isinstance(value, tuple):
                value = list(value)
            elif isinstance(value, (np.floating, np.integer, np.bool_)):
                value = value.item()
            out[key] = value
        return out


@dataclass(frozen=True)
class SketchInference:
    """Inferred strand parameters, the report, and the simulated strand that matched the span.

    Attributes
    ----------
    params : StrandParams
    report : SketchReport
    points_m : ndarray, shape (n, 3)
        The solved strand (world metres, root first) whose span was compared: the solver's nodes.
    dense_points_m : ndarray, shape (m, 3)
        The same strand sampled along its exact super-helix elements (for drawing).
    """

    params: StrandParams
    report: SketchReport
    points_m: np.ndarray
    dense_points_m: np.ndarray | None = None


def measure_stroke(points) -> StrokeMeasurement:
    """Geometric inference from a stroke: length, kappa0, straightness, ellipticity.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Side-view points ``(u, v)`` in metres, root first.

    Returns
    -------
    StrokeMeasurement

    Raises
    ------
    StrokeError
        If the stroke is unusable; the message names the problem.
    """
    stroke = prepare_stroke(points)
    seg = segment_stroke(stroke.points_m)
    helix = fit_half_helices(stroke.arc_length_m, seg, stroke.points_m)
    straight = detect_straight(seg, stroke.length_m, helix)
    inner = seg.inflection_indices[1:-1]
    if straight.straight:
        # Nothing to keep on a straight stroke: smooth it harder to drop the jitter's length.
        wide = prepare_stroke(points, smoothing_window_m=STRAIGHT_SMOOTHING_WINDOW_M)
        length, kappa, frac = wide.length_m, 0.0, None
    elif helix.curvature_source == "tip_hook" or len(inner) == 0:
        length, kappa, frac = stroke.length_m, helix.curvature_per_m, 1.0
    else:
        length, kappa = helix.length_m, helix.curvature_per_m
        p = seg.coords_m[:, 0]
        lo, hi = seg.extent_m
        frac = float((np.median(p[inner]) - lo) / (hi - lo)) if hi > lo else None
    return StrokeMeasurement(stroke=stroke, segmentation=seg, helix=helix, straight=straight,
                             length_m=float(length), curvature_per_m=float(kappa),
                             median_inflection_fraction=frac,
                             ellipticity=infer_ellipticity(frac))


def _root_frame(m: StrokeMeasurement, root_direction) -> tuple[np.ndarray, np.ndarray]:
    """World clamp direction and curl normal for the simulated strand."""
    pts = m.stroke.points_m
    s = m.stroke.arc_length_m
    if root_direction is None:
        j = int(np.searchsorted(s, min(ROOT_TANGENT_LENGTH_M, 0.05 * s[-1])))
        j = max(j, 1)
        d = embed_side_view(pts[j] - pts[0])
    else:
        d = np.asarray(root_direction, dtype=np.float64).ravel()
        if d.shape == (2,):
            d = embed_side_view(d)
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise ParameterError(
                f"root_direction must be a finite (3,) world or (2,) side-view vector, got {d!r}")
    norm = float(np.linalg.norm(d))
    if norm <= 1e-12:
        raise ParameterError("root_direction must be non-zero")
    d = d / norm
    # Curl normal, in the side-view plane: for a tip hook, toward the side the hook turns (the
    # solver keeps the hook on the side of the normal); otherwise toward the side the stroke
    # first swings to.
    seg = m.segmentation
    if m.helix.curvature_source == "tip_hook":
        start = int(np.searchsorted(s, s[-1] - m.helix.tip_window_m))
        t = np.diff(pts[start:], axis=0)
        turn = float(np.sum(t[:-1, 0] * t[1:, 1] - t[:-1, 1] * t[1:, 0]))
        d2 = np.array([d[2], d[1]])  # the root direction in (u, v)
        n2 = np.array([-d2[1], d2[0]]) * (1.0 if turn >= 0 else -1.0)
    else:
        q = seg.coords_m[:, 1]
        first = seg.inflection_indices[1] if len(seg.inflection_indices) > 2 else len(q) - 1
        n2 = seg.secondary_axis * (1.0 if q[first] >= q[0] else -1.0)
    n = embed_side_view(n2)
    n = n - (n @ d) * d
    if np.linalg.norm(n) < 1e-6:
        n = np.array([1.0, 0.0, 0.0]) - d[0] * d
    return d, n / np.linalg.norm(n)


def _read_stroke(points, root_direction, root_m, model: str):
    """Sections 2.1-2.3 and the clamp frame: (measurement, base params, root (3,), clamp
    direction, curl normal, the denoised samples of a straight stroke in the shape model or
    None)."""
    m = measure_stroke(points)
    direction, normal = _root_frame(m, root_direction)
    base = StrandParams(length_m=m.length_m, curvature_per_m=m.curvature_per_m,
                        ellipticity=m.ellipticity)
    pts = m.stroke.points_m
    root = embed_side_view(pts[0]) if root_m is None else np.asarray(root_m, dtype=np.float64)
    if root.shape != (3,) or not np.all(np.isfinite(root)):
        raise ParameterError(f"root_m must be 3 finite numbers, got {root_m!r}")
    denoised = None
    if model == "shape":
        denoised, jitter = denoise_straight(pts)
        clean = float(np.sum(np.linalg.norm(np.diff(denoised, axis=0), axis=1)))  # length (m)
        if not m.straight.straight and jitter <= JITTER_RMS_M:
            # within hand jitter of a smooth low-degree curve: straight hair (Section 2.3's
            # tests miss a slow millimetre wobble)
            st = dataclasses.replace(m.straight, straight=True,
                                     reasons=(*m.straight.reasons, "jitter"))
            m = dataclasses.replace(m, straight=st, curvature_per_m=0.0,
                                    median_inflection_fraction=None, ellipticity=0.0,
                                    length_m=clean)
            base = base.replace(length_m=m.length_m, curvature_per_m=0.0, ellipticity=0.0)
        if m.straight.straight:  # jitter on a straight stroke: its low-degree shape
            if clean < MIN_STROKE_LENGTH_M:  # a jittered click: ink, but no hair
                raise StrokeError(
                    f"stroke is too short: {clean * 1e3:.2f} mm of hair once its "
                    f"{jitter * 1e3:.3f} mm of hand jitter is removed, at least "
                    f"{MIN_STROKE_LENGTH_M * 1e3:.0f} mm needed")
            if root_direction is None:
                direction, normal = _root_frame(m, embed_side_view(denoised[1] - denoised[0]))
        else:
            denoised = None
    return m, base, root, direction, normal, denoised


@dataclass(frozen=True)
class StrandPlan:
    """A stroke read for the shape model up to its element count (:func:`plan_strand`): what
    :func:`infer_strand` computes before the inverse step, so that several examples can be
    inferred at one common resolution without being inferred twice.

    Attributes
    ----------
    measurement : StrokeMeasurement
    base : StrandParams
        The paper's reading (length, kappa0, e) and the natural material.
    root_m, direction, normal : (3,) ndarray
        The clamp.
    denoised : (n, 2) ndarray or None
        The low-degree samples a straight stroke is read from.
    target : photohair.sketch.inverse.ShapeTarget
        The 3-D target and its fit at the fewest elements that follow it.
    started_s, read_s : float
        ``time.perf_counter()`` at the start and after the reading (for the report).
    """

    measurement: StrokeMeasurement
    base: StrandParams
    root_m: np.ndarray
    direction: np.ndarray
    normal: np.ndarray
    denoised: np.ndarray | None
    target: object
    started_s: float
    read_s: float

    @property
    def elements(self) -> int:
        """The element count the stroke asks for by itself (``infer_strand(elements=None)``'s)."""
        return self.target.elements


def plan_strand(points, *, root_direction=None, root_m=None, obstacles=()) -> StrandPlan:
    """The shape model's reading of a stroke up to its element count (the first part of
    :func:`infer_strand`, same arguments); ``infer_strand(..., plan=plan)`` goes on from it,
    at any element count, with exactly the result it would give without it.

    Raises
    ------
    StrokeError, ParameterError
        As :func:`infer_strand`.
    """
    t0 = time.perf_counter()
    m, base, root, direction, normal, denoised = _read_stroke(points, root_direction, root_m,
                                                              "shape")
    t1 = time.perf_counter()
    target = shape_target(m, root, direction, normal, obstacles=obstacles,
                          denoised_uv=denoised)
    return StrandPlan(m, base, root, direction, normal, denoised, target, t0, t1)


def infer_strand(points, *, root_direction=None, elements: int | None = None, root_m=None,
                 obstacles=(), model: str = "shape", plan: StrandPlan | None = None
                 ) -> SketchInference:
    """Infer a physically-based strand from one stroke drawn over the side view (Section 2).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Side-view points ``(u, v) = (z, y)`` in metres, root first.
    root_direction : array_like, shape (3,) or (2,), optional
        Clamp direction of the root: a world vector, or a side-view ``(u, v)`` vector embedded as
        ``(0, v, u)``.  Default: the stroke's initial tangent (first 3 mm), embedded so.
    elements : int, optional
        Elements of the simulated strands (the solver's default if None).
    root_m : array_like, shape (3,), optional
        World position of the root (e.g. the stroke's first point projected on the head);
        default: the first point embedded on the sagittal plane, ``(0, v, u)``.
    obstacles : sequence, optional
        Contact terms for the simulated strands (the head's hull, a sphere), so that the span
        is matched by a strand lying on the head as it will on the full head of hair.
    plan : StrandPlan, optional
        :func:`plan_strand` of these same points, clamp, root and obstacles (shape model):
        the reading and the target are taken from it instead of being made again.
    model : str
        ``"shape"`` (default): the drawn shape, lifted to 3-D, made the strand's stable
        equilibrium by inverse statics (photohair.sketch.inverse); ``params.rest_curvature``
        holds the rest-curvature profile.  ``"paper"``: the paper's constant-kappa0 strand with
        E (then rho) fitted to the drawn span (Section 2.4).

    Returns
    -------
    SketchInference
        ``.params`` (length, kappa0, ellipticity, E, rho), ``.report`` and ``.points_m``.

    Raises
    ------
    StrokeError
        If the stroke cannot be read as a hair; the message names the problem.
    ParameterError
        If ``root_direction`` is not a finite non-zero 3- or 2-vector.
    """
    if model not in STRAND_MODELS:
        raise ParameterError(f"model must be one of {', '.join(STRAND_MODELS)}, got {model!r}")
    if plan is not None and model == "shape":  # read already (plan_strand)
        return _infer_shape(plan.measurement, plan.base, plan.root_m, plan.direction,
                            plan.normal, elements, obstacles, plan.denoised, plan.started_s,
                            plan.read_s, plan.target)
    t0 = time.perf_counter()
    m, base, root, direction, normal, denoised = _read_stroke(points, root_direction, root_m,
                                                              model)
    t1 = time.perf_counter()
    if model == "shape":
        return _infer_shape(m, base, root, direction, normal, elements, obstacles, denoised,
                            t0, t1)
    pts = m.stroke.points_m
    span_drawn = float(np.linalg.norm(pts[-1] - pts[0]))
    pf = fit_paper(m, base, root, direction, normal, span_drawn, elements=elements,
                   obstacles=obstacles)
    t2 = time.perf_counter()
    report = _report(
        m, pf.params, direction, normal, span_drawn, pf.fit.span_simulated_m, t0, t1, t2,
        fit_method=pf.fit.method, solves=pf.solves, solver_iterations=pf.fit.iterations,
        solver_converged=pf.fit.converged, search_s=t2 - t1 - pf.final_s,
        final_solve_s=pf.final_s, hook_reading=pf.hook_reading, hook_mismatch=pf.hook_mismatch,
        elements=len(pf.fit.points_m) - 1)
    return SketchInference(params=pf.params, report=report, points_m=pf.fit.points_m,
                           dense_points_m=pf.fit.dense_points_m)


def _report(m, params, direction, normal, span_drawn, span_sim, t0, t1, t2, **extra):
    seg, hx, pts = m.segmentation, m.helix, m.stroke.points_m
    return SketchReport(
        samples_m=pts, principal_axis=seg.principal_axis, secondary_axis=seg.secondary_axis,
        inflection_indices=seg.inflection_indices,
        inflection_points_m=pts[seg.inflection_indices], box_corners_m=seg.box_corners_m(),
        box_length_m=seg.box_length_m, box_width_m=seg.box_width_m,
        segment_radius_m=hx.radius_m, segment_pitch_m=hx.pitch_m,
        segment_arc_length_m=hx.arc_length_m, drawn_length_m=m.stroke.drawn_length_m,
        inferred_length_m=params.length_m, measured_curvature_per_m=m.curvature_per_m,
        curvature_source=m.helix.curvature_source, straight=m.straight.straight,
        straight_reasons=m.straight.reasons, sse_normalised=m.straight.sse_normalised,
        length_width_ratio=m.straight.length_width_ratio,
        median_inflection_fraction=m.median_inflection_fraction, root_direction=direction,
        curl_normal=normal, span_drawn_m=span_drawn, span_simulated_m=span_sim,
        span_relative_error=abs(span_sim - span_drawn) / span_drawn,
        geometry_s=t1 - t0, total_s=t2 - t0, **extra)


def _infer_shape(m, base, root, direction, normal, elements, obstacles, denoised, t0, t1,
                 target=None):
    """The shape path of :func:`infer_strand` (photohair.sketch.inverse)."""
    sf = fit_shape(m, base, root, direction, normal, obstacles=obstacles, elements=elements,
                   denoised_uv=denoised, target=target)
    t2 = time.perf_counter()
    pts = m.stroke.points_m
    span_drawn = float(np.linalg.norm(pts[-1] - pts[0]))
    tip = side_view(sf.points_m[-1] - sf.points_m[0])
    method = "stiffness" if sf.stiffness_factor > 1.0 else "none"
    report = _report(
        m, sf.params, direction, normal, span_drawn, float(np.linalg.norm(tip)), t0, t1, t2,
        fit_method=method, solves=1, solver_iterations=sf.iterations,
        solver_converged=sf.converged, search_s=t2 - t1 - sf.solve_s, final_solve_s=sf.solve_s,
        strand_model="shape", shape_error=sf.shape_error, stiffness_factor=sf.stiffness_factor,
        stable=sf.stable, max_rest_change_per_m=sf.max_rest_change_per_m,
        contact_force_n=sf.contact_force_n,
        parametric_curvature_per_m=sf.parametric_curvature_per_m,
        parametric_young_modulus_pa=sf.parametric_young_modulus_pa,
        parametric_residual=sf.parametric_residual, elements=sf.elements,
        target_curvature=sf.target_curvature)
    return SketchInference(params=sf.params, report=report, points_m=sf.points_m,
                           dense_points_m=sf.dense_points_m)
