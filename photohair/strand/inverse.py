"""Inverse statics: the rest curvature that makes a given super-helix shape a stable equilibrium.

Derouet-Jourdan, Bertails-Descoubes & Thollot, "Stable Inverse Dynamic Curves" (SIGGRAPH Asia
2010), on the super-helix of ``_kernel`` (its energy ``E(q) = sum_k l/2 (q_k - q0_k)^T K
(q_k - q0_k) + E_ext(q)``, q_k = (k1, k2, tau) per element):

* **Generalised force** ``G = dE_ext/dq`` at the target curvatures q*: one backward sweep of the
  moment of the downstream loads (the discrete moment balance; the same lumped gravity the
  forward solver uses, so a forward solve from the result returns q* to solver precision).
* **Rest curvature** in closed form: ``q0 = q* + (l K)^-1 G`` (no optimisation).
* **Contacts** (Derouet-Jourdan et al. 2013, frictionless): nodes lying on an obstacle may carry
  a push ``lambda_j >= 0`` along the surface normal; the pushes that leave the rest shape least
  extreme, ``min ||(l K)^-1/2 (G - B lambda)||``, are a non-negative least-squares problem
  (``scipy.optimize.nnls``), B's columns the generalised forces of unit pushes.
* **Stability** does not depend on q0: ``H = l K + d2E_g/dq2`` (restricted to motions that keep
  the pushing contacts) must be positive definite.  The smallest stiffness factor a with
  ``a l K + d2E_g`` positive semi-definite is the top of the generalised eigenproblem
  ``-d2E_g v = a l K v``; above 1 the shape needs hair stiffer than the strand's (the paper's
  "styling product"), e.g. gamma / 7.837 for a straight strand standing up (Greenhill 1881).

Units: SI.  The Hessian is central differences of the exact force (6N sweeps, compiled).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numba import njit
from scipy.optimize import nnls

from photohair.errors import ParameterError
from photohair.strand import _kernel
from photohair.strand.obstacles import SignedDistanceObstacle, SphereObstacle
from photohair.strand.params import StrandParams
from photohair.strand.shape import chain_sweep, node_jacobian, single_blas
from photohair.strand.statics import _prepare

#: A node closer than this (m) to an obstacle's surface (its hull) may be pushed by it.
CONTACT_GAP_M = 1e-3
#: Penetration (m) at which the forward solve's hull penalty carries the pushes inverse statics
#: chose: the solver's default penalty, tuned to the strand's own load, would let a node
#: pushed by several times that load sink centimetres, and the shape slide off the head.
PUSH_DEPTH_M = 2e-4
#: Step of the Hessian's central differences: turning angle per element, radians.
HESSIAN_STEP_RAD = 1e-5


@dataclass(frozen=True)
class InverseResult:
    """Rest curvatures that hold one strand's target shape, and how stable the shape is.

    Attributes
    ----------
    rest_curvature : (N, 3) ndarray
        q0 per element, material (k1, k2, tau), 1/m: give it to ``StrandParams.rest_curvature``.
    curvatures : (N, 3) ndarray
        The target q*, 1/m.
    gravity_force : (N, 3) ndarray
        dE_g/dq at q*, N m (the moment the rest curvature must carry).
    contact_nodes : (c,) int ndarray
        Nodes that may be pushed by an obstacle; ``contact_forces_n`` (c,) their pushes, N (>= 0).
    contact_normals : (c, 3) ndarray
    min_eigenvalue : float
        Smallest eigenvalue of (l K)^-1/2 H (l K)^-1/2 at the strand's stiffness (> 0: stable).
    stiffness_factor : float
        Smallest factor on the stiffness that makes the shape stable (0 when gravity alone would
        hold it, e.g. a hanging strand; < 1: natural hair of these parameters holds it).
    """

    rest_curvature: np.ndarray
    curvatures: np.ndarray
    gravity_force: np.ndarray
    contact_nodes: np.ndarray
    contact_forces_n: np.ndarray
    contact_normals: np.ndarray
    min_eigenvalue: float
    stiffness_factor: float

    @property
    def stable(self) -> bool:
        """The target is a strict minimum at the strand's own stiffness."""
        return bool(self.min_eigenvalue > 0.0)

    @property
    def hull_stiffness_n_m(self) -> float:
        """Hull penalty stiffness (N/m) that carries the largest push at PUSH_DEPTH_M: give it
        to ``SignedDistanceObstacle(min_stiffness_n_m=)`` for the forward solve (0 without
        pushes)."""
        return float(np.max(self.contact_forces_n, initial=0.0)) / PUSH_DEPTH_M

    @property
    def max_rest_change_per_m(self) -> float:
        """Largest |q0 - q*| over elements, 1/m: how much "styling" holding the shape takes."""
        return float(np.max(np.linalg.norm(self.rest_curvature - self.curvatures, axis=1)))


