"""Fit a photo project to its photo (issue 12, item 2): refine what the user drew toward the photo.

The user's strokes give the style; the photo says how long the hair is, how far it stands off
the head and where it ends.  :func:`fit_project` searches, with a derivative-free optimiser
(scipy's Powell on a normalised parameter vector), over

* the length of the example strands (every inferred ``length_m`` times ``exp(x)``),
* the volume offsets (every volume-stroke point moved along the head's distance gradient, its
  distance to the head scaled by ``exp(x)``),
* the cut lines (all cut strokes moved up or down, metres),
* the face sphere's radius (``exp(x)`` times),

with Powell's method (bounded line searches along each parameter in turn), minimising
``(1 - IoU) + w_orient * orientation / 90 + w_prior * |x / scale|^2`` on the photo's
hair mask: silhouette IoU and orientation agreement of coverage-true renders from the photo's
camera, with the user's strokes (x = 0) as the prior.  Each evaluation rebuilds the hair at the
fit's reduced settings (the example inferences are computed once and reused), so the search runs
within a time budget (default 60 s); ``progress`` is called after each evaluation and ``cancel``
stops the search (the best parameters so far are kept).  The result is a new project: the user's
file is never changed.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from photohair.errors import PhotohairError

__all__ = ["FitResult", "fit_project", "write_fit", "evaluate", "DEFAULT_BUDGET_S"]

#: Default time budget of a fit (s).
DEFAULT_BUDGET_S = 60.0
#: Build settings during the search: the IoU of a coverage-true render does not depend on the
#: strand count, and 60 guides keep the silhouette.
FIT_GUIDES = 50
FIT_STRANDS = 1000
#: Scale of each kind of parameter in the prior (one "unit" of change).
PRIOR_SCALE = {"length": 0.4, "volume": 0.7, "cut": 0.03, "sphere": 0.4}
#: Bounds of each kind (in its own units).
BOUNDS = {"length": (-1.2, 1.0), "volume": (-1.5, 1.0), "cut": (-0.08, 0.08), "sphere": (-0.7, 0.5)}


@dataclass(frozen=True, eq=False)
class FitResult:
    """What :func:`fit_project` found.

    Attributes
    ----------
    project : Project
        The fitted project (a new one).
    before, after : dict
        ``silhouette_iou``, ``orientation_deg`` and ``objective`` of the start and of the fit, at
        the fit's settings.
    parameters : dict
        The fitted values by name (``volume``, ``cut``, ``length``, ``sphere``).
    evaluations : int
    elapsed_s : float
    stopped : str
        ``"converged"``, ``"budget"`` or ``"cancelled"``.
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


class _InferCache:
    """``infer_strand`` remembered by stroke, root, clamp and obstacles (offsets to 0.5 mm)."""

    def __init__(self):
        from photohair.sketch import infer_strand

        self._infer = infer_strand
        self._memo = {}

    def __call__(self, points, *, root_direction=None, root_m=None, obstacles=(), elements=None,
                 model="paper"):
        key = (np.asarray(points, np.float64).tobytes(), np.round(np.asarray(root_m, float), 6).tobytes(),
               np.round(np.asarray(root_direction, float), 6).tobytes(), elements, model,
               tuple((type(o).__name__, round(float(np.mean(getattr(o, "offset_m", 0.0))) * 2000))
                     for o in obstacles))
        if key not in self._memo:
            self._memo[key] = self._infer(points, root_direction=root_direction, root_m=root_m,
                                          obstacles=obstacles, elements=elements, model=model)
        return self._memo[key]


def _move_volume(points_uv, dist, factor: float) -> np.ndarray:
    """Volume stroke with each point's distance to the head scaled by ``factor`` (along the
    distance gradient, in the sagittal plane)."""
    from photohair.style.volume import side_view_to_sagittal

    p = np.asarray(points_uv, np.float64)
    q = side_view_to_sagittal(p)
    d = dist.sample(q)
    g = dist.gradient(q)[:, [2, 1]]
    g /= np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)
    d = np.where(np.isfinite(d), np.maximum(d, 0.0), 0.0)
    return p + ((factor - 1.0) * d)[:, None] * g


