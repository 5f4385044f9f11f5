"""The app's photo actions: open and align the photo, landmarks, hair colour (paper Section 4).

The photo is placed under the side-view canvas by a registration (side-view metres -> photo
pixels): a first placement centred on the head, refined by hand (drag, wheel, rotate, mirror)
or from clicked landmarks (``photohair.photo.register_landmarks``); the hair colour comes from
the photo (``extract_hair_colour`` in the hair found from the strand strokes), an eyedropper or
by hand.  Every change is one undo step of the project's photo block.

:class:`PhotoActions` is a part of :class:`~photohair.app.controller.Controller`.
"""

from __future__ import annotations

import os

import numpy as np

from photohair.app.actions import guarded as _guarded
from photohair.errors import ParameterError, PhotohairError, RegistrationError, StrokeError

__all__ = ["PhotoActions", "initial_registration"]


def initial_registration(photo_width_px: int, photo_height_px: int, head_height_m: float = 0.26):
    """A first placement of a new photo: centred on the head, the head about half its height.

    Landmark clicks (or hand alignment) refine it; it only has to put the photo near the head.
    """
    from photohair.photo import Registration
    scale = 0.5 * photo_height_px / max(head_height_m, 1e-3)
    return Registration(scale, 0.0, (0.5 * (photo_width_px - 1), 0.5 * (photo_height_px - 1)),
                        False)


