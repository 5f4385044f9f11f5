"""A ponytail's tail fills the side-view outline drawn for it (issue 12): the drawn tail
strokes' spread, or the tie's ``tail_width_m`` profile (what ``fit`` measures on a photo).

The checks measure the built render strands' side-view extent across a known, straight axis,
independently of :mod:`photohair.style.tail_outline`."""

from types import SimpleNamespace

import numpy as np
import pytest

from photohair.style.ponytail import place_tie
from photohair.style.tail import build_tail, tail_shapes

#: The tie: behind the back of the head, on the sagittal plane (side view (u, v) = (z, y)),
#: far enough back that the tail hangs clear of the head (where the head pushes it, the tail
#: gives way: not what these checks are about).
TIE_UV = (-0.125, 0.068)
TIE_RADIUS_M = 0.012
#: The tail's axis: from the tie down and a little back, this long (m).
AXIS_DIR = np.array([-0.25, -1.0]) / np.hypot(0.25, 1.0)
LENGTH_M = 0.22
#: Fractions of the tail where the width is checked (below the tie's fan-out, above the tip).
CHECK_U = np.linspace(0.25, 0.9, 8)


def _drawn_half_width(u):
    """The drawn tail: narrow at the tie, widest two thirds down, narrower at the end (m)."""
    return 0.012 + 0.03 * np.sin(np.pi * np.clip(u / 0.66, 0, 1) * 0.5) - 0.02 * np.clip(
        (u - 0.66) / 0.34, 0, 1)


def _strokes(offsets):
    """Tail strokes along the axis at ``offsets`` (fractions of the drawn half-width across
    it), 12 points each, from the tie down."""
    u = np.linspace(0.0, 1.0, 12)
    normal = np.array([-AXIS_DIR[1], AXIS_DIR[0]])
    out = []
    for k, f in enumerate(offsets):
        pts = (np.asarray(TIE_UV) + LENGTH_M * u[:, None] * AXIS_DIR
               + (f * _drawn_half_width(u))[:, None] * normal)
        out.append(SimpleNamespace(kind="strand", id=f"t{k}", points=pts, params={"tie_id": "tie1"}))
    return out


def _tail_width(strands_m, u):
    """Side-view widths (m) of render strands (n, k, 3) across the axis at fractions ``u``:
    the extent across, of the strands' points lying within 2 mm (along the axis) of each
    place."""
    uv = strands_m[..., [2, 1]].reshape(-1, 2) - np.asarray(TIE_UV)
    along = uv @ AXIS_DIR
    across = uv @ np.array([-AXIS_DIR[1], AXIS_DIR[0]])
    out = []
    for x in np.asarray(u) * LENGTH_M:
        near = np.abs(along - x) < 0.002
        out.append(np.ptp(across[near]))
    return np.array(out)


def _build(head, strokes, **tie_params):
    tie = place_tie(SimpleNamespace(kind="tie", id="tie1", points=np.array([TIE_UV]), view="side",
                                    params={"radius_m": TIE_RADIUS_M, **tie_params}), head)
    tail = build_tail(tie, strokes, head, guides=32, model="shape", elements=40)
    rng = np.random.default_rng(0)
    # tied hair arrives at the tie from the head's side (the tie packs it over its disc)
    arrival = tie.center_m + rng.normal(0.0, 0.3 * TIE_RADIUS_M, (1500, 3)) * [0.0, 1.0, 1.0]
    # (without the render strands' small random wander, which widens a tail by up to
    # 2 variation tie diameters at its end: the check is of the outline they follow)
    return tail, tail_shapes(tail, arrival, 96, variation=0.0)


@pytest.fixture(scope="module")
def head(scalp_scene):
    return scalp_scene[0]


def test_tail_fills_the_spread_of_its_drawn_strokes(head):
    tail, strands = _build(head, _strokes((1.0, 0.2, -1.0)))
    assert tail.converged.mean() > 0.9
    # every guide holds the shape it was given (a bulge natural hair cannot hold is stiffened)
    width = _tail_width(strands, CHECK_U)
    target = 2.0 * _drawn_half_width(CHECK_U)
    np.testing.assert_allclose(width, target, rtol=0.05, atol=0.0015)


def test_tail_takes_the_ties_width_profile(head):
    # the strokes drawn as before; the tie's profile (e.g. measured on a photo) differs from
    # their spread: wider below the tie, much narrower in the middle and at the end (and
    # clear of the head: where the head pushes the tail, the tail gives way)
    profile = np.array([0.035, 0.05, 0.05, 0.04, 0.02])
    tail, strands = _build(head, _strokes((1.0, 0.2, -1.0)), tail_width_m=profile.tolist())
    width = _tail_width(strands, CHECK_U)
    target = np.interp(CHECK_U, np.linspace(0, 1, len(profile)), profile)
    assert np.max(np.abs(2.0 * _drawn_half_width(CHECK_U) - target)) > 0.02  # they do differ
    np.testing.assert_allclose(width, target, rtol=0.05, atol=0.0015)
    # the tail's middle stays where the strokes put it
    uv = strands[..., [2, 1]].reshape(-1, 2) - np.asarray(TIE_UV)
    across = uv @ np.array([-AXIS_DIR[1], AXIS_DIR[0]])
    along = uv @ AXIS_DIR
    mid = [0.5 * (across[m].min() + across[m].max()) for m in
           (np.abs(along - x) < 0.002 for x in CHECK_U * LENGTH_M)]
    assert np.max(np.abs(mid)) < 0.003


def test_one_tail_stroke_gives_a_tail_as_thick_as_its_tie_that_narrows_to_its_end(head):
    tail, strands = _build(head, _strokes((0.0,)))
    width = _tail_width(strands, CHECK_U)
    np.testing.assert_allclose(width, 2 * TIE_RADIUS_M * (1.0 - CHECK_U), rtol=0.05, atol=0.0015)
