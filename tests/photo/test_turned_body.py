"""Strands traced over a turned head's photo where the body shows (photohair.photo.turned with
photohair.head.body): a strand drawn over the shoulder lies on it, out of its root's plane, and
maps back to its pixels.  The photo is made independently: 3-D points turned by the yaw and
seen by the profile camera (tests/photo/test_yaw.py's scene)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from photohair.head import default_head
from photohair.head.body import BodyPose, body_for_head
from photohair.photo import Registration
from photohair.photo.turned import side_view_to_photo, stroke_to_side_view

from test_yaw import profile, turn, visible_head_points  # noqa: E402 (tests/photo is on the path)


@pytest.fixture(scope="module")
def head():
    return default_head()


def _first_hits(mesh, origins, f):
    loc, ray, _ = mesh.ray.intersects_location(origins, np.tile(f, (len(origins), 1)), multiple_hits=True)
    out = np.full((len(origins), 3), np.nan)
    for p, r in zip(loc, ray):
        if not np.isfinite(out[r, 0]) or (p - origins[r]) @ f < (out[r] - origins[r]) @ f:
            out[r] = p
    return out


@pytest.mark.parametrize("mirror", [False, True])
def test_a_strand_drawn_over_the_shoulder_lies_on_it_and_maps_back(head, mirror):
    yaw = math.radians(40.0)
    reg = Registration(1500.0, 0.03, (300.0, 200.0), mirror, yaw)
    body = body_for_head(head, BodyPose())
    f = np.asarray(reg.view_direction)
    root = visible_head_points(head, reg, 3)[0]
    # the camera-side shoulder (x < 0 unmirrored: the camera at -X) and down over the chest:
    # where the camera's rays through a line of (y, z) on the plane x = 0 first meet the body
    side = 1.0 if mirror else -1.0
    tip = body.capsules[1 if side < 0 else 2]
    ys = np.linspace(tip[4] + 0.06, tip[4] - 0.10, 9)
    zs = np.linspace(tip[2] - 0.01, tip[2] + 0.08, 9)
    probe = np.column_stack([np.zeros(9), ys, zs]) + side * 0.12 * np.array([1.0, 0, 0])
    on_body = _first_hits(body.mesh(), probe - 1.0 * f, f)
    on_head = _first_hits(head.mesh, probe - 1.0 * f, f)
    keep = np.isfinite(on_body[:, 0]) & ~((on_head - probe) @ f < (on_body - probe) @ f)
    assert keep.sum() >= 6
    strand = np.r_[root[None], on_body[keep]]
    assert np.abs(strand[1:, 0] - root[0]).max() > 0.05  # out of the root's plane
    px = profile(reg).to_pixels(turn(strand, reg.yaw_rad, mirror)[:, [2, 1]])  # the photo
    uv = stroke_to_side_view(px, "strand", reg, head, body)
    np.testing.assert_allclose(uv, strand[:, [2, 1]], atol=1e-9)  # the very points on the body
    np.testing.assert_allclose(side_view_to_photo(uv, "strand", reg, head, body), px, atol=1e-6)
    # the root's plane would put them |x - x_root| tan(yaw) off in the side view
    plane = stroke_to_side_view(px, "strand", reg, head)
    assert np.abs(plane[1:, 0] - strand[1:, 2]).max() > 0.04
    # a strand not drawn over the body keeps its root's plane, with or without the body
    hang = root + np.column_stack([np.zeros(6), -np.linspace(0, 0.05, 6), -np.linspace(0, 0.04, 6)])
    hpx = profile(reg).to_pixels(turn(hang, reg.yaw_rad, mirror)[:, [2, 1]])
    np.testing.assert_allclose(stroke_to_side_view(hpx, "strand", reg, head, body),
                               stroke_to_side_view(hpx, "strand", reg, head), atol=1e-12)


def test_points_between_the_root_and_the_body_take_depths_by_index(head):
    """A strand drawn in the air (above the body, where no ray meets it) from the root and then
    over the shoulder: its depths there are linear by point index between the root's and the
    body's, and it maps back to its pixels."""
    reg = Registration(1500.0, 0.0, (300.0, 200.0), False, math.radians(40.0))
    body = body_for_head(head, BodyPose())
    f = np.asarray(reg.view_direction)
    root = visible_head_points(head, reg, 3)[0]
    tip = body.capsules[1]
    b = _first_hits(body.mesh(), np.array([[-0.12, tip[4] - 0.02, tip[2] + 0.03]]) - f, f)[0]
    assert np.isfinite(b[0])
    top_of_body = body.mesh().bounds[1, 1]
    t = np.linspace(0, 1, 5)[1:-1]
    air = np.column_stack([root[0] + t * (b[0] - root[0]), np.linspace(top_of_body + 0.02, top_of_body + 0.01, 3),
                           root[2] + t * 0.03])
    strand = np.r_[root[None], air, b[None]]
    assert not np.isfinite(_first_hits(body.mesh(), air - f, f)[:, 0]).any()  # in the air
    px = profile(reg).to_pixels(turn(strand, reg.yaw_rad, False)[:, [2, 1]])
    uv = stroke_to_side_view(px, "strand", reg, head, body)
    np.testing.assert_allclose(uv, strand[:, [2, 1]], atol=1e-9)
    np.testing.assert_allclose(side_view_to_photo(uv, "strand", reg, head, body), px, atol=1e-6)


def test_strands_traced_beside_the_body_map_back_to_their_pixels(head):
    """The bundled 3/4 sample: its strands down her back were traced beside her body (their rays
    miss it), so tracing keeps them in their roots' planes, with or without the body; read back
    with the body they must land on the pixels they were traced on, not on her sweater (their
    side-view lines meet the body's visible side)."""
    from pathlib import Path

    from photohair.io import load_project

    project = load_project(Path(__file__).resolve().parents[2] / "samples" / "photo_long_wavy.project.json")
    reg = Registration.from_dict(project.photo.registration)
    body = body_for_head(head, project.body)
    moved = 0
    for s in project.strand_strokes:
        uv = np.asarray(s.points)
        px = side_view_to_photo(uv, "strand", reg, head)  # in the roots' planes
        if not np.allclose(stroke_to_side_view(px, "strand", reg, head, body), uv, atol=1e-9):
            continue  # drawn over the body: the other tests' case
        back = side_view_to_photo(uv, "strand", reg, head, body)
        np.testing.assert_allclose(back, px, atol=1e-6)
        moved += 1
    assert moved >= 2
