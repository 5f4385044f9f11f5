"""Fit a photo project to its photo (issue 12, item 2): refine what the user drew toward the photo.

The user's strokes give the style; the photo says how long the hair is, how far it stands off
the head and where it ends.  :func:`fit_project` searches, with a derivative-free optimiser
(scipy's COBYLA, Powell's trust region on linear models, on a normalised parameter vector), over

* the face sphere's radius (``exp(x)`` times),
* the volume (every volume-stroke point moved along the head's distance gradient, its distance
  to the head scaled by ``exp(x)``),
* the length of each example strand (its stroke drawn ``exp(x)`` times as long: cut short at its
  end or continued along its last direction),
* the cut lines (every cut stroke moved ``x`` metres away from the head, along its distance
  gradient),
* the hairline, where it lies on the edge of the photo's hair or outside it (each such point
  moved the fraction ``x`` of its way to ``HAIRLINE_INSET_PX`` inside the hair: a hairline
  traced on the skin roots strands there),

minimising ``(1 - IoU) + w_boundary * (1 - F) + w_orient * orientation / 90 + w_prior *
|x / scale|^2`` on the photo's hair mask: silhouette IoU, boundary F-score (2 px, closed
silhouettes: the acceptance's outline measure) and orientation agreement of coverage-true
renders from the photo's camera, with the user's strokes (x = 0) as the prior.  Every evaluation builds the project
exactly as it will be saved (the strokes edited, at the fit's reduced settings; inferences are
remembered by stroke, so an unchanged stroke is not inferred again), so the best evaluation is
what the fitted file gives: the fit returns the best evaluated state, the start if nothing beat
it, and the check of the saved file confirms it.  The search stops at a time budget (default
60 s), after ``max_evaluations``, or when ``cancel`` says so; ``progress`` is called after each
evaluation.  The result is a new project: the user's file is never changed.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from photohair.errors import PhotohairError

__all__ = ["FitResult", "fit_project", "write_fit", "evaluate", "DEFAULT_BUDGET_S"]

#: Default time budget of a fit (s).
DEFAULT_BUDGET_S = 60.0
#: Build settings during the search: the project's own guides (None), as they are the physics
#: that makes the silhouette (a tied style's tail is the guides gathered at its tie: 50 of the
#: ponytail's 100 gave a thinner tail, IoU 0.843 instead of 0.868, and a fit at 50 lowered the
#: IoU at 100), and fewer render strands, as the IoU of a coverage-true render does not depend
#: on the strand count.
FIT_GUIDES = None
FIT_STRANDS = 1000
#: Scale of each kind of parameter in the prior (one "unit" of change).
PRIOR_SCALE = {"length": 0.4, "volume": 0.7, "cut": 0.004, "sphere": 0.4, "hairline": 1.0}
#: Bounds of each kind (in its own units).
BOUNDS = {"length": (-1.2, 1.0), "volume": (-1.5, 1.0), "cut": (-0.02, 0.02), "sphere": (-0.7, 0.5),
          "hairline": (0.0, 1.0)}
#: Weight of the boundary term (1 - boundary F) in the objective.
W_BOUNDARY = 0.5
#: Tolerance (px) of the boundary F-score in the objective: the acceptance's 2 px.
BOUNDARY_TOLERANCE_PX = 2.0
#: The "hairline" lever moves hairline points this far inside the photo's hair at x = 1 (px).
HAIRLINE_INSET_PX = 5.0
#: First step of the search along each parameter, in prior-scale units.
SEARCH_STEP = 0.5
#: The search stops when the next evaluation (timed as this many times the last one) and the
#: check of the saved file would not end within the budget.
RESERVE_FACTOR = 1.2


@dataclass(frozen=True, eq=False)
class FitResult:
    """What :func:`fit_project` found.

    Attributes
    ----------
    project : Project
        The fitted project (a new one): the best evaluated state, the start if none beat it.
    before, after : dict
        ``silhouette_iou``, ``boundary_f_score`` (2 px), ``orientation_deg`` and ``objective``
        of the start and of the fitted
        project as saved (rebuilt from its own strokes), at the fit's settings.
    parameters : dict
        The fitted values by name (``volume``, ``cut``, ``length:<stroke id>``, ``sphere``,
        ``hairline``).
    evaluations : int
    elapsed_s : float
    stopped : str
        ``"converged"``, ``"budget"``, ``"evaluations"`` or ``"cancelled"``.
    history : list of float
        Objective of each evaluation.
    overlay_rgb : (H, 2W + 8, 3) uint8
        Before | after mask differences over the photo (orange photo only, blue render only,
        white both).
    """

    project: object
    before: dict
    after: dict
    parameters: dict
    evaluations: int
    elapsed_s: float
    stopped: str
    history: list = field(default_factory=list)
    overlay_rgb: np.ndarray = field(default=None, repr=False)

    def to_dict(self) -> dict:
        return {"before": self.before, "after": self.after, "parameters": self.parameters,
                "evaluations": self.evaluations, "elapsed_s": self.elapsed_s, "stopped": self.stopped,
                "history": [float(h) for h in self.history]}


class _Stop(Exception):
    pass


def _away_from_head(points_uv, dist) -> tuple:
    """(distance to the head (n,), unit side-view direction away from it (n, 2)) of points."""
    from photohair.style.volume import side_view_to_sagittal

    q = side_view_to_sagittal(np.asarray(points_uv, np.float64))
    d = dist.sample(q)
    g = dist.gradient(q)[:, [2, 1]]
    g /= np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)
    return np.where(np.isfinite(d), np.maximum(d, 0.0), 0.0), g


def _move_volume(points_uv, dist, factor: float) -> np.ndarray:
    """Volume stroke with each point's distance to the head scaled by ``factor`` (along the
    distance gradient, in the sagittal plane)."""
    p = np.asarray(points_uv, np.float64)
    d, g = _away_from_head(p, dist)
    return p + ((factor - 1.0) * d)[:, None] * g


def _move_cut(points_uv, dist, by_m: float) -> np.ndarray:
    """Cut stroke moved ``by_m`` away from the head (toward it when negative)."""
    p = np.asarray(points_uv, np.float64)
    _, g = _away_from_head(p, dist)
    return p + by_m * g


class _Problem:
    """The parameter vector <-> project edits, and the objective."""

    def __init__(self, ctx, w_orient, w_prior, guides, strands, infer=None, w_boundary=0.0):
        from photohair.validate.compare import ORIENTATION_SIGMA_PX, _bbox
        from photohair.photo.orientation import orientation_field

        self.ctx = ctx
        p = ctx.project
        self.settings = {"guides": p.settings.guides if guides is None else min(guides, p.settings.guides),
                         "strands": min(strands, p.settings.strands)}
        self.w_orient, self.w_prior, self.w_boundary = w_orient, w_prior, w_boundary
        if infer is None:
            from photohair.sketch.memo import InferenceMemo
            infer = InferenceMemo(maxsize=256)
        self.infer = infer
        self.names, self.kinds = [], []
        self.hairline_to = _hairline_targets(p, ctx.registration, ctx.mask, ctx.head)
        # the strongest levers first: the search's first steps go along them in this order (on
        # the benchmark's views: the hairline off the skin, the cuts onto the outline, then
        # the volume, the face sphere and the lengths)
        if self.hairline_to is not None:
            self.names.append("hairline")
            self.kinds.append("hairline")
        if p.cut_strokes:
            self.names.append("cut")
            self.kinds.append("cut")
        if p.volume is not None:
            self.names.append("volume")
            self.kinds.append("volume")
        if p.face_sphere is not None and p.face_sphere.enabled:
            self.names.append("sphere")
            self.kinds.append("sphere")
        for s in p.strand_strokes:
            self.names.append(f"length:{s.id}")
            self.kinds.append("length")
        self.scale = np.array([PRIOR_SCALE[k] for k in self.kinds])
        self.lo = np.array([BOUNDS[k][0] for k in self.kinds])
        self.hi = np.array([BOUNDS[k][1] for k in self.kinds])
        self.dist = ctx.head.distance_field
        self.roi = _bbox(ctx.mask, 8)
        self.sigma = ORIENTATION_SIGMA_PX
        f = orientation_field(ctx.photo.rgb, method="structure_tensor", sigma_px=self.sigma, roi=self.roi)
        self.photo_angle = f.angle_rad
        self.evaluations = 0
        self.history = []

    def project_for(self, x):
        """The project the parameters ``x`` stand for, as it will be saved (full settings)."""
        from photohair.io import FaceSphere

        p = self.ctx.project
        for xi, name, kind in zip(x, self.names, self.kinds):
            xi = float(xi)
            if xi == 0.0:
                continue
            if kind == "volume":
                v = p.volume
                p = p.replace_stroke(v.id, dataclasses.replace(v, points=_move_volume(v.points, self.dist, np.exp(xi))))
            elif kind == "length":
                sid = name.split(":", 1)[1]
                s = next(s for s in p.strand_strokes if s.id == sid)
                p = p.replace_stroke(sid, dataclasses.replace(
                    s, points=_stretch(np.asarray(s.points, np.float64), np.exp(xi))))
            elif kind == "cut":
                for c in p.cut_strokes:
                    p = p.replace_stroke(c.id, dataclasses.replace(c, points=_move_cut(c.points, self.dist, xi)))
            elif kind == "sphere":
                fs = p.face_sphere
                p = p.with_face_sphere(FaceSphere(fs.center_m, float(fs.radius_m * np.exp(xi)), fs.enabled))
            elif kind == "hairline":
                h = p.hairline
                pts = np.asarray(h.points, np.float64)
                p = p.replace_stroke(h.id, dataclasses.replace(h, points=pts + xi * (self.hairline_to - pts)))
        return p

    def build_project(self, project):
        from photohair.style import build_hairstyle

        return build_hairstyle(project.with_settings(**self.settings), head=self.ctx.head, infer=self.infer)

    def measure(self, hs) -> dict:
        """``silhouette_iou``, ``boundary_f_score`` (closed silhouettes, 2 px) and ``orientation_deg``
        of a built hairstyle against the photo, and the ``render``."""
        from photohair.validate.compare import composite_over, render_for_photo
        from photohair.validate.metrics import boundary_f_score, orientation_agreement_deg, silhouette_iou
        from photohair.photo.orientation import orientation_field

        w, h = self.ctx.size
        r = render_for_photo(hs, self.ctx.head, self.ctx.registration, w, h, colour=self.ctx.colour)
        iou = silhouette_iou(self.ctx.mask, r.hair_mask)
        bf = boundary_f_score(r.hair_mask, self.ctx.mask, tolerance_px=BOUNDARY_TOLERANCE_PX).f_score
        comp = composite_over(r.rgba, self.ctx.photo.rgb)
        f = orientation_field(comp, method="structure_tensor", sigma_px=self.sigma, roi=self.roi)
        x0, y0, x1, y1 = self.roi
        common = (self.ctx.mask & r.hair_mask)[y0:y1, x0:x1]
        orient = orientation_agreement_deg(self.photo_angle, f.angle_rad, common) if common.any() else 90.0
        return {"silhouette_iou": float(iou), "boundary_f_score": float(bf), "orientation_deg": float(orient),
                "render": r}

    def score(self, m: dict, x=None) -> float:
        prior = 0.0 if x is None else float(np.sum((np.asarray(x) / self.scale) ** 2))
        return ((1.0 - m["silhouette_iou"]) + self.w_boundary * (1.0 - m["boundary_f_score"])
                + self.w_orient * m["orientation_deg"] / 90.0 + self.w_prior * prior)

    def objective(self, x):
        try:
            m = self.measure(self.build_project(self.project_for(x)))
        except PhotohairError:
            m = {"silhouette_iou": 0.0, "boundary_f_score": 0.0, "orientation_deg": 90.0, "render": None}
        value = self.score(m, x)
        self.evaluations += 1
        self.history.append(value)
        return value, m


def _hairline_targets(project, registration, mask, head=None):
    """Where the "hairline" lever moves the hairline's points at x = 1 (side-view metres), or
    None when every point already lies well inside the photo's hair.

    Roots are spread over the whole scalp, up to the hairline and over the triangles it
    crosses (a few millimetres beyond it), so a hairline traced on the edge of the photo's
    hair, or a few pixels outside it, roots strands on the skin the photo shows bare; they hang
    over the forehead, the temple or the neck, outside every cut.  Each point less than
    ``HAIRLINE_INSET_PX`` inside the hair mask (or outside it) goes to the nearest pixel that
    far inside; points deeper in the hair (a hairline the hair covers) and the two ends (on the
    head's outline, where the scalp's contour closes through the midline) stay.  Over a turned
    head's photo the points go to and from the photo on the head (photohair.photo.turned).
    """
    import cv2

    from photohair.photo.headmask import nearest_inside_px
    from photohair.photo.turned import side_view_to_photo, stroke_to_side_view

    if project.hairline is None or mask is None or not np.any(mask):
        return None
    m = np.asarray(mask, bool)
    h, w = m.shape
    r = int(np.ceil(HAIRLINE_INSET_PX))
    deep = cv2.erode(m.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1)),
                     borderType=cv2.BORDER_REPLICATE).astype(bool)
    if not deep.any():
        return None
    uv = np.asarray(project.hairline.points, np.float64)
    px = side_view_to_photo(uv, "hairline", registration, head)
    inside = (px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)
    ij = np.clip(np.round(px).astype(int), 0, [w - 1, h - 1])
    move = inside & ~deep[ij[:, 1], ij[:, 0]]
    move[[0, -1]] = False  # its ends stay on the head's outline, where the scalp closes
    if not move.any():
        return None
    target = np.where(move[:, None], nearest_inside_px(deep, px), px)
    moved = stroke_to_side_view(target, "hairline", registration, head)
    return np.where(move[:, None], moved, uv)


def evaluate(project, *, context=None) -> dict:
    """IoU, boundary F (2 px) and orientation of a project against its photo, at the fit's settings."""
    from photohair.validate.photo_project import load_photo_context

    ctx = context or load_photo_context(project)
    prob = _Problem(ctx, 0.5, 0.0, FIT_GUIDES, FIT_STRANDS)
    m = prob.measure(prob.build_project(ctx.project))
    return {k: m[k] for k in ("silhouette_iou", "boundary_f_score", "orientation_deg")}


