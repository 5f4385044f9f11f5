"""Whole-or-absent output folders (photohair.io.atomic, issue 14 item 1)."""

from __future__ import annotations

import json
import os

import pytest

from photohair.errors import OutputError, OutputLockedError
from photohair.io.atomic import (MARKER_NAME, atomic_output_dir, atomic_write_bytes,
                                 check_output_dir, is_complete, output_lock, read_marker)


def _write(out, name, text):
    out.file(name).write_text(text)


def test_folder_appears_whole_with_a_marker(tmp_path):
    dest = tmp_path / "o"
    with atomic_output_dir(dest, kind="build", project_sha256="abc", params={"n": 1}) as out:
        _write(out, "a.txt", "one")
        _write(out, "b.txt", "two")
        assert not dest.exists()  # nothing in place before the end
        assert out.staging.parent == dest.parent
    assert sorted(p.name for p in dest.iterdir()) == [MARKER_NAME, "a.txt", "b.txt"]
    m = read_marker(dest)
    assert m["kind"] == "build" and m["project_sha256"] == "abc" and m["params"] == {"n": 1}
    assert m["files"]["a.txt"]["bytes"] == 3
    import photohair
    assert m["photohair_version"] == photohair.__version__
    assert is_complete(dest, kind="build", project_sha256="abc", params={"n": 1},
                       verify="sha256")
    assert not is_complete(dest, project_sha256="other")
    assert not is_complete(dest, kind="report")
    assert not is_complete(dest, params={"n": 2})
    (dest / "a.txt").write_text("changed!")
    assert not is_complete(dest)  # size differs
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".o.photohair-")]
    assert leftovers == []


def test_replacing_swaps_the_whole_folder(tmp_path):
    dest = tmp_path / "o"
    with atomic_output_dir(dest, kind="build") as out:
        _write(out, "old_only.txt", "x")
        _write(out, "summary.json", "1")
    with atomic_output_dir(dest, kind="build") as out:
        _write(out, "summary.json", "2")
    assert (dest / "summary.json").read_text() == "2"
    assert not (dest / "old_only.txt").exists()  # no mix of the two runs


def test_failure_leaves_the_old_folder_untouched(tmp_path):
    dest = tmp_path / "o"
    with atomic_output_dir(dest, kind="build") as out:
        _write(out, "summary.json", "old")
    before = read_marker(dest)
    with pytest.raises(RuntimeError):
        with atomic_output_dir(dest, kind="build") as out:
            _write(out, "summary.json", "new")
            raise RuntimeError("solver exploded")
    assert (dest / "summary.json").read_text() == "old"
    assert read_marker(dest) == before
    assert [p.name for p in tmp_path.iterdir() if "stage" in p.name] == []


def test_a_second_writer_is_refused_before_work(tmp_path):
    dest = tmp_path / "o"
    with atomic_output_dir(dest, kind="build") as out:
        with pytest.raises(OutputLockedError, match="another photohair process"):
            with atomic_output_dir(dest, kind="build"):
                pass
        _write(out, "summary.json", "first")
    assert (dest / "summary.json").read_text() == "first"
    with output_lock(dest):  # released after the first finished
        pass


def test_stale_staging_folders_of_killed_runs_are_removed(tmp_path):
    dest = tmp_path / "o"
    stale = tmp_path / ".o.photohair-stage-dead"
    stale.mkdir()
    (stale / "hair.usdc").write_text("half")
    with atomic_output_dir(dest, kind="build") as out:
        _write(out, "summary.json", "1")
    assert not stale.exists()


def test_bad_output_paths_are_refused_up_front(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("mine")
    with pytest.raises(OutputError, match="not a folder"):
        check_output_dir(f)
    assert f.read_text() == "mine"
    theirs = tmp_path / "docs"
    theirs.mkdir()
    (theirs / "thesis.tex").write_text("years of work")
    with pytest.raises(OutputError, match="thesis.tex"):
        check_output_dir(theirs)
    with pytest.raises(OutputError, match="thesis.tex"):
        with atomic_output_dir(theirs, kind="build"):
            pass
    assert (theirs / "thesis.tex").read_text() == "years of work"
    with pytest.raises(OutputError, match="empty"):
        check_output_dir("")
    # outputs of an earlier photohair (no marker) may be replaced
    old = tmp_path / "old"
    old.mkdir()
    for name in ("summary.json", "hair.usdc", "hair.guides.ply", "render_front.png"):
        (old / name).write_text("x")
    assert check_output_dir(old) == old.resolve()


def test_unwritable_place_gives_an_output_error():
    with pytest.raises(OutputError, match="-o"):
        with atomic_output_dir("/sys/photohair-out", kind="build"):
            pass


def test_symlinked_output_folder_is_followed(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    with atomic_output_dir(link, kind="build") as out:
        _write(out, "summary.json", "1")
    assert link.is_symlink() and (real / "summary.json").read_text() == "1"


def test_atomic_write_bytes_replaces_and_leaves_no_temp(tmp_path):
    p = tmp_path / "x.json"
    atomic_write_bytes(p, b"1")
    atomic_write_bytes(p, b"22")
    assert p.read_bytes() == b"22"
    assert [q.name for q in tmp_path.iterdir()] == ["x.json"]
    assert json.loads(p.read_text()) == 22
    assert oct(os.stat(p).st_mode & 0o777) == oct(0o644)
