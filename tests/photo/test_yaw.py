"""Three-quarter photos (issue 12): a registration with a head yaw.

References, independent of the yaw code: a scene turned about the vertical axis by a rotation
matrix written here and seen by the PROFILE camera is a synthetic "photo" of known yaw (its hair
mask exact, its landmarks the head's 3-D landmarks projected by the profile map); the
registration must recover the yaw from those landmarks, and a render of the unturned hairstyle
from the recovered camera must give the same hair mask.  Old projects: a registration without a
yaw is bit for bit today's (numbers computed by the code before the yaw existed).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import trimesh

from photohair.errors import ProjectFileError, RegistrationError
from photohair.head import default_head
from photohair.io import load_project, save_project
from photohair.photo import Registration, register_head_landmarks, register_landmarks
from photohair.photo.registration import MAX_YAW_RAD, MIN_YAW_RAD
from photohair.render import RegisteredCamera
from photohair.style import build_hairstyle
from photohair.validate.compare import project_strands_px, render_for_photo
from photohair.validate.metrics import silhouette_iou

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
W, H = 360, 480


def turn(points, yaw_rad: float, mirror: bool) -> np.ndarray:
    """Points turned about the vertical (Y) axis so that the profile camera sees them as the
    camera at ``yaw_rad`` sees the unturned ones: a rotation by -m * yaw (m = -1 mirrored)."""
    phi = (1.0 if mirror else -1.0) * yaw_rad
    c, s = math.cos(phi), math.sin(phi)
    rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.asarray(points, np.float64) @ rot.T


def landmarks_3d(head, mirror: bool) -> dict:
    """The head's landmarks as 3-D points on the photographed side (x = -m |x|)."""
    m = -1.0 if mirror else 1.0
    return {k: np.array([-m * head.landmark_depths_m[k], uv[1], uv[0]]) for k, uv in head.landmarks.items()}


def profile(reg: Registration) -> Registration:
    return Registration(reg.scale_px_per_m, reg.rotation_rad, reg.translation_px, reg.mirror)


@pytest.fixture(scope="module")
def head():
    return default_head()


# --- the camera model ------------------------------------------------------------------------

@pytest.mark.parametrize("mirror", [False, True])
@pytest.mark.parametrize("yaw_deg", [-40.0, 25.0, 60.0])
def test_yawed_camera_is_the_profile_camera_of_the_turned_head(yaw_deg, mirror):
    reg = Registration(1500.0, 0.15, (180.0, 240.0), mirror, math.radians(yaw_deg))
    pts = np.random.default_rng(3).normal(0.0, 0.08, (50, 3))
    ref = profile(reg).to_pixels(turn(pts, reg.yaw_rad, mirror)[:, [2, 1]])
    np.testing.assert_allclose(reg.project(pts), ref, atol=1e-9)
    cam = RegisteredCamera.from_registration(reg, W, H)
    np.testing.assert_allclose(cam.project(pts), ref, atol=1e-8)
    # the camera looks along the view direction, and sagittal points map as the side-view map says
    np.testing.assert_allclose(cam.forward, reg.view_direction, atol=1e-12)
    sag = np.column_stack([np.zeros(50), pts[:, 1], pts[:, 2]])
    np.testing.assert_allclose(reg.to_pixels(pts[:, [2, 1]]), reg.project(sag), atol=1e-9)
    np.testing.assert_allclose(reg.to_side_view(reg.to_pixels(pts[:, [2, 1]])), pts[:, [2, 1]], atol=1e-12)
    # the side-view u of a sagittal stroke is the photo's stretched by 1 / cos(yaw)
    a = profile(reg).to_side_view(reg.to_pixels(pts[:, [2, 1]]))
    np.testing.assert_allclose(a[:, 0] / pts[:, 2], math.cos(reg.yaw_rad), rtol=1e-9)


def test_a_positive_yaw_shows_the_face(head):
    """Turning to +yaw brings the nose tip nearer the camera relative to the ear of that side
    (the face shows), -yaw takes it away (the back of the head shows)."""
    for mirror in (False, True):
        lm = landmarks_3d(head, mirror)

        def lead(yaw):
            reg = Registration(1500.0, 0.0, (180.0, 240.0), mirror, yaw)
            cam = RegisteredCamera.from_registration(reg, W, H)
            return cam.depth_m(lm["ear"]) - cam.depth_m(lm["nose_tip"])

        assert lead(-0.6) < lead(0.0) < lead(0.6) < lead(1.2)
        assert lead(1.2) > 0.0 > lead(-0.6)


