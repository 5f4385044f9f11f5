"""Controller and state logic without a display: strokes in -> project and strands out."""

import json
import os
import threading

import numpy as np
import pytest

from photohair.app.controller import Controller
from photohair.app.files import AUTOSAVE_DELAY_S, add_recent, load_recent, overrides_path
from photohair.app.state import AppState, Mode
from photohair.io import Project, autosave_path, load_project, project_to_dict, read_hair_file

from .conftest import HAIRLINE, strand_stroke, with_hairline


_with_hairline = with_hairline


def test_hairline_then_strand_gives_an_example_strand(make_controller, fakes):
    c = _with_hairline(make_controller())
    assert c.state.scalp is not None and fakes.scalp_calls == 1
    c.set_mode(Mode.STRAND)
    stroke = strand_stroke()
    sid = c.add_stroke(stroke)
    st = c.state
    assert [s.id for s in st.project.strand_strokes] == [sid]
    assert st.selected_id == sid
    ex = st.examples[sid]
    # the stand-in puts the stroke at x = -0.05: (u, v) -> (x, v, u)
    np.testing.assert_allclose(ex.points_m[:, [2, 1]], stroke)
    assert ex.params.length_m == pytest.approx(np.linalg.norm(np.diff(stroke, axis=0),
                                                              axis=1).sum())
    strands = c.result_strands(nodes=12)
    assert strands.shape == (1, 12, 3)
    np.testing.assert_allclose(strands[0, 0], ex.points_m[0])
    np.testing.assert_allclose(strands[0, -1], ex.points_m[-1])


def test_strand_before_hairline_is_an_error_and_keeps_the_project(make_controller):
    c = make_controller()
    c.set_mode("strand")
    before = project_to_dict(c.state.project)
    assert c.add_stroke(strand_stroke()) is None
    assert project_to_dict(c.state.project) == before
    assert "hairline first" in c.state.errors[-1].message
    assert not c.state.dirty


def test_bad_strokes_are_reported_not_raised(make_controller):
    c = _with_hairline(make_controller())
    c.set_mode("strand")
    n = len(c.state.project.strokes)
    c.add_stroke([[0.0, np.nan], [0.1, 0.2]])
    c.add_stroke([[0.0, 0.1]])
    assert len(c.state.project.strokes) == n
    assert "NaN" in c.state.errors[-2].message and "at least 2" in c.state.errors[-1].message
    # a stroke the solver refuses keeps the stroke (it can be undone) but shows the error
    sid = c.add_stroke([[0.0, 0.1], [0.0, 0.05]])
    assert sid is not None and sid not in c.state.examples
    assert "too short" in c.state.errors[-1].message


def test_redrawing_near_a_root_replaces_that_example(make_controller):
    c = _with_hairline(make_controller())
    c.set_mode("strand")
    a = c.add_stroke(strand_stroke((-0.02, 0.11)))
    b = c.add_stroke(strand_stroke((0.04, 0.09)))
    # 6 mm from a's root: replaces a, keeps its place in the drawing order
    a2 = c.add_stroke(strand_stroke((-0.02 + 0.006, 0.11), length_m=0.3))
    ids = [s.id for s in c.state.project.strand_strokes]
    assert ids == [a2, b] and a2 != a
    assert set(c.state.examples) == {a2, b}
    # 2 cm away: a new example
    c.add_stroke(strand_stroke((-0.07, 0.08)))
    assert len(c.state.project.strand_strokes) == 3


def test_double_click_near_a_root_deletes_and_click_selects(make_controller):
    c = _with_hairline(make_controller())
    c.set_mode("strand")
    a = c.add_stroke(strand_stroke((-0.02, 0.11)))
    b = c.add_stroke(strand_stroke((0.04, 0.09)))
    assert c.click((0.04 + 0.003, 0.09)) and c.state.selected_id == b
    assert not c.click((0.2, 0.2), double=True)          # nowhere near a root
    assert len(c.state.project.strand_strokes) == 2
    assert c.click((-0.02, 0.11 - 0.004), double=True)
    assert [s.id for s in c.state.project.strand_strokes] == [b]
    assert a not in c.state.examples


def test_volume_cut_and_face_sphere(make_controller):
    c = _with_hairline(make_controller())
    c.set_mode("volume")
    v1 = c.add_stroke([[0.1, 0.15], [-0.05, 0.18], [-0.15, 0.0]])
    v2 = c.add_stroke([[0.1, 0.16], [-0.05, 0.19], [-0.16, 0.0]])
    assert c.state.project.volume.id == v2 and v1 != v2      # at most one volume stroke
    c.set_mode("cut")
    c.add_stroke([[-0.2, -0.1], [0.05, -0.1]])
    assert len(c.state.project.cut_strokes) == 1
    c.set_mode("face_sphere")
    c.add_stroke([[0.16, -0.03], [0.16, 0.03]])
    fs = c.state.project.face_sphere
    assert fs.center_m == pytest.approx((0.0, -0.03, 0.16)) and fs.radius_m == pytest.approx(0.06)
    assert c.toggle_face_sphere() and not c.state.project.face_sphere.enabled


