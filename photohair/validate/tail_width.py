"""A ponytail's tail width measured on a photo's hair mask (issue 12: fit to the photo).

The tail's outline is a width along its axis (:mod:`photohair.style.tail_outline`: the drawn
tail strokes' spread, or the tie's ``tail_width_m`` profile).  The photo shows that width
directly: across the drawn tail's axis, at even fractions of its length, the run of hair
(closed as the boundary F-score closes it) that holds the axis, from its edge on one side to
its edge on the other.  A measurement, not a search: a few dozen rays per tie.

An edge counts only where the hair meets the background: a run that reaches the head's
silhouette (just below the tie, where the tail's hair joins the head's), the image's border or
the ray's end does not show the tail's edge there; such places take the width of their
measured neighbours.  Where the axis finds no hair (the photo's tail ends before the drawn
one), the tail is ``MIN_WIDTH_M`` wide there.
"""

from __future__ import annotations

import numpy as np

__all__ = ["photo_tail_edges", "photo_tail_widths", "tail_widths_px", "project_tail_widths", "with_tail_widths", "TailLever",
           "PROFILE_SAMPLES"]

#: Widths measured per tail (the tie's ``tail_width_m`` profile), at even fractions of its length.
PROFILE_SAMPLES = 16
#: Step along a ray (px).
STEP_PX = 0.25
#: A ray goes at most this far from the axis (m), or this many times the drawn half-width
#: plus the tie's radius, whichever is larger.
MAX_REACH_M = 0.05
REACH_FACTOR = 2.0
#: The hair found nearest the axis along its normal counts when within this (m) of it.
SEARCH_M = 0.01
#: Width (m) of the tail where the photo shows no hair at its axis.
MIN_WIDTH_M = 0.002
#: Closing radius (px) of the photo's hair mask: the boundary F-score's.
CLOSING_PX = 3
#: Point spacing (m) of a tail stroke the lever moves (the move varies along it).
SHIFT_STEP_M = 0.01


def tail_widths_px(hair: np.ndarray, blocked: np.ndarray, centres_px: np.ndarray, normals_px: np.ndarray,
                   reach_px: np.ndarray, search_px: float) -> np.ndarray:
    """(k, 2) distances (px) from each centre (k, 2) along -normal and +normal (k, 2, unit) to
    the edge of the hair (H, W bool) run that holds it (or that the nearest hair along the
    normal within ``search_px`` begins): nan on a side where the run reaches ``blocked``
    (H, W bool), the image's border or ``reach_px`` (k,) first; 0 on both sides where no hair
    is found."""
    H, W = hair.shape
    out = np.full((len(centres_px), 2), np.nan)
    for i, (c, n) in enumerate(zip(np.asarray(centres_px, float), np.asarray(normals_px, float))):
        t = np.arange(-reach_px[i], reach_px[i] + STEP_PX, STEP_PX)
        q = np.round(c[None] + t[:, None] * n[None]).astype(int)
        inside = (q[:, 0] >= 0) & (q[:, 0] < W) & (q[:, 1] >= 0) & (q[:, 1] < H)
        qc = np.clip(q, 0, [W - 1, H - 1])
        h = inside & hair[qc[:, 1], qc[:, 0]]
        b = ~inside | blocked[qc[:, 1], qc[:, 0]]
        near = np.nonzero(h & (np.abs(t) <= search_px))[0]
        if not len(near):
            out[i] = 0.0
            continue
        j = near[np.argmin(np.abs(t[near]))]
        lo, hi = j, j
        while lo > 0 and h[lo - 1]:
            lo -= 1
        while hi < len(t) - 1 and h[hi + 1]:
            hi += 1
        # an edge is where hair meets background: the next step is neither hair nor blocked
        ok_lo = lo > 0 and not b[lo - 1] and not b[lo:j + 1].any()
        ok_hi = hi < len(t) - 1 and not b[hi + 1] and not b[j:hi + 1].any()
        out[i, 0] = (0.5 * STEP_PX - t[lo]) if ok_lo else np.nan
        out[i, 1] = (t[hi] + 0.5 * STEP_PX) if ok_hi else np.nan
    return out


