"""Snapping traced strokes to strands and edges, and the orientation fields (issue 6, part 3)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from photohair.errors import PhotoError, StrokeError
from photohair.photo import orientation_field, snap_stroke
from photohair.photo.synthetic import edge_image, hand_noise, strand_image


def test_structure_tensor_of_a_ramp_is_its_gradient_squared():
    # the one structure tensor (orientation fields and the hair mask's texture): on a linear
    # ramp a x + b y every gradient is (a, b), so away from the border jxx = a^2, jxy = a b,
    # jyy = b^2 whatever the scales; a vertical step keeps jyy = jxy = 0
    from photohair.photo.orientation import structure_tensor

    yy, xx = np.mgrid[0:64, 0:64].astype(np.float32)
    a, b = 0.3, -0.7
    for gs in (0.0, 1.5):
        jxx, jxy, jyy = structure_tensor(a * xx + b * yy, 2.0, gs)
        sl = (slice(16, 48), slice(16, 48))
        np.testing.assert_allclose([jxx[sl], jxy[sl], jyy[sl]], [np.full((32, 32), v) for v in (a * a, a * b, b * b)],
                                   rtol=1e-4, atol=1e-6)
    step = (xx > 31).astype(np.float32)
    jxx, jxy, jyy = structure_tensor(step, 1.0)
    assert jxx[32, 31] > 0.05 and np.abs(jxy).max() < 1e-6 and np.abs(jyy).max() < 1e-6


def _mean_dist(points, curve):
    return float(cKDTree(curve).query(points)[0].mean())


@pytest.fixture(scope="module")
def strands():
    return strand_image(seed=1)


@pytest.fixture(scope="module")
def edge():
    return edge_image(seed=2)


@pytest.mark.parametrize("method", ["structure_tensor", "gabor"])
@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 75.0, 120.0, 165.0])
def test_orientation_of_stripes(method, angle_deg):
    # stripes along direction a (pixel coords, y down): intensity varies along the normal
    a = np.radians(angle_deg)
    yy, xx = np.mgrid[0:96, 0:96].astype(np.float64)
    d = -np.sin(a) * xx + np.cos(a) * yy
    img = (0.5 + 0.4 * np.cos(2 * np.pi * d / 5.0)).astype(np.float32)
    f = orientation_field(img, method=method, wavelength_px=5.0)
    c = f.angle_rad[30:66, 30:66]
    err = np.degrees(np.abs(np.mod(c - a + np.pi / 2, np.pi) - np.pi / 2))
    assert np.median(err) < 3.0
    assert np.median(f.coherence[30:66, 30:66]) > 0.5
    assert f.angle_rad.min() >= 0 and f.angle_rad.max() < np.pi


def test_orientation_roi_matches_full_image(strands):
    img, _ = strands
    full = orientation_field(img)
    part = orientation_field(img, roi=(100, 40, 220, 120))
    assert part.origin_px == (100, 40) and part.angle_rad.shape == (80, 120)
    d = np.abs(np.mod(part.angle_rad - full.angle_rad[40:120, 100:220] + np.pi / 2, np.pi) - np.pi / 2)
    assert d.max() < 1e-3
    np.testing.assert_allclose(part.coherence, full.coherence[40:120, 100:220], atol=1e-3)


@pytest.mark.parametrize("mode", ["interactive", "quality"])
def test_strand_snap_halves_error(strands, mode):
    img, curves = strands
    before, after = [], []
    for k, c in enumerate(curves[3:9]):
        raw = hand_noise(c, rms_px=3.5, seed=k)
        out = snap_stroke(img, raw, "strand", mode=mode)
        assert out.shape == raw.shape
        assert np.abs(out - raw).max() <= 6.0 + 1e-9  # stays in the corridor
        before.append(_mean_dist(raw, c))
        after.append(_mean_dist(out, c))
    assert np.mean(before) > 2.5
    assert np.mean(after) < 0.5 * np.mean(before)
    assert np.mean(after) < 1.0


@pytest.mark.parametrize("kind", ["hairline", "volume"])
def test_edge_snap_halves_error(edge, kind):
    img, curve = edge
    before, after = [], []
    for k in range(4):
        raw = hand_noise(curve, rms_px=3.5, seed=10 + k)
        out = snap_stroke(img, raw, kind)
        before.append(_mean_dist(raw, curve))
        after.append(_mean_dist(out, curve))
    assert np.mean(after) < 0.5 * np.mean(before)


def test_snap_on_flat_image_stays_put():
    img = np.full((100, 200), 128, np.uint8)
    raw = np.column_stack([np.linspace(20, 180, 50), np.full(50, 50.0)])
    np.testing.assert_allclose(snap_stroke(img, raw, "strand"), raw, atol=1e-9)


def test_snap_errors(strands):
    img, _ = strands
    with pytest.raises(PhotoError, match="kind"):
        snap_stroke(img, [[0, 0], [50, 0]], "fringe")
    with pytest.raises(StrokeError, match="short"):
        snap_stroke(img, [[10, 10], [10.5, 10]], "strand")
    with pytest.raises(StrokeError, match="NaN"):
        snap_stroke(img, [[10, 10], [np.nan, 10]], "strand")
    with pytest.raises(StrokeError, match="outside"):
        snap_stroke(img, [[5000, 5000], [5100, 5000]], "strand")
