"""Render a parted style from the front (issue 16): the long wavy sample with a side parting.

The parting is drawn on the top view (``(u, v) = (x, -z)``: seen from above, the face toward the
bottom), 2.5 cm to the head's +x side of the midline, from behind the front hairline back over
the crown.  Writes docs/img/parting_front.png (front, a little above), docs/img/parting_top.png
(from above) and docs/img/parting_unparted_front.png (the same style without the parting), and
prints the build's timings.  Run: python docs/scripts/render_parting.py [--size N]
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from PIL import Image

from photohair.cli import parse_camera, render_views
from photohair.io import Stroke, load_project
from photohair.style import build_hairstyle

ROOT = Path(__file__).resolve().parents[2]
IMG = ROOT / "docs" / "img"
BACKGROUND = (236, 234, 230)
#: The parting on the top view, front to back.
PARTING_TOP = [[0.025, -0.075], [0.026, -0.045], [0.025, -0.015], [0.022, 0.015], [0.018, 0.04]]


def _render(hs, cameras: str, size: int) -> list:
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for p in render_views(hs, Path(tmp), size, parse_camera(cameras), mask=False):
            rgba = Image.open(p)
            bg = Image.new("RGBA", rgba.size, BACKGROUND + (255,))
            out.append(Image.alpha_composite(bg, rgba).convert("RGB"))
    return out


def main(size: int = 1024) -> None:
    project = load_project(ROOT / "samples" / "long_wavy.project.json")
    parting = Stroke("parting", PARTING_TOP, view="top",
                     params={"angle_deg": 40.0, "falloff_m": 0.035, "gap_m": 0.0025})
    parted = build_hairstyle(project.with_stroke(parting))
    print("parted build", {k: round(v, 2) for k, v in parted.timings.items()})
    front, top = _render(parted, "orbit:0,25;orbit:0,75", size)
    front.save(IMG / "parting_front.png", optimize=True)
    top.save(IMG / "parting_top.png", optimize=True)
    plain = build_hairstyle(project)
    _render(plain, "orbit:0,25", size)[0].save(IMG / "parting_unparted_front.png",
                                               optimize=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(args[args.index("--size") + 1]) if "--size" in args else 1024)