def _tail_axes(project):
    """{tie id: (TieStroke, TailAxis)} of the project's ties with tail strokes."""
    from photohair.style.tail_outline import tail_axis

    tails: dict = {}
    for s in project.strand_strokes:
        tid = (s.params or {}).get("tie_id")
        if tid is not None:
            tails.setdefault(tid, []).append(np.asarray(s.points, np.float64))
    out = {}
    for t in project.ties:
        if t.id in tails and (getattr(t, "view", "side") or "side") == "side":
            out[t.id] = (t, tail_axis(tails[t.id]))
    return out


def _radius(tie_stroke) -> float:
    return float((tie_stroke.params or {}).get("radius_m") or 0.015)


def photo_tail_edges(project, mask: np.ndarray, registration, head_px: np.ndarray,
                     samples: int = PROFILE_SAMPLES) -> dict:
    """{tie id: (samples, 2) distances (m)} from the drawn axis of each tail of ``project``
    (side-view ties with tail strokes; :func:`photohair.style.tail_outline.tail_axis`) to the
    tail's edges in a photo's hair ``mask`` (H, W bool), registered by ``registration``, along
    the axis' normal (-normal, +normal), at ``samples`` even fractions of its length; the head's
    silhouette ``head_px`` (H, W bool, :func:`photohair.photo.headmask.head_silhouette_px`)
    blocks.  A side not seen at a place takes its measured neighbours' distance; a tail none of
    whose places shows an edge with hair at the axis is left out."""
    from photohair.validate.metrics import closed_silhouette

    hair = closed_silhouette(np.asarray(mask, bool), CLOSING_PX) & ~head_px
    out = {}
    for tid, (tie, axis) in _tail_axes(project).items():
        u = np.linspace(0.0, 1.0, samples)
        c_uv = np.stack([np.interp(u, axis.fractions, axis.points_uv[:, k]) for k in range(2)], axis=1)
        n_uv = np.stack([np.interp(u, axis.fractions, axis.normals_uv[:, k]) for k in range(2)], axis=1)
        half = np.interp(u, axis.fractions, axis.half_width_m)
        c_px = np.asarray(registration.to_pixels(c_uv), np.float64)
        n_px = np.asarray(registration.to_pixels(c_uv + 1e-3 * n_uv), np.float64) - c_px
        s = np.linalg.norm(n_px, axis=1) / 1e-3  # px per metre across the axis
        n_px /= np.maximum(s[:, None] * 1e-3, 1e-12)
        reach = s * np.maximum(MAX_REACH_M, REACH_FACTOR * half + _radius(tie))
        d = tail_widths_px(hair, head_px, c_px, n_px, reach, float(s.mean()) * SEARCH_M) / s[:, None]
        seen = np.isfinite(d) & (d > 0)
        if not seen.any(axis=0).all():
            continue
        for k in range(2):
            good = np.isfinite(d[:, k])
            d[:, k] = np.interp(u, u[good], d[good, k])
        out[tid] = d
    return out


def photo_tail_widths(project, mask: np.ndarray, registration, head_px: np.ndarray,
                      samples: int = PROFILE_SAMPLES) -> dict:
    """{tie id: (samples,) widths (m)}: the tails' widths in the photo
    (:func:`photo_tail_edges`), at least ``MIN_WIDTH_M``."""
    return {tid: np.maximum(d.sum(axis=1), MIN_WIDTH_M)
            for tid, d in photo_tail_edges(project, mask, registration, head_px, samples).items()}


def project_tail_widths(project, samples: int = PROFILE_SAMPLES) -> dict:
    """{tie id: (samples,) widths (m)} the project's tails take as it stands: each tie's
    ``tail_width_m`` profile, else its drawn strokes' (:mod:`photohair.style.tail_outline`)."""
    from photohair.style.tail_outline import target_half_widths

    out = {}
    u = np.linspace(0.0, 1.0, samples)
    for tid, (tie, axis) in _tail_axes(project).items():
        given = (tie.params or {}).get("tail_width_m")
        if given is not None:
            w = np.asarray(given, np.float64)
            out[tid] = np.interp(u, np.linspace(0.0, 1.0, len(w)), w)
        else:
            out[tid] = np.interp(u, axis.fractions, 2.0 * target_half_widths(axis, _radius(tie)))
    return out


def with_tail_widths(project, widths: dict):
    """The project with each tie of ``widths`` ({tie id: (k,) m}) given that profile."""
    import dataclasses

    p = project
    for tid, w in widths.items():
        tie = next(t for t in p.ties if t.id == tid)
        params = {**dict(tie.params or {}), "tail_width_m": [float(x) for x in np.asarray(w).reshape(-1)]}
        p = p.replace_stroke(tid, dataclasses.replace(tie, params=params))
    return p


