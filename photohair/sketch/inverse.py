"""The inverse step: the drawn shape as the strand's stable equilibrium (after Section 2).

The paper fits stiffness and mass so that a simulated strand has the drawn *span*.  Here the
stroke's 3-D reading (photohair.sketch.lift) is the target: its super-helix curvatures q* are
fitted (photohair.strand.shape), the rest curvature that makes it the equilibrium under gravity,
with the head's pushes where it lies on the head, follows in closed form
(photohair.strand.inverse), and the shape's stability is checked; when natural hair could not
hold it, the stiffness is raised by the factor it needs (the paper's "styling product").  The
strand is then solved forward from its natural shape with the solver's gravity ramp, and that
strand is what the user sees.

The paper's parameters (length, kappa0, e) stay the reading of the stroke.  A parametric fit
tells how far *natural* hair can follow the drawing: the equilibrium residual at q* of a rod with
constant rest curvature (0, kappa0, 0) and modulus E is linear in (E, E kappa0) (K is
proportional to E, the gravity force does not depend on it), a 2-unknown non-negative least
squares in the K^-1 norm; its normalised residual is 0 when such a rod holds the drawing.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls
from scipy.spatial import cKDTree

from photohair.polyline import resample_spacing
from photohair.sketch.lift import (CHAMFER_STEP_M, clamp_transition, curliness_by_quarter,
                                   side_view, target_curve)
from photohair.strand import SignedDistanceObstacle, helix_points, solve_statics
from photohair.strand.statics import helix_samples
from photohair.strand.inverse import inverse_rest_curvature
from photohair.strand.params import NATURAL_YOUNG_MODULUS_PA, StrandParams, clip_profile
from photohair.strand.shape import fit_curve, single_blas

#: Element count of the shape path: the fewest whose fitted chain follows the target within
#: FIT_TOLERANCE (side-view chamfer / L) and FIT_CURLINESS (curliness per quarter), tried from
#: about FIRST_TURN_RAD of turning per element up by FIT_GROWTH, in these bounds.  A
#: super-helix element is a helix: a drawn wave or curl needs a few per half turn, not the
#: dozens a polyline would (and the solve's cost grows faster than the element count).
MIN_SHAPE_ELEMENTS = 12
MAX_SHAPE_ELEMENTS = 120
FIRST_TURN_RAD = 1.0
FIT_TOLERANCE = 0.002
FIT_CURLINESS = 0.05
FIT_GROWTH = 1.4
#: Longest element, metres, free and against obstacles (the nodes carry the contacts: a strand
#: lying on the head with nodes 2 cm apart slides off it and needs stiffer hair to stay).
MAX_ELEMENT_LENGTH_M = 0.025
MAX_CONTACT_ELEMENT_LENGTH_M = 0.01
#: Margin on the minimal stiffness factor when the shape needs stiffer hair.
STIFFNESS_MARGIN = 1.25
#: Largest stiffness factor used (beyond it the shape is reported unstable as is).
MAX_STIFFNESS_FACTOR = 400.0
#: Side-view error (chamfer / L) of the forward solve above which the strand is stiffened
#: by REACH_STIFFENING and solved again, at most REACH_ATTEMPTS solves.
REACH_TOLERANCE = 0.004
REACH_STIFFENING = 4.0
REACH_ATTEMPTS = 5
#: Arc length over which the target bends from the clamp direction into the drawn curve
#: (at most a tenth of the strand), metres.
CLAMP_TRANSITION_M = 0.015
#: Largest rest curvature used, as a fraction of StrandParams' bound.
MAX_REST_FRACTION = 0.9
#: Samples per element of the dense strand.
DENSE_PER_ELEMENT = 4


@dataclass(frozen=True)
class ShapeFit:
    """Result of the inverse step for one stroke (see the module docstring)."""

    params: StrandParams
    points_m: np.ndarray
    dense_points_m: np.ndarray
    target_m: np.ndarray
    target_curvature: np.ndarray  # q* (N, 3): the drawn shape in the material frame, 1/m
    elements: int
    converged: bool
    iterations: int
    stable: bool
    stiffness_factor: float  # E used / E natural (1: natural hair holds and reaches the shape)
    min_eigenvalue: float    # stability at natural stiffness (nan when not checked)
    max_rest_change_per_m: float
    contact_nodes: int
    contact_force_n: float
    target_error_m: float
    shape_error: float
    parametric_curvature_per_m: float
    parametric_young_modulus_pa: float
    parametric_residual: float
    solve_s: float


def _turning(curve: np.ndarray) -> float:
    t = np.diff(curve, axis=0)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
    return float(np.sum(np.arccos(np.clip(np.sum(t[1:] * t[:-1], axis=1), -1.0, 1.0))))


def shape_elements(curve: np.ndarray, max_element_m: float = MAX_ELEMENT_LENGTH_M) -> int:
    """First element count tried for a target curve (n, 3): ~FIRST_TURN_RAD of turning each,
    none longer than ``max_element_m``, in [MIN_SHAPE_ELEMENTS, MAX_SHAPE_ELEMENTS]."""
    length = float(np.sum(np.linalg.norm(np.diff(curve, axis=0), axis=1)))
    n = max(math.ceil(_turning(curve) / FIRST_TURN_RAD), math.ceil(length / max_element_m))
    return int(np.clip(n, MIN_SHAPE_ELEMENTS, MAX_SHAPE_ELEMENTS))


class SideViewError:
    """The side-view error of strands against one target curve (n, 3), the target's half done
    once: :func:`photohair.sketch.lift.chamfer_over_length` (same densification, same value)
    and the curliness per quarter."""

    def __init__(self, curve: np.ndarray, length_m: float):
        self.length_m = float(length_m)
        self.ref = _densified(side_view(curve))
        self.tree = cKDTree(self.ref)
        self.curl = curliness_by_quarter(side_view(curve))

    def __call__(self, points_m: np.ndarray) -> tuple[float, float]:
        """(chamfer / L, largest curliness difference per quarter) of a strand (m, 3)."""
        uv = side_view(points_m)
        a = _densified(uv)
        d = 0.5 * (self.tree.query(a)[0].mean() + cKDTree(a).query(self.ref)[0].mean())
        return (float(d / self.length_m),
                float(np.abs(curliness_by_quarter(uv) - self.curl).max()))


def _densified(uv: np.ndarray) -> np.ndarray:
    return resample_spacing(uv, CHAMFER_STEP_M)


def chain_error(fit, curve, error: SideViewError | None = None) -> tuple[float, float]:
    """(side-view chamfer / L, largest curliness difference per quarter) of a fitted chain
    (photohair.strand.shape.CurveFit, sampled along its helices) against its target curve:
    what the user will see of the difference."""
    n = len(fit.curvatures)
    dense = helix_samples(fit.points_m[None], fit.frames[None], fit.curvatures[None],
                          np.array([fit.length_m / n]), DENSE_PER_ELEMENT)[0]
    return (error or SideViewError(curve, fit.length_m))(dense)


def fit_target(curve: np.ndarray, direction, normal, elements: int | None = None,
               max_element_m: float = MAX_ELEMENT_LENGTH_M, error: SideViewError | None = None):
    """Super-helix fit of a target curve (photohair.strand.shape.fit_curve) at ``elements``
    or, when None, at the fewest elements (none longer than ``max_element_m``) that follow it
    (FIT_TOLERANCE, FIT_CURLINESS)."""
    if elements is not None:
        return fit_curve(curve, direction, normal, int(elements))
    n = shape_elements(curve, max_element_m)
    while True:
        fit = fit_curve(curve, direction, normal, n)
        err, curl = chain_error(fit, curve, error)
        if (err <= FIT_TOLERANCE and curl <= FIT_CURLINESS) or n >= MAX_SHAPE_ELEMENTS:
            return fit
        n = min(MAX_SHAPE_ELEMENTS, math.ceil(n * FIT_GROWTH))


def parametric_fit(base: StrandParams, q: np.ndarray, gforce: np.ndarray):
    """(kappa0, E, normalised residual) of the constant-curvature rod closest to holding
    curvatures q (N, 3) under the generalised force ``gforce`` (N, 3), see the module
    docstring.  Bending only (the twist is the frame's choice).  Two readings of where the rest
    curvature points, the better kept: the paper's (0, kappa0) in the given material frame
    (exact for strands the solver made), or kappa0 along each element's own curvature (a drawn
    curve's frame is a choice).  With no load information (G ~ 0) E stays natural."""
    n_el = q.shape[0]
    l = base.length_m / n_el
    khat = l * np.array(base.stiffness_nm2)[:2] / base.young_modulus_pa  # l K / E, bending
    w = 1.0 / np.sqrt(khat)  # K^-1/2 weighting (up to the common E)
    kb = q[:, :2]
    rhs = -(gforce[:, :2] * w).ravel()
    gnorm = float(np.linalg.norm(rhs))
    mag = np.linalg.norm(kb, axis=1, keepdims=True)
    if gnorm < 1e-30:
        return float(np.median(mag)), NATURAL_YOUNG_MODULUS_PA, 0.0
    e2 = np.zeros((n_el, 2))
    e2[:, 1] = 1.0
    own = np.where(mag > 1e-9, kb / np.maximum(mag, 1e-300), 0.0)
    best = (0.0, NATURAL_YOUNG_MODULUS_PA, 1.0)
    col_e = (khat * kb * w).ravel()
    for u in (e2, own):
        # K (q - kappa0 u) + G = E khat q - (E kappa0) khat u + G = 0
        col_b = -(khat * u * w).ravel()
        with single_blas():
            (e_fit, b_fit), res = nnls(np.column_stack([col_e, col_b]), rhs)
        if e_fit > 0 and res / gnorm < best[2]:
            best = (float(b_fit / e_fit), float(e_fit), float(res / gnorm))
    return best


@dataclass(frozen=True)
class ShapeTarget:
    """The drawn shape a stroke asks for, before the inverse step: the 3-D target curve
    (n, 3) with its clamp transition, its side-view error measure, and its super-helix fit
    (photohair.strand.shape.CurveFit) at ``elements``."""

    curve: np.ndarray
    error: SideViewError
    fit: object

    @property
    def elements(self) -> int:
        return len(self.fit.curvatures)


def shape_target(m, root, direction, normal, *, obstacles=(), elements: int | None = None,
                 denoised_uv=None) -> ShapeTarget:
    """The target of a measured stroke ``m`` (photohair.sketch.StrokeMeasurement) fitted at
    ``elements`` (None: the fewest that follow it, :func:`fit_target`); ``root``,
    ``direction``, ``normal``: the clamp, as for solve_statics."""
    root = np.asarray(root, dtype=np.float64)
    depth_sign = 1.0 if root[0] > 1e-3 else -1.0
    curve = target_curve(m, root, depth_sign=depth_sign, denoised_uv=denoised_uv,
                         obstacles=obstacles)
    total = float(np.sum(np.linalg.norm(np.diff(curve, axis=0), axis=1)))
    curve = clamp_transition(curve, direction, min(CLAMP_TRANSITION_M, 0.1 * total))
    error = SideViewError(curve, np.sum(np.linalg.norm(np.diff(curve, axis=0), axis=1)))
    fit = fit_target(curve, direction, normal, elements,
                     MAX_CONTACT_ELEMENT_LENGTH_M if len(obstacles) else MAX_ELEMENT_LENGTH_M,
                     error)
    return ShapeTarget(curve, error, fit)


def fit_shape(m, base: StrandParams, root, direction, normal, *, obstacles=(),
              elements: int | None = None, gravity=(0.0, -9.81, 0.0),
              denoised_uv=None, target: ShapeTarget | None = None) -> ShapeFit:
    """The inverse step for a measured stroke ``m`` (photohair.sketch.StrokeMeasurement).

    ``base`` holds the paper's reading (kappa0, e) and the material; its length is replaced by
    the target's.  ``root``, ``direction``, ``normal``: the clamp, as for solve_statics.
    ``target``: the :func:`shape_target` of these same inputs, if already made (at
    ``elements`` or at its own count; refitted at ``elements`` if that differs).
    """
    t0 = time.perf_counter()
    root = np.asarray(root, dtype=np.float64)
    if target is None:
        target = shape_target(m, root, direction, normal, obstacles=obstacles,
                              elements=elements, denoised_uv=denoised_uv)
    elif elements is not None and target.elements != int(elements):
        target = ShapeTarget(target.curve, target.error,
                             fit_target(target.curve, direction, normal, elements))
    curve, error, fit = target.curve, target.error, target.fit
    n_el = len(fit.curvatures)
    params = base.replace(length_m=fit.length_m, rest_curvature=None)
    e_nat = params.young_modulus_pa
    inv = inverse_rest_curvature(params, root, direction, fit.curvatures, normal,
                                 gravity=gravity, obstacles=obstacles)
    k_fit, e_fit, resid = parametric_fit(params, fit.curvatures, inv.gravity_force)
    min_eig = inv.min_eigenvalue
    scale = 1.0
    if inv.stiffness_factor > 1.0:  # natural hair cannot hold it: the least stiffer hair
        scale = min(STIFFNESS_MARGIN * inv.stiffness_factor, MAX_STIFFNESS_FACTOR)
    t1 = time.perf_counter()
    best = None
    # q0 - q* = (l K)^-1 (G - B lambda) and the pushes lambda minimise a K^-1-weighted norm,
    # so a stiffness factor a leaves lambda as it is and divides q0 - q* by a
    change = inv.rest_curvature - fit.curvatures
    # the head's pushes counted on above, carried by the solve's hull penalty at a small depth
    held = [dataclasses.replace(ob, min_stiffness_n_m=inv.hull_stiffness_n_m)
            if isinstance(ob, SignedDistanceObstacle) else ob for ob in obstacles]
    for attempt in range(REACH_ATTEMPTS):
        trial = params.replace(young_modulus_pa=e_nat * scale)
        trial = trial.replace(rest_curvature=clip_profile(fit.curvatures + change / scale,
                                                          MAX_REST_FRACTION))
        res = solve_statics(trial, root[None], np.asarray(direction)[None],
                            np.asarray(normal)[None], elements=n_el, obstacles=held,
                            gravity=gravity)
        dense = helix_points(res, per_element=DENSE_PER_ELEMENT)[0]
        err = error(dense)[0]
        if best is None or err < best[0]:
            best = (err, trial, res, dense, inv, scale)
        if err <= REACH_TOLERANCE or scale >= MAX_STIFFNESS_FACTOR:
            break
        # grown from its natural shape under gravity, the strand settled on another
        # equilibrium (long heavy curls do): stiffer hair follows the drawing
        scale = min(scale * REACH_STIFFENING, MAX_STIFFNESS_FACTOR)
    err, params, res, dense, inv, scale = best
    return ShapeFit(params=params, points_m=res.points[0], dense_points_m=dense, target_m=curve,
                    target_curvature=fit.curvatures,
                    elements=n_el, converged=bool(res.converged[0]),
                    iterations=int(res.iterations[0]), stable=bool(res.stable[0]),
                    stiffness_factor=float(scale), min_eigenvalue=float(min_eig),
                    max_rest_change_per_m=inv.max_rest_change_per_m / scale,
                    contact_nodes=int(np.count_nonzero(inv.contact_forces_n > 0)),
                    contact_force_n=float(inv.contact_forces_n.sum()),
                    target_error_m=fit.max_error_m, shape_error=err,
                    parametric_curvature_per_m=k_fit, parametric_young_modulus_pa=e_fit,
                    parametric_residual=resid, solve_s=time.perf_counter() - t1)
