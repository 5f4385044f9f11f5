"""Local outline correction of a photo fit (issue 12, item 2): the cut and volume strokes moved
point by point onto the photo's outline.

A global lever moves every point of a stroke together; an outline within 2 px needs each part
of it in its place.  This is an iterative closest-edge correction (ICP-like, Gauss-Newton with
the identity Jacobian).  After a build, the coverage-true render from the photo's camera and
the photo's hair mask are closed into silhouettes (as the boundary F-score sees them,
:func:`photohair.validate.metrics.closed_silhouette`), and along each stroke point's direction of
motion -- a cut point along its stroke's normal, toward the outside of the photo's hair; a
volume point along the head's distance gradient -- the outward edge of each silhouette nearest
to the point is found (sub-pixel, within ``REACH_PX``).  The residual is the signed distance
from the render's edge to the photo's.  A cut moves the edge of the hair it trims by as much as
it moves, and the volume stroke's envelope the hair's outer layer, so each point moves by its
residual, damped (``STEP``), smoothed along the stroke (weighted by where both edges were
found), and bounded to ``MAX_SHIFT_M`` from the stroke the user drew (the prior, also in the
objective: the mean square shift over ``PRIOR_SCALE_M``).  Where the hair ends before a cut
(the render's edge more than ``ACTIVE_PX`` inside it) the cut does not make the outline there:
it goes onto the photo's edge where that lies inside the render's, and stays where the render
falls short (pulled in there it would trim the strands running along the outline) or reaches
beyond the cut by more than a ribbon (that hair does not cross the cut: it is rooted outside).

Each step is one evaluation (build, render, score), for the cuts and the volume in turn; a
step is kept only when it lowers the objective, otherwise it is halved.  The corrected strokes
are ordinary strokes (resampled every ``SPACING_PX`` along the user's), so the saved project
rebuilds to what was measured.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from photohair.polyline import resample_spacing

__all__ = ["OutlineTrack", "outline_tracks", "edge_offsets_px", "outline_step", "apply_shifts", "shift_prior",
           "correct_outline", "REACH_PX", "SPACING_PX", "MAX_SHIFT_M", "STEP"]

#: How far along a point's direction of motion an edge is looked for, each way (px).
REACH_PX = 30.0
#: Spacing of the corrected strokes' points (px): the user's stroke resampled (finer than the
#: outline's wiggles that 2 px can see; a proposed stroke's points are 6 px apart).
SPACING_PX = 3.0
#: Smoothing of the residuals along a stroke (Gaussian sigma, px of arc).
SMOOTH_PX = 3.0
#: Farthest a point moves from where the user drew it (m), by kind.
MAX_SHIFT_M = {"cut": 0.02, "volume": 0.03}
#: Scale of a point's shift in the prior (m): one unit of the objective's prior per this RMS.
PRIOR_SCALE_M = {"cut": 0.004, "volume": 0.006}
#: Damping of the Gauss-Newton step (1 = the full residual).
STEP = 0.8
#: A step is tried again halved when it does not lower the objective, down to this (0.8, then
#: 0.4: a minute holds a dozen evaluations on a loaded machine).
MIN_STEP = 0.3
#: A group's steps stop when none of its points would move this far (px).
MIN_MOVE_PX = 0.5
#: A cut makes the render's edge where that edge lies at most this far inside it (px): the
#: strands' ribbons end there (their half-width and the silhouette's closing reach ~3 px).
ACTIVE_PX = 3.0
#: ... and beyond it by at most this (px): a strand crossing a cut at a slant ends in the
#: corner of its ribbon.
BEYOND_PX = 4.0
#: Closing radius of the silhouettes (px): the boundary F-score's.
CLOSING_PX = 3
#: Rounds of steps (each round one step per kind of stroke).
ROUNDS = 4


class _Halt(Exception):
    pass


@dataclass(frozen=True, eq=False)
class OutlineTrack:
    """One stroke under correction.

    Attributes
    ----------
    stroke_id : str
    kind : {"cut", "volume"}
    base_px : (n, 2) float64
        The user's stroke resampled every ``SPACING_PX``, photo pixels.
    outward : float
        +1 or -1: the side of the stroke's left normal that is outside the photo's hair (cuts).
    """

    stroke_id: str
    kind: str
    base_px: np.ndarray
    outward: float = 1.0


def _normals(px: np.ndarray) -> np.ndarray:
    """Unit left normals (n, 2) of a polyline in pixels (central differences)."""
    t = np.gradient(px, axis=0)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    return np.column_stack([t[:, 1], -t[:, 0]])


def _signed_distance(sil: np.ndarray) -> np.ndarray:
    """Distance (px) to the silhouette's edge, positive inside."""
    import cv2

    u8 = sil.astype(np.uint8)
    inside = cv2.distanceTransform(u8, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    outside = cv2.distanceTransform(1 - u8, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return inside - outside


def outline_tracks(project, registration, photo_silhouette, *, spacing_px: float = SPACING_PX) -> tuple:
    """The project's cut strokes and volume stroke as :class:`OutlineTrack`\\ s (resampled)."""
    sd = _signed_distance(np.asarray(photo_silhouette, bool))
    h, w = sd.shape
    out = []
    strokes = list(project.cut_strokes) + ([project.volume] if project.volume is not None else [])
    for s in strokes:
        px = np.asarray(registration.to_pixels(np.asarray(s.points, np.float64)), np.float64)
        px = resample_spacing(px, spacing_px)
        side = 1.0
        if s.kind == "cut":  # which side is outside the photo's hair: where its distance falls
            n = _normals(px)
            a, b = (np.clip(np.round(px + k * 4.0 * n).astype(int), 0, [w - 1, h - 1]) for k in (1, -1))
            side = 1.0 if np.sum(sd[a[:, 1], a[:, 0]] - sd[b[:, 1], b[:, 0]]) <= 0 else -1.0
        out.append(OutlineTrack(s.id, s.kind, px, side))
    return tuple(out)


def edge_offsets_px(silhouette, points_px, directions_px, *, reach_px: float = REACH_PX,
                    step_px: float = 0.5) -> np.ndarray:
    """Signed position of a silhouette's outward edge along each point's direction (px).

    Along ``points + t directions`` (``directions`` unit vectors pointing out of the hair),
    ``t`` in ``[-reach_px, reach_px]``, the silhouette (bilinear) falls through 0.5; the result
    is the ``t`` of that crossing nearest to the point (positive: the edge lies beyond it), NaN
    where it has none within reach.

    Returns
    -------
    (n,) float64
    """
    from scipy.ndimage import map_coordinates

    p = np.asarray(points_px, np.float64).reshape(-1, 2)
    d = np.asarray(directions_px, np.float64).reshape(-1, 2)
    t = np.arange(-reach_px, reach_px + 0.5 * step_px, step_px)
    q = p[:, None, :] + t[None, :, None] * d[:, None, :]
    v = map_coordinates(np.asarray(silhouette, np.float32), [q[..., 1].ravel(), q[..., 0].ravel()], order=1,
                        mode="constant", cval=0.0).reshape(q.shape[:2])
    a, b = v[:, :-1], v[:, 1:]
    cross = (a >= 0.5) & (b < 0.5)
    frac = (a - 0.5) / np.maximum(a - b, 1e-9)
    tc = np.where(cross, t[None, :-1] + frac * step_px, np.inf)
    k = np.argmin(np.abs(tc), axis=1)
    best = tc[np.arange(len(p)), k]
    return np.where(np.isfinite(best), best, np.nan)


def _smooth_along(values: np.ndarray, weights: np.ndarray, px: np.ndarray, sigma_px: float) -> np.ndarray:
    """Weighted Gaussian smoothing over arc length; 0 where no weight is near."""
    seg = np.linalg.norm(np.diff(px, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    k = np.exp(-0.5 * ((s[:, None] - s[None, :]) / sigma_px) ** 2)
    wv = np.where(weights > 0, np.nan_to_num(values), 0.0) * weights
    num, den = k @ wv, k @ weights
    return np.where(den > 0.05, num / np.maximum(den, 1e-12), 0.0)


def _directions(track: OutlineTrack, px: np.ndarray, registration, distance_field) -> np.ndarray:
    """Unit directions (n, 2), photo pixels, in which a track's points move (out of the hair)."""
    if track.kind == "cut":
        return track.outward * _normals(px)
    from photohair.style.volume import side_view_to_sagittal

    uv = np.asarray(registration.to_side_view(px), np.float64)
    g = distance_field.gradient(side_view_to_sagittal(uv))[:, [2, 1]]
    g /= np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)
    d = np.asarray(registration.to_pixels(uv + 1e-3 * g), np.float64) - px
    return d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)


def outline_step(tracks, shifts_px: dict, render_silhouette, photo_silhouette, registration, distance_field, *,
                 kinds=("cut", "volume"), step: float = STEP) -> dict:
    """One damped Gauss-Newton step: the new shifts (px, by stroke id) of the tracks of ``kinds``.

    Each point moves along its direction by ``step`` times its smoothed residual (the photo's
    edge less the render's; for a cut the render's edge where the render reaches it, else the
    cut itself), its total shift bounded to ``MAX_SHIFT_M``.
    """
    px_per_m = _px_per_m(registration)
    new = dict(shifts_px)
    for tr in tracks:
        if tr.kind not in kinds:
            continue
        px = tr.base_px + shifts_px[tr.stroke_id]
        d = _directions(tr, px, registration, distance_field)
        t_photo = edge_offsets_px(photo_silhouette, px, d)
        t_render = edge_offsets_px(render_silhouette, px, d)
        if tr.kind == "cut":
            # where the hair ends before the cut, the cut does not make the edge: it goes onto the
            # photo's edge where that lies inside the render's (the hair is too long there), and
            # stays where the hair is too short (a cut pulled in there trims the strands that
            # run along the outline at their first crossing, and the rest of each is lost)
            # beyond the cut by more than a ribbon the render's hair does not cross it (cuts hold:
            # strands rooted outside it), so the cut cannot move that edge
            reached = np.isfinite(t_render) & (t_render >= -ACTIVE_PX) & (t_render <= BEYOND_PX)
            too_long = ~reached & np.isfinite(t_render) & (t_photo < t_render)
            r = np.where(reached, t_photo - t_render, np.where(too_long, t_photo, np.nan))
        else:
            r = t_photo - t_render
        ok = np.isfinite(r)
        r = np.clip(_smooth_along(r, ok.astype(np.float64), px, SMOOTH_PX), -REACH_PX, REACH_PX)
        s = shifts_px[tr.stroke_id] + step * r[:, None] * d
        lim = MAX_SHIFT_M[tr.kind] * px_per_m
        norm = np.linalg.norm(s, axis=1, keepdims=True)
        new[tr.stroke_id] = s * np.minimum(1.0, lim / np.maximum(norm, 1e-12))
    return new


def _px_per_m(registration) -> float:
    a = np.asarray(registration.to_pixels(np.array([[0.0, 0.0], [1e-3, 0.0]])), np.float64)
    return float(np.linalg.norm(a[1] - a[0]) * 1e3)


def apply_shifts(project, tracks, shifts_px: dict, registration):
    """The project with each shifted track's stroke replaced by its corrected points (side-view
    metres); tracks with no shift keep the user's stroke as drawn."""
    p = project
    for tr in tracks:
        s = shifts_px[tr.stroke_id]
        if not np.any(s):
            continue
        uv = np.asarray(registration.to_side_view(tr.base_px + s), np.float64)
        p = p.replace_stroke(tr.stroke_id, dataclasses.replace(p.stroke(tr.stroke_id), points=uv))
    return p


def shift_prior(tracks, shifts_px: dict, registration) -> float:
    """The correction's prior: for each kind, the mean square shift of its points over
    ``PRIOR_SCALE_M`` squared, summed over kinds."""
    px_per_m = _px_per_m(registration)
    total = 0.0
    for kind, scale in PRIOR_SCALE_M.items():
        s = [shifts_px[t.stroke_id] for t in tracks if t.kind == kind]
        if s:
            total += float(np.mean(np.sum(np.vstack(s) ** 2, axis=1))) / (scale * px_per_m) ** 2
    return total


def shift_rms_m(tracks, shifts_px: dict, registration, kind: str) -> float:
    """RMS shift (m) of the points of one kind of track (0 without such tracks)."""
    s = [shifts_px[t.stroke_id] for t in tracks if t.kind == kind]
    if not s:
        return 0.0
    return float(np.sqrt(np.mean(np.sum(np.vstack(s) ** 2, axis=1))) / _px_per_m(registration))


def correct_outline(problem, measured, value, before_evaluation, after_evaluation, *, rounds: int = ROUNDS):
    """Correct the base project's cut and volume strokes toward the photo's outline.

    Parameters
    ----------
    problem : FitProblem
        Its ``base`` is corrected; ``evaluate_project`` scores each step.
    measured, value : dict, float
        The base project's measurement (with its ``render``) and objective.
    before_evaluation : callable() -> bool
        Called before each evaluation; False stops the correction (budget, cancel,
        evaluations), keeping the best state so far.
    after_evaluation : callable(value, measured)
        Called after each evaluation.

    Returns
    -------
    (project, prior, value, measured, info)
        The best state (the base itself when no step lowered the objective), its prior (the
        base's ``local_prior`` and the correction's), objective and measurement, and ``info``:
        RMS shifts (m) by kind, steps kept.
    """
    from photohair.photo.turned import outline_registration
    from photohair.validate.metrics import closed_silhouette

    ctx = problem.ctx
    reg = outline_registration(ctx.registration, ctx.head)  # cut and volume strokes are outlines (photo.turned)
    photo_sil = closed_silhouette(ctx.mask, CLOSING_PX)
    tracks = outline_tracks(problem.base, reg, photo_sil)
    zero = {t.stroke_id: np.zeros_like(t.base_px) for t in tracks}
    best = {"shifts": zero, "project": problem.base, "prior": problem.local_prior, "value": value, "m": measured,
            "kept": 0}
    steps = {k: STEP for k in ("cut", "volume") if any(t.kind == k for t in tracks)}

    def attempt(kind):
        if best["m"].get("render") is None:
            steps[kind] = 0.0
            return
        render_sil = closed_silhouette(best["m"]["render"].hair_mask, CLOSING_PX)
        new = outline_step(tracks, best["shifts"], render_sil, photo_sil, reg, problem.dist, kinds=(kind,),
                           step=steps[kind])
        move = max((np.max(np.linalg.norm(new[t.stroke_id] - best["shifts"][t.stroke_id], axis=1))
                    for t in tracks if t.kind == kind), default=0.0)
        if move < MIN_MOVE_PX:
            steps[kind] = 0.0  # converged
            return
        if not before_evaluation():
            raise _Halt
        project = apply_shifts(problem.base, tracks, new, reg)
        prior = problem.local_prior + shift_prior(tracks, new, reg)
        val, m = problem.evaluate_project(project, local_prior=prior)
        after_evaluation(val, m)
        if val < best["value"]:
            best.update(shifts=new, project=project, prior=prior, value=val, m=m, kept=best["kept"] + 1)
        else:
            steps[kind] *= 0.5
            if steps[kind] < MIN_STEP:
                steps[kind] = 0.0

    try:
        for _ in range(rounds):
            live = [k for k, a in steps.items() if a > 0]
            if not live:
                break
            for kind in live:
                attempt(kind)
    except _Halt:
        pass
    info = {f"outline_{k}_rms_m": shift_rms_m(tracks, best["shifts"], reg, k) for k in ("cut", "volume")}
    info["outline_steps_kept"] = best["kept"]
    return best["project"], best["prior"], best["value"], best["m"], info
