"""What a photo project needs before it is compared, proposed on or fitted: the photo, the head,
the registration, the photo's hair mask and colour (issue 12).

:func:`load_photo_context` does the report's first steps once (load, register, segment,
sample the colour) so that ``propose`` and ``fit`` see the photo as the report does, and
:func:`propose_project` turns the photo into proposed strokes on a project.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import cv2
import numpy as np

from photohair.errors import PhotohairError, ReportError

__all__ = ["PhotoContext", "load_photo_context", "propose_project", "photo_px_error", "project_registration",
           "photo_hair_colour", "working_photo", "scaled_registration", "MAX_WORKING_SIDE_PX"]


@dataclass(frozen=True, eq=False)
class PhotoContext:
    """A loaded photo project.

    Attributes
    ----------
    project : Project
    photo : Photo
    head : Head
    registration : Registration
    registration_info : dict
        ``source`` ("project" or "landmarks"), and for landmarks ``rms_px`` and residuals.
    mask : (H, W) bool
        The photo's hair mask.
    colour : photohair.photo.HairColour
    """

    project: object
    photo: object
    head: object
    registration: object
    registration_info: dict
    mask: np.ndarray
    colour: object

    @property
    def size(self) -> tuple:
        h, w = self.photo.rgb.shape[:2]
        return w, h


def load_photo_context(project, *, mask=None) -> PhotoContext:
    """Load a photo project's photo, head and registration, and segment its hair.

    Parameters
    ----------
    project : Project or path-like
        A project with a photo block and (unless ``mask`` is given) strand strokes to seed the
        hair mask.
    mask : (H, W) bool, optional
        The photo's hair mask, when known (an exact mask); else ``hair_mask`` seeded by the
        strand strokes, as the report does.
    """
    from photohair.io import load_project
    from photohair.photo import hair_mask, load_photo
    from photohair.style.hairstyle import load_project_head

    if isinstance(project, (str, Path)):
        project = load_project(project, require_files=True)
    if project.photo is None:
        raise ReportError("the project has no photo block: load a photo and register it first")
    photo = load_photo(project.photo.image)
    head = load_project_head(project)
    h, w = photo.rgb.shape[:2]
    reg, info = project_registration(project, head, (h, w))
    if mask is None:
        if not project.strand_strokes:
            raise ReportError("the project has no strand stroke to seed the photo's hair mask: trace one "
                              "strand over the hair first")
        from photohair.head.body import body_for_head
        from photohair.photo.turned import side_view_to_photo

        body = body_for_head(head, project.body)
        strand_px = [side_view_to_photo(s.points, "strand", reg, head, body) for s in project.strand_strokes]
        try:
            mask = hair_mask(photo, strand_px)
        except PhotohairError as exc:
            raise ReportError(f"hair mask: {exc}") from exc
    mask = np.asarray(mask, bool)
    if mask.shape != (h, w):
        raise ReportError(f"the hair mask is {mask.shape[1]}x{mask.shape[0]} but the photo is {w}x{h}")
    colour = photo_hair_colour(project, photo, mask)
    return PhotoContext(project, photo, head, reg, dict(info), mask, colour)


def _scalp_low_v(project, head):
    if project.hairline is None:
        return None
    try:
        from photohair.style.hairstyle import project_scalp

        return float(project_scalp(head, project.hairline.points).contour_m[:, 1].min())
    except PhotohairError:
        return None


def propose_project(project, *, mask=None, context: PhotoContext | None = None):
    """Propose strokes from a photo project's photo and return ``(new_project, proposal)``.

    The new project holds the user's strokes plus the proposals (ordinary strokes, ids starting
    with ``proposed-``); the given project is not changed.
    """
    from photohair.photo.propose import apply_proposal, propose_strokes

    ctx = context or load_photo_context(project, mask=mask)
    p = ctx.project
    proposal = propose_strokes(ctx.mask, ctx.head, ctx.registration, scalp_low_v=_scalp_low_v(p, ctx.head),
                               has_hairline=p.hairline is not None, has_face_sphere=p.face_sphere is not None)
    return apply_proposal(p, proposal), proposal


def photo_px_error(exc: PhotohairError, registration) -> str:
    """The message of a build error, with its side-view places also given in photo pixels.

    Errors that carry ``point_uv`` / ``nearest_uv`` (a root off the head, a hairline off the
    head) get "at photo pixel (x, y); nearest valid place (x, y)" appended.
    """
    msg = str(exc)
    pt = getattr(exc, "point_uv", None)
    if pt is None or registration is None:
        return msg
    x, y = np.asarray(registration.to_pixels(np.asarray(pt, np.float64)), np.float64).ravel()[:2]
    msg += f" (at photo pixel ({x:.0f}, {y:.0f})"
    near = getattr(exc, "nearest_uv", None)
    if near is not None:
        nx, ny = np.asarray(registration.to_pixels(np.asarray(near, np.float64)), np.float64).ravel()[:2]
        msg += f"; nearest valid place: photo pixel ({nx:.0f}, {ny:.0f})"
    return msg + ")"


#: The report works on a copy of the photo at most this many pixels on a side (the largest the
#: registered camera renders); a 24 MP camera photo is downscaled, its registration with it.
MAX_WORKING_SIDE_PX = 4096


def working_photo(photo, max_side_px: int = MAX_WORKING_SIDE_PX):
    """``(photo, scale)``: the photo itself (scale 1) or a copy downscaled (INTER_AREA) so
    that its longer side is ``max_side_px``; ``scale`` = new pixels per file pixel."""
    from photohair.photo.load import Photo

    h, w = photo.rgb.shape[:2]
    if max(h, w) <= max_side_px:
        return photo, 1.0
    f = max_side_px / max(h, w)
    nw, nh = max(1, round(w * f)), max(1, round(h * f))
    rgb = cv2.resize(photo.rgb, (nw, nh), interpolation=cv2.INTER_AREA)
    alpha = None if photo.alpha is None else cv2.resize(photo.alpha, (nw, nh),
                                                         interpolation=cv2.INTER_AREA)
    return Photo(rgb, alpha, photo.path, photo.bit_depth), nw / w


def scaled_registration(reg, f: float):
    """The registration onto the photo resized by ``f`` (pixel centres: x' = f x + (f - 1) / 2)."""
    from photohair.photo import Registration

    tx, ty = reg.translation_px
    c = 0.5 * (f - 1.0)
    return Registration(reg.scale_px_per_m * f, reg.rotation_rad, (tx * f + c, ty * f + c),
                        reg.mirror, reg.yaw_rad)


def project_registration(project, head, photo_hw):
    """``(Registration, info)`` of a photo project: its own, or fitted to its clicked landmarks
    (the head's yaw estimated: :func:`photohair.photo.register_head_landmarks`)."""
    from photohair.photo import Registration, register_head_landmarks

    blk = project.photo
    if blk.registration is not None:
        return Registration.from_dict(blk.registration), {"source": "project"}
    if len(blk.landmarks_px) >= 2:
        fit = register_head_landmarks(head, blk.landmarks_px, weights=blk.landmark_weights or None)
        return fit.registration, {"source": "landmarks", "rms_px": fit.rms_px,
                                  "residuals_px": dict(fit.residuals_px) if isinstance(fit.residuals_px, Mapping)
                                  else _jsonable(fit.residuals_px)}
    raise ReportError(f"the project's photo {blk.image} has neither a registration nor 2+ clicked landmarks; "
                      "register the photo (drag/scale it or click landmarks) before making a report")


def photo_hair_colour(project, photo, mask):
    """The project's manual hair colour, else the photo's (k-means in CIELAB inside the mask)."""
    from photohair.photo import HairColour, extract_hair_colour

    blk = project.photo
    if blk.hair_colour is not None and blk.hair_colour.get("source") == "manual":
        return HairColour.from_dict(blk.hair_colour)
    return extract_hair_colour(photo, mask)
