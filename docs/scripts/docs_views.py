"""The docs pictures' camera set-up: a built hairstyle rendered from named views, over the docs'
light background (what render_samples.py, render_parting.py and render_directions.py share)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from PIL import Image

from photohair.render.views import parse_camera, render_views

BACKGROUND = (236, 234, 230)
#: The front view (a little above the eyes) and the view from above the forehead.
FRONT_AND_TOP = "orbit:0,25;orbit:0,70"


def rendered_views(hs, size: int, camera: str | None = None) -> list:
    """``[(view name, RGB image), ...]`` of ``hs`` from each view of ``camera`` (a ``photohair
    render --camera`` value; None: front, side, back and three-quarter), ``size`` pixels square,
    over BACKGROUND."""
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for p in render_views(hs, Path(tmp), size, parse_camera(camera), mask=False):
            rgba = Image.open(p)
            bg = Image.new("RGBA", rgba.size, BACKGROUND + (255,))
            out.append((p.stem.split("_", 1)[1], Image.alpha_composite(bg, rgba).convert("RGB")))
    return out
