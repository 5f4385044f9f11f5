"""Usability over photos (issue 12, item 6): errors in photo pixels with the nearest valid place,
snapping that keeps a hairline on the head, a warning for photos far from a profile view, and the
face sphere from the head's landmarks."""

import math
from pathlib import Path

import numpy as np
import pytest

from photohair.errors import ScalpError, StrokeError
from photohair.io import Stroke, load_project, save_project
from photohair.photo import Registration
from photohair.style import locate_root
from photohair.style.project_head import load_project_head, project_scalp
from photohair.validate import make_report

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
BOB = SAMPLES / "photo_bob_synthetic.project.json"


def _pixels(msg, label):
    import re
    m = re.search(label + r" \((-?\d+), (-?\d+)\)", msg)
    assert m, msg
    return np.array([float(m.group(1)), float(m.group(2))])


def _copy(tmp_path, project):
    for sub in ("heads", "photos"):
        (tmp_path / sub).symlink_to(SAMPLES / sub)
    path = tmp_path / "p.project.json"
    save_project(project, path)
    return path


def test_off_head_root_reported_in_photo_pixels_with_a_valid_place(tmp_path):
    project = load_project(BOB).with_settings(guides=20, strands=100)
    reg = Registration.from_dict(project.photo.registration)
    bad_px = np.array([[30.0, 30.0], [60.0, 120.0], [80.0, 200.0]])  # over the background
    project = project.with_stroke(Stroke("strand", reg.to_side_view(bad_px), id="offhead"))
    path = _copy(tmp_path, project)
    with pytest.raises(StrokeError) as err:
        make_report(path, tmp_path / "out")
    msg = str(err.value)
    assert "offhead" in msg
    np.testing.assert_allclose(_pixels(msg, "at photo pixel"), bad_px[0], atol=1)
    near_px = _pixels(msg, "nearest valid place: photo pixel")
    # the place it names is valid: a stroke starting there finds its root on the scalp
    head = load_project_head(project)
    scalp = project_scalp(head, project.hairline.points)
    uv = reg.to_side_view(np.vstack([near_px, near_px + [10, 40], near_px + [15, 90]]))
    locate_root(head, scalp, uv)