def _one(params, root, direction, normal, curvatures, gravity, obstacles=()):
    q = np.ascontiguousarray(curvatures, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 3 or q.shape[0] < 2:
        raise ParameterError(f"curvatures must have shape (N, 3) with N >= 2, got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ParameterError("curvatures contain NaN or inf")
    if not isinstance(params, StrandParams):
        raise ParameterError(f"params must be a StrandParams, got {type(params).__name__}")
    pb = _prepare([params], np.reshape(root, (1, 3)), np.reshape(direction, (1, 3)),
                  None if normal is None else np.reshape(normal, (1, 3)), gravity, q.shape[0],
                  obstacles)
    return q, pb


@njit(cache=True)
def _gravity_grad(q, l, R0, x0, mass, gvec, X, R, DH, AM, out):
    """dE_g/dq of one strand at curvatures q into ``out`` (elastic part and contacts off)."""
    n_el = q.shape[0]
    _kernel.strand_energy_grad(q, q, np.zeros(3), l, R0, x0, mass, gvec, np.zeros((1, 1, 1)),
                               np.zeros(3), 1.0, np.zeros(n_el + 1), 0.0, np.zeros((0, 4)), X,
                               R, DH, AM, out, True)


@njit(cache=True)
def _ext_hessian(om, l, R0, x0, mass, gvec, h, out):
    """Central-difference Hessian (3N, 3N) of the gravity energy at ``om`` (no contacts)."""
    n_el = om.shape[0]
    n = 3 * n_el
    X = np.zeros((n_el + 1, 3))
    R = np.zeros((n_el + 1, 3, 3))
    DH = np.zeros((n_el, 3, 3))
    AM = np.zeros((n_el, 3, 3))
    gp = np.zeros((n_el, 3))
    gm = np.zeros((n_el, 3))
    trial = om.copy()
    for i in range(n):
        k = i // 3
        a = i % 3
        trial[k, a] = om[k, a] + h
        _gravity_grad(trial, l, R0, x0, mass, gvec, X, R, DH, AM, gp)
        trial[k, a] = om[k, a] - h
        _gravity_grad(trial, l, R0, x0, mass, gvec, X, R, DH, AM, gm)
        trial[k, a] = om[k, a]
        for j in range(n):
            out[j, i] = (gp[j // 3, j % 3] - gm[j // 3, j % 3]) / (2.0 * h)


def generalized_force(params: StrandParams, root, direction, curvatures, normal=None, *,
                      gravity=(0.0, -9.81, 0.0), obstacles=()) -> np.ndarray:
    """dE_ext/dq (N, 3) of one strand at super-helix curvatures ``curvatures`` (N, 3): the
    gravity (and penalty contact) part of the solver's energy gradient, N m.  Same conventions
    as :func:`photohair.strand.solve_statics` (root, clamp direction, curl normal = d1)."""
    q, pb = _one(params, root, direction, normal, curvatures, gravity, obstacles)
    return chain_sweep(q, pb.lengths[0], pb.R0[0], pb.roots[0], mass=pb.mass[0], gvec=pb.gvec,
                       sdf=pb.sdf, sdf_origin=pb.sdf_origin, sdf_inv_h=pb.sdf_inv_h,
                       hull=pb.hull[0], kpen=pb.kpen[0], spheres=pb.spheres, want_grad=True)[4]


def gravity_hessian(params: StrandParams, root, direction, curvatures, normal=None, *,
                    gravity=(0.0, -9.81, 0.0)) -> np.ndarray:
    """d2E_g/dq2 (3N, 3N) at ``curvatures`` by central differences of the exact force."""
    q, pb = _one(params, root, direction, normal, curvatures, gravity)
    out = np.zeros((q.size, q.size))
    _ext_hessian(q, pb.lengths[0], pb.R0[0], pb.roots[0], pb.mass[0], pb.gvec,
                 HESSIAN_STEP_RAD / pb.lengths[0], out)
    return 0.5 * (out + out.T)


@njit(cache=True)
def _near_field(sdf, origin, inv_h, X, hull, gap, phi, grad):
    """Signed distance and gradient at nodes 1.. of X where within ``gap`` of the hull
    (phi = +inf elsewhere)."""
    for j in range(1, X.shape[0]):
        v, g0, g1, g2 = _kernel._sdf_lookup(sdf, origin, inv_h, X[j, 0], X[j, 1], X[j, 2],
                                            hull[j] + gap)
        phi[j] = v
        grad[j, 0] = g0
        grad[j, 1] = g1
        grad[j, 2] = g2


def _contact_candidates(X: np.ndarray, pb, obstacles, s: int = 0
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Nodes of strand ``s`` within CONTACT_GAP_M of an obstacle's surface (its hull), with
    outward normals."""
    nodes, normals = [], []
    for ob in obstacles:
        if isinstance(ob, SphereObstacle):
            v = X[1:] - np.asarray(ob.center_m)
            d = np.linalg.norm(v, axis=1)
            near = np.nonzero(d - ob.radius_m < CONTACT_GAP_M)[0]
            nodes.append(near + 1)
            normals.append(v[near] / np.maximum(d[near, None], 1e-12))
        elif isinstance(ob, SignedDistanceObstacle):
            phi = np.full(len(X), np.inf)
            grad = np.zeros((len(X), 3))
            _near_field(pb.sdf, pb.sdf_origin, pb.sdf_inv_h, X, pb.hull[s], CONTACT_GAP_M, phi,
                        grad)
            hull = np.zeros((len(X), 3))  # the hull each node meets (an envelope's layer)
            _kernel.hulls_at(pb.sdf_origin, pb.hull[s], np.full(len(X), pb.hull[s][0]), X, hull)
            grad[:, 1:] -= hull[:, 1:]  # the push: along the gradient of phi - hull
            gn = np.linalg.norm(grad, axis=1)
            near = np.nonzero(np.isfinite(phi) & (phi - hull[:, 0] < CONTACT_GAP_M)
                              & (gn > 1e-9))[0]
            nodes.append(near)
            normals.append(grad[near] / gn[near, None])
    if not nodes:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 3))
    return (np.concatenate(nodes).astype(np.int64),
            np.concatenate(normals).astype(np.float64).reshape(-1, 3))


def _hold(q, pb, s, obstacles):
    """Inverse statics of strand ``s`` of a prepared batch at curvatures q (N, 3): (q0, the
    gravity force G (N, 3), contact nodes, normals, pushes, push columns B (3N, c), diag of
    l K (3N,))."""
    n_el = q.shape[0]
    l = float(pb.lengths[s])
    kflat = np.tile(l * pb.kdiag[s], n_el)  # diag of l K, element-major
    X, R, DH, AM, g = chain_sweep(q, l, pb.R0[s], pb.roots[s], mass=pb.mass[s], gvec=pb.gvec,
                                  want_grad=True)
    gflat = g.reshape(-1)
    nodes, normals = _contact_candidates(X, pb, obstacles, s)
    lam = np.zeros(len(nodes))
    cols = np.zeros((gflat.size, len(nodes)))
    if len(nodes):
        # a unit push n at node j: its potential's gradient is -J_j^T n (J = dx/dq)
        J = node_jacobian(X, R, DH, AM).reshape(n_el + 1, 3, 3 * n_el)
        cols = np.einsum("cai,ca->ic", J[nodes], normals)
        isq = 1.0 / np.sqrt(kflat)
        with single_blas():
            lam, _ = nnls(cols * isq[:, None], gflat * isq)
    total = gflat - cols @ lam  # gravity plus the pushes, as generalised forces
    return q + (total / kflat).reshape(n_el, 3), g, nodes, normals, lam, cols, kflat


def _stiffness_factor(hg: np.ndarray, kflat: np.ndarray, constraints: np.ndarray | None):
    """(min eigenvalue of K^-1/2 (K + Hg) K^-1/2, smallest stable stiffness factor), on the
    motions that keep the rows of ``constraints`` (pushing contacts) at zero."""
    isq = 1.0 / np.sqrt(kflat)
    a = hg * isq[:, None] * isq[None, :]
    if constraints is not None and len(constraints):
        c = constraints * isq[None, :]
        z = scipy.linalg.null_space(c)
        if z.shape[1] == 0:
            return 1.0, 0.0
        a = z.T @ a @ z
    lam = float(scipy.linalg.eigh(0.5 * (a + a.T), eigvals_only=True, subset_by_index=[0, 0])[0])
    return 1.0 + lam, max(0.0, -lam)


def inverse_rest_curvature(params: StrandParams, root, direction, curvatures, normal=None, *,
                           gravity=(0.0, -9.81, 0.0), obstacles=(),
                           check_stability: bool = True) -> InverseResult:
    """Rest curvatures q0 that make the shape with curvatures q* (N, 3) an equilibrium.

    Parameters
    ----------
    params : StrandParams
        Length, stiffness, density (its rest curvature is ignored: it is what is computed).
    root, direction, normal : (3,) arrays
        Root (m), clamp direction and curl normal (material d1 at the root), as for
        :func:`photohair.strand.solve_statics`.
    curvatures : (N, 3) array
        The target shape q*, 1/m (e.g. from :func:`photohair.strand.shape.fit_curve`).
    obstacles : sequence
        Obstacles whose surface may push the nodes lying on it (frictionless, >= 0; the
        pushes are chosen by NNLS to make the rest shape least extreme).
    check_stability : bool
        Compute the Hessian check (else min_eigenvalue and stiffness_factor are nan).
    """
    q, pb = _one(params, root, direction, normal, curvatures, gravity, obstacles)
    q0, g, nodes, normals, lam, cols, kflat = _hold(q, pb, 0, obstacles)
    min_eig, factor = math.nan, math.nan
    if check_stability:
        hg = gravity_hessian(params, root, direction, q, normal, gravity=gravity)
        active = cols[:, lam > 1e-12 * max(1.0, float(np.abs(lam).max(initial=0.0)))].T
        with single_blas():  # a 3N x 3N problem: threads only cost
            min_eig, factor = _stiffness_factor(hg, kflat, active)
    return InverseResult(rest_curvature=q0, curvatures=q.copy(), gravity_force=g,
                         contact_nodes=nodes, contact_forces_n=lam, contact_normals=normals,
                         min_eigenvalue=min_eig, stiffness_factor=factor)


@njit(cache=True)
def _gravity_forces(q, lengths, R0, roots, mass, gvec, out):
    """dE_g/dq (S, N, 3) of S strands at curvatures q (S, N, 3): one sweep each."""
    n_el = q.shape[1]
    X = np.zeros((n_el + 1, 3))
    R = np.zeros((n_el + 1, 3, 3))
    DH = np.zeros((n_el, 3, 3))
    AM = np.zeros((n_el, 3, 3))
    for s in range(q.shape[0]):
        _gravity_grad(q[s], lengths[s], R0[s], roots[s], mass[s], gvec, X, R, DH, AM, out[s])


def inverse_rest_curvatures(params, roots, directions, curvatures, normals=None, *,
                            gravity=(0.0, -9.81, 0.0), obstacles=()) -> np.ndarray:
    """Rest curvatures (S, N, 3) that make the shapes ``curvatures`` (S, N, 3) equilibria of S
    strands: :func:`inverse_rest_curvature` without the stability check, for a batch (e.g. a
    head's guides holding blended shapes; their forward solve checks the result), in one
    prepared batch.  ``obstacles`` as for :func:`photohair.strand.solve_statics` (a
    SignedDistanceObstacle may carry one hull offset per strand); without them one compiled
    sweep does all strands.  Conventions as for solve_statics (``params``: S StrandParams)."""
    q = np.ascontiguousarray(curvatures, dtype=np.float64)
    if q.ndim != 3 or q.shape[2] != 3 or q.shape[1] < 2:
        raise ParameterError(f"curvatures must have shape (S, N, 3) with N >= 2, got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ParameterError("curvatures contain NaN or inf")
    pb = _prepare(params, roots, directions, normals, gravity, q.shape[1], obstacles)
    if pb.S != q.shape[0]:
        raise ParameterError(f"curvatures has {q.shape[0]} strands, params {pb.S}")
    if len(obstacles):
        return np.stack([_hold(q[s], pb, s, obstacles)[0] for s in range(pb.S)])
    g = np.zeros_like(q)
    _gravity_forces(q, pb.lengths, pb.R0, pb.roots, pb.mass, pb.gvec, g)
    return q + g / (pb.lengths[:, None, None] * pb.kdiag[:, None, :])
