"""Section 3.4 parameter interpolation against exact references."""

import numpy as np
import pytest

from photohair.errors import ParameterError
from photohair.strand import StrandParams
from photohair.style import interpolate_params, interpolation_weights

rng = np.random.default_rng(0)
GUIDES = rng.uniform(-0.1, 0.1, (300, 2))


def test_one_example_is_copied_everywhere():
    p = StrandParams(0.2, 30.0, 0.1, young_modulus_pa=3e9)
    out = interpolate_params([[0.0, 0.1]], [p], GUIDES)
    assert all(q == p for q in out)


def test_two_examples_interpolate_linearly_along_their_line():
    a, b = np.array([-0.05, 0.0]), np.array([0.05, 0.0])
    pa, pb = StrandParams(0.1, 0.0), StrandParams(0.3, 60.0)
    g = np.array([[-0.05, 0.03], [0.0, -0.02], [0.025, 0.0], [0.2, 0.0], [-0.3, 0.1]])
    out = interpolate_params([a, b], [pa, pb], g)
    t = np.array([0.0, 0.5, 0.75, 1.0, 0.0])  # projected on the segment, clamped
    np.testing.assert_allclose([q.length_m for q in out], 0.1 + 0.2 * t)
    np.testing.assert_allclose([q.curvature_per_m for q in out], 60.0 * t)


@pytest.mark.parametrize("count", [2, 3, 5])
def test_a_guide_at_an_example_root_gets_its_parameters_bit_for_bit(count):
    # barycentric weights at a triangle's vertex come out as 1 - 2e-16 and 1e-17: the blend
    # must still be the example itself, exactly (a soft curly strand is multi-stable, and one
    # ulp on its modulus settled a guide at an example's root on another equilibrium)
    ex = np.array([[-0.0731, -0.0517], [0.0913, -0.0409], [0.0027, 0.1013], [0.0519, 0.0633],
                   [-0.0617, 0.0711]])[:count]
    params = [StrandParams(0.1 + 0.07 * k, 13.0 * k + 0.1, 0.03 * k, 1e9 * (1.3 + k) / 3.0,
                           density_kg_m3=1300.0 + 7.1 * k) for k in range(count)]
    out = interpolate_params(ex, params, ex)
    assert out == params
    W = interpolation_weights(ex, ex)
    assert np.array_equal(W, np.eye(count))


def test_three_plus_examples_reproduce_a_linear_field_inside_the_hull():
    ex = np.array([[-0.08, -0.05], [0.09, -0.04], [0.0, 0.1], [0.05, 0.06], [-0.06, 0.07]])
    f = lambda uv: 0.2 + 1.5 * uv[:, 0] - 0.7 * uv[:, 1]  # noqa: E731
    params = [StrandParams(float(L)) for L in f(ex)]
    from scipy.spatial import Delaunay

    inside = Delaunay(ex).find_simplex(GUIDES) >= 0
    out = interpolate_params(ex, params, GUIDES[inside])
    np.testing.assert_allclose([q.length_m for q in out], f(GUIDES[inside]), rtol=1e-12)
    W = interpolation_weights(ex, GUIDES)
    np.testing.assert_allclose(W.sum(axis=1), 1.0)
    assert np.all(W >= -1e-12)


def test_outside_points_take_the_nearest_hull_edge():
    ex = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]])
    W = interpolation_weights(ex, [[0.05, -0.2], [-0.3, 0.05], [0.2, 0.2]])
    np.testing.assert_allclose(W[0], [0.5, 0.5, 0.0])  # below the bottom edge, at its middle
    np.testing.assert_allclose(W[1], [0.5, 0.0, 0.5])  # left of the left edge
    np.testing.assert_allclose(W[2], [0.0, 0.5, 0.5])  # beyond the hypotenuse


def test_collinear_examples_fall_back_to_piecewise_linear():
    ex = np.array([[0.0, 0.0], [0.05, 0.05], [0.1, 0.1]])
    params = [StrandParams(0.1), StrandParams(0.2), StrandParams(0.4)]
    out = interpolate_params(ex, params, [[0.025, 0.025], [0.075, 0.075], [0.5, 0.5]])
    np.testing.assert_allclose([q.length_m for q in out], [0.15, 0.3, 0.4])


def test_no_example_is_an_error():
    with pytest.raises(ParameterError, match="no example strands"):
        interpolation_weights(np.zeros((0, 2)), GUIDES)
