"""Fit a photo project to its photo (issue 12, item 2): refine what the user drew toward the photo.

The user's strokes give the style; the photo says how long the hair is, how far it stands off
the head and where it ends.  :func:`fit_project` runs three stages on the photo's hair mask:

1. **the hairline off the skin** (a hairline traced on the edge of the photo's hair roots
   strands on the skin beyond it, where no cut reaches them): its points on the edge moved into
   the hair (:func:`photohair.validate.fit_levers.hairline_targets`), kept when it pays; then
   each ponytail's tail to the outline the photo shows across its axis, kept when it pays
   (:class:`photohair.validate.tail_width.TailLever`);
2. **the outline, point by point** (:mod:`photohair.validate.fit_outline`): after each build the
   coverage-true render's outline is compared with the photo's along each cut-stroke point's
   normal and each volume-stroke point's distance gradient, and the points move by the local
   residual (Gauss-Newton with the identity Jacobian: damped, smoothed, bounded, the user's
   strokes as the prior), a step kept only when it lowers the objective;
3. **the global levers** (:mod:`photohair.validate.fit_levers`: the example lengths, the face
   sphere, what is left of the hairline and tail levers) on what the first stages left, searched by a
   derivative-free optimiser (scipy's COBYLA, Powell's trust region on linear models, on a
   normalised parameter vector).

All three minimise ``(1 - IoU) + w_boundary * (1 - F) + w_orient * orientation / 90 + w_prior * prior``:
silhouette IoU, boundary F-score (2 px, closed silhouettes: the acceptance's outline measure)
and orientation agreement of coverage-true renders from the photo's camera.  Every evaluation
builds the project exactly as it will be saved (the strokes edited, at the project's own
settings; inferences are remembered by stroke, so an unchanged stroke is not inferred again),
so the best evaluation is what the fitted file gives: the fit returns the best evaluated state,
the start if nothing beat it, and the check of the saved file confirms it.  The search stops at
a time budget (default 60 s), after ``max_evaluations`` (of all stages together), or when
``cancel`` says so; ``progress`` is called after each evaluation.  The result is a new project
made of ordinary strokes: the user's file is never changed.

**Two starts.**  A fit usually runs on a project with strokes ``propose`` added (its volume
stroke replaces the user's); the proposal can start the fit below what the user traced (on a
three-quarter photo, a volume and cuts from an imperfect hair mask).  Given the user's own
project (``traced``), the fit measures both, starts from the one its objective scores better
and reports which (``start``), so its end is never worse, by its own objective, than either.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from photohair.errors import PhotohairError
from photohair.validate.fit_levers import FIT_GUIDES, FIT_STRANDS, W_BOUNDARY, FitProblem
from photohair.validate.fit_output import read_fit, write_fit

__all__ = ["FitResult", "fit_project", "write_fit", "read_fit", "evaluate", "DEFAULT_BUDGET_S"]

#: Default time budget of a fit (s).
DEFAULT_BUDGET_S = 60.0
#: First step of the search along each parameter, in prior-scale units.
SEARCH_STEP = 0.5
#: The global search has converged when COBYLA's trust region radius shrinks to this
#: (prior-scale units).
SEARCH_TOL = 0.02
#: scipy's COBYLA status for "the trust region radius reaches its lower bound" (its success).
COBYLA_SMALL_TRUST_REGION = 0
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
        The fitted values by name: the global levers (``length:<stroke id>``, ``sphere``,
        ``hairline``, ``tail:<tie id>``), the first stage's whole steps (``hairline_step``,
        ``tail:<tie id>_step``: 1 when taken) and the outline correction's RMS shifts
        (``outline_cut_rms_m``, ``outline_volume_rms_m``, metres) and steps kept
        (``outline_steps_kept``); all 0 when the start was kept.
    evaluations : int
    elapsed_s : float
    start : str
        The state the stages started from: ``"given"`` (the project fitted) or ``"traced"``
        (the user's own project, scored better by the objective; ``before`` holds both as
        ``candidates``).
    stopped : str
        Why the fit ended: ``"converged"`` only when the global search's convergence test
        passed (COBYLA's trust region shrank to its tolerance: no step of that size along its
        model lowers the objective); ``"stages_done"`` when every stage ran to its end without
        such a test (no global lever to search, so the bounded outline rounds were the last
        stage, or COBYLA ended on its iteration cap); ``"budget"``, ``"evaluations"`` or
        ``"cancelled"`` when that stopped it first.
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
    start: str = "given"

    @property
    def converged(self) -> bool:
        """True only when the search's convergence test passed (``stopped == "converged"``)."""
        return self.stopped == "converged"

    def to_dict(self) -> dict:
        return {"before": self.before, "after": self.after, "parameters": self.parameters,
                "evaluations": self.evaluations, "elapsed_s": self.elapsed_s, "stopped": self.stopped,
                "start": self.start, "history": [float(h) for h in self.history]}


class _Stop(Exception):
    pass


