"""Section 3.5: hull offset from the volume stroke, voting for the interior, cutting."""

import numpy as np
import pytest

from photohair.errors import StrokeError
from photohair.head import distance_field
from photohair.style.volume import (BASE_OFFSET_M, all_cut_segments,
                                    cutting_segments_from_volume, drawn_clearance,
                                    example_hull_ratio, first_crossing_lengths, hull_offsets,
                                    max_offset_from_volume)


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


def test_volume_stroke_inside_the_head_is_refused(sphere_field):
    with pytest.raises(StrokeError, match="inside the head"):
        max_offset_from_volume(sphere_field, [[0.0, 0.05], [0.01, 0.06]], scalp_low_v=0.0)
    with pytest.raises(StrokeError, match="no point above the scalp"):
        max_offset_from_volume(sphere_field, [[0.0, -0.2], [0.01, -0.3]], scalp_low_v=0.0)


def test_drawn_clearance_is_how_far_the_stroke_runs_from_the_head(sphere_field):
    # a stroke rooted on the sphere (radius 0.1) at the top that rises to 8 mm above it and
    # runs round it: it may lie on a hull of 8 mm (+ the 0.5 mm tolerance; the field's
    # accuracy: a few tenths of a mm), the steep rise from the root (above the hull's ramp)
    # does not count; a stroke hanging free of the head has no clearance limit
    a = np.linspace(np.pi / 2, np.pi / 2 - 1.2, 200)
    r = 0.1 + 0.008 * np.clip((np.pi / 2 - a) / 0.05, 0.0, 1.0)
    stroke = np.c_[r * np.cos(a), r * np.sin(a)]  # (u, v) = (z, y)
    root = np.array([0.0, 0.1, 0.0])
    assert drawn_clearance(sphere_field, stroke, root, ramp=0.8) == pytest.approx(0.0085,
                                                                                  abs=5e-4)
    # a few points dipping to 3 mm (under CLEARANCE_QUANTILE of the stroke) are moved out
    dipped = stroke.copy()
    dipped[100:103] *= 0.103 / np.linalg.norm(dipped[100:103], axis=1, keepdims=True)
    assert drawn_clearance(sphere_field, dipped, root, ramp=0.8) == pytest.approx(0.0085,
                                                                                  abs=5e-4)
    # ... but a stroke lying 3 mm above the head for a third of its length may not be lifted
    low = stroke.copy()
    low[120:] *= 0.103 / np.linalg.norm(low[120:], axis=1, keepdims=True)
    assert drawn_clearance(sphere_field, low, root, ramp=0.8) == pytest.approx(0.0035,
                                                                               abs=5e-4)
    hang = np.c_[np.zeros(50), np.linspace(-0.15, -0.3, 50)]
    assert drawn_clearance(sphere_field, hang, np.array([0.0, -0.15, 0.0]), 0.8) == np.inf


def test_example_hull_ratio_is_blended_with_the_weights():
    # a guide at an example keeps its fraction, one halfway between two blends them
    W = np.array([[1.0, 0.0], [0.5, 0.5], [0.25, 0.75]])
    np.testing.assert_allclose(example_hull_ratio([0.2, 1.0], W), [0.2, 0.6, 0.8])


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


def test_all_cut_segments_are_the_volumes_bottom_edge_and_each_cut_strokes_segments():
    volume = np.array([[0.1, 0.0], [0.1, 0.15], [-0.1, 0.15], [-0.1, -0.2], [0.05, -0.2],
                       [0.05, -0.1]])
    cuts = [np.array([[0.0, -0.1], [0.02, -0.12], [0.04, -0.13]]), np.array([[0.1, 0.0]]),
            np.array([[-0.05, -0.05], [-0.06, -0.07]])]
    segs = all_cut_segments(volume, cuts, scalp_low_v=0.0)
    assert segs.shape == (1 + 2 + 0 + 1, 2, 2)  # a one-point cut stroke has no segment
    np.testing.assert_allclose(segs[0, :, 1], [-0.2, -0.2])  # the volume's bottom edge
    np.testing.assert_allclose(segs[1:3].reshape(-1, 2)[[0, 1, 3]], cuts[0])
    np.testing.assert_allclose(segs[3], cuts[2])
    np.testing.assert_allclose(all_cut_segments(None, cuts, 0.0), segs[1:])
    assert all_cut_segments(None, [], 0.0).shape == (0, 2, 2)


def test_first_crossing_length_is_exact_for_straight_strands():
    # strands hanging straight down from v = 0 at u = 0, 0.05; a horizontal cut at v = -0.12
    s = np.linspace(0, 0.3, 31)
    strands = np.stack([np.c_[0 * s, -s, 0 * s + u] for u in (0.0, 0.05, 0.3)])
    cut = np.array([[[-0.1, -0.12], [0.1, -0.12]]])
    at = first_crossing_lengths(strands, cut)
    np.testing.assert_allclose(at[:2], 0.12)
    assert np.isinf(at[2])  # passes beside the cut segment
