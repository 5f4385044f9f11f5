"""A densely sampled stroke is a stroke (issue 14 item 13)."""

from __future__ import annotations

import numpy as np
import pytest

from photohair.errors import StrokeError
from photohair.sketch import infer_strand
from photohair.sketch.stroke import DUPLICATE_TOLERANCE_M, validate_points


def test_million_point_stroke_keeps_its_shape():
    t = np.linspace(0.0, 1.0, 1_000_000)
    pts = np.stack([0.02 * np.sin(6 * np.pi * t), -0.3 * t], axis=1)  # 300 mm, 0.3 um steps
    kept = validate_points(pts)
    assert len(kept) > 1000
    gaps = np.linalg.norm(np.diff(kept, axis=0), axis=1)
    assert gaps.min() > 0.5 * DUPLICATE_TOLERANCE_M
    assert np.allclose(kept[0], pts[0]) and np.linalg.norm(kept[-1] - pts[-1]) < 2e-6


def test_dense_stroke_infers_like_a_sparse_one():
    t = np.linspace(0.0, 1.0, 200_000)
    dense = np.stack([0.01 * np.sin(4 * np.pi * t), -0.25 * t], axis=1)
    sparse = dense[::2000]
    a, b = infer_strand(dense).params, infer_strand(sparse).params
    assert a.length_m == pytest.approx(b.length_m, rel=0.02)


def test_really_one_point_is_still_refused():
    with pytest.raises(StrokeError, match="distinct"):
        validate_points(np.zeros((1000, 2)) + 1e-9 * np.arange(1000)[:, None] * 1e-3)