def evaluate(project, *, context=None) -> dict:
    """IoU, boundary F (2 px) and orientation of a project against its photo, at the fit's settings."""
    from photohair.validate.photo_project import load_photo_context

    ctx = context or load_photo_context(project)
    prob = FitProblem(ctx, 0.5, 0.0, FIT_GUIDES, FIT_STRANDS)
    m = prob.measure(prob.build_project(ctx.project))
    return {k: m[k] for k in ("silhouette_iou", "boundary_f_score", "orientation_deg")}


def fit_project(project, *, mask=None, budget_s: float = DEFAULT_BUDGET_S, w_orient: float = 0.5,
                w_boundary: float = W_BOUNDARY, w_prior: float = 0.02, guides: int | None = FIT_GUIDES,
                strands: int | None = FIT_STRANDS, max_evaluations: int | None = None,
                progress: Callable[[float, str], None] | None = None,
                cancel: Callable[[], bool] | None = None, context=None, traced=None) -> FitResult:
    """Fit a photo project's cut and volume strokes, example lengths, hairline and face sphere to
    its photo.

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
    guides, strands : int or None
        Build settings during the search (at most the project's; None: the project's).
    max_evaluations : int, optional
        Stop after this many evaluations of all stages together (whatever the clock says): a
        fit that does the same work on any machine.
    progress : callable(fraction, message), optional
    cancel : callable() -> bool, optional
        Polled before each evaluation; True stops the search, keeping the best so far.
    traced : Project or path-like, optional
        The user's own project (e.g. the one ``propose`` was run on), with the same photo: a
        second candidate start, measured against the same hair mask; the stages start from
        the better of the two by the objective (``FitResult.start``).

    Returns
    -------
    FitResult
        ``project`` is a new project (the given one and its file are not changed): the best
        evaluated state, never worse than the start (the better of ``project`` and
        ``traced``).
    """
    from scipy.optimize import minimize

    from photohair.io import project_from_dict, project_to_dict
    from photohair.validate.fit_outline import correct_outline
    from photohair.validate.photo_project import load_photo_context

    t0 = time.perf_counter()
    progress = progress or (lambda f, m: None)
    ctx = context or load_photo_context(project, mask=mask)
    tp = None if traced is None else _traced_project(traced, ctx.project)
    prob = FitProblem(ctx, w_orient, w_prior, guides, strands, w_boundary=w_boundary)
    progress(0.0, "first build")
    try:
        hs0 = prob.build_project(ctx.project)
    except PhotohairError as exc:
        if getattr(exc, "point_uv", None) is None:
            raise
        from photohair.validate.photo_project import photo_px_error
        raise type(exc)(photo_px_error(exc, ctx.registration)) from exc
    m0 = prob.measure(hs0)
    f0 = prob.score(m0)
    start, start_project = "given", ctx.project
    candidates = {"given": {**_numbers(m0), "objective": f0}}
    if tp is not None:
        progress(0.0, "first build of the traced project")
        mt = prob.measure(prob.build_project(tp))
        ft = prob.score(mt)
        candidates["traced"] = {**_numbers(mt), "objective": ft}
        if ft < f0:  # the user's own strokes score better: the stages start from them
            start, start_project, m0, f0 = "traced", tp, mt, ft
            prob.rebase(tp)
    before = {**_numbers(m0), "objective": f0, "start": start, "candidates": candidates}
    state = {"stopped": None, "last_eval_s": 0.0, "t_eval": 0.0, "best_m": m0}

    def may_evaluate() -> bool:
        """False (and why, in ``state``) when the next evaluation must not run."""
        if cancel is not None and cancel():
            state["stopped"] = "cancelled"
            return False
        if max_evaluations is not None and prob.evaluations >= max_evaluations:
            state["stopped"] = "evaluations"
            return False
        # the next evaluation and the final check must end within the budget (one always runs);
        # the first build's one-off work (the examples inferred) is not what an evaluation costs
        if (prob.evaluations >= 1
                and time.perf_counter() - t0 + 2 * RESERVE_FACTOR * state["last_eval_s"] > budget_s):
            state["stopped"] = "budget"
            return False
        state["t_eval"] = time.perf_counter()
        return True

    def evaluated(val, m, best_m):
        state["last_eval_s"] = time.perf_counter() - state["t_eval"]
        frac = min(1.0, (time.perf_counter() - t0) / budget_s)
        progress(frac, f"evaluation {prob.evaluations}: IoU {m['silhouette_iou']:.3f}, boundary F "
                       f"{m['boundary_f_score']:.2f}, orientation {m['orientation_deg']:.1f} deg "
                       f"(best IoU {best_m['silhouette_iou']:.3f})")

    # stage 1: the hairline off the skin (its roots hang strands outside every cut, where the
    # outline's residuals cannot reach them), all the way in, then each ponytail's tail to the
    # outline the photo shows; a lever that does not pay stays for the last stage
    f1, m1, steps = f0, m0, {}
    for direct in [n for n in prob.names if n == "hairline" or n.startswith("tail:")]:
        if not may_evaluate():
            break
        x = np.where(np.asarray(prob.names) == direct, 1.0, 0.0)
        val, m = prob.objective(x)
        evaluated(val, m, m1 if val >= f1 else m)
        if val < f1:
            f1, m1, steps[direct] = val, m, 1.0
            prob.rebase(prob.project_for(x), prob.local_prior + float(np.sum((x / prob.scale) ** 2)))

    # stage 2: the cut and volume strokes, point by point, onto the photo's outline
    local = {"best_m": m1, "best_f": f1}

    def after_local(val, m):
        if val < local["best_f"]:
            local.update(best_f=val, best_m=m)
        evaluated(val, m, local["best_m"])

    if state["stopped"] is None:
        base, local_prior, f1, m1, outline_info = correct_outline(prob, m1, f1, may_evaluate, after_local)
        prob.rebase(base, local_prior)
    else:
        outline_info = {}

    # stage 3: the global levers on what it left
    n = len(prob.names)
    best = {"x": np.zeros(n), "f": f1, "m": m1}

    def fun(z):
        if not np.any(z):  # the start of this stage: measured already
            return f1
        if not may_evaluate():
            raise _Stop
        x = np.clip(np.asarray(z) * prob.scale, prob.lo, prob.hi)
        val, m = prob.objective(x)
        if val < best["f"]:
            best.update(x=x, f=val, m=m)
        evaluated(val, m, best["m"])
        return val

    if n and state["stopped"] is None:
        # COBYLA (Powell's derivative-free trust region on linear models): its first n steps
        # go ``SEARCH_STEP`` along each parameter in turn, after which every step follows the
        # model: a few dozen evaluations (what a minute allows) already move every lever
        bounds = list(zip(prob.lo / prob.scale, prob.hi / prob.scale))
        try:
            res = minimize(fun, np.zeros(n), method="COBYLA", bounds=bounds,
                           options={"rhobeg": SEARCH_STEP, "tol": SEARCH_TOL, "maxiter": 10_000})
        except _Stop:
            pass
        else:
            if res.status == COBYLA_SMALL_TRUST_REGION:
                state["stopped"] = "converged"
    if state["stopped"] is None:
        state["stopped"] = "stages_done"
    # the fitted file, as saved and read back, rebuilt: the best evaluation's own project, so
    # the check gives the search's number (inferences are remembered, so it costs one build)
    kept_start = prob.base is start_project and not np.any(best["x"])
    fitted, m_saved = start_project, m0
    if not kept_start:
        fitted = project_from_dict(json.loads(json.dumps(project_to_dict(prob.project_for(best["x"])))))
        progress(1.0, "measuring the fitted project as saved")
        m_saved = prob.measure(prob.build_project(fitted))
        if prob.score(m_saved, local_prior=0.0) > f0:  # (a build that is not repeatable)
            fitted, kept_start, m_saved = start_project, True, m0
    after = {**_numbers(m_saved), "objective": float(prob.score(m_saved, local_prior=0.0)),
             "search_silhouette_iou": best["m"]["silhouette_iou"],
             "search_boundary_f_score": best["m"]["boundary_f_score"],
             "search_orientation_deg": best["m"]["orientation_deg"], "kept_start": bool(kept_start)}
    params = {name: float(v) for name, v in zip(prob.names, best["x"])}
    params.update(outline_info, hairline_step=steps.pop("hairline", 0.0),
                  **{f"{k}_step": a for k, a in steps.items()})
    if kept_start:
        params = {k: 0.0 for k in params}
    progress(1.0, f"done: IoU {m0['silhouette_iou']:.3f} -> {m_saved['silhouette_iou']:.3f} in "
                  f"{prob.evaluations} evaluations")
    return FitResult(fitted, before, after, params, prob.evaluations, time.perf_counter() - t0,
                     state["stopped"], list(prob.history),
                     _overlay(ctx, m0["render"].hair_mask, m_saved["render"].hair_mask), start=start)