class TailLever:
    """The fit's "tail" lever: for each tie with a tail the photo shows, ``x`` in 0..1 moves the
    tail's side-view outline from the project's own (``x = 0``) to the photo's (``x = 1``),
    measured across the candidate's own tail axis (so after its example lengths changed):

    * its width (the tie's ``tail_width_m``) from :func:`project_tail_widths` to the photo's
      less one comparison-render strand's width (the outermost strands lie half their width
      inside the outline's edges: :func:`photohair.validate.compare.coverage_widths_m` at the
      scored strand count);
    * its middle: the tail strokes are moved across the axis the fraction ``x`` of the way to
      the photo's middle (not at the tie: the move grows over the outline's fan-out below it),
      so the user sees where the fit put the tail.

    Only over a profile photo (``Registration.yaw_rad == 0``): a turned head's photo shows the
    tail's lateral fan mixed into its width.

    Parameters
    ----------
    ctx : photohair.validate.photo_project.PhotoContext
    strands : int
        Render strands of the builds the fit scores.
    """

    def __init__(self, ctx, strands: int):
        from photohair.photo.headmask import head_silhouette_px
        from photohair.validate.compare import coverage_widths_m

        self.ctx = ctx
        self.head_px = head_silhouette_px(ctx.head, ctx.registration, ctx.mask.shape)
        self.inset_m = float(coverage_widths_m(ctx.project.settings.strand_width_m, int(strands)))
        # a turned head's photo mixes the tail's lateral fan into its width: profiles only
        profile = float(getattr(ctx.registration, "yaw_rad", 0.0)) == 0.0
        self.ties = tuple(photo_tail_edges(ctx.project, ctx.mask, ctx.registration, self.head_px)) if profile else ()

    def apply(self, project, x: dict):
        """``project`` with each tie ``x`` names ({tie id: fraction}) given its moved outline."""
        x = {tid: float(f) for tid, f in x.items() if f != 0.0}
        if not x:
            return project
        own = project_tail_widths(project)
        edges = photo_tail_edges(project, self.ctx.mask, self.ctx.registration, self.head_px)
        axes = _tail_axes(project)
        widths = {}
        for tid, f in x.items():
            if tid not in edges or tid not in own:
                continue
            photo = np.maximum(edges[tid].sum(axis=1) - self.inset_m, MIN_WIDTH_M)
            widths[tid] = np.maximum(own[tid] + f * (photo - own[tid]), MIN_WIDTH_M)
            shift = 0.5 * (edges[tid][:, 1] - edges[tid][:, 0])  # along +normal
            project = _shift_tail_strokes(project, tid, axes[tid][1], f * shift)
        return with_tail_widths(project, widths)


def _shift_tail_strokes(project, tie_id, axis, shift_m):
    """The project with the tail strokes of ``tie_id`` moved across ``axis`` by ``shift_m``
    (k,) at even fractions of it, faded in from 0 at the tie over the outline's fan-out."""
    import dataclasses

    from photohair.polyline import resample_count
    from photohair.style.tail_outline import WIDTH_FADE_RADII, axis_coordinates

    tie = next(t for t in project.ties if t.id == tie_id)
    fade_m = WIDTH_FADE_RADII * _radius(tie)
    k = np.linspace(0.0, 1.0, len(shift_m))
    p = project
    for st in [s for s in project.strand_strokes if (s.params or {}).get("tie_id") == tie_id]:
        pts = np.asarray(st.points, np.float64)
        # the same curve with a point every SHIFT_STEP_M, so the move follows the photo
        n = max(len(pts), int(np.ceil(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum() / SHIFT_STEP_M)) + 1)
        pts = resample_count(pts, n)
        t, _ = axis_coordinates(pts, axis)
        nrm = np.stack([np.interp(t, axis.fractions, axis.normals_uv[:, j]) for j in range(2)], axis=1)
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        f = np.clip(arc / max(fade_m, 1e-9), 0.0, 1.0)
        move = np.interp(t, k, shift_m) * f * f * (3.0 - 2.0 * f)
        p = p.replace_stroke(st.id, dataclasses.replace(st, points=pts + move[:, None] * nrm))
    return p
