"""The body under the head (photohair.head.body): its distance against hand-computed references,
its pose, the grid it puts into the head's, long hair resting on it in the statics, and the
comparison render, where it hides the hair behind it."""

from __future__ import annotations

import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from photohair.errors import ParameterError
from photohair.head import default_head
from photohair.head.body import BodyPose, body_for_head, collision_field
from photohair.strand import SignedDistanceObstacle, StrandParams, solve_statics


@pytest.fixture(scope="module")
def head():
    return default_head()


@pytest.fixture(scope="module")
def body(head):
    return body_for_head(head, BodyPose())


def _capsule(p, a, b, r):
    """Distance to a capsule, by brute force along its axis (independent of the kernel)."""
    t = np.linspace(0.0, 1.0, 20001)
    axis = a[None] + t[:, None] * (b - a)[None]
    return np.min(np.linalg.norm(p[:, None, :] - axis[None], axis=2), axis=1) - r


def test_distance_matches_brute_force_union(body):
    rng = np.random.default_rng(3)
    p = rng.uniform([-0.35, -0.9, -0.3], [0.35, 0.0, 0.3], size=(400, 3))
    caps = [_capsule(p, c[:3], c[3:6], c[6]) for c in body.capsules]
    # the trunk by a dense point cloud of its rounded box: inside points count negative
    c, half, rnd = body.box[:3], body.box[3:6], body.box[6]
    q = np.abs(p - c) - (half - rnd)
    box = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0) - rnd
    want = np.minimum(np.min(caps, axis=0), box)
    np.testing.assert_allclose(body.signed_distance(p), want, atol=2e-5)


def test_body_sits_under_the_head_at_adult_proportions(head, body):
    chin = head.landmarks["chin"][1]
    lo, hi = body.mesh().bounds
    width = hi[0] - lo[0]
    assert 0.40 < width < 0.48            # bideltoid breadth of an adult (the head is 0.229 m)
    top_of_shoulder = np.max(body.mesh().vertices[np.abs(body.mesh().vertices[:, 0]) > 0.15][:, 1])
    assert chin - 0.12 < top_of_shoulder < chin - 0.06   # the shoulders' tips ~8.5 cm below the chin
    # no scalp point is inside (or within 1 cm of) the body: roots are clear of it
    scalp_pts = head.mesh.vertices[head.mesh.vertices[:, 1] > chin + 0.005]
    assert body.signed_distance(scalp_pts).min() > 0.01
    # a scaled head gets a scaled body
    big = head.mesh.copy()
    big.apply_scale(1.2)
    b2 = body_for_head(SimpleNamespace(mesh=big, landmarks={k: (1.2 * u, 1.2 * v) for k, (u, v) in head.landmarks.items()}), BodyPose())
    assert b2.mesh().extents[0] == pytest.approx(1.2 * width, rel=0.03)


def test_pose_turns_moves_and_scales_the_body(head, body):
    rng = np.random.default_rng(5)
    p = rng.uniform([-0.3, -0.6, -0.3], [0.3, 0.0, 0.3], size=(300, 3))
    yaw = 40.0
    turned = body_for_head(head, BodyPose(yaw_deg=yaw))
    a = math.radians(yaw)
    rot = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    piv = body.pivot_m
    # a point turned with the body keeps its distance; +yaw turns the chest (+Z) toward +X
    np.testing.assert_allclose(turned.signed_distance((p - piv) @ rot.T + piv), body.signed_distance(p), atol=1e-12)
    chest = piv + np.array([0.0, -0.25, 0.14])
    assert body.signed_distance(chest[None])[0] < 0
    assert turned.signed_distance(((chest - piv) @ rot.T + piv)[None])[0] < 0
    off = np.array([0.02, -0.03, 0.01])
    moved = body_for_head(head, BodyPose(offset_m=tuple(off)))
    np.testing.assert_allclose(moved.signed_distance(p + off), body.signed_distance(p), atol=1e-12)
    assert body_for_head(head, BodyPose(enabled=False)) is None
    for bad in (dict(yaw_deg=120.0), dict(scale=0.1), dict(offset_m=(0, 0, 1.0)), dict(offset_m=(0, 0)),
                dict(yaw_deg=float("nan")), dict(enabled="yes")):
        with pytest.raises(ParameterError):
            BodyPose(**bad)


def test_collision_field_is_the_union_of_head_and_body(head, body):
    field = collision_field(head, body)
    dist = head.distance_field
    assert field.values.shape == dist.values.shape and not field.values.flags.writeable
    rng = np.random.default_rng(7)
    ijk = rng.integers(0, np.array(dist.shape), size=(3000, 3))
    nodes = dist.origin + dist.spacing_m * ijk
    got = field.values[tuple(ijk.T)]
    head_v = dist.values[tuple(ijk.T)]
    body_v = body.signed_distance(nodes)
    near = body_v < 0.1  # within FIELD_REACH_M of the body's box at least
    np.testing.assert_allclose(got[near], np.minimum(head_v, body_v)[near], atol=1e-12)
    assert np.all(got <= head_v) and np.all(got >= np.minimum(head_v, body_v) - 1e-12)
    assert collision_field(head, None) is dist
    assert collision_field(head, body) is field  # cached