def test_manual_edits_keep_the_yaw():
    reg = Registration(1500.0, 0.1, (100.0, 200.0), False, 0.5)
    for r in (reg.translated(3, 4), reg.scaled_about(1.1, (50, 60)), reg.rotated_about(0.2, (10, 20)),
              reg.mirrored((0.02, 0.01))):
        assert r.yaw_rad == 0.5
    m = reg.mirrored((0.02, 0.01))
    np.testing.assert_allclose(m.to_pixels([0.02, 0.01]), reg.to_pixels([0.02, 0.01]), atol=1e-9)
    y = reg.with_yaw(-0.3, (0.05, -0.02))
    assert y.yaw_rad == -0.3
    np.testing.assert_allclose(y.to_pixels([0.05, -0.02]), reg.to_pixels([0.05, -0.02]), atol=1e-9)
    back = Registration.from_matrix(reg.to_matrix(), yaw_rad=0.5)
    np.testing.assert_allclose(back.to_matrix(), reg.to_matrix(), atol=1e-9)


def test_yaw_beyond_the_limit_is_refused():
    with pytest.raises(RegistrationError, match="yaw_rad must be within"):
        Registration(1500.0, 0.0, (0.0, 0.0), False, math.radians(80.0))
    with pytest.raises(RegistrationError, match="yaw_rad"):
        Registration.from_dict({"scale_px_per_m": 1500.0, "rotation_rad": 0.0, "translation_px": [0, 0],
                                "mirror": False, "yaw_rad": float("nan")})


# --- old projects ------------------------------------------------------------------------------

#: photo_long_wavy's landmarks and the registration the code before the yaw fitted to them
#: (samples/photo_long_wavy.project.json at main 2a5ff0d).
OLD_LANDMARKS = {"nose_tip": (388.0, 290.0), "chin": (342.0, 396.0), "forehead": (365.0, 212.0), "top": (292.0, 40.0)}
OLD_REGISTRATION = {"scale_px_per_m": 1449.0265516482289, "rotation_rad": 0.1693465362182275,
                    "translation_px": [245.58176043621415, 231.54957364447998], "mirror": False}


def test_profile_fit_is_bit_for_bit_the_old_one(head):
    fit = register_landmarks(head.landmarks, OLD_LANDMARKS)  # yaw_rad=0: the profile, as before
    assert fit.registration.to_dict() == OLD_REGISTRATION  # exact equality, no tolerance
    assert fit.registration.yaw_rad == 0.0


def test_profile_map_is_bit_for_bit_the_similarity():
    reg = Registration.from_dict(OLD_REGISTRATION)
    s, th = OLD_REGISTRATION["scale_px_per_m"], OLD_REGISTRATION["rotation_rad"]
    old = s * np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]]) @ np.diag([1.0, -1.0])
    np.testing.assert_array_equal(reg.to_matrix()[:, :2], old)
    uv = np.random.default_rng(0).normal(0.0, 0.1, (20, 2))
    np.testing.assert_array_equal(reg.to_pixels(uv), uv @ old.T + np.asarray(OLD_REGISTRATION["translation_px"]))


def test_old_project_file_loads_as_a_profile_and_saves_unchanged(tmp_path):
    src = SAMPLES / "photo_bob_synthetic.project.json"
    p = load_project(src)
    assert "yaw_rad" not in p.photo.registration
    assert Registration.from_dict(p.photo.registration).yaw_rad == 0.0
    out = tmp_path / "p.project.json"
    save_project(p, out)
    assert "yaw_rad" not in json.loads(out.read_text())["photo"]["registration"]


def test_yawed_project_file_round_trips_and_bad_yaw_is_named(tmp_path):
    p = load_project(SAMPLES / "photo_bob_synthetic.project.json")
    reg = Registration.from_dict(p.photo.registration).with_yaw(0.4)
    out = tmp_path / "yawed.project.json"
    save_project(p.with_photo(registration=reg.to_dict()), out)
    assert Registration.from_dict(load_project(out).photo.registration) == reg
    data = json.loads(out.read_text())
    data["photo"]["registration"]["yaw_rad"] = 2.0
    out.write_text(json.dumps(data))
    with pytest.raises(ProjectFileError, match=r"photo\.registration\.yaw_rad"):
        load_project(out)


