"""The tie term of the statics (issue 16): a node held in a ball by a bilateral penalty."""

import numpy as np
import pytest

from photohair.errors import ParameterError
from photohair.strand import StrandParams, solve_statics, strand_energies
from photohair.strand import _kernel
from photohair.strand.statics import _prepare
from photohair.strand.tie import TIE_PENETRATION_FRACTION, Tie, anchor_rows


def _energy_and_grad(pb, om, anchor):
    n = om.shape[0]
    X = np.zeros((n + 1, 3))
    R = np.zeros((n + 1, 3, 3))
    DH = np.zeros((n, 3, 3))
    AM = np.zeros((n, 3, 3))
    g = np.zeros((n, 3))
    e = _kernel.strand_energy_grad(om, pb.om0[0], pb.kdiag[0], pb.lengths[0], pb.R0[0],
                                   pb.roots[0], pb.mass[0], pb.gvec, pb.sdf, pb.sdf_origin,
                                   pb.sdf_inv_h, pb.hull[0], pb.kpen[0], pb.spheres, X, R, DH,
                                   AM, g, True, anchor)
    return e, g, X


def test_tie_gradient_is_exact():
    # the kernel's O(N) gradient with an active tie against central differences of its energy
    p = StrandParams(0.15, curvature_per_m=20.0)
    tie = Tie(np.array([0.02, -0.08, 0.06]), 0.01, node=9)
    pb = _prepare([p], np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), None, (0, -9.81, 0), 12,
                  (), [tie])
    rng = np.random.default_rng(3)
    om = np.ascontiguousarray(pb.om0[0] + rng.normal(0, 5.0, pb.om0[0].shape))
    e, g, X = _energy_and_grad(pb, om, pb.anchors[0])
    assert np.linalg.norm(X[9] - tie.center_m) > 2 * tie.radius_m  # the tie is active
    h = 1e-6
    fd = np.zeros_like(om)
    for k in range(om.shape[0]):
        for a in range(3):
            op, omn = om.copy(), om.copy()
            op[k, a] += h
            omn[k, a] -= h
            fd[k, a] = (_energy_and_grad(pb, op, pb.anchors[0])[0]
                        - _energy_and_grad(pb, omn, pb.anchors[0])[0]) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())
    # and the tie's energy is what the docstring says: k/2 (|x - c| - r)^2 on top of the rest
    e0 = _energy_and_grad(pb, om, np.zeros(6))[0]
    pen = np.linalg.norm(X[9] - tie.center_m) - tie.radius_m
    assert e - e0 == pytest.approx(0.5 * pb.anchors[0, 5] * pen ** 2, rel=1e-9)


@pytest.mark.parametrize("node, centre", [(None, (0.0, -0.12, 0.08)), (20, (0.0, -0.06, 0.1))])
def test_tie_holds_the_node_within_its_radius(node, centre):
    # a straight strand clamped horizontally sags under its weight; a tie below and behind its
    # free tip pulls the held node there, a point the free strand does not reach
    p = StrandParams(0.2)
    root = np.zeros((1, 3))
    d = np.array([[0.0, 0.0, 1.0]])
    free = solve_statics([p], root, d, elements=30)
    centre = np.array(centre)  # within reach of the node (its arc length from the root)
    tie = Tie(centre, 0.01, node=node)
    held = solve_statics([p], root, d, elements=30, ties=[tie])
    j = 30 if node is None else node
    assert np.linalg.norm(free.points[0, j] - centre) > 5 * tie.radius_m
    assert held.converged[0] and held.stable[0]
    # a penalty: the load pulls the node at most TIE_PENETRATION_FRACTION of r out of the ball
    assert np.linalg.norm(held.points[0, j] - centre) <= (1 + TIE_PENETRATION_FRACTION) * 0.01
    # an equilibrium: no small change of the curvatures lowers the energy (ties included)
    e0, _ = strand_energies([p], root, d, held.curvatures, ties=[tie])
    rng = np.random.default_rng(0)
    for _ in range(10):
        dq = rng.normal(0, 0.05, held.curvatures.shape)
        e1, _ = strand_energies([p], root, d, held.curvatures + dq, ties=[tie])
        assert e1[0] > e0[0]


def test_tie_inside_the_ball_changes_nothing():
    # a tie whose ball already holds the free strand's tip exerts no force: the same shape
    p = StrandParams(0.1)
    root, d = np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]])
    free = solve_statics([p], root, d, elements=20)
    held = solve_statics([p], root, d, elements=20,
                         ties=[Tie(free.points[0, -1], 0.005)])
    np.testing.assert_allclose(held.points, free.points, atol=1e-6)


def test_anchor_rows_are_checked():
    with pytest.raises(ParameterError, match="one entry"):
        anchor_rows([None], 2, 10, np.ones(2))
    with pytest.raises(ParameterError, match="elements"):
        anchor_rows([Tie(np.zeros(3), 0.01, node=11)], 1, 10, np.ones(1))
    with pytest.raises(ParameterError, match="Tie or None"):
        anchor_rows(["x"], 1, 10, np.ones(1))
    with pytest.raises(ParameterError, match="radius_m"):
        Tie(np.zeros(3), 0.0)
    with pytest.raises(ParameterError, match="node"):
        Tie(np.zeros(3), 0.01, node=0)
    rows = anchor_rows([None, Tie(np.ones(3), 0.02)], 2, 10, np.array([1.0, 2.0]))
    assert rows[0, 0] == 0 and rows[1, 0] == 10
    assert rows[1, 5] == pytest.approx(2.0 / (0.1 * 0.02))
