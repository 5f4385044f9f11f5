"""Shortcut keys, photo snapping of strokes, and the pure helpers of the app."""

import re

import numpy as np
import pytest
import trimesh

from photohair.app.derived import resample_strand
from photohair.app.photo_actions import initial_registration
from photohair.app.state import Mode
from photohair.app.ui import SHORTCUTS, silhouette_image
from photohair.io import project_to_dict

from .conftest import HAIRLINE, strand_stroke


def test_shortcut_keys(make_controller):
    c = make_controller()
    for key, mode in (("h", Mode.HAIRLINE), ("S", Mode.STRAND), ("v", Mode.VOLUME),
                      ("c", Mode.CUT), ("l", Mode.LANDMARKS), ("p", Mode.PHOTO),
                      ("f", Mode.FACE_SPHERE)):
        assert c.press_key(key) and c.state.mode is mode
    c.press_key("H")
    c.add_stroke(HAIRLINE)
    c.press_key("S")
    sid = c.add_stroke(strand_stroke())
    d1 = project_to_dict(c.state.project)
    assert c.press_key("DELETE") and not c.state.project.strand_strokes
    assert c.press_key("Z", ctrl=True) and project_to_dict(c.state.project) == d1
    assert c.press_key("Z", ctrl=True, shift=True) and not c.state.project.strand_strokes
    assert c.press_key("Z", ctrl=True)
    assert c.press_key("Y", ctrl=True) and not c.state.project.strand_strokes
    c.undo()
    assert c.press_key("U") and c.state.hairstyle_current
    assert not c.press_key("X")
    assert sid in c.state.examples


def test_every_mode_key_is_in_the_help():
    """Each mode's key, and U, is a key of its own in the help overlay's list."""
    from photohair.app.state import MODE_KEYS

    keys = {part for k, _ in SHORTCUTS for part in re.split(r"[ /+,]+", k)}
    missing = [k for k in (*MODE_KEYS.values(), "U") if k not in keys]
    assert not missing, f"keys missing from the help overlay: {missing}"


def test_strokes_snap_to_the_photo_unless_unsnapped(make_controller):
    c = make_controller()
    assert c.open_photo("samples/photos/synthetic_bob01_side.png")
    c.press_key("H")
    c.add_stroke(HAIRLINE)
    hair = c.state.project.hairline
    assert hair.raw_points is not None
    np.testing.assert_array_equal(hair.raw_points, HAIRLINE)
    reg = c.state.registration
    # snapped points moved at most the snapping corridor (6 px) on the photo
    moved = np.linalg.norm(reg.to_pixels(hair.points) - reg.to_pixels(hair.raw_points), axis=1)
    assert moved.max() <= 6.0 + 1e-6
    c.press_key("S")
    sid = c.add_stroke(strand_stroke(), unsnapped=True)
    s = c.state.project.stroke(sid)
    assert s.raw_points is None
    np.testing.assert_array_equal(s.points, strand_stroke())


def test_silhouette_of_a_box_fills_its_side_view():
    box = trimesh.creation.box(extents=(0.1, 0.2, 0.1))   # x, y, z: side view 0.1 (z) x 0.2 (y)
    img = silhouette_image(box, (-0.2, -0.2), (0.2, 0.2), 400)   # 1 mm pixels
    filled = img[..., 3] > 0
    assert filled.sum() == pytest.approx(100 * 200, rel=0.03)
    ys, xs = np.nonzero(filled)
    assert np.ptp(xs) + 1 == pytest.approx(100, abs=2) and np.ptp(ys) + 1 == pytest.approx(200, abs=2)
    assert xs.mean() == pytest.approx(199.5, abs=1) and ys.mean() == pytest.approx(199.5, abs=1)


def test_resample_strand_is_even_in_arc_length():
    t = np.linspace(0, np.pi, 50) ** 2 / np.pi           # uneven spacing along a half circle
    p = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1)
    q = resample_strand(p, 20)
    seg = np.linalg.norm(np.diff(q, axis=0), axis=1)
    assert seg.std() / seg.mean() < 0.02
    np.testing.assert_allclose(q[[0, -1]], p[[0, -1]])


def test_initial_registration_centres_the_photo_on_the_head():
    reg = initial_registration(640, 480, 0.26)
    np.testing.assert_allclose(reg.to_pixels([0.0, 0.0]), [319.5, 239.5])
    top, bottom = reg.to_pixels([[0.0, 0.13], [0.0, -0.13]])
    assert bottom[1] - top[1] == pytest.approx(240.0)     # the head is half the photo's height


def test_eyedropper_takes_the_photo_colour(make_controller):
    c = make_controller()
    c.open_photo("samples/photos/synthetic_bob01_side.png")
    reg = c.state.registration
    rgb = c.state.photo.rgb
    y, x = np.array(rgb.shape[:2]) // 2
    uv = reg.to_side_view(np.array([x, y], float))
    assert c.pick_colour(uv, radius_px=0)
    np.testing.assert_allclose(c.state.project.settings.hair_colour, rgb[y, x] / 255.0, atol=1e-9)
    c.pick_colour((10.0, 10.0))                       # far outside the photo
    assert "outside the photo" in c.state.errors[-1].message


def test_stale_scalp_is_dropped(make_controller, fakes):
    import threading
    c = make_controller(synchronous=False)
    gate = threading.Event()
    orig = fakes.scalp

    def slow_scalp(head, points):
        gate.wait(10)
        return orig(head, points)

    c._scalp_fn = slow_scalp
    c.set_mode("hairline")
    c.add_stroke(HAIRLINE)
    second = HAIRLINE + [0.0, 0.005]
    c.add_stroke(second)                               # redrawn before the first scalp is done
    gate.set()
    assert c.wait_idle(5)
    np.testing.assert_allclose(c.state.scalp[1], second)