# --- registration from landmarks ---------------------------------------------------------------

def synthetic_landmarks(head, truth: Registration, noise_px: float = 0.0, seed: int = 0) -> dict:
    """The head's 3-D landmarks turned by the true yaw and mapped by its profile (independent of
    the yaw code), with Gaussian click noise."""
    rng = np.random.default_rng(seed)
    out = {}
    for k, x in landmarks_3d(head, truth.mirror).items():
        t = turn(x[None], truth.yaw_rad, truth.mirror)[0]
        out[k] = tuple(profile(truth).to_pixels(t[[2, 1]]) + rng.normal(0.0, noise_px, 2))
    return out


@pytest.mark.parametrize("mirror", [False, True])
@pytest.mark.parametrize("yaw_deg", [-35.0, 20.0, 45.0, 65.0])
def test_yaw_is_recovered_from_the_landmarks(head, yaw_deg, mirror):
    truth = Registration(1400.0, 0.12, (190.0, 230.0), mirror, math.radians(yaw_deg))
    fit = register_head_landmarks(head, synthetic_landmarks(head, truth))
    assert fit.registration.mirror is mirror
    assert math.degrees(fit.registration.yaw_rad) == pytest.approx(yaw_deg, abs=0.05)
    assert fit.rms_px < 0.01
    # with 1 px of click noise: within a few degrees (ten draws)
    errs = [math.degrees(register_head_landmarks(head, synthetic_landmarks(head, truth, 1.0, s),
                                                 mirror=mirror).registration.yaw_rad) - yaw_deg
            for s in range(10)]
    assert np.max(np.abs(errs)) < 4.0, errs


def test_midline_landmarks_give_the_yaw_toward_the_face(head):
    """Without the ear, +yaw and -yaw fit alike: the face's side is taken (its landmarks show)."""
    truth = Registration(1400.0, 0.05, (190.0, 230.0), False, math.radians(40.0))
    lm = {k: v for k, v in synthetic_landmarks(head, truth).items() if k != "ear"}
    fit = register_head_landmarks(head, lm, mirror=False)
    assert math.degrees(fit.registration.yaw_rad) == pytest.approx(40.0, abs=0.05)


def test_a_profile_stays_a_profile(head):
    """A profile photo's landmarks with click noise: the yaw found is under MIN_YAW_RAD and is
    dropped, so the registration is exactly the profile fit."""
    truth = Registration(1400.0, 0.12, (190.0, 230.0), True, 0.0)
    lm = synthetic_landmarks(head, truth, 0.7, 4)
    fit = register_head_landmarks(head, lm)
    assert fit.registration == register_landmarks(head.landmarks, lm).registration
    assert MIN_YAW_RAD > 0 and MAX_YAW_RAD < 0.5 * math.pi


# --- render from the recovered camera ------------------------------------------------------------

@pytest.fixture(scope="module")
def hairstyle():
    project = load_project(SAMPLES / "long_wavy.project.json").with_settings(guides=40, strands=1200)
    return build_hairstyle(project)


def turned_scene(hs, yaw_rad: float, mirror: bool):
    """The hairstyle, head and body turned by the true yaw (for the profile camera)."""
    mesh = hs.head.mesh
    turned = trimesh.Trimesh(turn(mesh.vertices, yaw_rad, mirror), mesh.faces, process=False)
    strands = np.asarray(hs.strands_m)
    t_strands = turn(strands.reshape(-1, 3), yaw_rad, mirror).reshape(strands.shape)
    body = None  # the body under the head (it hides hair in both renders), turned with it
    if hs.body is not None:
        b = hs.body.mesh()
        t_body = trimesh.Trimesh(turn(b.vertices, yaw_rad, mirror), b.faces, process=False)
        body = SimpleNamespace(mesh=lambda: t_body)
    return SimpleNamespace(strands_m=t_strands, guides_m=t_strands, strand_widths_m=hs.strand_widths_m,
                           scalp=hs.scalp, head=SimpleNamespace(mesh=turned), body=body), turned