class _Problem:
    """The parameter vector <-> project edits, and the objective."""

    def __init__(self, ctx, w_orient, w_prior, guides, strands):
        from photohair.validate.compare import ORIENTATION_SIGMA_PX, _bbox
        from photohair.photo.orientation import orientation_field

        self.ctx = ctx
        p = ctx.project.with_settings(guides=min(guides, ctx.project.settings.guides),
                                      strands=min(strands, ctx.project.settings.strands))
        self.base = p
        self.w_orient, self.w_prior = w_orient, w_prior
        self.infer = _InferCache()
        self.names, self.kinds = [], []
        # the strongest levers first: Powell searches the directions in this order
        if p.volume is not None:
            self.names.append("volume")
            self.kinds.append("volume")
        if p.cut_strokes:
            self.names.append("cut")
            self.kinds.append("cut")
        self.names.append("length")
        self.kinds.append("length")
        if p.face_sphere is not None and p.face_sphere.enabled:
            self.names.append("sphere")
            self.kinds.append("sphere")
        self.scale = np.array([PRIOR_SCALE[k] for k in self.kinds])
        self.lo = np.array([BOUNDS[k][0] for k in self.kinds])
        self.hi = np.array([BOUNDS[k][1] for k in self.kinds])
        self.lengths0 = None
        self.dist = ctx.head.distance_field
        w, h = ctx.size
        self.roi = _bbox(ctx.mask, 8)
        self.sigma = ORIENTATION_SIGMA_PX
        f = orientation_field(ctx.photo.rgb, method="structure_tensor", sigma_px=self.sigma, roi=self.roi)
        self.photo_angle = f.angle_rad
        self.evaluations = 0
        self.history = []

    def project_for(self, x, base=None):
        from photohair.io import FaceSphere, Stroke

        p = base if base is not None else self.base
        overrides = {}
        for xi, name, kind in zip(x, self.names, self.kinds):
            if kind == "length" and self.lengths0 is not None:
                for sid, length in self.lengths0.items():
                    overrides[sid] = {"length_m": float(length * np.exp(xi))}
            elif kind == "volume":
                v = p.volume
                p = p.replace_stroke(v.id, Stroke("volume", _move_volume(v.points, self.dist, float(np.exp(xi))),
                                                  raw_points=v.raw_points, id=v.id))
            elif kind == "cut":
                for c in p.cut_strokes:
                    p = p.replace_stroke(c.id, Stroke("cut", c.points + np.array([0.0, float(xi)]),
                                                      raw_points=c.raw_points, id=c.id))
            elif kind == "sphere":
                fs = p.face_sphere
                p = p.with_face_sphere(FaceSphere(fs.center_m, float(fs.radius_m * np.exp(xi)), fs.enabled))
        return p, overrides

    def build(self, x, base=None):
        from photohair.style import build_hairstyle

        p, overrides = self.project_for(x, base)
        return p, build_hairstyle(p, head=self.ctx.head, overrides=overrides or None, infer=self.infer)

    def measure(self, hs):
        from photohair.validate.compare import composite_over, render_for_photo
        from photohair.validate.metrics import orientation_agreement_deg, silhouette_iou
        from photohair.photo.orientation import orientation_field

        w, h = self.ctx.size
        r = render_for_photo(hs, self.ctx.head, self.ctx.registration, w, h, colour=self.ctx.colour)
        iou = silhouette_iou(self.ctx.mask, r.hair_mask)
        comp = composite_over(r.rgba, self.ctx.photo.rgb)
        f = orientation_field(comp, method="structure_tensor", sigma_px=self.sigma, roi=self.roi)
        x0, y0, x1, y1 = self.roi
        common = (self.ctx.mask & r.hair_mask)[y0:y1, x0:x1]
        orient = orientation_agreement_deg(self.photo_angle, f.angle_rad, common) if common.any() else 90.0
        return float(iou), float(orient), r

    def objective(self, x):
        try:
            _, hs = self.build(x)
            iou, orient, _ = self.measure(hs)
        except PhotohairError:
            iou, orient = 0.0, 90.0
        prior = float(np.sum((np.asarray(x) / self.scale) ** 2))
        value = (1.0 - iou) + self.w_orient * orient / 90.0 + self.w_prior * prior
        self.evaluations += 1
        self.history.append(value)
        return value, iou, orient


def evaluate(project, *, context=None) -> dict:
    """IoU and orientation of a project against its photo, at the fit's settings."""
    from photohair.validate.photo_project import load_photo_context

    ctx = context or load_photo_context(project)
    prob = _Problem(ctx, 0.5, 0.0, FIT_GUIDES, FIT_STRANDS)
    _, hs = prob.build(np.zeros(0)) if not prob.names else prob.build(np.zeros(len(prob.names)))
    iou, orient, _ = prob.measure(hs)
    return {"silhouette_iou": iou, "orientation_deg": orient}


