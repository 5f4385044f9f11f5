"""The bundled three-quarter photo registered in profile and with its yaw (issue 12).

``docs/img/photo_yaw.png``: samples/photos/flickr_acani_08.jpg with the bundled head rendered from
the registered camera (its face in skin colour, the clicked landmarks as white dots and the model's
landmarks seen from that camera as green crosses): left, the profile registration the clicked
landmarks gave before the yaw (nose tip, chin, forehead, top; rms 12.6 px); right, the registration
``samples/photo_long_wavy.project.json`` holds (the same landmarks and both pupils, yaw fitted).
Run: python docs/scripts/make_yaw_figure.py
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import cv2
import numpy as np

from photohair.head import default_head
from photohair.io import load_project
from photohair.photo import Registration, load_photo, register_landmarks
from photohair.render import RegisteredCamera, render_hair
from photohair.validate.compare import composite_over

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "samples" / "photo_long_wavy.project.json"
OUT = ROOT / "docs" / "img" / "photo_yaw.png"
#: The landmarks clicked before the pupils were (the sample at main 2a5ff0d).
PROFILE_CLICKS = ("nose_tip", "chin", "forehead", "top")


def panel(photo, head, reg: Registration, clicked: dict) -> np.ndarray:
    """The head from the registration's camera over the photo, with the landmarks."""
    h, w = photo.rgb.shape[:2]
    cam = RegisteredCamera.from_registration(reg, w, h)
    r = render_hair(np.zeros((0, 2, 3)), cam, head=head.mesh)
    img = composite_over(r.rgba, photo.rgb)
    img = cv2.addWeighted(img, 0.75, photo.rgb, 0.25, 0.0)
    m = -1.0 if reg.mirror else 1.0
    for name, uv in head.landmarks.items():
        if name not in clicked:
            continue
        x = -m * head.landmark_depths_m[name]
        p = np.round(reg.project(np.array([x, uv[1], uv[0]]))).astype(int)
        cv2.drawMarker(img, tuple(int(v) for v in p), (40, 230, 40), cv2.MARKER_CROSS, 14, 2)
        q = np.round(np.asarray(clicked[name])).astype(int)
        cv2.circle(img, tuple(int(v) for v in q), 4, (255, 255, 255), -1)
    label = f"yaw {math.degrees(reg.yaw_rad):.1f} deg" if reg.yaw_rad else "profile (yaw 0)"
    cv2.putText(img, label, (12, 28), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (255, 255, 255), 2, cv2.LINE_AA)
    return img


def main() -> int:
    project = load_project(SAMPLE, require_files=True)
    photo = load_photo(project.photo.image)
    head = default_head()
    clicks = dict(project.photo.landmarks_px)
    old = {k: clicks[k] for k in PROFILE_CLICKS}
    profile = register_landmarks(head.landmarks, old).registration
    yawed = Registration.from_dict(project.photo.registration)
    img = np.hstack([panel(photo, head, profile, old), np.full((photo.rgb.shape[0], 8, 3), 255, np.uint8),
                     panel(photo, head, yawed, clicks)])
    cv2.imwrite(str(OUT), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    print("wrote", OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
