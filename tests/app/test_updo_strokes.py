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


def _fanned_tail(c, tid):
    """Two tail strokes from the tie, straight and fanning out: half the spread grows from 5 mm
    at the tie to 3 cm at the end, so the drawn half-width along the tail is 0.005 + 0.025 u."""
    c.set_mode(Mode.STRAND)
    t = np.linspace(0.0, 1.0, 21)[:, None]
    for side in (1.0, -1.0):
        pts = TIE_C + np.hstack([side * (0.005 + 0.025 * t), -0.2 * t])
        c.add_stroke(pts)
    assert all(s.params["tie_id"] == tid for s in c.state.project.strand_strokes)


def test_the_tail_width_slider_scales_a_ties_tail(make_controller, tmp_path):
    c = with_hairline(make_controller())
    tid = _tie(c, radius=0.012)
    assert c.tail_width_m(tid) is None  # no tail drawn yet: nothing to show
    c.set_tail_width(0.05, tid)
    assert "draw the tail first" in c.state.errors[-1].message
    _fanned_tail(c, tid)
    # the drawn spread, as the build takes it: at least the cone from the tie's radius to 0,
    # 2 max(0.005 + 0.025 u, 0.012 (1 - u)); its mean over the tail, integrated by hand
    cross = 0.007 / 0.037
    mean = 2.0 * (0.012 * (cross - cross ** 2 / 2) + 0.005 * (1 - cross)
                  + 0.0125 * (1 - cross ** 2))
    assert c.tail_width_m(tid) == pytest.approx(mean, rel=0.03)
    # the slider: one undo step per drag; the drawn taper kept, scaled to the slider's mean
    c.set_tail_width(0.06, tid)
    c.set_tail_width(0.08, tid)
    c.end_gesture()
    profile = np.asarray(c.state.project.stroke(tid).params["tail_width_m"])
    assert len(profile) >= 2 and profile.mean() == pytest.approx(0.08, rel=1e-9)
    assert profile[-1] / profile[0] == pytest.approx(0.06 / 0.024, rel=0.05)  # as drawn
    assert c.tail_width_m(tid) == pytest.approx(0.08)
    assert c.undo() and c.state.project.stroke(tid).params.get("tail_width_m") is None
    assert c.redo()
    # a width the schema refuses leaves the project as it was
    before = c.state.project
    c.set_tail_width(0.7, tid)
    assert "tail width" in c.state.errors[-1].message and c.state.project is before
    # saved and opened: the profile holds (a fitted project's is scaled the same way)
    path = tmp_path / "tail.project.json"
    assert c.save(path)
    assert load_project(path).stroke(tid).params["tail_width_m"] == pytest.approx(list(profile))
    c.set_tail_width(0.04, tid)
    np.testing.assert_allclose(c.state.project.stroke(tid).params["tail_width_m"], profile / 2)
    # back to the strokes' spread
    c.set_tail_width(None, tid)
    assert c.state.project.stroke(tid).params.get("tail_width_m") is None
    assert c.tail_width_m(tid) == pytest.approx(mean, rel=0.03)
    # only a tie has a tail width
    c.set_tail_width(0.05, c.state.project.strand_strokes[0].id)
    assert "select a tie" in c.state.errors[-1].message