def test_hairline_off_the_head_reported_in_photo_pixels(tmp_path):
    project = load_project(BOB).with_settings(guides=20, strands=100)
    reg = Registration.from_dict(project.photo.registration)
    hl = project.hairline
    px = reg.to_pixels(hl.points)
    px[len(px) // 2] = [470.0, 470.0]  # one point far off the head
    project = project.replace_stroke(hl.id, Stroke("hairline", reg.to_side_view(px), id=hl.id))
    path = _copy(tmp_path, project)
    with pytest.raises(ScalpError) as err:
        make_report(path, tmp_path / "out")
    msg = str(err.value)
    assert "at photo pixel" in msg and "nearest valid place: photo pixel" in msg


def test_snapping_never_moves_a_stroke_out_of_the_allowed_region():
    from photohair.photo import snap_stroke

    img = np.full((200, 200), 200, np.uint8)
    img[:, :100] = 40  # a strong vertical edge at x = 100
    drawn = np.column_stack([np.full(40, 104.0), np.linspace(20, 180, 40)])
    free = snap_stroke(img, drawn, "hairline")
    assert np.abs(free[:, 0] - 100).mean() < 1.5  # pulled onto the edge
    allowed = np.zeros((200, 200), bool)
    allowed[:, 103:] = True  # e.g. the head: the edge lies off it
    held = snap_stroke(img, drawn, "hairline", allowed_mask=allowed)
    ix = np.round(held).astype(int)
    assert allowed[ix[:, 1], ix[:, 0]].all()


def test_hairline_region_is_the_head_without_the_ear():
    from photohair.head import default_head
    from photohair.photo.headmask import hairline_allowed_px, head_silhouette_px

    project = load_project(BOB)
    reg = Registration.from_dict(project.photo.registration)
    head = default_head()
    sil = head_silhouette_px(head, reg, (512, 512))
    ok = hairline_allowed_px(head, reg, (512, 512))
    assert ok.sum() < sil.sum() and not (ok & ~sil).any()
    ear = np.round(reg.to_pixels(np.asarray(head.landmarks["ear"]))).astype(int)
    assert sil[ear[1] - 3: ear[1] + 4, ear[0] - 3: ear[0] + 4].all()
    v = np.asarray(head.mesh.vertices)
    on_ear = np.abs(v[:, 0]) > 0.95 * 0.5 * np.ptp(v[:, 0])
    centre = np.round(reg.to_pixels(np.median(v[on_ear][:, [2, 1]], axis=0))).astype(int)
    assert not ok[centre[1] - 2: centre[1] + 3, centre[0] - 2: centre[0] + 3].any()  # the ear is excluded
    top = np.round(reg.to_pixels(np.asarray(head.landmarks["top"]) - [0, 0.01])).astype(int)
    assert ok[top[1], top[0]]  # the crown is allowed


def test_face_sphere_from_landmarks_keeps_hair_off_the_face():
    from photohair.head import default_head
    from photohair.photo.headmask import face_sphere_from_landmarks

    head = default_head()
    (x, v, u), r = face_sphere_from_landmarks(head.landmarks)
    lm = head.landmarks
    c = np.array([u, v])
    # the nose tip inside the sphere, the forehead and chin just outside its surface (the face is
    # shielded), the crown, the back of the head and the ear well outside
    assert np.linalg.norm(np.asarray(lm["nose_tip"]) - c) < r
    for k in ("forehead", "chin"):
        assert np.linalg.norm(np.asarray(lm[k]) - c) < 1.2 * r
    for k in ("top", "back", "ear"):
        assert np.linalg.norm(np.asarray(lm[k]) - c) > r


def test_three_quarter_photo_is_flagged_and_the_profile_is_not():
    from photohair.head import default_head
    from photohair.photo import load_photo, register_landmarks
    from photohair.photo.profile import check_profile_view

    head = default_head()
    # the bundled 3/4 sample with its clicked landmarks
    three_q = load_photo(SAMPLES / "photos" / "flickr_acani_08.jpg")
    fit = register_landmarks(head.landmarks, {"nose_tip": (388, 290), "chin": (342, 396),
                                              "forehead": (365, 212), "top": (292, 40)})
    check = check_profile_view(three_q, landmark_rms_px=fit.rms_px, registration=fit.registration, head=head)
    assert check.far_from_profile and "profile view" in check.message
    # the synthetic profile, with landmarks placed exactly from its camera
    bob = load_project(BOB)
    reg = Registration.from_dict(bob.photo.registration)
    clicked = {k: tuple(reg.to_pixels(np.asarray(v))) for k, v in head.landmarks.items()}
    fit2 = register_landmarks(head.landmarks, clicked)
    ok = check_profile_view(load_photo(SAMPLES / "photos" / "synthetic_bob01_side.png"),
                            landmark_rms_px=fit2.rms_px, registration=fit2.registration, head=head)
    assert not ok.far_from_profile, ok.message


def test_report_warns_about_a_three_quarter_photo(tmp_path):
    project = load_project(SAMPLES / "photo_long_wavy.project.json").with_settings(guides=20, strands=300)
    path = _copy(tmp_path, project)
    res = make_report(path, tmp_path / "out")
    assert res.data["warnings"] and "profile view" in res.data["warnings"][0]
    assert 'data-warning="profile"' in res.html_path.read_text()
    # the sample is registered with its yaw, the report renders from that camera and says so
    assert res.data["registration"]["yaw_rad"] == pytest.approx(math.radians(47.8), abs=math.radians(0.1))
    assert res.data["profile_view"]["yaw_deg"] == pytest.approx(47.8, abs=0.1)
    assert "turned 48 deg" in res.data["warnings"][0]
