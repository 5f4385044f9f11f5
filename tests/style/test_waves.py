"""Guides keep the waves of the examples they are blended from (issue 11, quality), and stand
no farther off the head than their examples."""

from pathlib import Path

import numpy as np
import pytest

from photohair.io import load_project
from photohair.sketch.lift import curliness_by_quarter
from photohair.strand.params import resample_profile
from photohair.style import build_hairstyle
from photohair.style.interpolate import interpolation_weights
from photohair.style.shape_model import blend_keeping_waves, shape_nodes, split_waves
from photohair.style.strands import resample_polylines

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
M, L = 60, 0.3


def _wavy(phase, amplitude=60.0, bend=5.0, wavelength=0.04):
    """A head-frame profile (M, 3): a constant bend toward the head plus waves of k2."""
    s = (np.arange(M) + 0.5) / M * L
    q = np.zeros((M, 3))
    q[:, 1] = -bend + amplitude * np.sin(2 * np.pi * s / wavelength + phase)
    return q


def _energy(q):
    return float(np.mean(q[:, :2] ** 2))


def test_waves_out_of_phase_are_kept_not_cancelled():
    a, b = _wavy(0.0), _wavy(np.pi)
    targets = np.stack([a, b])
    W = np.array([[0.5, 0.5], [1.0, 0.0], [0.0, 1.0], [0.3, 0.7]])
    out = blend_keeping_waves(W, np.ones((4, 2), bool), targets, [L, L])
    # the old blend, sample by sample: opposite phases leave the bend alone
    plain = np.einsum("ge,emc->gmc", W, targets)
    assert _energy(split_waves(plain[0], L)[1]) < 0.01 * _energy(split_waves(a, L)[1])
    for g in range(4):  # the waves keep the examples' energy, the bend is the blend's
        smooth, waves = split_waves(out[g], L)
        assert _energy(waves) == pytest.approx(_energy(split_waves(a, L)[1]), rel=0.05)
        # (the split leaks 5 % of a 4 cm wave into the smooth part; the ends are fitted)
        np.testing.assert_allclose(smooth[15:-15, 1], -5.0, atol=0.05 * 60.0)
        assert abs(smooth[15:-15, 1].mean() + 5.0) < 0.5
    # a guide rooted at an example's root holds exactly that example
    np.testing.assert_allclose(out[1], a, atol=1e-9)
    np.testing.assert_allclose(out[2], b, atol=1e-9)


def test_a_wavy_and_a_straight_example_give_half_the_wave_energy_half_way():
    wavy, straight = _wavy(0.3), _wavy(0.0, amplitude=0.0)
    out = blend_keeping_waves(np.array([[0.5, 0.5]]), np.ones((1, 2), bool),
                              np.stack([wavy, straight]), [L, L])
    e = _energy(split_waves(out[0], L)[1])
    assert e == pytest.approx(0.5 * _energy(split_waves(wavy, L)[1]), rel=0.05)
    # the examples' wavelength: as many sign changes of the waves as the wavy example's
    sign = lambda q: int(np.sum(np.diff(np.sign(split_waves(q, L)[1][3:-3, 1])) != 0))  # noqa: E731
    assert sign(out[0]) == sign(wavy)


def _build(name, guides=200):
    project = load_project(SAMPLES / f"{name}.project.json").with_settings(
        guides=guides, strands=200)
    return project, build_hairstyle(project)


def test_long_wavy_guides_are_nearly_as_wavy_as_their_examples():
    """3-D curliness (1 - chord / arc) per quarter of the uncut guides against that of the
    examples on the head blended with the guides' weights: with the examples' waves blended
    sample by sample the guides kept 0.74 0.39 0.52 0.65 of it (mean 0.57); now 0.86 0.48
    0.78 0.77 (mean 0.72; the second quarter, where the fringe's weight is largest, still
    half).  Without the body under the head: where the guides lie on its shoulders and chest,
    frictionless contact presses their waves flat (with it 0.98 0.38 0.81 0.77)."""
    from photohair.head.body import BodyPose

    project = load_project(SAMPLES / "long_wavy.project.json").with_settings(
        guides=200, strands=200).with_body(BodyPose(enabled=False))
    hs = build_hairstyle(project)
    ex_pts = resample_polylines([e.points_m for e in hs.examples],
                                np.full(len(hs.examples), 1e9), 64)
    c_ex = np.array([curliness_by_quarter(e) for e in ex_pts])
    W = interpolation_weights(np.array([e.root_m for e in hs.examples])[:, [2, 1]],
                              hs.roots.positions_m[:, [2, 1]])
    uncut = ~hs.cut
    assert uncut.sum() >= 60
    want = np.median(W[uncut] @ c_ex, axis=0)
    got = np.median([curliness_by_quarter(g) for g in hs.guides_m[uncut]], axis=0)
    ratio = got / want
    assert ratio.mean() > 0.65, ratio
    assert np.all(ratio > 0.4) and np.all(ratio < 1.3), ratio


def test_curly_guides_stand_no_farther_off_the_head_than_its_examples():
    """The wedge at the back of curly's crown: guides whose smoothed path stood farther from
    the head than any example does (9.2 cm) by more than 2 cm, above the hairline's lowest
    point: 12 of 200 with the examples' bends blended, 5 now."""
    from scipy.ndimage import gaussian_filter1d

    project, hs = _build("curly")
    field = hs.head.distance_field
    highest = max(field.sample(e.points_m).max() for e in hs.examples)
    path = gaussian_filter1d(hs.guides_m, sigma=3, axis=1, mode="nearest")
    d = field.sample(path.reshape(-1, 3)).reshape(path.shape[:2])
    d = np.where(path[..., 1] > hs.scalp.contour_m[:, 1].min(), d, -1.0)
    assert int((d.max(axis=1) > highest + 0.02).sum()) <= 6