@pytest.mark.parametrize("yaw_deg, mirror", [(40.0, False), (55.0, True), (-30.0, False)])
def test_render_from_the_recovered_camera_gives_the_photo_mask(head, hairstyle, yaw_deg, mirror):
    truth = Registration(1000.0, 0.08, (185.0, 200.0), mirror, math.radians(yaw_deg))
    scene, turned_mesh = turned_scene(hairstyle, truth.yaw_rad, mirror)
    photo_mask = render_for_photo(scene, turned_mesh, profile(truth), W, H).hair_mask
    assert photo_mask.sum() > 5000
    fit = register_head_landmarks(head, synthetic_landmarks(head, truth, 0.5, 1))
    assert math.degrees(fit.registration.yaw_rad) == pytest.approx(yaw_deg, abs=3.0)
    mask = render_for_photo(hairstyle, hairstyle.head, fit.registration, W, H).hair_mask
    iou = silhouette_iou(photo_mask, mask)
    assert iou > 0.95, iou
    # a profile registration of the same landmarks (what photohair did before) is far off
    old = register_landmarks(head.landmarks, synthetic_landmarks(head, truth, 0.5, 1), mirror=mirror)
    iou_old = silhouette_iou(photo_mask, render_for_photo(hairstyle, hairstyle.head, old.registration, W, H).hair_mask)
    assert iou_old < iou - 0.05, (iou_old, iou)
    # the projected strands lie where the turned strands do
    px = project_strands_px(np.asarray(hairstyle.strands_m)[:5], truth, W, H)
    ref = [profile(truth).to_pixels(s[:, [2, 1]]) for s in scene.strands_m[:5]]
    np.testing.assert_allclose(np.stack(px), np.stack(ref), atol=1e-8)


# --- strokes traced over a turned head's photo (photohair.photo.turned) -------------------------

from photohair.photo.turned import outline_stretch, side_view_to_photo, stroke_to_side_view  # noqa: E402


def visible_head_points(head, reg: Registration, n: int = 12) -> np.ndarray:
    """Head points the camera sees: the first hits of rays cast here (trimesh, camera side)."""
    f = reg.view_direction
    rng = np.random.default_rng(5)
    uv = np.column_stack([rng.uniform(-0.06, 0.08, 4 * n), rng.uniform(-0.02, 0.11, 4 * n)])
    origins = np.column_stack([np.zeros(len(uv)), uv[:, 1], uv[:, 0]]) - 1.0 * f
    loc, ray, _ = head.mesh.ray.intersects_location(origins, np.tile(f, (len(uv), 1)), multiple_hits=True)
    first = {}
    for p, r in zip(loc, ray):
        if r not in first or (p - origins[r]) @ f < (first[r] - origins[r]) @ f:
            first[r] = p
    pts = np.array([first[r] for r in sorted(first)])
    # keep those that are also the outermost along X on the camera's side (the way back's rule)
    side = 1.0 if reg.mirror else -1.0
    keep = [_outermost_x(head, p, side) == pytest.approx(p[0], abs=1e-9) for p in pts]
    return pts[np.asarray(keep)][:n]


def _outermost_x(head, p, side):
    """x of the head's outermost surface along X on the camera's side, at p's (y, z)."""
    o = np.array([[side * 1.0, p[1], p[2]]])
    loc, _, _ = head.mesh.ray.intersects_location(o, np.array([[-side, 0.0, 0.0]]), multiple_hits=True)
    return loc[np.argmax(side * loc[:, 0]), 0]


@pytest.mark.parametrize("mirror", [False, True])
def test_a_hairline_traced_on_the_photo_lies_on_the_head(head, mirror):
    reg = Registration(1500.0, 0.1, (200.0, 260.0), mirror, math.radians(40.0))
    pts = visible_head_points(head, reg)
    assert len(pts) >= 6
    px = profile(reg).to_pixels(turn(pts, reg.yaw_rad, mirror)[:, [2, 1]])  # the photo, independently
    uv = stroke_to_side_view(px, "hairline", reg, head)
    np.testing.assert_allclose(uv, pts[:, [2, 1]], atol=1e-9)  # the very head points, in the side view
    np.testing.assert_allclose(side_view_to_photo(uv, "hairline", reg, head), px, atol=1e-6)
    # the sagittal map alone would put them |x| tan(yaw) off
    assert np.abs(reg.to_side_view(px)[:, 0] - pts[:, 2]).max() > 0.03


