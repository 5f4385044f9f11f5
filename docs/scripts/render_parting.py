"""Render parted styles from the front (issue 16): a centre parting and a side parting.

Each parting is drawn on the top view (``(u, v) = (x, -z)``: seen from above, the face toward the
bottom), from just behind the front hairline back toward the crown:

- ``docs/img/parting_centre.png``: the long wavy sample with a centre parting (x = 0);
- ``docs/img/parting_side.png``: the short straight sample with a side parting 3 cm to the
  head's +x side (its left: on the right of a front view).

Each picture is the front view (a little above the eyes) beside a view from above the forehead,
512 x 512 pixels each.  Run: python docs/scripts/render_parting.py [--size N]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image
from docs_views import FRONT_AND_TOP, rendered_views

from photohair.io import Stroke, load_project
from photohair.style import build_hairstyle

ROOT = Path(__file__).resolve().parents[2]
IMG = ROOT / "docs" / "img"
#: The parting's params: leaning 60-70 degrees away (the hair lies down on each side), reaching
#: 5-6 cm, a 6 mm line of bare scalp.
STYLES = {
    "centre": ("long_wavy", 0.0, {"angle_deg": 70.0, "falloff_m": 0.06, "gap_m": 0.003}),
    "side": ("short_straight", 0.03, {"angle_deg": 60.0, "falloff_m": 0.05, "gap_m": 0.003}),
}


def parting_stroke(x_m: float, params: dict) -> Stroke:
    """A parting at ``x_m`` on the top view, front to back (bending a little toward the
    midline at the crown)."""
    pts = [[x_m, -0.075], [x_m, -0.045], [x_m, -0.015], [0.9 * x_m, 0.015], [0.8 * x_m, 0.035]]
    return Stroke("parting", pts, view="top", params=params)


def main(size: int = 512) -> None:
    for tag, (sample, x_m, params) in STYLES.items():
        project = load_project(ROOT / "samples" / f"{sample}.project.json")
        hs = build_hairstyle(project.with_stroke(parting_stroke(x_m, params)))
        print(tag, sample, {k: round(v, 2) for k, v in hs.timings.items()})
        tiles = [np.asarray(img) for _, img in rendered_views(hs, size, FRONT_AND_TOP)]
        Image.fromarray(np.concatenate(tiles, axis=1)).save(IMG / f"parting_{tag}.png",
                                                            optimize=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(args[args.index("--size") + 1]) if "--size" in args else 512)
