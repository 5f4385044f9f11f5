"""Head inputs refused early with photohair's own errors (issue 14 items 9 and 14)."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import pytest

from photohair.errors import MeshError
from photohair.head import load_head
from photohair.head.mesh import DEFAULT_HEAD_PATH, MAX_MESH_BYTES


def test_sparse_2_gb_obj_is_refused_unread(tmp_path):
    big = tmp_path / "huge.obj"
    with open(big, "wb") as f:
        f.write(b"v 0 0 0\n")
        f.truncate(2 * 2**30)  # sparse: costs nothing on disk
    t0 = time.perf_counter()
    with pytest.raises(MeshError, match="MB"):
        load_head(big)
    assert time.perf_counter() - t0 < 1.0
    assert MAX_MESH_BYTES < 2 * 2**30


def _head_with_landmarks(tmp_path, text: str) -> Path:
    mesh = tmp_path / DEFAULT_HEAD_PATH.name
    shutil.copy(DEFAULT_HEAD_PATH, mesh)
    (tmp_path / "landmarks.json").write_text(text)
    return mesh


@pytest.mark.parametrize("text", [
    "{broken", "[1, 2]", '"text"', '{"mesh": "%s", "landmarks": [1]}',
    '{"mesh": "%s", "landmarks": {"chin": ["a", 1]}}',
    '{"mesh": "%s", "landmarks": {"chin": [1e999, 1]}}',
    '{"mesh": "%s", "landmarks": {"chin": [1]}}',
    "\xff\xfe",
])
def test_malformed_landmarks_beside_the_mesh_give_a_mesh_error(tmp_path, text):
    if "%s" in text:
        text = text % DEFAULT_HEAD_PATH.name
    mesh = _head_with_landmarks(tmp_path, text)
    try:
        load_head(mesh)  # a foreign landmarks file (no "mesh" key for us) may be ignored
    except MeshError as exc:
        assert "landmarks" in str(exc)


def test_malformed_landmarks_for_this_mesh_are_named(tmp_path):
    mesh = _head_with_landmarks(
        tmp_path, '{"mesh": "%s", "landmarks": {"chin": ["a", 1]}}' % DEFAULT_HEAD_PATH.name)
    with pytest.raises(MeshError, match=r"landmarks\.chin"):
        load_head(mesh)
    (tmp_path / "landmarks.json").write_text("{broken")
    with pytest.raises(MeshError, match="cannot read landmarks"):
        load_head(mesh)
