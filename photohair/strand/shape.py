"""Super-helix curvatures of a given 3-D curve (the target shape of inverse statics).

A G1 piecewise helix through a clamped root: first "floating tangents" (Derouet-Jourdan,
Bertails-Descoubes & Thollot, CAGD 2013) in their simplest form, the material frames at the N+1
element ends from the curve's tangents (parallel-transported, so no twist is invented; the first
frame is the clamp, so the first element absorbs any difference between the clamp and the
curve), each element the helix rotating one frame into the next, ``q_k = log(R_k^T R_{k+1}) / l``;
then Gauss-Newton on the node positions (exact kinematic Jacobian of the super-helix chain) with
a weak pull toward that start, which removes the drift of the chords.

Units: SI (metres, 1/m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from threadpoolctl import ThreadpoolController

from photohair.errors import ParameterError
from photohair.strand import _kernel

#: Gauss-Newton rounds and the relative cost change that ends them.
GN_ROUNDS = 12
GN_RTOL = 1e-6
#: Weight of the pull toward the floating-tangent start, per element, in metres of position
#: per 1/m of curvature, times the element length squared.
PRIOR_WEIGHT = 0.05


@dataclass(frozen=True)
class CurveFit:
    """Super-helix curvatures fitted to a 3-D curve.

    Attributes
    ----------
    curvatures : (N, 3) ndarray
        (k1, k2, tau) per element, 1/m.
    length_m : float
        Arc length of the curve (= of the strand), metres.
    points_m : (N + 1, 3) ndarray
        The fitted strand's nodes, metres.
    frames : (N + 1, 3, 3) ndarray
        Its material frames at the nodes (columns d1, d2, d3).
    rms_error_m, max_error_m : float
        Node distance to the curve at the same arc length, metres.
    """

    curvatures: np.ndarray
    length_m: float
    points_m: np.ndarray
    frames: np.ndarray
    rms_error_m: float
    max_error_m: float


def _so3_log(Rm: np.ndarray) -> np.ndarray:
    """Rotation vectors (k, 3) of rotation matrices (k, 3, 3)."""
    tr = np.clip((np.trace(Rm, axis1=1, axis2=2) - 1.0) * 0.5, -1.0, 1.0)
    th = np.arccos(tr)
    v = np.stack([Rm[:, 2, 1] - Rm[:, 1, 2], Rm[:, 0, 2] - Rm[:, 2, 0],
                  Rm[:, 1, 0] - Rm[:, 0, 1]], axis=1)
    s = np.sin(th)
    small = s < 1e-6
    fac = np.where(small, 0.5 + th * th / 12.0, th / (2.0 * np.where(small, 1.0, s)))
    out = v * fac[:, None]
    near_pi = (th > np.pi - 1e-3)
    if np.any(near_pi):  # axis from the symmetric part
        for i in np.nonzero(near_pi)[0]:
            w, vec = np.linalg.eigh(0.5 * (Rm[i] + Rm[i].T))
            axis = vec[:, -1]
            if axis @ v[i] < 0:
                axis = -axis
            out[i] = axis * th[i]
    return out


def _resample(points: np.ndarray, s_new: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(d)])
    return np.stack([np.interp(s_new, s, points[:, a]) for a in range(3)], axis=1)


def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _transport(d1: np.ndarray, t_old: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    """Parallel transport of the unit vector d1 (normal to t_old) to be normal to t_new."""
    c = _cross(t_old, t_new)
    s = math.sqrt(float(c @ c))
    cos = float(np.clip(t_old @ t_new, -1.0, 1.0))
    if s < 1e-12:
        out = d1 - (d1 @ t_new) * t_new
    else:
        k = c / s
        out = d1 * cos + _cross(k, d1) * s + k * (k @ d1) * (1.0 - cos)
    return out / math.sqrt(float(out @ out))


def chain_sweep(q: np.ndarray, l: float, R0: np.ndarray, x0: np.ndarray, *, mass=None,
                gvec=None, sdf=None, sdf_origin=None, sdf_inv_h: float = 1.0, hull=None,
                kpen: float = 0.0, spheres=None, want_grad: bool = False):
    """One pass along the super-helix chain at curvatures ``q`` (N, 3), elastic part off: the
    frames propagated from the clamp R0 at x0 (``_kernel.strand_energy_grad``).  Returns nodes
    X (N+1, 3), frames R (N+1, 3, 3), dh/dq DH (N, 3, 3), A (N, 3, 3) and, with
    ``want_grad``, the generalised force dE_ext/dq (N, 3) of the node masses ``mass`` (N+1,)
    under ``gvec`` plus the penalty contacts (else zeros)."""
    q = np.ascontiguousarray(q, dtype=np.float64)
    n = q.shape[0]
    X = np.zeros((n + 1, 3))
    R = np.zeros((n + 1, 3, 3))
    DH = np.zeros((n, 3, 3))
    AM = np.zeros((n, 3, 3))
    grad = np.zeros((n, 3))
    _kernel.strand_energy_grad(
        q, q, np.zeros(3), float(l), R0, x0, np.zeros(n + 1) if mass is None else mass,
        np.zeros(3) if gvec is None else gvec, _NO_SDF if sdf is None else sdf,
        np.zeros(3) if sdf_origin is None else sdf_origin, float(sdf_inv_h),
        np.zeros(n + 1) if hull is None else hull, float(kpen),
        np.zeros((0, 4)) if spheres is None else spheres, X, R, DH, AM, grad, bool(want_grad))
    return X, R, DH, AM, grad


def chain(q: np.ndarray, l: float, R0: np.ndarray, x0: np.ndarray):
    """Nodes X (N+1, 3), frames R (N+1, 3, 3), dh/dq DH (N, 3, 3), A (N, 3, 3) of a chain."""
    return chain_sweep(q, l, R0, x0)[:4]


#: No distance field: read-only like a DistanceField's values (numba types read-only arrays
#: separately, so the kernel is compiled once for both).
_NO_SDF = np.zeros((1, 1, 1))
_NO_SDF.flags.writeable = False
_BLAS = None


def single_blas():
    """Context with one BLAS thread (the small dense solves here lose to threading on a busy
    machine); the library scan is done once."""
    global _BLAS
    if _BLAS is None:
        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


@njit(cache=True)
def _jacobian(X, R, DH, AM, out):
    n = DH.shape[0]
    for k in range(n):
        T = R[k] @ DH[k]
        W = R[k + 1] @ AM[k].T
        for j in range(k + 1, n + 1):
            v0 = X[j, 0] - X[k + 1, 0]
            v1 = X[j, 1] - X[k + 1, 1]
            v2 = X[j, 2] - X[k + 1, 2]
            for c in range(3):
                w0 = W[0, c]
                w1 = W[1, c]
                w2 = W[2, c]
                out[3 * j, 3 * k + c] = T[0, c] + w1 * v2 - w2 * v1
                out[3 * j + 1, 3 * k + c] = T[1, c] + w2 * v0 - w0 * v2
                out[3 * j + 2, 3 * k + c] = T[2, c] + w0 * v1 - w1 * v0


def node_jacobian(X, R, DH, AM) -> np.ndarray:
    """d x_j / d q_k as a (3 (N+1), 3 N) matrix (rows node-major x, y, z; columns element-major).

    A change dq of element k moves node k+1 by R_k DH_k dq and turns everything beyond it by the
    spatial rotation vector R_{k+1} A_k^T dq about node k+1 (see ``_kernel``)."""
    n = DH.shape[0]
    out = np.zeros((3 * (n + 1), 3 * n))
    _jacobian(X, R, DH, AM, out)
    return out


def fit_curve(points_m, direction, normal, elements: int) -> CurveFit:
    """Super-helix curvatures (N, 3) of a strand clamped at ``points_m[0]`` along ``direction``
    (material d1 = ``normal`` there) that follows the 3-D polyline ``points_m`` (n, 3).

    Raises
    ------
    ParameterError
        Bad shapes, fewer than 2 distinct points, or a normal parallel to the direction.
    """
    pts = np.asarray(points_m, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2 or not np.all(np.isfinite(pts)):
        raise ParameterError(f"points_m must be (n >= 2, 3) finite, got {pts.shape}")
    n_el = int(elements)
    if n_el < 2:
        raise ParameterError(f"elements must be >= 2, got {elements!r}")
    d3 = np.asarray(direction, dtype=np.float64)
    d3 = d3 / np.linalg.norm(d3)
    d1 = np.asarray(normal, dtype=np.float64)
    d1 = d1 - (d1 @ d3) * d3
    if np.linalg.norm(d1) < 1e-9:
        raise ParameterError("normal is parallel to direction")
    d1 /= np.linalg.norm(d1)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    length = float(seg.sum())
    if length <= 0:
        raise ParameterError("points_m has zero length")
    l = length / n_el
    s_nodes = np.arange(n_el + 1) * l
    target = _resample(pts, s_nodes)
    # tangents at the nodes from a finer resampling (central differences)
    fine = _resample(pts, np.linspace(0.0, length, 8 * n_el + 1))
    tf = np.gradient(fine, axis=0)
    tf /= np.linalg.norm(tf, axis=1, keepdims=True)
    t_nodes = tf[::8]
    frames = np.zeros((n_el + 1, 3, 3))
    frames[0] = np.stack([d1, np.cross(d3, d1), d3], axis=1)
    cur_d1, cur_t = d1, d3
    for k in range(1, n_el + 1):
        t = t_nodes[k]
        cur_d1 = _transport(cur_d1, cur_t, t)
        cur_t = t
        frames[k] = np.stack([cur_d1, _cross(t, cur_d1), t], axis=1)
    rel = np.einsum("kba,kbc->kac", frames[:-1], frames[1:])  # R_k^T R_{k+1}
    q_init = _so3_log(rel) / l
    q = q_init.copy()
    R0 = np.ascontiguousarray(frames[0])
    x0 = np.ascontiguousarray(pts[0])
    mu = PRIOR_WEIGHT * l * l
    with single_blas():  # small dense solves: threads only cost
        q = _gauss_newton(q, q_init, l, R0, x0, target, mu)
    X, R = chain(q, l, R0, x0)[:2]
    err = np.linalg.norm(X - target, axis=1)
    return CurveFit(curvatures=q, length_m=length, points_m=X, frames=R,
                    rms_error_m=float(np.sqrt(np.mean(err ** 2))), max_error_m=float(err.max()))


def _gauss_newton(q, q_init, l, R0, x0, target, mu):
    """Levenberg-damped Gauss-Newton on the node positions with a pull toward ``q_init``."""
    n_el = q.shape[0]

    def cost(qq):
        X = chain(qq, l, R0, x0)[0]
        r = (X[1:] - target[1:]).ravel()
        p = mu * (qq - q_init).ravel()
        return float(r @ r + p @ p)

    c = cost(q)
    damp = 1e-6
    for _ in range(GN_ROUNDS):
        X, R, DH, AM = chain(q, l, R0, x0)
        J = node_jacobian(X, R, DH, AM)[3:]
        r = (X[1:] - target[1:]).ravel()
        p = (q - q_init).ravel()
        A = J.T @ J + mu * mu * np.eye(J.shape[1])
        b = J.T @ r + mu * mu * p
        improved = False
        for _ls in range(8):
            step = np.linalg.solve(A + damp * np.trace(A) / len(A) * np.eye(len(A)), -b)
            q_new = q + step.reshape(n_el, 3)
            c_new = cost(q_new)
            if c_new < c:
                improved = True
                damp = max(damp * 0.3, 1e-9)
                break
            damp *= 10.0
        if not improved:
            break
        rel_change = (c - c_new) / max(c, 1e-300)
        q, c = q_new, c_new
        if rel_change < GN_RTOL:
            break
    return q
