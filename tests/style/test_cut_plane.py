"""Cuts over a photo of a turned head (issue 12): a cut or volume stroke traced on a
three-quarter photo says where the hair ends *in that picture*, so it cuts along the camera's
view direction, not along X as a side-view stroke does.

References: the plane is checked against the registration itself (a head point projected into
the photo and read back as an outline stroke's point, photohair.photo.turned); the crossing
against a strand and a line whose crossing is worked out by hand; in profile the plane is the
side view, so profile builds are unchanged."""

import math

import numpy as np
import pytest

from photohair.head import default_head
from photohair.head.sideview import SIDE_VIEW_PLANE, outline_plane, outline_stretch
from photohair.photo import Registration
from photohair.photo.turned import outline_registration
from photohair.style.volume import clip_at_crossings, cut_plane, first_crossing_lengths

YAW = math.radians(47.8)


@pytest.fixture(scope="module")
def head():
    return default_head()


@pytest.mark.parametrize("mirror", [False, True])
@pytest.mark.parametrize("yaw", [0.0, 0.4, -0.8, YAW, 1.2])
def test_the_plane_is_where_the_photo_shows_a_point_read_as_an_outline_stroke(head, yaw, mirror):
    reg = Registration(1500.0, 0.07, (300.0, 250.0), mirror, yaw)
    p = np.random.default_rng(1).uniform(-0.2, 0.2, (40, 3))
    read_back = outline_registration(reg, head).to_side_view(reg.project(p))
    assert np.allclose(p @ outline_plane(yaw, mirror, head.mesh).T, read_back, atol=1e-12)


def test_in_profile_the_plane_is_the_side_view(head):
    assert np.array_equal(outline_plane(0.0, True, head.mesh), SIDE_VIEW_PLANE)
    project = type("P", (), {"photo": None})()
    assert np.array_equal(cut_plane(project, head), SIDE_VIEW_PLANE)


def test_a_strand_standing_out_toward_the_camera_is_cut_where_the_photo_shows_it_cross(head):
    # a strand leaving the back of the head sideways, toward a camera turned 47.8 deg (on -X)
    t = np.linspace(0.0, 1.0, 31)[:, None]
    top, bottom = np.array([0.0, 0.0, -0.10]), np.array([-0.12, -0.30, -0.13])
    strand = top + t * (bottom - top)
    line = np.array([[[-0.15, 0.10], [-0.15, -0.40]]])  # a cut traced down the photo, u = -0.15
    # in the side view (u = z, from -0.10 to -0.13) it never reaches the line
    assert np.isinf(first_crossing_lengths(strand[None], line)[0])
    plane = outline_plane(YAW, False, head.mesh)
    k = outline_stretch(YAW, head.mesh)
    # seen from the camera, u = k (cos psi z + sin psi x) runs linearly from u0 to u1
    u0 = k * (math.cos(YAW) * top[2] + math.sin(YAW) * top[0])
    u1 = k * (math.cos(YAW) * bottom[2] + math.sin(YAW) * bottom[0])
    frac = (-0.15 - u0) / (u1 - u0)
    assert 0.0 < frac < 1.0
    at = first_crossing_lengths(strand[None], line, plane)[0]
    assert at == pytest.approx(frac * np.linalg.norm(bottom - top), rel=1e-9)  # its own 3-D arc length
    clipped, hit = clip_at_crossings(strand[None], line, plane=plane)
    assert hit[0] and (clipped[0, -1] @ plane.T)[0] == pytest.approx(-0.15, abs=1e-9)  # its tip on the line
    assert np.linalg.norm(np.diff(clipped[0], axis=0), axis=1).sum() == pytest.approx(at, rel=1e-9)


def test_a_yawed_project_cuts_in_its_cameras_plane(head):
    reg = Registration(1500.0, 0.0, (300.0, 250.0), False, YAW).to_dict()
    project = type("P", (), {"photo": type("B", (), {"registration": reg})()})()
    assert np.array_equal(cut_plane(project, head), outline_plane(YAW, False, head.mesh))


def test_after_a_build_over_the_three_quarter_photo_no_strand_crosses_a_cut_as_the_camera_sees_it():
    """The demo photo (yaw 47.8 deg) with the cuts ``propose`` traces along its hair's outline:
    seen from its camera, no guide and no render strand reaches past a cut line (cut along X,
    strands standing out sideways toward the camera crossed them in the photo)."""
    from pathlib import Path

    from photohair.io import load_project
    from photohair.style import build_hairstyle
    from photohair.style.volume import all_cut_segments
    from photohair.validate.photo_project import load_photo_context, propose_project

    samples = Path(__file__).resolve().parents[2] / "samples"
    ctx = load_photo_context(load_project(samples / "photo_long_wavy.project.json"))
    proposed, _ = propose_project(ctx.project, context=ctx)
    assert proposed.cut_strokes
    hs = build_hairstyle(proposed.with_settings(guides=30, strands=300), head=ctx.head)
    plane = cut_plane(proposed, ctx.head)
    segs = all_cut_segments(proposed.volume.points, [c.points for c in proposed.cut_strokes],
                            float(hs.scalp.contour_m[:, 1].min()))
    def crossing(lines):  # crossing a cut more than 1 mm of its length before its tip
        length = np.linalg.norm(np.diff(lines, axis=1), axis=2).sum(axis=1)
        return first_crossing_lengths(lines, segs, plane) < length - 1e-3, length

    assert hs.cut.sum() >= 0.3 * len(hs.cut)  # the cuts bite
    assert not crossing(hs.guides_m)[0].any()
    # render strands are trimmed at their first crossing, but never below a tenth of their
    # length: only strands rooted at a cut line, kept at that floor, may still cross (6 of these
    # 300, 8-24 mm long, measured), none longer than a tenth of the longest example (+10 % for
    # the strands' length variation)
    cross, length = crossing(hs.strands_m)
    assert cross.mean() <= 0.05
    assert length[cross].max(initial=0.0) <= 0.11 * max(e.params.length_m for e in hs.examples)