def write_fit(result: FitResult, project_path, out_path, *, source_path=None) -> dict:
    """Save a fit: the fitted project at ``out_path`` (never over ``source_path``), and beside it
    ``<name>.fit.json`` (before/after numbers, parameters, evaluations, time) and
    ``<name>.fit.png`` (before | after overlays).  Returns the paths written."""
    import cv2

    from photohair.errors import OutputError
    from photohair.io import save_project

    out = Path(out_path)
    if source_path is not None and out.resolve() == Path(source_path).resolve():
        raise OutputError(f"-o {out}: the fit never overwrites the project it fits; give another file name")
    if not out.parent.is_dir():
        raise OutputError(f"-o {out}: folder {out.parent} does not exist")
    stem = out.name[: -len(".project.json")] if out.name.endswith(".project.json") else out.stem
    js, png = out.with_name(stem + ".fit.json"), out.with_name(stem + ".fit.png")
    save_project(result.project, out)
    data = {"project": str(source_path) if source_path else None, "fitted": str(out), **result.to_dict()}
    tmp = js.with_name("." + js.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(js)
    if result.overlay_rgb is not None:
        tmp = png.with_name("." + png.stem + ".tmp.png")
        cv2.imwrite(str(tmp), cv2.cvtColor(result.overlay_rgb, cv2.COLOR_RGB2BGR))
        tmp.replace(png)
    return {"project": out, "json": js, "png": png}


def fit_project(project, *, mask=None, budget_s: float = DEFAULT_BUDGET_S, w_orient: float = 0.5,
                w_boundary: float = W_BOUNDARY, w_prior: float = 0.02, guides: int | None = FIT_GUIDES, strands: int = FIT_STRANDS,
                max_evaluations: int | None = None,
                progress: Callable[[float, str], None] | None = None,
                cancel: Callable[[], bool] | None = None, context=None) -> FitResult:
    """Fit a photo project's volume, example lengths, cut lines and face sphere to its photo.

    Parameters
    ----------
    project : Project or path-like
        A photo project (registered photo, strand strokes).
    mask : (H, W) bool, optional
        The photo's hair mask when known; else segmented from the strand strokes.
    budget_s : float
        Wall-clock budget of the whole fit (s): the search stops when the next evaluation and
        the check of the fitted file would not end within it (each timed as the last
        evaluation); at least one evaluation runs.
    w_orient, w_boundary, w_prior : float
        Weights of the orientation term, of the boundary term (1 - boundary F at 2 px on the
        closed silhouettes) and of the prior (the user's strokes).
    guides, strands : int
        Build settings during the search (at most the project's; guides None: the project's).
    max_evaluations : int, optional
        Stop after this many evaluations (whatever the clock says): a fit that does the same
        work on any machine.
    progress : callable(fraction, message), optional
    cancel : callable() -> bool, optional
        Polled between evaluations; True stops the search, keeping the best so far.

    Returns
    -------
    FitResult
        ``project`` is a new project (the given one and its file are not changed): the best
        evaluated state, never worse than the start.
    """
    from scipy.optimize import minimize

    from photohair.io import project_from_dict, project_to_dict
    from photohair.validate.photo_project import load_photo_context

    t0 = time.perf_counter()
    progress = progress or (lambda f, m: None)
    ctx = context or load_photo_context(project, mask=mask)
    prob = _Problem(ctx, w_orient, w_prior, guides, strands, w_boundary=w_boundary)
    progress(0.0, "first build")
    try:
        hs0 = prob.build_project(ctx.project)
    except PhotohairError as exc:
        if getattr(exc, "point_uv", None) is None:
            raise
        from photohair.validate.photo_project import photo_px_error
        raise type(exc)(photo_px_error(exc, ctx.registration)) from exc
    m0 = prob.measure(hs0)
    # the first build's one-off work (the examples inferred, the hulls shaped) is not what an
    # evaluation costs: the budget rule starts from the first evaluation's time
    last_eval_s = 0.0
    f0 = prob.score(m0)
    before = {**_numbers(m0), "objective": f0}
    n = len(prob.names)
    best = {"x": np.zeros(n), "f": f0, "m": m0}
    stopped = "converged"

    def fun(z):
        nonlocal stopped, last_eval_s
        if cancel is not None and cancel():
            stopped = "cancelled"
            raise _Stop
        if not np.any(z):  # the start: measured already
            return f0
        if max_evaluations is not None and prob.evaluations >= max_evaluations:
            stopped = "evaluations"
            raise _Stop
        # the next evaluation and the final check must end within the budget (one step always)
        if (prob.evaluations >= 1
                and time.perf_counter() - t0 + 2 * RESERVE_FACTOR * last_eval_s > budget_s):
            stopped = "budget"
            raise _Stop
        x = np.clip(np.asarray(z) * prob.scale, prob.lo, prob.hi)
        t = time.perf_counter()
        val, m = prob.objective(x)
        last_eval_s = time.perf_counter() - t
        if val < best["f"]:
            best.update(x=x, f=val, m=m)
        frac = min(1.0, (time.perf_counter() - t0) / budget_s)
        progress(frac, f"evaluation {prob.evaluations}: IoU {m['silhouette_iou']:.3f}, boundary F "
                       f"{m['boundary_f_score']:.2f}, orientation {m['orientation_deg']:.1f} deg "
                       f"(best IoU {best['m']['silhouette_iou']:.3f})")
        return val

    if n:
        # COBYLA (Powell's derivative-free trust region on linear models): its first n steps
        # go ``SEARCH_STEP`` along each parameter in turn, after which every step follows the
        # model: a few dozen evaluations (what a minute allows) already move every lever
        bounds = list(zip(prob.lo / prob.scale, prob.hi / prob.scale))
        try:
            minimize(fun, np.zeros(n), method="COBYLA", bounds=bounds,
                     options={"rhobeg": SEARCH_STEP, "tol": 0.02, "maxiter": 10_000})
        except _Stop:
            pass
    # the fitted file, as saved and read back, rebuilt: the best evaluation's own project, so
    # the check gives the search's number (inferences are remembered, so it costs one build)
    fitted = project_from_dict(json.loads(json.dumps(project_to_dict(prob.project_for(best["x"])))))
    progress(1.0, "measuring the fitted project as saved")
    m1 = prob.measure(prob.build_project(fitted))
    kept_start = not np.any(best["x"])
    if not kept_start and prob.score(m1) > f0:  # (a build that is not repeatable)
        fitted, kept_start, m1 = ctx.project, True, m0
    after = {**_numbers(m1), "objective": float(prob.score(m1)),
             "search_silhouette_iou": best["m"]["silhouette_iou"],
             "search_boundary_f_score": best["m"]["boundary_f_score"],
             "search_orientation_deg": best["m"]["orientation_deg"], "kept_start": bool(kept_start)}
    params = {name: (0.0 if kept_start else float(v)) for name, v in zip(prob.names, best["x"])}
    progress(1.0, f"done: IoU {m0['silhouette_iou']:.3f} -> {m1['silhouette_iou']:.3f} in "
                  f"{prob.evaluations} evaluations")
    return FitResult(fitted, before, after, params, prob.evaluations, time.perf_counter() - t0, stopped,
                     list(prob.history), _overlay(ctx, m0["render"].hair_mask, m1["render"].hair_mask))


def _numbers(m: dict) -> dict:
    return {k: m[k] for k in ("silhouette_iou", "boundary_f_score", "orientation_deg")}


def _overlay(ctx, before_mask, after_mask) -> np.ndarray:
    """Before | after: photo-only (orange), render-only (blue) and common (white) hair pixels."""
    from photohair.validate.report import mask_difference_image

    a = mask_difference_image(ctx.photo.rgb, ctx.mask, before_mask)
    b = mask_difference_image(ctx.photo.rgb, ctx.mask, after_mask)
    gap = np.full((a.shape[0], 8, 3), 255, np.uint8)
    return np.hstack([a, gap, b])


def _stretch(points: np.ndarray, factor: float) -> np.ndarray:
    """The polyline made ``factor`` times as long: shortened by cutting its end, lengthened by
    continuing along its last direction (its shape is kept)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    L = cum[-1] * factor
    if factor <= 1.0:
        keep = cum < L
        j = int(np.count_nonzero(keep))
        f = (L - cum[j - 1]) / max(seg[j - 1], 1e-12)
        end = points[j - 1] + f * (points[j] - points[j - 1])
        return np.vstack([points[:j], end])
    d = points[-1] - points[-2]
    d = d / max(np.linalg.norm(d), 1e-12)
    return np.vstack([points, points[-1] + d * (L - cum[-1])])
