"""Tip-hook reading (photohair.sketch.hook): descriptors, mismatch and the search."""

from __future__ import annotations

import numpy as np
import pytest

from photohair.sketch import infer_strand as _infer_strand
from photohair.sketch.hook import HookDescriptors, describe, mismatch, score
from photohair.strand import StrandParams


def infer_strand(*args, **kw):
    """The paper's strand model (span fit): these tests are its reference checks."""
    return _infer_strand(*args, model="paper", **kw)


def _hooked(radius=0.02, drop=0.2, turn=np.pi / 2, n=400):
    """Straight down ``drop`` metres, then a circular arc of ``radius`` turning ``turn``."""
    y = np.linspace(0.0, -drop, n)
    line = np.column_stack([np.zeros(n), y])
    a = np.linspace(0.0, turn, n)[1:]
    arc = np.column_stack([radius - radius * np.cos(a), -drop - radius * np.sin(a)])
    return np.vstack([line, arc])


def test_descriptors_of_a_line_and_quarter_circle():
    r = 0.02
    d = describe(_hooked(r), window_m=np.pi / 2 * r)
    assert d.arc_length_m == pytest.approx(0.2 + np.pi / 2 * r, rel=1e-4)
    np.testing.assert_allclose(d.tip_offset_m, [r, -0.2 - r], atol=1e-9)
    np.testing.assert_allclose(d.extent_m, [r, 0.2 + r], atol=1e-9)
    np.testing.assert_allclose(d.tip_extent_m, [r, r], atol=2e-4)
    assert d.tip_curvature_per_m == pytest.approx(1.0 / r, rel=0.01)


def test_mismatch_is_zero_for_equal_and_adds_the_relative_terms():
    a = HookDescriptors(0.3, np.array([0.0, -0.2]), np.array([0.02, 0.2]),
                        np.array([0.02, 0.02]), 40.0)
    assert mismatch(a, a) == 0.0
    longer = HookDescriptors(0.315, a.tip_offset_m, a.extent_m, a.tip_extent_m, 40.0)
    assert mismatch(longer, a) == pytest.approx(0.05)            # 5 % longer
    moved = HookDescriptors(0.3, np.array([0.02, -0.2]), a.extent_m, a.tip_extent_m, 40.0)
    assert mismatch(moved, a) == pytest.approx(0.02 / 0.2)      # tip 2 cm off on a 20 cm span
    tighter = HookDescriptors(0.3, a.tip_offset_m, a.extent_m, a.tip_extent_m, 60.0)
    assert mismatch(tighter, a) == pytest.approx(0.3 * 0.5)     # curvature term, weight 0.3


def test_score_penalises_unnatural_stiffness_per_e_fold():
    p = StrandParams(0.3, 50.0)
    stiff = p.replace(young_modulus_pa=p.young_modulus_pa * np.e)
    assert score(0.1, p, 0.02) == pytest.approx(0.1)
    assert score(0.1, stiff, 0.02) == pytest.approx(0.12)


def test_drawn_hook_gives_a_natural_strand_ending_in_the_drawn_hook(jitter):
    stroke = jitter(_hooked(0.025, 0.25, 0.7 * np.pi), 5e-4, seed=3)
    inf = infer_strand(stroke)
    rep = inf.report
    assert rep.curvature_source == "tip_hook"
    assert not rep.straight and inf.params.curvature_per_m > 0
    # the simulated strand's side view ends where the drawing does, with a hook of its size
    sim = inf.dense_points_m[:, [2, 1]]
    span = np.linalg.norm(stroke[-1] - stroke[0])
    assert np.linalg.norm((sim[-1] - sim[0]) - (stroke[-1] - stroke[0])) < 0.1 * span
    assert rep.hook_reading in ("circle", "grid")
    assert rep.hook_mismatch < 0.1
    assert abs(rep.span_relative_error) < 0.05
    # the 3D length is at least what was drawn, and the hidden depth is not invented
    assert rep.drawn_length_m * 0.98 < inf.params.length_m < rep.drawn_length_m * 1.2
