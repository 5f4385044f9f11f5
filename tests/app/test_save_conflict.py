"""The app never silently overwrites a project changed on disk (issue 14 items 3 and 9)."""

from __future__ import annotations

import os

from photohair.app.files import overrides_path
from photohair.io import Project, load_project, save_project

from .test_controller import _with_hairline


def _saved_project(tmp_path, name="p.project.json"):
    path = tmp_path / name
    save_project(Project(str(tmp_path / "head.obj")), path)
    return path


def test_save_refuses_when_the_file_changed_on_disk(make_controller, tmp_path):
    path = _saved_project(tmp_path)
    c = make_controller()
    assert c.open(path)
    _with_hairline(c)  # the user's unsaved work
    # meanwhile another program (or another photohair) saves the file
    theirs = Project(str(tmp_path / "their_head.obj"))
    save_project(theirs, path)
    os.utime(path, ns=(os.stat(path).st_atime_ns, os.stat(path).st_mtime_ns + 10**9))
    assert c.save() is None  # nothing written
    assert load_project(path).head_mesh.endswith("their_head.obj")
    assert c.state.save_conflict == str(path)
    assert "changed on disk" in c.state.errors[-1].message
    assert c.state.dirty
    # the user chooses to overwrite
    assert c.resolve_save_conflict("overwrite")
    assert load_project(path).hairline is not None and not c.state.dirty
    assert c.state.save_conflict is None
    # from now on the file is ours again: a plain save works
    _with_hairline(c)
    assert c.save()


def test_cancel_keeps_both_versions(make_controller, tmp_path):
    path = _saved_project(tmp_path)
    c = make_controller()
    assert c.open(path)
    _with_hairline(c)
    path.write_text(path.read_text().replace("head.obj", "edited.obj"))
    assert c.save() is None
    assert c.resolve_save_conflict("cancel") is False
    assert "edited.obj" in path.read_text() and c.state.dirty
    assert c.save_as(tmp_path / "mine.project.json")  # Save As elsewhere is fine
    assert load_project(tmp_path / "mine.project.json").hairline is not None


def test_touched_but_unchanged_file_is_no_conflict(make_controller, tmp_path):
    path = _saved_project(tmp_path)
    c = make_controller()
    assert c.open(path)
    _with_hairline(c)
    os.utime(path, ns=(0, 10**18))  # e.g. a backup tool touched it: same bytes
    assert c.save()
    assert c.state.save_conflict is None


def test_huge_integer_in_the_overrides_side_file_is_ignored(make_controller, tmp_path):
    path = _saved_project(tmp_path)
    overrides_path(path).write_text(
        '{"s1": {"young_modulus_pa": ' + "9" * 400 + ', "ellipticity": 0.1, '
        '"length_m": true, "curvature_per_m": "x"}}')
    from photohair.app.files import _read_overrides
    assert _read_overrides(path) == {"s1": {"ellipticity": 0.1}}
    c = make_controller()
    assert c.open(path)  # no traceback


def test_report_into_a_folder_of_the_users_files_goes_to_a_subfolder(tmp_path):
    from photohair.app.controller import Controller
    (tmp_path / "holiday.jpg").write_bytes(b"\xff\xd8")
    assert Controller._report_folder(tmp_path) == tmp_path / "photohair-report"
    empty = tmp_path / "reports"
    empty.mkdir()
    assert Controller._report_folder(empty) == empty
    (empty / "report.html").write_text("an older report")
    assert Controller._report_folder(empty) == empty