def _hang(obstacles, root, direction):
    params = StrandParams(length_m=0.35)
    return solve_statics(params, root[None], direction[None], elements=40, obstacles=obstacles).points[0]


def test_long_strand_above_a_shoulder_rests_on_it(head, body):
    """A strand hanging from above the shoulder drapes over it: no node inside the body, it
    touches it (its nodes within 3 mm of its surface) and passes it aside (without the body the
    same strand hangs straight through the shoulder)."""
    tip = body.capsules[1]  # the camera-side shoulder (x < 0)
    x = 0.8 * tip[3] + 0.2 * tip[0]
    root = np.array([x, -0.10, tip[2] + 0.01])
    direction = np.array([0.0, -1.0, 0.0])
    free = _hang([], root, direction)
    assert body.signed_distance(free).min() < -0.03  # falls through the shoulder without the body
    field = collision_field(head, body)
    rest = _hang([SignedDistanceObstacle.from_field(field, offset_m=0.0)], root, direction)
    d = body.signed_distance(rest)
    assert d.min() > -1.5e-3                    # outside the body (the contact penalty's give)
    assert np.sum(d < 3e-3) >= 3                # and resting on it, not hanging clear
    # draped over it: pushed aside by most of the shoulder's radius (5 cm) where it passes it (it
    # slides off the round shoulder, with no friction in the statics, instead of through it)
    assert np.max(np.linalg.norm((rest - free)[:, [0, 2]], axis=1)) > 0.03


def test_body_hides_the_hair_behind_it_in_the_comparison_render(head, body):
    """Strands behind the body (seen from the profile camera at -X) leave the hair mask where the
    body covers them, those in front of it stay: each strand's centre line against visibility
    computed by hand from the body's distance along the pixel's ray."""
    from photohair.photo import Registration
    from photohair.validate.compare import render_for_photo

    W, H = 300, 420
    reg = Registration(500.0, 0.0, (150.0, 40.0), False)
    f = np.asarray(reg.view_direction, dtype=np.float64)
    assert f[0] == pytest.approx(1.0)  # the camera at -X looks along +X
    y = np.linspace(-0.05, -0.6, 40)
    strands = [np.column_stack([np.full(40, depth), y, np.full(40, uu)])
               for depth, us in ((0.30, np.linspace(-0.2, 0.2, 9)), (-0.30, np.linspace(-0.175, 0.175, 8)))
               for uu in us]  # behind the body; in front of it, between those behind
    strands = np.array(strands)
    hs = SimpleNamespace(strands_m=strands, guides_m=strands, strand_widths_m=np.full(len(strands), 0.008),
                         body=body)
    mask = render_for_photo(hs, None, reg, W, H, fibres=None).hair_mask

    centre = np.concatenate([s[0] + np.linspace(0.02, 0.98, 300)[:, None] * (s[-1] - s[0])[None] for s in strands])
    ts = np.linspace(0.0, 0.8, 321)
    hidden = body.signed_distance(centre[:, None, :] - ts[None, :, None] * f[None, None, :]).min(axis=1) < 0
    px = np.rint(np.asarray(reg.project(centre), np.float64)).astype(int)
    seen = mask[px[:, 1], px[:, 0]]
    behind = centre[:, 0] > 0
    assert hidden[behind].mean() > 0.3 and not hidden[~behind].any()   # the scene tests something
    assert np.all(seen[~behind])                                        # in front: all hair
    assert np.mean(seen[behind] == ~hidden[behind]) > 0.98              # behind: hidden where covered
    no_body = render_for_photo(SimpleNamespace(**{**vars(hs), "body": None}), None, reg, W, H, fibres=None).hair_mask
    assert np.all(no_body[px[:, 1], px[:, 0]])                          # without it, all hair


def test_the_project_file_keeps_the_body_pose_and_old_files_unchanged(tmp_path):
    import json
    import shutil

    from photohair.errors import ProjectFileError
    from photohair.io import load_project, save_project
    from photohair.samples import SAMPLES_DIR

    # an older file (no "body"): loads with the body as the head puts it, saves byte-identical
    src = tmp_path / "long_wavy.project.json"
    shutil.copy(SAMPLES_DIR / "long_wavy.project.json", src)
    (tmp_path / "heads").symlink_to(SAMPLES_DIR / "heads")
    p = load_project(src)
    assert p.body is None
    out = tmp_path / "again.project.json"
    save_project(p, out)
    assert out.read_bytes() == src.read_bytes()
    # a pose round-trips
    pose = BodyPose(yaw_deg=-35.0, offset_m=(0.01, -0.02, 0.0), scale=0.9)
    save_project(p.with_body(pose), out)
    assert load_project(out).body == pose
    assert json.loads(out.read_text())["body"] == {"enabled": True, "yaw_deg": -35.0,
                                                   "offset_m": [0.01, -0.02, 0.0], "scale": 0.9}
    # a bad one is named
    data = json.loads(out.read_text())
    data["body"]["yaw_deg"] = 135.0
    out.write_text(json.dumps(data))
    with pytest.raises(ProjectFileError, match=r"body\.yaw_deg"):
        load_project(out)
