"""Render each sketch sample from four views (front, side, back, three-quarter) at 1024x1024.

Writes docs/img/render_<sample>_<view>.png (hair and head over a light background) and a
4-view contact sheet docs/img/sample_<sample>.png.  Run: python docs/scripts/render_samples.py
[NAMES...] [--model shape|paper] (with a model: ..._<sample>_<model>.png).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image
from docs_views import rendered_views

from photohair.io import load_project
from photohair.style import build_hairstyle

ROOT = Path(__file__).resolve().parents[2]
IMG = ROOT / "docs" / "img"


def main(names=("short_straight", "long_wavy", "curly"), size=1024, model=None) -> None:
    """``model``: a Settings.strand_model to render with instead of the project's; the
    pictures are then named ``..._<model>.png``."""
    for name in names:
        project = load_project(ROOT / "samples" / f"{name}.project.json")
        tag = name
        if model is not None:
            project = project.with_settings(strand_model=model)
            tag = f"{name}_{model}"
        hs = build_hairstyle(project)
        tiles = []
        for view, img in rendered_views(hs, size):
            img.save(IMG / f"render_{tag}_{view}.png", optimize=True)
            tiles.append(np.asarray(img.resize((size // 2, size // 2), Image.LANCZOS)))
        Image.fromarray(np.concatenate(tiles, axis=1)).save(IMG / f"sample_{tag}.png",
                                                            optimize=True)
        print("rendered", name, {k: round(v, 2) for k, v in hs.timings.items()})


if __name__ == "__main__":
    args = sys.argv[1:]
    chosen = None
    if "--model" in args:
        i = args.index("--model")
        chosen = args[i + 1]
        del args[i:i + 2]
    main(tuple(args) or ("short_straight", "long_wavy", "curly"), model=chosen)
