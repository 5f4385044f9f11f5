"""The top sketch view and the stroke kinds of issue 16 in the app: partings and directions are
ordinary strokes (drawn on either view, checked, selected, edited, deleted, undone, saved)."""

import json

import numpy as np
import pytest

from photohair.app.state import VIEW_MODES, Mode
from photohair.io import load_project, project_to_dict
from photohair.io.schema import param_defaults

from .conftest import with_hairline

PARTING_TOP = np.array([[0.02, -0.07], [0.021, -0.03], [0.02, 0.01], [0.018, 0.04]])
DIRECTION_TOP = np.array([[0.045, 0.02], [0.045, -0.01], [0.045, -0.04]])


_ready = with_hairline


def test_top_view_strokes_get_their_view_and_are_selected(make_controller, fakes):
    c = _ready(make_controller())
    c.set_mode(Mode.PARTING)
    pid = c.add_stroke(PARTING_TOP, view="top")
    assert pid is not None and fakes.check_calls == 1
    part = c.state.project.stroke(pid)
    assert part.kind == "parting" and part.view == "top"
    np.testing.assert_array_equal(part.points, PARTING_TOP)
    assert c.state.selected_id == pid
    c.set_mode(Mode.DIRECTION)
    did = c.add_stroke(DIRECTION_TOP, view="top")
    assert c.state.project.stroke(did).view == "top"
    side = c.add_stroke([[-0.08, 0.02], [-0.09, -0.03]], view="side")
    assert c.state.project.stroke(side).view == "side"
    assert [s.id for s in c.state.project.direction_strokes] == [did, side]
    assert c.state.dirty and not c.state.errors


def test_the_top_view_refuses_side_view_kinds_with_a_message(make_controller):
    c = _ready(make_controller())
    n = len(c.state.project.strokes)
    for mode in (Mode.STRAND, Mode.HAIRLINE, Mode.VOLUME, Mode.CUT):
        assert mode not in VIEW_MODES["top"]
        c.set_mode(mode)
        assert c.add_stroke(PARTING_TOP, view="top") is None
        assert "top view takes parting (R), direction (D)" in c.state.errors[-1].message
    c.set_mode(Mode.PARTING)
    assert c.add_stroke(PARTING_TOP, view="front") is None
    assert "unknown sketch view" in c.state.errors[-1].message
    assert len(c.state.project.strokes) == n


def test_a_stroke_off_the_head_is_refused_when_drawn(make_controller):
    c = _ready(make_controller())
    before = project_to_dict(c.state.project)
    c.set_mode(Mode.DIRECTION)
    assert c.add_stroke([[0.05, 0.0], [0.3, 0.0]], view="top") is None
    assert "leaves the head" in c.state.errors[-1].message
    assert project_to_dict(c.state.project) == before


def test_partings_need_the_hairline_first(make_controller):
    c = make_controller()
    c.set_mode(Mode.PARTING)
    assert c.add_stroke(PARTING_TOP, view="top") is None
    assert "hairline first" in c.state.errors[-1].message


def test_select_edit_undo_and_delete_a_parting(make_controller):
    c = _ready(make_controller())
    c.set_mode(Mode.PARTING)
    pid = c.add_stroke(PARTING_TOP, view="top")
    c.select(None)
    # a click near the line in its own view selects it; on the other view it does not
    assert not c.click([0.05, 0.08], view="top")
    assert c.click([0.024, -0.01], view="top") and c.state.selected_id == pid
    c.select(None)
    assert not c.click([0.024, -0.01], view="side") and c.state.selected_id is None
    c.select(pid)
    # slider drags: one undo step per drag
    c.set_stroke_param("angle_deg", 40.0)
    c.set_stroke_param("angle_deg", 45.0)
    c.end_gesture()
    c.set_stroke_param("gap_m", 0.003)
    p = c.state.project.stroke(pid)
    assert p.params["angle_deg"] == 45.0 and p.params["gap_m"] == 0.003
    assert p.id == pid and p.view == "top"
    defaults = param_defaults("parting")
    assert c.undo() and c.state.project.stroke(pid).params["gap_m"] == defaults["gap_m"]
    assert c.undo() and c.state.project.stroke(pid).params["angle_deg"] == defaults["angle_deg"]
    assert c.redo() and c.state.project.stroke(pid).params["angle_deg"] == 45.0
    # out of range and unknown parameters are refused with the schema's words
    c.set_stroke_param("angle_deg", 120.0)
    assert "angle_deg" in c.state.errors[-1].message and "<= 90" in c.state.errors[-1].message
    c.set_stroke_param("tilt_deg", 10.0)
    assert "has no parameter 'tilt_deg'" in c.state.errors[-1].message
    assert c.state.project.stroke(pid).params["angle_deg"] == 45.0
    # Delete removes the selected stroke; undo brings it back
    c.select(pid)
    assert c.press_key("DELETE")
    assert c.state.project.partings == () and c.state.selected_id is None
    assert c.undo() and c.state.project.partings[0].id == pid


def test_double_click_deletes_a_direction_stroke_in_its_mode(make_controller):
    c = _ready(make_controller())
    c.set_mode(Mode.DIRECTION)
    did = c.add_stroke(DIRECTION_TOP, view="top")
    assert c.click([0.045, 0.0], view="top", double=True)
    assert c.state.project.direction_strokes == ()
    assert c.undo() and c.state.project.direction_strokes[0].id == did


def test_mode_keys_and_the_new_kinds_survive_save_and_open(make_controller, tmp_path):
    c = _ready(make_controller())
    assert c.press_key("R") and c.state.mode is Mode.PARTING
    pid = c.add_stroke(PARTING_TOP, view="top")
    c.set_stroke_param("angle_deg", 25.0, stroke_id=pid)
    assert c.press_key("D") and c.state.mode is Mode.DIRECTION
    did = c.add_stroke(DIRECTION_TOP, view="top")
    path = tmp_path / "v.project.json"
    assert c.save(path)
    data = json.loads(path.read_text())
    assert data["version"] == 2
    kinds = {s["id"]: (s["kind"], s["view"], s["params"]) for s in data["strokes"]}
    assert kinds[pid][:2] == ("parting", "top") and kinds[pid][2]["angle_deg"] == 25.0
    assert kinds[did][:2] == ("direction", "top")
    d = make_controller()
    assert d.open(path)
    assert d.state.project == load_project(path)
    assert d.state.project.stroke(pid).params["angle_deg"] == 25.0


def test_a_version_1_project_opens_migrated(make_controller, tmp_path):
    from pathlib import Path
    src = Path(__file__).resolve().parents[1] / "data" / "project_v1" / "short_straight.project.json"
    data = json.loads(src.read_text())
    assert data["version"] == 1
    path = tmp_path / "old.project.json"
    path.write_text(json.dumps(data))
    c = make_controller()
    assert c.open(path)  # (its head mesh is not beside the copy: reported, the project opens)
    assert [s.kind for s in c.state.project.strokes] == [s["kind"] for s in data["strokes"]]
    assert all(s.view == "side" for s in c.state.project.strokes)
    c.set_mode(Mode.PARTING)
    assert c.add_stroke(PARTING_TOP, view="top") is not None  # a v2 stroke in a migrated file
    assert c.save(path) and json.loads(path.read_text())["version"] == 2
