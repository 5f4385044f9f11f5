"""Fixtures of the batch tests: small copies of the bundled sample projects and a broken one."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from photohair.io import load_project, save_project

ROOT = Path(__file__).resolve().parents[2]
#: The bundled samples (``photohair/samples`` once they ship as package data).
SAMPLES = next(p for p in (ROOT / "photohair" / "samples", ROOT / "samples") if p.is_dir())
#: Small enough for a test: the statics and the render of a few hundred strands.
SMALL = {"guides": 12, "strands": 200}
#: The sketch samples of the batch tests (photo samples are in the report test).
BUILD_SAMPLES = ("curly", "short_straight", "long_wavy")
BROKEN_MESSAGE = "head mesh file not found"


def small_copy(name: str, folder: Path, *, seed: int | None = None, out_name: str | None = None) -> Path:
    """A copy of sample ``name`` with few guides and strands, saved in ``folder`` (its mesh and
    photo paths rewritten to the bundled files)."""
    project = load_project(SAMPLES / f"{name}.project.json")
    changes = dict(SMALL)
    if seed is not None:
        changes["seed"] = seed
    folder.mkdir(parents=True, exist_ok=True)
    return save_project(project.with_settings(**changes),
                        folder / f"{out_name or name}.project.json")


def broken_project(folder: Path) -> Path:
    """A project whose head mesh does not exist."""
    data = json.loads((SAMPLES / "curly.project.json").read_text())
    data["head"]["mesh"] = "heads/nowhere/missing_head.obj"
    path = folder / "broken.project.json"
    path.write_text(json.dumps(data))
    return path


@pytest.fixture(scope="module")
def projects(tmp_path_factory) -> Path:
    """A folder of three small sample projects and a broken one."""
    folder = tmp_path_factory.mktemp("batch_projects")
    for name in BUILD_SAMPLES:
        small_copy(name, folder)
    broken_project(folder)
    return folder


def cli(*args, timeout=600, **kw) -> subprocess.CompletedProcess:
    """Run ``python -m photohair.cli ARGS`` with this checkout on the path."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYOPENGL_PLATFORM="egl")
    return subprocess.run([sys.executable, "-m", "photohair.cli", *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=timeout, **kw)
