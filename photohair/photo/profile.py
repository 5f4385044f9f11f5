"""Is the photo a profile view?  (issue 12, item 6)

photohair draws strokes over a side view of the head.  A photo of a head turned from the profile
is registered with a yaw (photohair.photo.registration) and the comparison is rendered from that
camera; the strokes traced over it take their depth from the head (photohair.photo.turned), but a
strand is placed in its root's plane and an outline as the head's section's, which the more the
head is turned the less they are.  Three independent signs that the photo is far from what the
registration can stand for:

* the landmark fit: the registration (its yaw included) leaves an rms residual on the clicked
  landmarks; above ``MAX_LANDMARK_RMS_FRACTION`` of the head's height in pixels (top to chin) the
  landmarks do not lie as the head's do (the bundled 3/4 sample in profile: 12.6 px, 3.8 %);
* the yaw: above ``WARN_YAW_RAD`` (45 deg) the side of the head is seen nearly face on;
* for a profile registration only, OpenCV's Haar cascades: a frontal face found where no profile
  face is (either way round); the registration should have a yaw (click 3+ landmarks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["ProfileCheck", "check_profile_view", "MAX_LANDMARK_RMS_FRACTION"]

from photohair.photo.registration import WARN_YAW_RAD

#: How far from the sagittal plane the hair at the side of the head lies (m): the warning's example.
SIDE_HAIR_DEPTH_M = 0.07

#: Largest landmark rms, as a fraction of the head's height in the photo, of a profile view.
MAX_LANDMARK_RMS_FRACTION = 0.025


@dataclass(frozen=True)
class ProfileCheck:
    """The verdict: ``far_from_profile`` and, when so, a message saying why; ``yaw_deg`` the
    registration's yaw (the comparison is rendered from it)."""

    far_from_profile: bool
    message: str
    landmark_rms_fraction: float | None
    frontal_faces: int
    profile_faces: int
    yaw_deg: float = 0.0

    def to_dict(self) -> dict:
        return {"far_from_profile": self.far_from_profile, "message": self.message,
                "landmark_rms_fraction": self.landmark_rms_fraction,
                "frontal_faces": self.frontal_faces, "profile_faces": self.profile_faces,
                "yaw_deg": self.yaw_deg}


def _faces(grey, name, min_px):
    cc = cv2.CascadeClassifier(cv2.data.haarcascades + name)
    if cc.empty():  # pragma: no cover - the contrib wheel ships them
        return np.zeros((0, 4), int)
    found = cc.detectMultiScale(grey, 1.1, 5, minSize=(min_px, min_px))
    return np.asarray(found, int).reshape(-1, 4)


def check_profile_view(photo, *, landmark_rms_px: float | None = None, registration=None,
                       head=None) -> ProfileCheck:
    """Check whether a photo is far from a profile view.

    Parameters
    ----------
    photo : Photo or (H, W, 3) uint8
    landmark_rms_px : float, optional
        The rms residual of the landmark registration (``LandmarkFit.rms_px``).
    registration, head : Registration, Head, optional
        Give the head's height in pixels for the landmark test (top to chin landmarks).
    """
    rgb = photo.rgb if hasattr(photo, "rgb") else np.asarray(photo)
    reasons = []
    frac = None
    yaw = float(getattr(registration, "yaw_rad", 0.0)) if registration is not None else 0.0
    cam = f"the registered camera (yaw {math.degrees(yaw):.0f} deg)" if yaw else "a side view"
    if landmark_rms_px is not None and registration is not None and head is not None:
        lm = head.landmarks
        if "top" in lm and "chin" in lm:
            height_px = abs(lm["top"][1] - lm["chin"][1]) * float(registration.scale_px_per_m)
            if height_px > 0:
                frac = float(landmark_rms_px) / height_px
                if frac > MAX_LANDMARK_RMS_FRACTION:
                    reasons.append(f"the landmarks fit {cam} with {landmark_rms_px:.1f} px rms "
                                   f"({100 * frac:.1f} % of the head's height; a profile fits within "
                                   f"{100 * MAX_LANDMARK_RMS_FRACTION:.1f} %)")
    grey = cv2.cvtColor(np.ascontiguousarray(rgb[..., :3]), cv2.COLOR_RGB2GRAY)
    min_px = max(24, min(grey.shape) // 12)
    frontal = _faces(grey, "haarcascade_frontalface_default.xml", min_px)
    profile = len(_faces(grey, "haarcascade_profileface.xml", min_px)) + \
        len(_faces(cv2.flip(grey, 1), "haarcascade_profileface.xml", min_px))
    if len(frontal) and not profile and yaw == 0.0:
        reasons.append("a frontal face detector finds a face and the profile detector none (click 3 or more "
                       "landmarks, the ear among them if it shows, to register the head's yaw)")
    if abs(yaw) > WARN_YAW_RAD:
        off = SIDE_HAIR_DEPTH_M * math.tan(abs(yaw))
        reasons.append(f"the head is turned {math.degrees(abs(yaw)):.0f} deg from the profile (more than "
                       f"{math.degrees(WARN_YAW_RAD):.0f}): a strand traced over the side of the head, "
                       f"{100 * SIDE_HAIR_DEPTH_M:.0f} cm off its root's plane, lands {100 * off:.0f} cm off in the "
                       f"side view, and the far side of the head, which no stroke shows, takes much of the photo")
    far = bool(reasons)
    msg = ("the photo looks far from a profile view: " + "; ".join(reasons)
           + ". photohair draws strokes over a side view of the head, so the registration and the metrics are "
             "approximate; a photo taken from the side works best") if far else ""
    return ProfileCheck(far, msg, frac, int(len(frontal)), int(profile), math.degrees(yaw))
