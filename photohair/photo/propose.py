"""Lines proposed from the photo (issue 12, item 1; the paper's future work: generic lines
adjusted automatically).

From a registered photo's hair mask and the head's silhouette in the photo,
:func:`propose_strokes` proposes ordinary strokes the user keeps, edits or deletes:

* the **volume stroke**: the hair mask's outer contour where it meets the background (not the
  skin) but its lower end, front to back (its points above the scalp set the hull offset);
* **cut strokes**: wherever strands would leave the photo's hair, its whole outline: against the
  background (the hair ends there: below at its lower boundary, and a strand sticking out beyond
  the outline elsewhere is trimmed to it) and against the skin (where the face, the forehead or
  an ear shows, no hair hangs over it), each run one stroke, ``CUT_OUTSIDE_PX`` outside the
  outline (so that hair lying along it is not cut) and drawn a few pixels longer at both ends so
  that strands beside it are cut too; not where the outline is the image's border;
* a **hairline** where the photo shows one (the hair/skin boundary on the head), only when the
  project has none and only if it gives a scalp.

And the face sphere from the head's landmarks when the project has none.
All geometry is done in photo pixels and returned in side-view metres (over a photo of a turned
head by the rules of :mod:`photohair.photo.turned`: the volume and cut strokes as outlines, the
hairline on the head).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from photohair.errors import PhotoError, PhotohairError
from photohair.polyline import resample_spacing

__all__ = ["Proposal", "propose_strokes", "apply_proposal", "PROPOSED_PREFIX"]

#: Id prefix of proposed strokes (re-proposing replaces them, the user's own strokes stay).
PROPOSED_PREFIX = "proposed-"
#: Spacing of the points of a proposed stroke along the contour (px).
STEP_PX = 6.0
#: Shortest run of contour that becomes a cut stroke or a hairline (px).
MIN_RUN_PX = 24.0
#: How much longer than the boundary a cut stroke is drawn at each end (px).
CUT_EXTEND_PX = 10.0
#: How far outside the outline a cut stroke lies (px): hair lying along the outline stays whole.
CUT_OUTSIDE_PX = 2.0


@dataclass(frozen=True, eq=False)
class Proposal:
    """Strokes proposed from the photo, side-view metres.

    Attributes
    ----------
    volume_uv : (n, 2) ndarray or None
    cuts_uv : tuple of (n, 2) ndarray
    hairline_uv : (n, 2) ndarray or None
    face_sphere : (centre (3,), radius) or None
        Proposed when the project has no sphere.
    notes : tuple of str
        What was proposed or why not.
    mask : (H, W) bool
        The hair mask the proposal came from.
    """

    volume_uv: np.ndarray | None
    cuts_uv: tuple
    hairline_uv: np.ndarray | None
    face_sphere: tuple | None
    notes: tuple
    mask: np.ndarray = field(repr=False, default=None)

    def to_dict(self) -> dict:
        return {"volume_points": None if self.volume_uv is None else len(self.volume_uv),
                "cuts": [len(c) for c in self.cuts_uv],
                "hairline_points": None if self.hairline_uv is None else len(self.hairline_uv),
                "face_sphere": None if self.face_sphere is None else
                {"center_m": list(self.face_sphere[0]), "radius_m": self.face_sphere[1]},
                "notes": list(self.notes)}


def _outer_contour(mask: np.ndarray) -> np.ndarray:
    """(n, 2) float pixels of the largest region's outer contour, counter-clockwise on screen
    (outside on the right of the walking direction in y-down pixels)."""
    u8 = mask.astype(np.uint8)
    contours, _ = cv2.findContours(u8, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise PhotoError("the hair mask is empty: nothing to propose strokes from")
    c = max(contours, key=cv2.contourArea)[:, 0, :].astype(np.float64)
    # orientation: with y down, a positive shoelace area walks clockwise on screen
    x, y = c[:, 0], c[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return c if area < 0 else c[::-1]


def _smooth_closed(c: np.ndarray, sigma: float) -> np.ndarray:
    from scipy.ndimage import gaussian_filter1d

    return np.column_stack([gaussian_filter1d(c[:, k], sigma, mode="wrap") for k in range(2)])


def _runs(flags: np.ndarray) -> list:
    """Index runs (cyclic) where flags is True, as lists of indices, longest first."""
    n = len(flags)
    if flags.all():
        return [list(range(n))]
    if not flags.any():
        return []
    start = int(np.argmin(flags))  # a False index: runs never wrap past it
    order = [(start + k) % n for k in range(n)]
    runs, cur = [], []
    for i in order:
        if flags[i]:
            cur.append(i)
        elif cur:
            runs.append(cur)
            cur = []
    if cur:
        runs.append(cur)
    return sorted(runs, key=len, reverse=True)


def _resample_px(p: np.ndarray, step: float) -> np.ndarray:
    return p[:1] if _length(p) <= 0 else resample_spacing(p, step)


def _length(p: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def _extend(p: np.ndarray, by_px: float) -> np.ndarray:
    if len(p) < 2:
        return p
    k = min(3, len(p) - 1)
    a = p[0] - p[k]
    b = p[-1] - p[-1 - k]
    a = a / max(np.linalg.norm(a), 1e-9)
    b = b / max(np.linalg.norm(b), 1e-9)
    return np.vstack([p[0] + by_px * a, p, p[-1] + by_px * b])


def propose_strokes(mask, head, registration, *, scalp_low_v: float | None = None,
                    has_hairline: bool = True, has_face_sphere: bool = True) -> Proposal:
    """Propose a volume stroke, cut strokes, a hairline and a face sphere from a hair mask.

    Parameters
    ----------
    mask : (H, W) bool
        The photo's hair mask (e.g. :func:`photohair.photo.hair_mask` seeded by the strokes).
    head : Head
        The project's head (silhouette and landmarks).
    registration : Registration
        Side view -> photo pixels.
    scalp_low_v : float, optional
        Height (m) of the scalp's lowest point (the project's scalp); by default the ear
        landmark's height.
    has_hairline, has_face_sphere : bool
        Whether the project already has them (then none is proposed).

    Returns
    -------
    Proposal
    """
    from photohair.photo.headmask import face_sphere_from_landmarks, head_silhouette_px
    from photohair.photo.turned import outline_registration, stroke_to_side_view
    from photohair.validate.metrics import closed_silhouette

    m = np.asarray(mask, bool)
    if m.ndim != 2 or not m.any():
        raise PhotoError("propose needs a non-empty (H, W) hair mask")
    H, W = m.shape
    notes = []
    sil = closed_silhouette(m, 2)
    headm = head_silhouette_px(head, registration, m.shape)
    if scalp_low_v is None:
        scalp_low_v = float(head.landmarks["ear"][1]) if "ear" in head.landmarks else 0.0

    c = _smooth_closed(_outer_contour(sil), 1.5)
    t = np.roll(c, -2, axis=0) - np.roll(c, 2, axis=0)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-9)
    out_n = np.column_stack([-t[:, 1], t[:, 0]])  # outward normal (clockwise walk, y down)
    probe = np.round(c + 3.0 * out_n).astype(int)
    inside_img = (probe[:, 0] >= 0) & (probe[:, 0] < W) & (probe[:, 1] >= 0) & (probe[:, 1] < H)
    px_ok = np.clip(probe, 0, [W - 1, H - 1])
    on_skin = inside_img & headm[px_ok[:, 1], px_ok[:, 0]]
    on_border = (c[:, 0] < 2) | (c[:, 0] > W - 3) | (c[:, 1] < 2) | (c[:, 1] > H - 3)
    outline = outline_registration(registration, head)
    uv = np.asarray(outline.to_side_view(c), dtype=np.float64)
    # outward normal in the side view (v up): map a short step and compare
    uv_out = np.asarray(outline.to_side_view(c + out_n), dtype=np.float64) - uv
    uv_out /= np.maximum(np.linalg.norm(uv_out, axis=1, keepdims=True), 1e-12)

    # cuts: wherever strands leave the hair (its whole outline but the image's border); the
    # volume stroke: the outline against the background, except where the hair ends below
    brow_v = float(head.landmarks["forehead"][1]) if "forehead" in head.landmarks else scalp_low_v
    ear_v = float(head.landmarks["ear"][1]) if "ear" in head.landmarks else scalp_low_v
    low = uv[:, 1] < min(ear_v, brow_v)
    lower_end = ~on_border & low & (uv_out[:, 1] < 0.5)
    cut_flag = ~on_border
    volume = None
    runs = _runs(~on_skin & ~on_border & ~lower_end)
    if runs and _length(c[runs[0]]) >= MIN_RUN_PX:
        vol_px = _resample_px(c[runs[0]], STEP_PX)
        volume = np.asarray(outline.to_side_view(vol_px), dtype=np.float64)
        if volume[0, 0] < volume[-1, 0]:  # front (larger u) first
            volume = volume[::-1]
        notes.append(f"volume stroke: {len(volume)} points along {_length(vol_px):.0f} px of outline")
    else:
        notes.append("no volume stroke: the hair mask has no outline against the background above the scalp")

    cuts = []
    for run in _runs(cut_flag):
        seg_px = c[run] + CUT_OUTSIDE_PX * out_n[run]
        if _length(seg_px) < MIN_RUN_PX:
            break
        seg_px = _extend(_resample_px(seg_px, STEP_PX), CUT_EXTEND_PX)
        cuts.append(np.asarray(outline.to_side_view(seg_px), dtype=np.float64))
    notes.append(f"{len(cuts)} cut stroke(s) along the hair's outline")

    # hairline: hair against skin on the head, when the project has none
    hairline = None
    if not has_hairline:
        runs = _runs(on_skin & ~on_border)
        if runs and _length(c[runs[0]]) >= 2 * MIN_RUN_PX:
            hl_px = _resample_px(c[runs[0]], STEP_PX)
            cand = stroke_to_side_view(hl_px, "hairline", registration, head)
            try:
                from photohair.head import scalp_from_hairline

                scalp_from_hairline(head, cand)
                hairline = cand
                notes.append(f"hairline: {len(cand)} points where the photo shows hair against skin")
            except PhotohairError as exc:
                notes.append(f"no hairline proposed: the hair/skin boundary does not give a scalp ({exc})")
        else:
            notes.append("no hairline proposed: the photo shows no hair/skin boundary on the head")

    sphere = None
    if not has_face_sphere and all(k in head.landmarks for k in ("nose_tip", "chin", "forehead")):
        sphere = face_sphere_from_landmarks(head.landmarks)
        notes.append("face sphere from the head's landmarks")
    return Proposal(volume, tuple(cuts), hairline, sphere, tuple(notes), m)


def apply_proposal(project, proposal: Proposal):
    """The project with the proposed strokes in it (a new Project; the user's strokes stay).

    The volume stroke replaces the project's (a project has one); earlier proposed cut strokes
    (ids starting with ``PROPOSED_PREFIX``) are replaced by the new ones; a proposed hairline
    and face sphere are added only where the project had none.
    """
    from photohair.io import FaceSphere, Stroke

    p = project
    for s in p.strokes:
        if s.kind == "cut" and s.id.startswith(PROPOSED_PREFIX):
            p = p.without_stroke(s.id)
    if proposal.volume_uv is not None:
        vid = PROPOSED_PREFIX + "volume"
        if any(s.id == vid for s in p.strokes):
            p = p.without_stroke(vid)
        p = p.with_stroke(Stroke("volume", proposal.volume_uv, id=vid))
    for i, cuv in enumerate(proposal.cuts_uv):
        p = p.with_stroke(Stroke("cut", cuv, id=f"{PROPOSED_PREFIX}cut-{i + 1}"))
    if proposal.hairline_uv is not None and p.hairline is None:
        p = p.with_stroke(Stroke("hairline", proposal.hairline_uv, id=PROPOSED_PREFIX + "hairline"))
    if proposal.face_sphere is not None and p.face_sphere is None:
        centre, radius = proposal.face_sphere
        p = p.with_face_sphere(FaceSphere(tuple(centre), float(radius)))
    return p