def write_fit(result: FitResult, project_path, out_path, *, source_path=None) -> dict:
    """Save a fit: the fitted project at ``out_path`` (never over ``source_path``), and beside it
    ``<name>.fit.json`` (before/after numbers, parameters, evaluations, time) and
    ``<name>.fit.png`` (before | after overlays).  Returns the paths written."""
    import json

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
                w_prior: float = 0.02, guides: int = FIT_GUIDES, strands: int = FIT_STRANDS,
                progress: Callable[[float, str], None] | None = None,
                cancel: Callable[[], bool] | None = None, context=None) -> FitResult:
    """Fit a photo project's example lengths, volume, cut lines and face sphere to its photo.

    Parameters
    ----------
    project : Project or path-like
        A photo project (registered photo, strand strokes).
    mask : (H, W) bool, optional
        The photo's hair mask when known; else segmented from the strand strokes.
    budget_s : float
        Wall-clock budget of the whole fit (s): the search stops in time for the final check of
        the fitted file (one build with the example inference); the evaluation running at the
        deadline may end a little after it.
    w_orient, w_prior : float
        Weights of the orientation term and of the prior (the user's strokes).
    guides, strands : int
        Build settings during the search (at most the project's).
    progress : callable(fraction, message), optional
    cancel : callable() -> bool, optional
        Polled between evaluations; True stops the search, keeping the best so far.

    Returns
    -------
    FitResult
        ``project`` is a new project (the given one and its file are not changed).
    """
    from scipy.optimize import minimize

    from photohair.validate.photo_project import load_photo_context

    t0 = time.perf_counter()
    progress = progress or (lambda f, m: None)
    ctx = context or load_photo_context(project, mask=mask)
    prob = _Problem(ctx, w_orient, w_prior, guides, strands)
    progress(0.0, "first build (example strands inferred once)")
    t_first = time.perf_counter()
    try:
        _, hs0 = prob.build(np.zeros(len(prob.names)))
    except PhotohairError as exc:
        if getattr(exc, "point_uv", None) is None:
            raise
        from photohair.validate.photo_project import photo_px_error
        raise type(exc)(photo_px_error(exc, ctx.registration)) from exc
    prob.lengths0 = {e.stroke_id: float(e.params.length_m) for e in hs0.examples}
    iou0, or0, r0 = prob.measure(hs0)
    # the search stops early enough for the check of the saved file (a build with the example
    # inference, like the first one) to end within the budget
    deadline = budget_s - 1.2 * (time.perf_counter() - t_first)
    f0 = (1.0 - iou0) + w_orient * or0 / 90.0
    before = {"silhouette_iou": iou0, "orientation_deg": or0, "objective": f0}
    n = len(prob.names)
    best = {"x": np.zeros(n), "f": f0, "iou": iou0, "orient": or0}
    stopped = "converged"

    def fun(z):
        nonlocal stopped
        if cancel is not None and cancel():
            stopped = "cancelled"
            raise _Stop
        if time.perf_counter() - t0 > deadline and prob.evaluations >= 1:  # at least one step
            stopped = "budget"
            raise _Stop
        x = np.clip(np.asarray(z) * prob.scale, prob.lo, prob.hi)
        val, iou, orient = prob.objective(x)
        if val < best["f"]:
            best.update(x=x, f=val, iou=iou, orient=orient)
        frac = min(1.0, (time.perf_counter() - t0) / budget_s)
        progress(frac, f"evaluation {prob.evaluations}: IoU {iou:.3f}, orientation {orient:.1f} deg "
                       f"(best IoU {best['iou']:.3f})")
        return val

    if n:
        # Powell: a bounded line search along each parameter in turn, then along the
        # combined direction; derivative-free, and the first sweep already moves every lever
        bounds = list(zip(prob.lo / prob.scale, prob.hi / prob.scale))
        try:
            minimize(fun, np.zeros(n), method="Powell", bounds=bounds,
                     options={"xtol": 0.05, "ftol": 1e-3, "maxfev": 10_000})
        except _Stop:
            pass
    fitted, _ = prob.project_for(best["x"], base=ctx.project)
    # the length factor is build-time only: it is written by drawing the strand strokes that
    # much longer or shorter, and the fitted file is measured as saved (inferred afresh)
    fitted = _with_lengths(fitted, prob, best["x"])
    progress(1.0, "measuring the fitted project as saved")
    check = _Problem(dataclasses.replace(ctx, project=fitted), w_orient, 0.0, guides, strands)
    _, hs1 = check.build(np.zeros(len(check.names)))
    iou1, or1, r1 = check.measure(hs1)
    after = {"silhouette_iou": iou1, "orientation_deg": or1,
             "objective": float((1.0 - iou1) + w_orient * or1 / 90.0),
             "search_silhouette_iou": best["iou"], "search_orientation_deg": best["orient"]}
    params = {name: float(v) for name, v in zip(prob.names, best["x"])}
    progress(1.0, f"done: IoU {iou0:.3f} -> {best['iou']:.3f} in {prob.evaluations} evaluations")
    return FitResult(fitted, before, after, params, prob.evaluations, time.perf_counter() - t0, stopped,
                     list(prob.history), _overlay(ctx, r0.hair_mask, r1.hair_mask))


def _overlay(ctx, before_mask, after_mask) -> np.ndarray:
    """Before | after: photo-only (orange), render-only (blue) and common (white) hair pixels."""
    from photohair.validate.report import mask_difference_image

    a = mask_difference_image(ctx.photo.rgb, ctx.mask, before_mask)
    b = mask_difference_image(ctx.photo.rgb, ctx.mask, after_mask)
    gap = np.full((a.shape[0], 8, 3), 255, np.uint8)
    return np.hstack([a, gap, b])


def _with_lengths(project, prob, x):
    """Scale each strand stroke by the fitted length factor (the stroke is what a project
    stores; drawn longer, the inferred strand is longer)."""
    from photohair.io import Stroke

    p = project
    for xi, kind in zip(x, prob.kinds):
        if kind != "length" or abs(xi) < 1e-9:
            continue
        for s in p.strand_strokes:
            pts = np.asarray(s.points, np.float64)
            p = p.replace_stroke(s.id, Stroke("strand", _stretch(pts, float(np.exp(xi))), raw_points=s.raw_points,
                                              id=s.id))
    return p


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