def test_undo_redo_every_edit(make_controller):
    c = make_controller()
    states = [project_to_dict(c.state.project)]
    _with_hairline(c)
    states.append(project_to_dict(c.state.project))
    c.set_mode("strand")
    a = c.add_stroke(strand_stroke())
    states.append(project_to_dict(c.state.project))
    c.set_override("curvature_per_m", 50.0)
    states.append(project_to_dict(c.state.project))
    c.set_colour((0.5, 0.4, 0.3))
    states.append(project_to_dict(c.state.project))
    c.delete_example(a)
    states.append(project_to_dict(c.state.project))
    assert len(c.state.undo_stack) == 5
    for want in reversed(states[:-1]):
        assert c.undo()
        assert project_to_dict(c.state.project) == want
    assert not c.can_undo and not c.state.dirty      # back at the opened state
    for want in states[1:]:
        assert c.redo()
        assert project_to_dict(c.state.project) == want
    assert not c.can_redo
    # an edit after undo clears the redo stack
    c.undo()
    c.set_mode("cut")
    c.add_stroke([[-0.2, -0.1], [0.05, -0.1]])
    assert not c.can_redo


def test_override_is_undone_and_resolves_the_example(make_controller, fakes):
    c = _with_hairline(make_controller())
    c.set_mode("strand")
    a = c.add_stroke(strand_stroke(length_m=0.2))
    inferred = c.state.examples[a].params
    root = c.state.examples[a].points_m[0].copy()
    for v in (30.0, 40.0, 50.0):                      # one slider drag = one undo step
        c.set_override("length_m", v / 100)
    c.end_gesture()
    assert c.state.overrides == {a: {"length_m": 0.5}}
    ex = c.state.examples[a]
    assert ex.params.length_m == 0.5 and ex.inferred == inferred
    # re-solved from the same root with the new length: its arc length is the override
    arc = np.linalg.norm(np.diff(ex.points_m, axis=0), axis=1).sum()
    assert arc == pytest.approx(0.5, rel=0.02)
    np.testing.assert_allclose(ex.points_m[0], root, atol=1e-12)
    c.undo()
    assert c.state.overrides == {} and c.state.examples[a].params.length_m == inferred.length_m
    c.redo()
    assert c.state.overrides[a]["length_m"] == 0.5
    c.select(None)
    c.set_override("length_m", 0.1)
    assert "select an example" in c.state.errors[-1].message
    c.set_override("length_m", 99.0, stroke_id=a)
    assert "must be in" in c.state.errors[-1].message


def test_head_yaw_is_set_by_hand_and_undone(make_controller):
    """The head-yaw slider (a three-quarter photo): the registration turns about the head's
    centre, which keeps its pixel; one undo step per drag; beyond 75 deg an error names it."""
    c = make_controller()
    assert c.open_photo("samples/photos/skimage_camera.png")
    before = c.state.registration
    n = len(c.state.undo_stack)
    for deg in (10.0, 25.0, 40.0):
        assert c.photo_yaw(deg)
    c.end_gesture()
    reg = c.state.registration
    assert reg.yaw_rad == pytest.approx(np.radians(40.0))
    np.testing.assert_allclose(reg.to_pixels([0.0, 0.0]), before.to_pixels([0.0, 0.0]), atol=1e-9)
    assert len(c.state.undo_stack) == n + 1
    assert not c.photo_yaw(80.0)
    assert "yaw_rad must be within" in c.state.errors[-1].message
    assert c.state.registration == reg
    c.undo()
    assert c.state.registration == before


def test_photo_gestures_are_one_undo_step_each(make_controller, tmp_path):
    from photohair.app.transform import CanvasTransform
    c = make_controller()
    assert c.open_photo("samples/photos/skimage_camera.png")
    assert c.state.photo is not None and c.state.registration is not None
    n = len(c.state.undo_stack)
    t = CanvasTransform(800, 600, (0.0, 0.0), 2000.0)
    for _ in range(5):
        c.photo_drag(t, 3.0, 1.0)
    c.end_gesture()
    assert len(c.state.undo_stack) == n + 1
    np.testing.assert_allclose(
        t.with_registration(c.state.registration).photo_to_screen([10.0, 10.0]) -
        t.with_registration(c.state.undo_stack[-1] and
                            _reg(c.state.undo_stack[-1].project)).photo_to_screen([10.0, 10.0]),
        [15.0, 5.0], atol=1e-6)
    c.photo_scale(t, 1.1, (400, 300))
    c.photo_scale(t, 1.1, (400, 300))
    c.end_gesture()
    mirrored_before = c.state.registration.mirror
    c.set_mode("photo")
    assert c.press_key("M") and c.state.registration.mirror != mirrored_before
    assert c.press_key("E")
    assert len(c.state.undo_stack) == n + 4
    c.undo()
    c.undo()
    c.undo()
    c.undo()
    assert len(c.state.undo_stack) == n


