"""Saves respect what the target is (issue 14 item 2): symlinks, devices, stale temps."""

from __future__ import annotations

import os
import stat
import time

import pytest

from photohair.errors import ProjectFileError
from photohair.io import Project, load_project, save_project
from photohair.io.project_file import STALE_TEMP_AGE_S, clean_stale_temps


def test_symlink_is_followed_and_kept(tmp_path):
    real = tmp_path / "store" / "a.project.json"
    real.parent.mkdir()
    save_project(Project("heads/h.obj"), real)
    link = tmp_path / "a.project.json"
    link.symlink_to(real)
    mesh = str(real.parent / "heads" / "other.obj")
    save_project(Project(mesh), link)
    assert link.is_symlink()  # the link stays a link ...
    assert os.readlink(link) == str(real)
    # ... and its target holds the new content, paths relative to the target's folder
    assert load_project(real).head_mesh == mesh
    assert '"mesh": "heads/other.obj"' in real.read_text()
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


def test_dangling_symlink_creates_its_target(tmp_path):
    real = tmp_path / "new.project.json"
    link = tmp_path / "link.project.json"
    link.symlink_to(real)
    save_project(Project("h.obj"), link)
    assert link.is_symlink() and real.is_file()


def test_device_node_is_refused_and_left_alone():
    before = os.stat("/dev/null")
    with pytest.raises(ProjectFileError, match="device"):
        save_project(Project("h.obj"), "/dev/null")
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev


def test_fifo_and_folder_are_refused(tmp_path):
    fifo = tmp_path / "pipe.project.json"
    os.mkfifo(fifo)
    with pytest.raises(ProjectFileError, match="not a regular file"):
        save_project(Project("h.obj"), fifo)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    folder = tmp_path / "dir.project.json"
    folder.mkdir()
    with pytest.raises(ProjectFileError, match="folder"):
        save_project(Project("h.obj"), folder)
    link = tmp_path / "to-null.project.json"
    link.symlink_to("/dev/null")
    with pytest.raises(ProjectFileError, match="points to /dev/null"):
        save_project(Project("h.obj"), link)


def test_stale_temps_of_killed_saves_are_removed(tmp_path):
    path = tmp_path / "a.project.json"
    old = tmp_path / ".a.project.json.k1ll3d.tmp"
    fresh = tmp_path / ".a.project.json.n0w.tmp"   # maybe another save in progress: kept
    other = tmp_path / ".b.project.json.x.tmp"     # another file's temp: kept
    for p in (old, fresh, other):
        p.write_text("{half")
    t = time.time() - 10 * STALE_TEMP_AGE_S
    os.utime(old, (t, t))
    os.utime(other, (t, t))
    save_project(Project("h.obj"), path)
    assert not old.exists() and fresh.exists() and other.exists()
    assert clean_stale_temps(tmp_path / "b.project.json") == [other]


def test_exports_clean_the_temps_of_killed_exports(tmp_path):
    import numpy as np

    from photohair.io import export_hair
    stale = tmp_path / ".hair.k1ll3d.usdc"
    fresh = tmp_path / ".hair.r1ght.usdc"   # maybe an export in progress: kept
    for p in (stale, fresh):
        p.write_bytes(b"half")
    t = time.time() - 10 * STALE_TEMP_AGE_S
    os.utime(stale, (t, t))
    strands = np.zeros((2, 4, 3))
    strands[:, :, 1] = -np.linspace(0, 0.1, 4)
    export_hair(tmp_path / "hair.usdc", strands)
    assert not stale.exists() and fresh.exists() and (tmp_path / "hair.usdc").is_file()
