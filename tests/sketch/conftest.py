"""Stroke fixtures for the sketch tests: projected helices, hand jitter, straight strokes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter1d


def hand_jitter(points: np.ndarray, rms_m: float, seed: int = 0,
                correlation_m: float = 3e-3) -> np.ndarray:
    """Add smooth hand jitter (Gaussian-filtered noise, given RMS, metres) normal to a stroke."""
    pts = np.asarray(points, dtype=np.float64)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate(([0.0], np.cumsum(seg)))
    # - 1e-6: a stroke of a round length (0.6 m) gets the same sample count, hence the same
    # jitter, whichever side of the multiple its arc length's round-off falls
    n = max(int(s[-1] / 2.5e-4 - 1e-6), 8)
    s_u = np.linspace(0.0, s[-1], n)
    pts_u = np.column_stack([np.interp(s_u, s, pts[:, 0]), np.interp(s_u, s, pts[:, 1])])
    rng = np.random.default_rng(seed)
    noise = gaussian_filter1d(rng.standard_normal((n, 2)), correlation_m / (s_u[1] - s_u[0]),
                              axis=0, mode="nearest")
    noise *= rms_m / np.sqrt(np.mean(np.sum(noise ** 2, axis=1)))
    noise *= (1.0 - np.exp(-s_u / correlation_m))[:, None]  # the pen starts on the root
    return pts_u + noise


def projected_helix(radius_m: float, c_m: float, half_turns: float, n: int = 2000,
                    phase: float = 0.0) -> np.ndarray:
    """Side view of a vertical helix hanging down from (0, 0): u = R cos t, v = -c t."""
    t = np.linspace(0.0, half_turns * np.pi, n) + phase
    return np.column_stack([radius_m * np.cos(t) - radius_m * np.cos(phase),
                            -c_m * (t - phase)])


@pytest.fixture
def jitter():
    return hand_jitter


@pytest.fixture
def helix_stroke():
    return projected_helix