def _reg(d):
    from photohair.photo import Registration
    return Registration.from_dict(d["photo"]["registration"])


def test_landmarks_register_the_photo(make_controller):
    c = make_controller()
    c.open_photo("samples/photos/skimage_camera.png")
    c.set_mode("landmarks")
    model = c.head().landmarks
    # the user clicks where the landmarks are on the photo, i.e. at model + an offset on canvas
    true_reg = c.state.registration.translated(30.0, -12.0).scaled_about(1.2, (100.0, 100.0))
    for name in ("nose_tip", "chin", "top"):
        uv_clicked = c.state.registration.to_side_view(true_reg.to_pixels(model[name]))
        assert c.place_landmark(uv_clicked, name)
    reg = c.state.registration
    for name in ("nose_tip", "chin", "top"):
        np.testing.assert_allclose(reg.to_pixels(model[name]), true_reg.to_pixels(model[name]),
                                   atol=1e-6)
    assert set(c.state.project.photo.landmarks_px) == {"nose_tip", "chin", "top"}


def test_dirty_flag_and_close_prompt(make_controller, tmp_path):
    c = make_controller()
    assert not c.state.dirty and c.request_close()
    _with_hairline(c)
    assert c.state.dirty and c.state.title.endswith("*")
    assert not c.request_close() and c.state.close_requested
    assert not c.resolve_close("cancel") and not c.state.close_requested
    assert not c.request_close()
    assert not c.resolve_close("save")      # untitled: the UI must ask for a file name first
    path = tmp_path / "a.project.json"
    assert c.save_as(path) and not c.state.dirty and c.request_close()
    c.set_mode("strand")
    c.add_stroke(strand_stroke())
    assert not c.request_close()
    assert c.resolve_close("save") and load_project(path).strand_strokes
    c.undo()
    assert c.state.dirty
    c.redo()
    assert not c.state.dirty                 # the same as saved again
    c.undo()
    assert c.resolve_close("discard")


def test_autosave_and_recovery_after_a_crash(make_controller, clock, tmp_path, config):
    path = tmp_path / "work.project.json"
    c = make_controller()
    _with_hairline(c)
    c.save_as(path)
    c.set_mode("strand")
    sid = c.add_stroke(strand_stroke())
    c.set_override("ellipticity", 0.2)
    assert not c.tick()                                  # too soon after the change
    clock.t += AUTOSAVE_DELAY_S + 0.1
    assert c.tick() and autosave_path(path).exists()
    assert not c.tick()                                  # nothing new to write
    # "crash": the controller goes away without saving; a new session opens the file
    c2 = make_controller()
    assert c2.open(path)
    assert c2.state.recovery_path == str(autosave_path(path))
    assert not c2.state.project.strand_strokes           # the saved file lacks the stroke
    assert c2.recover()
    assert [s.id for s in c2.state.project.strand_strokes] == [sid]
    assert c2.state.overrides == {sid: {"ellipticity": 0.2}}
    assert c2.state.dirty and c2.state.project_path == str(path)
    assert sid in c2.state.examples
    c2.save()
    assert not autosave_path(path).exists()
    c3 = make_controller()
    c3.open(path)
    assert c3.state.recovery_path is None
    assert c3.state.overrides == {sid: {"ellipticity": 0.2}}
    assert json.loads(overrides_path(path).read_text()) == {sid: {"ellipticity": 0.2}}


def test_untitled_work_is_autosaved_and_recovered(make_controller, clock, config):
    c = make_controller()
    _with_hairline(c)
    clock.t += AUTOSAVE_DELAY_S + 1
    assert c.tick()
    c2 = make_controller()
    assert c2.check_recovery() is not None
    assert c2.recover() and c2.state.project.hairline is not None and c2.state.dirty


def test_recent_files(config, tmp_path):
    for i in range(12):
        add_recent(tmp_path / f"p{i}.project.json", config)
    add_recent(tmp_path / "p3.project.json", config)
    r = load_recent(config)
    assert len(r) == 10 and r[0].endswith("p3.project.json")
    assert len(set(r)) == 10
    (config / "recent.json").write_text("{broken")
    assert load_recent(config) == []


