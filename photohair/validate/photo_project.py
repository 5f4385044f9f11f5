"""What a photo project needs before it is compared, proposed on or fitted: the photo, the head,
the registration, the photo's hair mask and colour (issue 12).

:func:`load_photo_context` does the report's first steps once (load, register, segment,
sample the colour) so that ``propose`` and ``fit`` see the photo as the report does, and
:func:`propose_project` turns the photo into proposed strokes on a project.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from photohair.errors import PhotohairError, ReportError

__all__ = ["PhotoContext", "load_photo_context", "propose_project", "photo_px_error"]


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
    from photohair.validate.report import _colour, _registration

    if isinstance(project, (str, Path)):
        project = load_project(project, require_files=True)
    if project.photo is None:
        raise ReportError("the project has no photo block: load a photo and register it first")
    photo = load_photo(project.photo.image)
    head = load_project_head(project)
    h, w = photo.rgb.shape[:2]
    reg, info = _registration(project, head, (h, w))
    if mask is None:
        if not project.strand_strokes:
            raise ReportError("the project has no strand stroke to seed the photo's hair mask: trace one "
                              "strand over the hair first")
        strand_px = [np.asarray(reg.to_pixels(np.asarray(s.points, np.float64)), np.float64).reshape(-1, 2)
                     for s in project.strand_strokes]
        try:
            mask = hair_mask(photo, strand_px)
        except PhotohairError as exc:
            raise ReportError(f"hair mask: {exc}") from exc
    mask = np.asarray(mask, bool)
    if mask.shape != (h, w):
        raise ReportError(f"the hair mask is {mask.shape[1]}x{mask.shape[0]} but the photo is {w}x{h}")
    colour = _colour(project, photo, mask)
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
