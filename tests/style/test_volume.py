"""Section 3.5: hull offset from the volume stroke, voting for the interior, cutting."""

import numpy as np
import pytest

from photohair.errors import StrokeError
from photohair.head import distance_field
from photohair.style.volume import (BASE_OFFSET_M, OUTLINE_MARGIN_M, cutting_segments_from_volume,
                                    first_crossing_lengths, hull_offsets,
                                    max_offset_from_volume, outline_hull)


@pytest.fixture(scope="module")
def sphere_field():
    import trimesh

    return distance_field(trimesh.creation.icosphere(subdivisions=5, radius=0.1),
                          spacing_m=0.004, margin_m=0.1, cache_dir=False)


def test_max_offset_is_the_largest_distance_above_the_scalp(sphere_field):
    # an arc 3 cm above the sphere (radius 0.13) over the top, plus points below the scalp
    a = np.linspace(0.2, np.pi - 0.2, 40)
    arc = np.c_[0.13 * np.cos(a), 0.13 * np.sin(a)]
    below = np.array([[0.2, -0.2], [0.25, -0.1]])  # far away but below the scalp: ignored
    off = max_offset_from_volume(sphere_field, np.r_[arc, below], scalp_low_v=0.0)
    assert off == pytest.approx(0.03, abs=0.002)


def test_outline_hull_puts_each_layer_where_the_stroke_is(sphere_field):
    """A stroke 1 cm off the sphere at the front and 4 cm at the back: along each direction the
    outermost layer (offset M = 4 cm) lies on the stroke (less the margin), the middle layer
    half way, and the field is the head's distance inside the head and never below it."""
    a = np.linspace(0.1, np.pi - 0.1, 80)
    D = 0.01 + 0.03 * (a - a[0]) / (a[-1] - a[0])
    stroke = np.c_[(0.1 + D) * np.cos(a), (0.1 + D) * np.sin(a)]
    M = max_offset_from_volume(sphere_field, stroke, scalp_low_v=0.0)
    hull = outline_hull(sphere_field, stroke, 0.0, M)
    assert hull.values.shape == sphere_field.values.shape
    assert outline_hull(sphere_field, stroke, 0.0, M) is hull  # cached
    r = np.linspace(0.1, 0.16, 601)
    for ang in (0.5, np.pi / 2, np.pi - 0.5):
        want = float(np.interp(ang, a, D)) - OUTLINE_MARGIN_M
        ray = np.c_[np.zeros_like(r), r * np.sin(ang), r * np.cos(ang)]  # (x, y = v, z = u)
        g = hull.sample(ray)
        d = sphere_field.sample(ray)
        assert np.all(g >= d - 1e-4)
        outer = d[np.argmax(g >= M)]  # head distance where the outermost layer begins
        middle = d[np.argmax(g >= M / 2)]
        assert outer == pytest.approx(want, abs=1.5e-3), ang
        assert middle == pytest.approx(want / 2, abs=1.5e-3), ang
    inside = sphere_field.values < 0
    np.testing.assert_array_equal(hull.values[inside], sphere_field.values[inside])


def test_volume_stroke_inside_the_head_is_refused(sphere_field):
    with pytest.raises(StrokeError, match="inside the head"):
        max_offset_from_volume(sphere_field, [[0.0, 0.05], [0.01, 0.06]], scalp_low_v=0.0)
    with pytest.raises(StrokeError, match="no point above the scalp"):
        max_offset_from_volume(sphere_field, [[0.0, -0.2], [0.01, -0.3]], scalp_low_v=0.0)


def test_hull_offsets_grow_with_root_height():
    y = np.array([0.0, 0.05, 0.1])
    np.testing.assert_allclose(hull_offsets(y, 0.03),
                               [BASE_OFFSET_M, (BASE_OFFSET_M + 0.03) / 2, 0.03])


@pytest.mark.parametrize("reverse", [False, True])
def test_voting_finds_the_bottom_edge_whatever_the_drawing_direction(reverse):
    # a silhouette: over the top, down the back, along the bottom (cut line), up the front
    stroke = np.array([[0.1, 0.0], [0.1, 0.15], [-0.1, 0.15], [-0.1, -0.2], [0.05, -0.2],
                       [0.05, -0.1]])
    if reverse:
        stroke = stroke[::-1]
    segs = cutting_segments_from_volume(stroke, scalp_low_v=0.0)
    assert len(segs) == 1
    np.testing.assert_allclose(np.sort(segs[0][:, 0]), [-0.1, 0.05])
    np.testing.assert_allclose(segs[0][:, 1], [-0.2, -0.2])


def test_first_crossing_length_is_exact_for_straight_strands():
    # strands hanging straight down from v = 0 at u = 0, 0.05; a horizontal cut at v = -0.12
    s = np.linspace(0, 0.3, 31)
    strands = np.stack([np.c_[0 * s, -s, 0 * s + u] for u in (0.0, 0.05, 0.3)])
    cut = np.array([[[-0.1, -0.12], [0.1, -0.12]]])
    at = first_crossing_lengths(strands, cut)
    np.testing.assert_allclose(at[:2], 0.12)
    assert np.isinf(at[2])  # passes beside the cut segment