def test_open_a_broken_file_shows_the_error_and_keeps_the_project(make_controller, tmp_path):
    c = _with_hairline(make_controller())
    bad = tmp_path / "bad.project.json"
    bad.write_text('{"format": "photohair-project", "version": 99}')
    before = project_to_dict(c.state.project)
    assert c.open(bad) is None
    assert project_to_dict(c.state.project) == before
    assert "newer" in c.state.errors[-1].message or "problem" in c.state.errors[-1].message


def test_full_update_and_export(make_controller, tmp_path, fakes):
    c = _with_hairline(make_controller())
    assert c.export(tmp_path / "x.hair") is None and "update the whole head" in \
        c.state.errors[-1].message
    c.set_mode("strand")
    c.add_stroke(strand_stroke((-0.02, 0.11)))
    c.add_stroke(strand_stroke((0.04, 0.09)))
    assert c.press_key("U")
    assert c.state.hairstyle_current and c.state.progress is None
    assert c.result_strands().shape == (10, 16, 3)
    paths = c.export(tmp_path / "x.hair")
    data = read_hair_file(paths[0])
    assert len(data.strands()) == 10


def test_stale_example_result_is_dropped(make_controller, fakes):
    c = _with_hairline(make_controller(synchronous=False))
    assert c.wait_idle(5)
    fakes.gate = threading.Event()
    c.set_mode("strand")
    a = c.add_stroke(strand_stroke((-0.02, 0.11)))
    a2 = c.add_stroke(strand_stroke((-0.02, 0.112), length_m=0.3))   # replaces a while solving
    fakes.gate.set()
    assert c.wait_idle(5)
    assert set(c.state.examples) == {a2}
    assert fakes.example_calls == 2                     # both were solved; a's result dropped
    np.testing.assert_allclose(c.state.examples[a2].points_m[-1, 1], 0.112 - 0.3)


def test_stale_full_update_is_dropped(make_controller, fakes):
    c = _with_hairline(make_controller(synchronous=False))
    c.set_mode("strand")
    c.add_stroke(strand_stroke())
    assert c.wait_idle(5)
    fakes.build_gate = threading.Event()
    assert c.update_all()
    c.add_stroke(strand_stroke((0.04, 0.09)))            # the project changes meanwhile
    fakes.build_gate.set()
    assert c.wait_idle(5)
    assert c.state.hairstyle is None and "dropped" in c.state.status
    assert c.update_all() and c.wait_idle(5)
    assert c.state.hairstyle_current


def test_progress_is_reported_while_building(make_controller, fakes):
    seen = []
    c = _with_hairline(make_controller(synchronous=False))
    c.set_mode("strand")
    c.add_stroke(strand_stroke())
    c.wait_idle(5)
    orig = fakes.build_hairstyle

    def slow(project, *, head=None, progress=None):
        def spy(stage, f):
            progress(stage, f)
            seen.append(c.state.progress)
        return orig(project, head=head, progress=spy)

    c._build_hairstyle = slow
    c.update_all()
    c.wait_idle(5)
    assert seen and seen[-1] == ("guides", 1.0)
    assert c.state.progress is None


def test_real_head_and_scalp(fakes, config, clock):
    """With the bundled head and the real scalp: the hairline's scalp lies on the head."""
    c = Controller(AppState(project=Project(
        os.path.join("samples", "heads", "makehuman", "makehuman_head_m.obj"))),
        solve_example=fakes.solve_example, config_folder=config, clock=clock, synchronous=True)
    try:
        c.set_mode("hairline")
        c.add_stroke(HAIRLINE)
        scalp = c.state.scalp
        assert scalp is not None and scalp.interior_area_m2 > 0.02
        assert not c.state.errors
        assert "nose_tip" in c.landmark_names()
    finally:
        c.shutdown()


def test_face_sphere_is_placed_from_the_landmarks_by_default(make_controller):
    from photohair.photo.headmask import face_sphere_from_landmarks
    c = make_controller()
    assert c.state.project.face_sphere is None
    assert c.toggle_face_sphere()  # no sphere yet: placed from the landmarks, not an error
    centre, radius = face_sphere_from_landmarks(c.head().landmarks)
    fs = c.state.project.face_sphere
    assert fs.enabled and fs.center_m == pytest.approx(centre) and fs.radius_m == pytest.approx(radius)
    c2 = make_controller()
    assert c2.open_photo("samples/photos/synthetic_bob01_side.png")
    assert c2.state.project.face_sphere.radius_m == pytest.approx(radius)
