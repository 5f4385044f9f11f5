"""style.smoothing.smooth_twice: the one twice-applied Savitzky-Golay fit behind the render
strands' curl (split_curl) and the shape model's waves (split_waves)."""

import numpy as np
import pytest
from scipy.signal import savgol_filter

from photohair.style.shape_model import split_waves
from photohair.style.smoothing import smooth_twice
from photohair.style.strands import split_curl


def _twice(x, w, axis):
    return savgol_filter(savgol_filter(x, w, 2, axis=axis, mode="interp"), w, 2, axis=axis,
                         mode="interp")


def test_a_parabola_stays_and_short_waves_go():
    s = np.linspace(0.0, 0.3, 61)  # 5 mm steps
    parabola = np.stack([s, 2.0 * s * s, 0 * s], axis=1)
    np.testing.assert_allclose(smooth_twice(parabola[None], 0.005, 0.06)[0], parabola,
                               atol=1e-12)
    wave = parabola + np.stack([0 * s, 0.004 * np.sin(2 * np.pi * s / 0.025), 0 * s], axis=1)
    left = smooth_twice(wave[None], 0.005, 0.06)[0] - parabola
    assert np.abs(left[5:-5, 1]).max() < 0.1 * 0.004  # under a tenth of the waves' amplitude
    # a window of under 5 samples: unchanged
    np.testing.assert_array_equal(smooth_twice(wave[None], 0.005, 0.015)[0], wave)  # 3 samples


@pytest.mark.parametrize("length_m", [0.05, 0.2, 0.45, 2.0])
def test_split_waves_is_the_twice_applied_fit_it_was(length_m):
    # the window split_waves took before it shared the helper: 2 int(window n / 2 L) + 1
    q = np.random.default_rng(1).normal(size=(64, 3))
    n, window = len(q), 0.12
    w = min(2 * int(0.5 * window * n / length_m) + 1, n - 1)
    smooth, waves = split_waves(q, length_m, window)
    ref = _twice(q, w, 0) if w >= 5 else q
    np.testing.assert_allclose(smooth, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(smooth + waves, q, rtol=0, atol=1e-15)


def test_split_curl_is_the_twice_applied_fit_it_was():
    # guides of other lengths (other windows in samples, one too short to resolve curl), each
    # smoothed over the window measured along its once-smoothed path, root kept
    rng = np.random.default_rng(2)
    m = 40
    t = np.linspace(0, 1, m)[:, None]
    shapes = np.stack([L * np.c_[0.3 * np.sin(9 * t), -t, 0.2 * np.cos(7 * t)]
                       + 0.002 * rng.normal(size=(m, 3)) for L in (0.04, 0.1, 0.25, 0.5)])
    shapes -= shapes[:, :1]
    smooth, curl, tangent = split_curl(shapes, 0.06)
    ref = shapes
    for _ in range(2):
        seg = np.linalg.norm(np.diff(ref, axis=1), axis=2).sum(axis=1) / (m - 1)
        nxt = shapes.copy()
        for g in range(len(shapes)):
            w = min(2 * int(0.5 * 0.06 / seg[g]) + 1, m - 1)
            if w >= 5:
                nxt[g] = _twice(shapes[g], w, 0)
        ref = nxt
    ref[:, 0] = shapes[:, 0]
    assert not np.array_equal(ref, shapes)
    np.testing.assert_allclose(smooth, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(smooth + curl, shapes, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(tangent, axis=2), 1.0, atol=1e-12)
