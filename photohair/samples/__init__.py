"""The bundled samples, shipped as package data: the CC0 MakeHuman head, photos and projects.

``SAMPLES_DIR`` is this folder wherever photohair is installed (a wheel, an editable install or a
clone, where the top-level ``samples`` link points here), so ``photohair demo`` and the default
head work from any directory.  Each file's licence is in the ``SOURCES.md`` beside it.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["SAMPLES_DIR", "sample_path"]

#: The folder holding the sample projects (``*.project.json``), ``heads/`` and ``photos/``.
SAMPLES_DIR = Path(__file__).resolve().parent


def sample_path(*parts: str) -> Path:
    """The path of a bundled sample file, e.g. ``sample_path("photos", "skimage_camera.png")``."""
    return SAMPLES_DIR.joinpath(*parts)
