"""The ears: found on the head, never in a scalp, whatever hairline is traced (issue 12)."""

from __future__ import annotations

import numpy as np
import pytest

from photohair.errors import ScalpError
from photohair.head import project_to_mesh, scalp_from_hairline, spread_roots
from photohair.head.ears import ear_region
from photohair.polyline import resample_spacing

#: The bundled head's left ear (the camera's side, x < 0) traced by eye over a shaded side view
#: (u, v) metres, a little inside its rim: a reference independent of how the code finds it.
EAR_BY_EYE_UV = np.array([
    (-0.019, 0.013), (-0.009, 0.014), (-0.003, 0.009), (-0.0016, -0.01), (-0.002, -0.034),
    (-0.009, -0.0356), (-0.017, -0.029), (-0.028, -0.014), (-0.0296, -0.002), (-0.026, 0.008),
])

#: Hairlines traced straight across the ear (the photo shows no more): the bundled ponytail's
#: (over the top of the ear, as photo_ponytail_synthetic is traced), one lower over its middle,
#: one that runs down the ear's back rim (where snapping to the photo's edges puts it); and a
#: bob's that passes below it (its scalp keeps the ear: not done, see photohair.head.scalp).
ACROSS_TOP = np.array([(0.08, 0.075), (0.05, 0.05), (0.02, 0.022), (0.0, 0.012), (-0.02, 0.01),
                       (-0.035, 0.0), (-0.06, -0.04), (-0.09, -0.06)])
ACROSS_MIDDLE = np.array([(0.08, 0.075), (0.05, 0.04), (0.02, 0.0), (-0.01, -0.01), (-0.03, -0.012),
                          (-0.05, -0.03), (-0.07, -0.05), (-0.095, -0.062)])
ON_THE_RIM = np.array([(0.08, 0.075), (0.05, 0.05), (0.02, 0.022), (-0.005, 0.02), (-0.027, 0.005),
                       (-0.026, -0.02), (-0.04, -0.045), (-0.07, -0.06), (-0.095, -0.065)])
BELOW = np.array([(0.08, 0.075), (0.05, 0.03), (0.03, -0.03), (0.0, -0.05), (-0.03, -0.055),
                  (-0.06, -0.07), (-0.095, -0.08)])


def _inside(polygon, points):
    """Points (n, 2) inside a simple polygon (even-odd rule), independent of the code's test."""
    x, y = points[:, 0:1], points[:, 1:2]
    a, b = polygon, np.roll(polygon, -1, axis=0)
    crosses = ((a[:, 1] > y) != (b[:, 1] > y)) & (
        x < (b[:, 0] - a[:, 0]) * (y - a[:, 1]) / np.where(b[:, 1] != a[:, 1], b[:, 1] - a[:, 1], 1.0) + a[:, 0])
    return crosses.sum(axis=1) % 2 == 1


