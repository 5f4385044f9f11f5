"""Render sketched root directions (issue 16): the short straight sample swept to one side.

Two direction strokes on the top view (``(u, v) = (x, -z)``: seen from above, the face toward the
bottom) comb the hair toward the head's +x side (its left: the right of a front view), over the
crown and along the front hairline, tilted 75 degrees from the scalp.  Writes
docs/img/directions_sweep.png: the sample as it is (front, from above) beside the same sample
with the two strokes (front, from above), 384 x 384 pixels each.
Run: python docs/scripts/render_directions.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image
from docs_views import FRONT_AND_TOP, rendered_views

from photohair.io import Stroke, load_project
from photohair.style import build_hairstyle

ROOT = Path(__file__).resolve().parents[2]
STROKES = (
    Stroke("direction", [[-0.04, 0.0], [0.0, 0.0], [0.04, 0.0]], view="top",
           params={"tilt_deg": 75.0}),
    Stroke("direction", [[-0.03, -0.05], [0.0, -0.055], [0.03, -0.06]], view="top",
           params={"tilt_deg": 75.0}),
)


def main(size: int = 384) -> None:
    project = load_project(ROOT / "samples" / "short_straight.project.json")
    swept = project
    for s in STROKES:
        swept = swept.with_stroke(s)
    tiles = []
    for p in (project, swept):
        tiles += [np.asarray(img) for _, img in rendered_views(build_hairstyle(p), size,
                                                                FRONT_AND_TOP)]
    Image.fromarray(np.concatenate(tiles, axis=1)).save(ROOT / "docs" / "img" /
                                                        "directions_sweep.png", optimize=True)


if __name__ == "__main__":
    main()