def _traced_project(traced, given):
    """The user's traced project (a Project, or loaded from its path), checked to show the same
    photo with the same registration as the project fitted: it is scored against that one's
    hair mask and camera."""
    from photohair.io import Project, load_project

    tp = traced if isinstance(traced, Project) else load_project(traced)
    same = (tp.photo is not None and given.photo is not None
            and Path(tp.photo.image).resolve() == Path(given.photo.image).resolve()
            and tp.photo.registration == given.photo.registration)
    if not same:
        raise PhotohairError("the traced project must show the same photo, registered the same way, as the "
                             "project fitted (it is a second start of the same fit)")
    return tp


def _numbers(m: dict) -> dict:
    return {k: m[k] for k in ("silhouette_iou", "boundary_f_score", "orientation_deg")}


def _overlay(ctx, before_mask, after_mask) -> np.ndarray:
    """Before | after: photo-only (orange), render-only (blue) and common (white) hair pixels."""
    from photohair.validate.report import mask_difference_image

    a = mask_difference_image(ctx.photo.rgb, ctx.mask, before_mask)
    b = mask_difference_image(ctx.photo.rgb, ctx.mask, after_mask)
    gap = np.full((a.shape[0], 8, 3), 255, np.uint8)
    return np.hstack([a, gap, b])