def _distance_to(polygon, points):
    """Distance (n,) of points outside a polygon to it (0 inside)."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    e = b - a
    t = np.clip(np.einsum("nkj,kj->nk", points[:, None] - a, e) / np.einsum("kj,kj->k", e, e), 0.0, 1.0)
    d = np.linalg.norm(points[:, None] - (a + t[..., None] * e), axis=2).min(axis=1)
    return np.where(_inside(polygon, points), 0.0, d)


def _area(polygon):
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@pytest.fixture(scope="module")
def reference_ear(head):
    """Faces of the ears by two independent definitions: the traced outline (the lateral faces
    seen inside it, either side) and the head's widest part (|x| at least 90 % of the
    half-width, where the ear landmark is taken)."""
    c = head.mesh.triangles_center
    traced = _inside(EAR_BY_EYE_UV, c[:, [2, 1]]) & (np.abs(c[:, 0]) > 0.06)
    v = np.asarray(head.mesh.vertices)
    widest = (np.abs(v[:, 0]) >= 0.9 * np.abs(v[:, 0]).max())[head.mesh.faces].all(axis=1)
    assert traced.sum() > 300 and widest.sum() > 200  # both ears, many faces each
    return traced | widest


def test_ear_region_is_the_ear(head, reference_ear):
    ears = ear_region(head)
    assert ears.sides == (-1, 1)
    assert ears.face_mask[reference_ear].all()
    # the ear, not the side of the head: its outline within 8 mm of the traced one, at most
    # twice its area
    left = ears.outline(-1)
    assert _distance_to(left, EAR_BY_EYE_UV).max() < 0.003  # the traced ear is in it, within 3 mm
    assert _distance_to(EAR_BY_EYE_UV, left).max() < 0.008
    assert _area(left) < 2.0 * _area(EAR_BY_EYE_UV)
    c = head.mesh.triangles_center[ears.face_mask]
    assert _distance_to(EAR_BY_EYE_UV, c[:, [2, 1]]).max() < 0.01
    area = head.mesh.area_faces[ears.face_mask].sum() / 2
    assert 20e-4 < area < 50e-4
    # mirror images: the other ear's outline is the same in the side view
    np.testing.assert_allclose(ears.outline(1).mean(axis=0), left.mean(axis=0), atol=0.002)


def test_a_head_without_ears_has_none(sphere):
    ears = ear_region(sphere)
    assert ears.sides == () and ears.n_faces == 0
    assert ears.outline(-1) is None


@pytest.mark.parametrize("stroke", [ACROSS_TOP, ACROSS_MIDDLE, ON_THE_RIM, ACROSS_TOP[::-1]],
                         ids=["across-top", "across-middle", "on-the-rim", "reversed"])
def test_no_scalp_on_the_ear_whatever_the_hairline(head, reference_ear, stroke):
    # the stroke does run over the ear in the side view
    uv = resample_spacing(stroke, 0.003)
    assert _inside(EAR_BY_EYE_UV, uv).any()
    try:  # what a hairline over the ear used to give: hair on the ear, or no scalp at all
        old = scalp_from_hairline(head, stroke, ears=False)
        assert (old.face_mask & reference_ear).sum() > 50
    except ScalpError:
        pass
    scalp = scalp_from_hairline(head, stroke)  # no error: tracing over the ear is normal
    assert not (scalp.face_mask & reference_ear).any()
    # the hair stops at the ear's root: the skull 8 mm above the ear's top is scalp, on both sides
    top = EAR_BY_EYE_UV[np.argmax(EAR_BY_EYE_UV[:, 1])] + [0.0, 0.008]
    for side in (-1, 1):
        _, f, hit = project_to_mesh(head, [top], side=side)
        assert hit[0] and scalp.face_mask[f[0]]
    # its contour never crosses the ear on the traced side
    c = scalp.contour_m
    assert not _inside(EAR_BY_EYE_UV, c[c[:, 0] < 0][:, [2, 1]]).any()
    roots = spread_roots(head, scalp, 150, seed=1, iterations=10)
    assert not reference_ear[roots.face_ids].any()


def test_a_line_below_the_ear_keeps_the_papers_scalp(head):
    np.testing.assert_array_equal(scalp_from_hairline(head, BELOW).face_ids,
                                  scalp_from_hairline(head, BELOW, ears=False).face_ids)


def test_the_scalp_around_the_ear_keeps_the_drawn_line_elsewhere(head):
    """Only the part over the ear moves: the scalp away from the ear is the one drawn."""
    old = scalp_from_hairline(head, ACROSS_TOP, ears=False)
    new = scalp_from_hairline(head, ACROSS_TOP)
    c = head.mesh.triangles_center
    ear_c = EAR_BY_EYE_UV.mean(axis=0)
    far = np.hypot(c[:, 2] - ear_c[0], c[:, 1] - ear_c[1]) > 0.05
    assert (old.face_mask[far] == new.face_mask[far]).mean() > 0.995
    assert new.area_m2 < old.area_m2
    # the contour is still one closed line through the drawn points
    d = np.linalg.norm(np.diff(np.vstack([new.contour_m, new.contour_m[:1]]), axis=0), axis=1)
    assert d.max() < 0.02