class PhotoActions:
    """Photo, landmarks and colour (a part of the Controller)."""

    # --- photo --------------------------------------------------------------------------
    @_guarded("open photo")
    def open_photo(self, path: str | os.PathLike) -> bool:
        """Load a photo under the canvas (first placement centred on the head; refine with L/P)."""
        from photohair.photo import load_photo
        photo = load_photo(path)
        block = self.state.project.photo
        reg = initial_registration(photo.width_px, photo.height_px,
                                   float(np.ptp(self.head().mesh.vertices[:, 1])))
        if block is None:
            project = self.state.project.with_photo(image=os.path.abspath(os.fspath(path)),
                                                    registration=reg.to_dict())
        else:
            project = self.state.project.with_photo(image=os.path.abspath(os.fspath(path)),
                                                    registration=reg.to_dict(),
                                                    landmarks_px={}, landmark_weights={})
        if project.face_sphere is None:  # a photo of long hair needs it; placed from the landmarks
            sphere = self._landmark_sphere()
            project = project.with_face_sphere(sphere) if sphere is not None else project
        self.state.photo = photo
        self.end_gesture()
        self._commit(project, label="opened photo")
        return True

    def _load_project_photo(self) -> None:
        block = self.state.project.photo
        self.state.photo = None
        if block is None:
            return
        from photohair.photo import load_photo
        try:
            self.state.photo = load_photo(block.image)
        except PhotohairError as exc:
            self.report_error("open photo", f"{exc} (the project is open without its photo)")

    def _set_registration(self, reg, label: str, gesture: str | None = None) -> None:
        project = self.state.project.with_photo(registration=reg.to_dict())
        self._commit(project, label=label, gesture=gesture)

    def _need_registration(self):
        reg = self.state.registration
        if reg is None:
            raise RegistrationError("open a photo first (File > Open photo)")
        return reg

    @_guarded("align photo")
    def photo_drag(self, transform, dx_px: float, dy_px: float) -> bool:
        """Move the photo by a screen drag (one undo step per drag; end it with end_gesture)."""
        self._need_registration()
        reg = transform.with_registration(self.state.registration).photo_dragged(dx_px, dy_px)
        self._set_registration(reg, "moved photo", gesture="photo_drag")
        return True

    @_guarded("align photo")
    def photo_scale(self, transform, factor: float, pivot_screen_px) -> bool:
        """Scale the photo on screen about the cursor (mouse wheel in mode P)."""
        self._need_registration()
        reg = transform.with_registration(self.state.registration).photo_scaled_about(
            factor, pivot_screen_px)
        self._set_registration(reg, "scaled photo", gesture="photo_scale")
        return True

    @_guarded("align photo")
    def photo_rotate(self, angle_rad: float, pivot_px=None) -> bool:
        """Turn the photo by ``angle_rad`` (clockwise on screen) about a photo pixel (its centre)."""
        reg = self._need_registration()
        if pivot_px is None:
            ph = self.state.photo
            pivot_px = ((ph.width_px - 1) / 2, (ph.height_px - 1) / 2) if ph else \
                reg.to_pixels([0.0, 0.0])
        from photohair.app.transform import CanvasTransform
        t = CanvasTransform(2, 2, (0.0, 0.0), 1000.0, reg)
        pivot_screen = t.photo_to_screen(np.asarray(pivot_px, dtype=np.float64))
        self._set_registration(t.photo_rotated_about(angle_rad, pivot_screen), "rotated photo",
                               gesture="photo_rotate")
        return True

    @_guarded("align photo")
    def photo_mirror(self) -> bool:
        """Flip the photo left-right about the head's centre (face looking the other way)."""
        reg = self._need_registration()
        self.end_gesture()
        self._set_registration(reg.mirrored((0.0, 0.0)), "mirrored photo")
        return True

    @_guarded("align photo")
    def photo_yaw(self, yaw_deg: float) -> bool:
        """Turn the head of the photo to ``yaw_deg`` from the profile (positive toward the face; a
        three-quarter photo), the head's centre kept in place (``Registration.with_yaw``)."""
        import math
        reg = self._need_registration()
        self._set_registration(reg.with_yaw(math.radians(float(yaw_deg))), "head yaw", gesture="photo_yaw")
        return True

    def landmark_names(self) -> list:
        """The head's landmark names (the order ``next_landmark`` cycles through)."""
        try:
            return list(self.head().landmarks)
        except PhotohairError:
            return []

    def next_landmark(self) -> str:
        """Choose the next landmark to click."""
        names = self.landmark_names() or [self.state.landmark_name]
        i = names.index(self.state.landmark_name) if self.state.landmark_name in names else -1
        self.state.landmark_name = names[(i + 1) % len(names)]
        self.state.status = f"click the {self.state.landmark_name.replace('_', ' ')} on the photo"
        return self.state.landmark_name

    @_guarded("landmark")
    def place_landmark(self, point_uv, name: str | None = None) -> bool:
        """Mark where a head landmark is on the photo; from 2 landmarks the photo is re-registered."""
        from photohair.photo import register_head_landmarks
        reg = self._need_registration()
        name = name or self.state.landmark_name
        px = reg.to_pixels(np.asarray(point_uv, dtype=np.float64).reshape(2))
        block = self.state.project.photo
        landmarks = dict(block.landmarks_px)
        landmarks[name] = (float(px[0]), float(px[1]))
        changes: dict = {"landmarks_px": landmarks}
        model = self.head().landmarks
        fit = None
        if len(set(landmarks) & set(model)) >= 2:
            fit = register_head_landmarks(self.head(), landmarks, block.landmark_weights or None)
            changes["registration"] = fit.registration.to_dict()
        self.end_gesture()
        self._commit(self.state.project.with_photo(**changes), label=f"landmark {name}")
        self.next_landmark()
        if fit is not None and len(landmarks) >= 3 and self.state.photo is not None:
            from photohair.photo.profile import check_profile_view
            check = check_profile_view(self.state.photo, landmark_rms_px=fit.rms_px,
                                       registration=fit.registration, head=self.head())
            if check.far_from_profile:
                self.report_error("photo view", check.message)
        return True

    # --- colour -------------------------------------------------------------------------
    @_guarded("colour")
    def set_colour(self, rgb) -> bool:
        """Set the hair colour by hand (sRGB 0..1; the picker / eyedropper)."""
        c = tuple(float(x) for x in np.asarray(rgb, dtype=np.float64).reshape(-1)[:3])
        self._commit(self.state.project.with_settings(hair_colour=c), label="hair colour",
                     gesture="colour")
        return True

    @_guarded("colour")
    def pick_colour(self, point_uv, radius_px: int = 2) -> bool:
        """Eyedropper: the hair colour from the photo around a canvas point (mean of a small patch)."""
        reg = self._need_registration()
        ph = self.state.photo
        if ph is None:
            raise RegistrationError("the photo file could not be loaded")
        x, y = np.round(reg.to_pixels(np.asarray(point_uv, dtype=np.float64).reshape(2)))
        x, y = int(x), int(y)
        if not (0 <= x < ph.width_px and 0 <= y < ph.height_px):
            raise ParameterError("the eyedropper is outside the photo: click on the hair")
        patch = ph.rgb[max(y - radius_px, 0):y + radius_px + 1,
                       max(x - radius_px, 0):x + radius_px + 1].reshape(-1, 3)
        return bool(self.set_colour(patch.mean(axis=0) / 255.0))

    @_guarded("colour")
    def colour_from_photo(self) -> bool:
        """Take the hair colour from the photo, in the hair found from the strand strokes."""
        from photohair.photo import extract_hair_colour, hair_mask
        reg = self._need_registration()
        if self.state.photo is None:
            raise RegistrationError("the photo file could not be loaded")
        from photohair.head.body import body_for_head
        from photohair.photo.turned import side_view_to_photo
        body = body_for_head(self.head(), self.state.project.body) if reg.yaw_rad else None
        strokes = [side_view_to_photo(s.points, "strand", reg, self.head(), body)
                   for s in self.state.project.strand_strokes]
        if not strokes:
            raise StrokeError("trace at least one strand stroke over the photo's hair first")
        mask = hair_mask(self.state.photo, strokes)
        hc = extract_hair_colour(self.state.photo, mask)
        block = {k: list(getattr(hc, k)) for k in ("shadow", "base", "highlight")}
        block["source"] = "photo"
        project = self.state.project.with_photo(hair_colour=block).with_settings(hair_colour=None)
        self.end_gesture()
        self._commit(project, label="colour from photo")
        return True

    def hair_colour(self) -> tuple:
        """The colour the result view uses: manual, else the photo's, else the hairstyle's."""
        st = self.state
        if st.project.settings.hair_colour is not None:
            return tuple(st.project.settings.hair_colour)
        if st.project.photo is not None and st.project.photo.hair_colour is not None:
            return tuple(st.project.photo.hair_colour["base"])
        if st.hairstyle is not None and getattr(st.hairstyle, "colour", None) is not None:
            return tuple(np.asarray(st.hairstyle.colour, dtype=float).reshape(-1)[:3])
        return (0.30, 0.20, 0.12)
