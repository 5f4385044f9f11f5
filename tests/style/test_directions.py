"""Sketched root directions (issue 16): direction strokes set the clamp direction field, smooth
over the root triangulation; root_tilt_deg stays the default; a stroke off the head is refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from photohair.errors import StrokeError
from photohair.io import Stroke, load_project
from photohair.style import build_hairstyle
from photohair.style.directions import (clamp_directions, default_vectors, direction_samples,
                                        tilt_toward)

SAMPLES = Path(__file__).resolve().parents[2] / "samples"

#: Seen from above (top view (u, v) = (x, -z), the face toward -v): on the left of the crown a
#: stroke combed forward (toward the face, +z), on the right one combed back (-z).
FORWARD_LEFT = np.array([[0.045, 0.02], [0.045, -0.01], [0.045, -0.04]])
BACK_RIGHT = np.array([[-0.045, -0.04], [-0.045, -0.01], [-0.045, 0.02]])


@pytest.fixture
def scene(scalp_scene):
    return scalp_scene


def _field(scene, strokes, tilt_deg=0.0):
    head, project, scalp, roots = scene
    flows = np.array([[0.0, -0.5, -0.8]])
    dirs, ex = clamp_directions(head, roots, roots.positions_m[:1], roots.normals[:1], flows,
                                np.ones((len(roots), 1)), tilt_rad=np.deg2rad(tilt_deg),
                                direction_strokes=strokes)
    return dirs, ex


def _angle_deg(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def _tangential(v, n):
    return v - np.sum(v * n, axis=-1, keepdims=True) * n


def test_direction_strokes_set_the_field_at_the_nearest_roots(scene):
    head, project, scalp, roots = scene
    strokes = [Stroke("direction", FORWARD_LEFT, view="top", id="f", params={"tilt_deg": 60}),
               Stroke("direction", BACK_RIGHT, view="top", id="b", params={"tilt_deg": 40})]
    dirs, _ = _field(scene, strokes)
    n = roots.normals
    for st, sign, tilt in ((strokes[0], +1.0, 60.0), (strokes[1], -1.0, 40.0)):
        # the stroke's own direction on the head, independent of the library's projection: the
        # top view's v is -z and the stroke is drawn at constant x, so on the head it is the
        # tangent with no x component, t = (0, -sign n_z / n_y, sign), at each root
        x = st.points[0, 0]
        zs = -st.points[:, 1]
        on = (np.abs(roots.positions_m[:, 0] - x) < 0.006) & (
            roots.positions_m[:, 2] > zs.min() + 0.004) & (roots.positions_m[:, 2] < zs.max() - 0.004)
        assert on.sum() >= 3
        want = np.stack([np.zeros(on.sum()), -sign * n[on, 2] / n[on, 1],
                         np.full(on.sum(), sign)], axis=1)
        got = _tangential(dirs[on], n[on])
        assert _angle_deg(got, want).max() < 12.0
        lean = _angle_deg(dirs[on], n[on])
        np.testing.assert_allclose(lean, tilt, atol=1.0)


def test_the_field_is_smooth_between_the_strokes(scene):
    head, project, scalp, roots = scene
    strokes = [Stroke("direction", FORWARD_LEFT, view="top", params={"tilt_deg": 60}),
               Stroke("direction", BACK_RIGHT, view="top", params={"tilt_deg": 60})]
    dirs, _ = _field(scene, strokes)
    p, n = roots.positions_m, roots.normals
    # across the crown the forward component goes from +sin(60) to -sin(60) monotonically
    band = (p[:, 2] > -0.02) & (p[:, 2] < 0.03) & (p[:, 1] > np.percentile(p[:, 1], 60))
    xs = np.linspace(-0.04, 0.04, 5)
    means = [dirs[band & (np.abs(p[:, 0] - x) < 0.008), 2].mean() for x in xs]
    assert means[0] < -0.5 and means[-1] > 0.5
    assert np.all(np.diff(means) > 0), means
    # neighbours in the root triangulation turn by little: no jumps anywhere in the field
    tri = roots.triangles
    e = np.unique(np.sort(np.r_[tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]], axis=1), axis=0)
    turn = _angle_deg(dirs[e[:, 0]], dirs[e[:, 1]])
    normal_turn = _angle_deg(n[e[:, 0]], n[e[:, 1]])
    assert np.percentile(turn - normal_turn, 99) < 20.0, np.percentile(turn, 99)


def test_without_direction_strokes_root_tilt_is_the_default(scene):
    head, project, scalp, roots = scene
    flows = np.array([[0.0, -0.5, -0.8]])
    dirs, _ = _field(scene, (), tilt_deg=45.0)
    ref = tilt_toward(roots.normals, default_vectors(roots.normals, np.tile(flows, (len(roots), 1)),
                                                     np.deg2rad(45.0)))
    np.testing.assert_allclose(dirs, ref, atol=1e-12)
    np.testing.assert_allclose(_angle_deg(dirs, roots.normals), 45.0, atol=1e-6)
    zero, _ = _field(scene, (), tilt_deg=0.0)
    np.testing.assert_allclose(zero, roots.normals, atol=1e-12)  # the paper's normal clamp


def test_side_view_strokes_are_mirrored_like_the_hairline(scene):
    head, project, scalp, roots = scene
    # on the back of the head, seen from the side: hair leaving the scalp straight down
    down = Stroke("direction", [[-0.08, 0.03], [-0.082, 0.0], [-0.078, -0.025]], view="side")
    samples = direction_samples(head, [down])
    assert (samples.positions_m[:, 0] < 0).any() and (samples.positions_m[:, 0] > 0).any()
    dirs, _ = _field(scene, [down])
    p = roots.positions_m
    back = (p[:, 2] < -0.06) & (p[:, 1] < 0.0) & (p[:, 1] > -0.03)
    for side in (p[:, 0] < -0.02, p[:, 0] > 0.02):
        assert (back & side).sum() >= 2
        assert np.all(dirs[back & side, 1] < -0.3)


def test_a_direction_stroke_off_the_head_is_refused(scene):
    head, project, scalp, roots = scene
    off = Stroke("direction", [[0.05, 0.0], [0.3, 0.0]], view="top", id="zz")
    with pytest.raises(StrokeError, match=r"direction stroke 1 \(id zz, top view\) leaves the head"):
        _field(scene, [off])
    face = Stroke("direction", [[0.075, -0.04], [0.08, -0.07]], view="side")  # on the cheek
    with pytest.raises(StrokeError, match="do not pass over the scalp"):
        _field(scene, [face])


def test_a_build_follows_a_direction_stroke(scene):
    project = load_project(SAMPLES / "short_straight.project.json").with_settings(
        guides=120, strands=200, strand_model="paper", root_tilt_deg=0.0)
    stroke = Stroke("direction", FORWARD_LEFT, view="top", params={"tilt_deg": 70})
    hs = build_hairstyle(project.with_stroke(stroke))
    base = build_hairstyle(project)
    p = hs.roots.positions_m
    on = (np.abs(p[:, 0] - 0.045) < 0.012) & (p[:, 2] > -0.015) & (p[:, 2] < 0.035)
    assert on.sum() >= 2
    first = hs.guides_m[on, 1] - hs.guides_m[on, 0]
    first_base = base.guides_m[on, 1] - base.guides_m[on, 0]
    # the guides under the stroke leave the scalp forward, where the normal clamp stood them up
    assert np.all(first[:, 2] > 0.5 * np.linalg.norm(first, axis=1))
    assert np.all(first[:, 2] > first_base[:, 2])
