"""The global levers of a photo fit and its objective (issue 12, item 2).

A :class:`FitProblem` turns a parameter vector into the project it stands for, builds it as it
will be saved and scores it against the photo.  Its levers are global, one number each:

* the face sphere's radius (``exp(x)`` times),
* the length of each example strand (its stroke drawn ``exp(x)`` times as long: cut short at its
  end or continued along its last direction),
* the hairline, where it lies on the edge of the photo's hair or outside it (each such point
  moved the fraction ``x`` of its way to ``HAIRLINE_INSET_PX`` inside the hair: a hairline
  traced on the skin roots strands there),
* each ponytail's tail, the fraction ``x`` of the way from its own side-view outline to the
  photo's, measured across its axis (:class:`photohair.validate.tail_width.TailLever`).

The cut and volume strokes are corrected point by point before these levers are searched
(:mod:`photohair.validate.fit_outline`); the problem's ``base`` is the project they left.
The objective is ``(1 - IoU) + w_boundary * (1 - F) + w_orient * orientation / 90 + w_prior *
(|x / scale|^2 + local prior)`` on the photo's hair mask: silhouette IoU, boundary F-score
(2 px, closed silhouettes: the acceptance's outline measure) and orientation agreement of
coverage-true renders from the photo's camera, with the user's strokes (x = 0) as the prior.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from photohair.errors import PhotohairError
from photohair.validate.tail_width import TailLever

__all__ = ["FitProblem", "PRIOR_SCALE", "BOUNDS", "W_BOUNDARY", "BOUNDARY_TOLERANCE_PX", "HAIRLINE_INSET_PX",
           "FIT_GUIDES", "FIT_STRANDS", "hairline_targets", "stretch"]

#: Build settings during the search: the project's own guides and render strands (None).  A
#: tied style's tail is the guides gathered at its tie (50 of the ponytail's 100 gave a thinner
#: tail); and 1,000 render strands, drawn as wide as the 100,000 fibres they stand for, are
#: capped at ``compare.MAX_COVERAGE_WIDTH_M`` (4 mm: half the coverage of 3,000) and 1.2 px
#: wider each than the saved render's: the proposed bob scored boundary F 0.23 at 1,000 against
#: 0.34 at its 3,000, for the same build time (the guides' statics dominate it).
FIT_GUIDES = None
FIT_STRANDS = None
#: Scale of each kind of parameter in the prior (one "unit" of change).  The hairline lever
#: moves only points the photo shows on the skin or on the hair's edge, so moving them all the
#: way in costs a quarter unit (at 1.0 the prior outweighed the first step's gain on the bob:
#: IoU 0.874 -> 0.877, boundary F 0.34 -> 0.36).
PRIOR_SCALE = {"length": 0.4, "sphere": 0.4, "hairline": 2.0, "tail": 2.0}
#: Bounds of each kind (in its own units).
BOUNDS = {"length": (-1.2, 1.0), "sphere": (-0.7, 0.5), "hairline": (0.0, 1.0), "tail": (0.0, 1.0)}
#: Weight of the boundary term (1 - boundary F) in the objective.
W_BOUNDARY = 0.5
#: Tolerance (px) of the boundary F-score in the objective: the acceptance's 2 px.
BOUNDARY_TOLERANCE_PX = 2.0
#: The "hairline" lever moves hairline points this far inside the photo's hair at x = 1 (px).
HAIRLINE_INSET_PX = 5.0


class FitProblem:
    """The parameter vector <-> project edits, and the objective.

    ``base`` is the project the levers edit (the user's, then what the outline correction
    left); ``local_prior`` the prior of that correction, added to every score.
    """

    def __init__(self, ctx, w_orient, w_prior, guides, strands, infer=None, w_boundary=0.0):
        from photohair.validate.compare import ORIENTATION_SIGMA_PX, _bbox
        from photohair.photo.orientation import orientation_field

        self.ctx = ctx
        p = ctx.project
        self.base = p
        self.local_prior = 0.0
        self.settings = {"guides": p.settings.guides if guides is None else min(guides, p.settings.guides),
                         "strands": p.settings.strands if strands is None else min(strands, p.settings.strands)}
        self.w_orient, self.w_prior, self.w_boundary = w_orient, w_prior, w_boundary
        if infer is None:
            from photohair.sketch.memo import InferenceMemo
            infer = InferenceMemo(maxsize=256)
        self.infer = infer
        self.tail = TailLever(ctx, self.settings["strands"])
        self._levers()
        self.dist = ctx.head.distance_field
        self.roi = _bbox(ctx.mask, 8)
        self.sigma = ORIENTATION_SIGMA_PX
        f = orientation_field(ctx.photo.rgb, method="structure_tensor", sigma_px=self.sigma, roi=self.roi)
        self.photo_angle = f.angle_rad
        self.evaluations = 0
        self.history = []

    def _levers(self):
        p = self.base
        self.names, self.kinds = [], []
        self.hairline_to = hairline_targets(p, self.ctx.registration, self.ctx.mask, self.ctx.head)
        # the strongest levers first: the search's first steps go along them in this order (on
        # the benchmark's views: the hairline off the skin, then the face sphere and the lengths)
        if self.hairline_to is not None:
            self.names.append("hairline")
            self.kinds.append("hairline")
        for tid in self.tail.ties:
            self.names.append(f"tail:{tid}")
            self.kinds.append("tail")
        if p.face_sphere is not None and p.face_sphere.enabled:
            self.names.append("sphere")
            self.kinds.append("sphere")
        for s in p.strand_strokes:
            self.names.append(f"length:{s.id}")
            self.kinds.append("length")
        self.scale = np.array([PRIOR_SCALE[k] for k in self.kinds])
        self.lo = np.array([BOUNDS[k][0] for k in self.kinds])
        self.hi = np.array([BOUNDS[k][1] for k in self.kinds])

    def rebase(self, project, local_prior: float = 0.0):
        """Make ``project`` the one the levers edit (x = 0), with the prior it carries."""
        self.base, self.local_prior = project, float(local_prior)
        self._levers()

    def project_for(self, x):
        """The project the parameters ``x`` stand for (on ``base``), as it will be saved."""
        from photohair.io import FaceSphere

        p = self.base
        tails = {}
        for xi, name, kind in zip(x, self.names, self.kinds):
            xi = float(xi)
            if xi == 0.0:
                continue
            if kind == "tail":  # measured on the candidate's strokes: after the lengths
                tails[name.split(":", 1)[1]] = xi
            elif kind == "length":
                sid = name.split(":", 1)[1]
                s = next(s for s in p.strand_strokes if s.id == sid)
                p = p.replace_stroke(sid, dataclasses.replace(
                    s, points=stretch(np.asarray(s.points, np.float64), np.exp(xi))))
            elif kind == "sphere":
                fs = p.face_sphere
                p = p.with_face_sphere(FaceSphere(fs.center_m, float(fs.radius_m * np.exp(xi)), fs.enabled))
            elif kind == "hairline":
                h = p.hairline
                pts = np.asarray(h.points, np.float64)
                p = p.replace_stroke(h.id, dataclasses.replace(h, points=pts + xi * (self.hairline_to - pts)))
        return self.tail.apply(p, tails)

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

    def score(self, m: dict, x=None, local_prior: float | None = None) -> float:
        """The objective of measured numbers ``m``, with the prior of ``x`` and of the local
        correction (``local_prior``; by default the base's)."""
        prior = 0.0 if x is None else float(np.sum((np.asarray(x) / self.scale) ** 2))
        prior += self.local_prior if local_prior is None else local_prior
        return ((1.0 - m["silhouette_iou"]) + self.w_boundary * (1.0 - m["boundary_f_score"])
                + self.w_orient * m["orientation_deg"] / 90.0 + self.w_prior * prior)

    def evaluate_project(self, project, x=None, local_prior: float | None = None):
        """Build, measure and score a project (one evaluation): ``(objective, measured)``."""
        try:
            m = self.measure(self.build_project(project))
        except PhotohairError:
            m = {"silhouette_iou": 0.0, "boundary_f_score": 0.0, "orientation_deg": 90.0, "render": None}
        value = self.score(m, x, local_prior)
        self.evaluations += 1
        self.history.append(value)
        return value, m

    def objective(self, x):
        return self.evaluate_project(self.project_for(x), x)


def hairline_targets(project, registration, mask, head=None):
    """Where the "hairline" lever moves the hairline's points at x = 1 (side-view metres), or
    None when every point already lies well inside the photo's hair.

    Roots are spread over the whole scalp, up to the hairline and over the triangles it
    crosses (a few millimetres beyond it), so a hairline traced on the edge of the photo's
    hair, or a few pixels outside it, roots strands on the skin the photo shows bare; they hang
    over the forehead, the temple or the neck, outside every cut.  Each point less than
    ``HAIRLINE_INSET_PX`` inside the hair mask (or outside it) goes to the nearest pixel that
    far inside; points deeper in the hair (a hairline the hair covers) and the two ends (on the
    head's outline, where the scalp's contour closes through the midline) stay.  Over a turned
    head's photo the points go to and from the photo on the head (photohair.photo.turned; needs
    ``head``).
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


def stretch(points: np.ndarray, factor: float) -> np.ndarray:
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
