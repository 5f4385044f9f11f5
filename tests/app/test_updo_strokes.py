"""Ties and braids in the app (issue 16): ordinary strokes, placed, checked, edited, undone."""

import json

import numpy as np
import pytest

from photohair.app.state import Mode
from photohair.io import load_project

from .conftest import strand_stroke, with_hairline

TIE_C = np.array([-0.1, 0.05])  # inside the stand-in head's 0.12 m


def _tie(c, centre=TIE_C, radius=0.012):
    c.set_mode(Mode.TIE)
    return c.add_stroke([centre, centre + [radius, 0.0]])


def test_a_tie_is_placed_by_centre_and_radius_edited_and_undone(make_controller, fakes):
    c = with_hairline(make_controller())
    calls = fakes.check_calls
    tid = _tie(c)
    tie = c.state.project.stroke(tid)
    assert tie.kind == "tie" and tie.view == "side" and fakes.check_calls == calls + 1
    np.testing.assert_allclose(tie.points, [TIE_C])
    assert tie.params["radius_m"] == pytest.approx(0.012) and c.state.selected_id == tid
    # the panel's slider: one undo step per drag
    c.set_stroke_param("radius_m", 0.02)
    c.set_stroke_param("radius_m", 0.025)
    c.end_gesture()
    assert c.state.project.stroke(tid).params["radius_m"] == 0.025
    assert c.undo() and c.state.project.stroke(tid).params["radius_m"] == pytest.approx(0.012)
    assert c.undo() and c.state.project.ties == ()
    assert c.redo() and c.state.project.ties[0].id == tid
    # a click inside the circle selects it in tie mode, a double-click deletes it
    c.select(None)
    assert c.click(TIE_C + [0.005, 0.0]) and c.state.selected_id == tid
    assert not c.click(TIE_C + [0.05, 0.0])
    assert c.click(TIE_C, double=True) and c.state.project.ties == ()
    assert c.undo() and c.state.project.ties[0].id == tid


def test_a_tie_the_check_refuses_leaves_the_project_as_it_was(make_controller):
    c = with_hairline(make_controller())
    before = c.state.project
    assert _tie(c, centre=np.array([0.3, 0.0])) is None  # the stand-in head: 0.12 m across
    assert "leaves the head" in c.state.errors[-1].message
    assert c.state.project is before


def test_strokes_from_a_tie_belong_to_it(make_controller, fakes):
    c = with_hairline(make_controller())
    tid = _tie(c)
    c.set_mode(Mode.STRAND)
    # tail strokes start at the tie; two close together are two strokes, not a replacement
    t1 = c.add_stroke(strand_stroke(tuple(TIE_C + [0.004, -0.002])))
    t2 = c.add_stroke(strand_stroke(tuple(TIE_C + [-0.004, -0.002])))
    scalp = c.add_stroke(strand_stroke((-0.02, 0.11)))
    p = c.state.project
    assert p.stroke(t1).params["tie_id"] == tid and p.stroke(t2).params["tie_id"] == tid
    assert p.stroke(scalp).params["tie_id"] is None
    # a braid from the tie is the tie's braid; one elsewhere is checked (it needs the scalp)
    c.set_mode(Mode.BRAID)
    calls = fakes.check_calls
    bid = c.add_stroke(strand_stroke(tuple(TIE_C), length_m=0.06))  # stand-in head
    b = c.state.project.stroke(bid)
    assert b.kind == "braid" and b.params["tie_id"] == tid and fakes.check_calls == calls + 1
    c.set_stroke_param("period_m", 0.05)
    c.set_stroke_param("width_m", 0.04, stroke_id=bid)
    b = c.state.project.stroke(bid)
    assert b.params["period_m"] == 0.05 and b.params["width_m"] == 0.04
    c.set_stroke_param("width_m", 0.5, stroke_id=bid)  # over the schema's 0.2 m
    assert "width_m" in c.state.errors[-1].message
    assert c.state.project.stroke(bid).params["width_m"] == 0.04


def test_ties_and_braids_survive_save_and_open(make_controller, tmp_path):
    c = with_hairline(make_controller())
    tid = _tie(c, radius=0.015)
    c.set_mode(Mode.BRAID)
    bid = c.add_stroke(strand_stroke(tuple(TIE_C), length_m=0.06))  # stand-in head
    assert c.press_key("T") and c.state.mode is Mode.TIE
    assert c.press_key("B") and c.state.mode is Mode.BRAID
    path = tmp_path / "b.project.json"
    assert c.save(path)
    data = json.loads(path.read_text())
    kinds = {s["id"]: (s["kind"], s["params"]) for s in data["strokes"]}
    assert kinds[tid][0] == "tie" and kinds[tid][1]["radius_m"] == pytest.approx(0.015)
    assert kinds[tid][1]["depth_m"] is None and kinds[tid][1]["region"] is None
    assert kinds[bid][0] == "braid" and kinds[bid][1]["tie_id"] == tid
    d = make_controller()
    assert d.open(path) and d.state.project == load_project(path)
