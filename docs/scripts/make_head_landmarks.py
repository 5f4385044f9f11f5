"""Recompute the bundled head's side-view landmarks (samples/heads/makehuman/landmarks.json).

The landmarks come from the head's geometry (:func:`photohair.head.landmarks.compute_landmarks`:
the sagittal section's profile and the ears), in the centred head frame, side view
(u, v) = (z, y), metres.  Run after changing the bundled mesh or the landmark rules:
python docs/scripts/make_head_landmarks.py (prints the values it wrote).
"""

from __future__ import annotations

import json
import sys

from photohair.head.landmarks import LANDMARK_NAMES, compute_landmarks
from photohair.head.mesh import DEFAULT_HEAD_PATH, load_head


def main() -> int:
    head = load_head(DEFAULT_HEAD_PATH, name="makehuman", landmarks_path=None)
    # load_head may have read the stored file: recompute from the geometry
    marks = compute_landmarks(head.mesh)
    data = {
        "mesh": DEFAULT_HEAD_PATH.name,
        "frame": "centred head frame (bounding-box centre at y = z = 0); side view (u, v) = (z, y), metres",
        "translation_m": [float(t) for t in head.translation_m],
        "landmarks": {k: [round(a, 5) for a in marks[k]] for k in LANDMARK_NAMES},
    }
    out = DEFAULT_HEAD_PATH.parent / "landmarks.json"
    out.write_text(json.dumps(data, indent=2) + "\n")
    print(json.dumps(data, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
