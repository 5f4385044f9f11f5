"""A small sample built once by ``photohair build`` with every export format (head frame)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from photohair.samples import sample_path

SAMPLE = sample_path("short_straight.project.json")
HEAD_FILE = sample_path("heads", "makehuman", "makehuman_head_m.obj")
FORMATS = "usdc,usda,abc,hair,ply,obj"


@pytest.fixture(scope="session")
def built_sample(tmp_path_factory):
    """(out_dir, summary): short_straight with 12 guides and 300 strands, all formats."""
    from photohair.cli import main
    from photohair.io.alembic import alembic_available

    formats = FORMATS if alembic_available() else FORMATS.replace("abc,", "")
    out = tmp_path_factory.mktemp("built") / "out"
    rc = main(["build", str(SAMPLE), "-o", str(out), "--formats", formats, "--guides", "12",
               "--strands", "300", "--quiet"])
    assert rc == 0
    return out, json.loads((out / "summary.json").read_text())


def head_file_mesh():
    """The head mesh file as it is on disk (not centred)."""
    import trimesh

    return trimesh.load(str(HEAD_FILE), force="mesh", process=False)


def roots_of(points, counts):
    import numpy as np

    return np.asarray(points)[np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)]