@pytest.mark.parametrize("mirror", [False, True])
def test_a_strand_traced_on_the_photo_hangs_in_its_roots_plane(head, mirror):
    reg = Registration(1500.0, -0.05, (200.0, 260.0), mirror, math.radians(35.0))
    root = visible_head_points(head, reg, 3)[0]
    strand = root + np.column_stack([np.zeros(8), -np.linspace(0, 0.3, 8), -np.linspace(0, 0.06, 8)])
    px = profile(reg).to_pixels(turn(strand, reg.yaw_rad, mirror)[:, [2, 1]])
    uv = stroke_to_side_view(px, "strand", reg, head)
    np.testing.assert_allclose(uv, strand[:, [2, 1]], atol=1e-9)
    np.testing.assert_allclose(side_view_to_photo(uv, "strand", reg, head), px, atol=1e-6)


def test_outline_strokes_take_the_heads_section():
    """An ellipsoid head's outline seen at a yaw maps onto its side-view outline (the photo's
    silhouette measured by rasterising the turned ellipsoid); a round head is not stretched, a
    flat one by 1 / cos(yaw)."""
    from photohair.photo.headmask import head_silhouette_px

    a_m, b_m = 0.075, 0.1
    ell = trimesh.creation.icosphere(subdivisions=4)
    ell.vertices *= [a_m, 0.12, b_m]
    reg = Registration(1200.0, 0.0, (300.0, 240.0), False, math.radians(50.0))
    sil = head_silhouette_px(ell, reg, (480, 600))
    row = sil[240]
    xs = np.nonzero(row)[0]
    edges = np.array([[xs.min() - 0.5, 240.0], [xs.max() + 0.5, 240.0]])
    uv = stroke_to_side_view(edges, "volume", reg, ell)
    np.testing.assert_allclose(uv[:, 0], [-b_m, b_m], atol=2.0 / 1200.0)  # within 2 px
    ball = trimesh.creation.icosphere(subdivisions=3)
    assert outline_stretch(reg, ball) == pytest.approx(1.0, abs=1e-3)
    disc = trimesh.creation.box((1e-4, 0.2, 0.2))
    assert outline_stretch(reg, disc) == pytest.approx(1.0 / math.cos(reg.yaw_rad), rel=1e-3)


def test_in_profile_every_stroke_maps_as_before(head):
    reg = Registration(1500.0, 0.1, (200.0, 260.0), True)
    px = np.random.default_rng(2).uniform(100, 400, (9, 2))
    for kind in ("hairline", "strand", "volume", "cut", "parting"):
        np.testing.assert_array_equal(stroke_to_side_view(px, kind, reg, head), reg.to_side_view(px))
        np.testing.assert_array_equal(side_view_to_photo(reg.to_side_view(px), kind, reg, head),
                                      reg.to_pixels(reg.to_side_view(px)))


# --- the eyes and the warning ---------------------------------------------------------------------

def test_the_eyes_lie_on_either_side_and_give_the_yaw(head):
    d = head.landmark_depths_m
    assert d["eye_near"] == -d["eye_far"] > 0.02 and d["ear"] > d["eye_near"]
    assert head.landmarks["eye_near"] == head.landmarks["eye_far"]
    # the pupils sit behind the forehead and above the nose tip, in front of the ear
    lm = head.landmarks
    assert lm["ear"][0] < lm["eye_near"][0] < lm["forehead"][0]
    assert lm["nose_tip"][1] < lm["eye_near"][1] < lm["forehead"][1]
    truth = Registration(1400.0, 0.1, (190.0, 230.0), False, math.radians(55.0))
    lm_px = {k: v for k, v in synthetic_landmarks(head, truth, 1.0, 3).items()
             if k in ("nose_tip", "chin", "eye_near", "eye_far")}
    fit = register_head_landmarks(head, lm_px, mirror=False)
    assert math.degrees(fit.registration.yaw_rad) == pytest.approx(55.0, abs=4.0)


def test_the_profile_check_names_a_large_yaw(head):
    from photohair.photo import load_photo
    from photohair.photo.profile import check_profile_view

    photo = load_photo(SAMPLES / "photos" / "synthetic_bob01_side.png")
    base = Registration(1700.0, 0.0, (250.0, 250.0), True)
    far = check_profile_view(photo, registration=base.with_yaw(math.radians(55.0)), head=head)
    assert far.far_from_profile and "turned 55 deg" in far.message and far.yaw_deg == pytest.approx(55.0)
    near = check_profile_view(photo, registration=base.with_yaw(math.radians(25.0)), head=head)
    assert not near.far_from_profile, near.message
