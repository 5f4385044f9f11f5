"""Batched static equilibrium of hair strands (super-helices under gravity and contact).

The rest shape of each strand is a stable minimum of its elastic + gravitational (+ contact)
energy, reached from the natural shape the way a real fiber settles: gravity is ramped up from
zero in a few stages, each stage minimised from the previous one by per-strand L-BFGS with an
exact O(N) gradient (see ``_kernel``), a tiny seeded perturbation breaks symmetric set-ups (a
curl plane that contains gravity is a saddle), and a final Lanczos check of the Hessian confirms
a minimum (a saddle is left along its negative direction and minimised again).  Strands are
independent problems solved in parallel; the arithmetic is batched in a compiled kernel.
See docs/strand.md for the model, the equilibrium chosen and the accuracy checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

import photohair.strand._kernel as _kernel  # not via the package: its __init__ imports this module
from photohair.errors import ParameterError
from photohair.strand.obstacles import SignedDistanceObstacle, SphereObstacle
from photohair.strand.params import StrandParams
from photohair.strand.tie import anchor_rows

#: Relative curvature residual at which a strand counts as converged.
GRADIENT_TOL = 1e-7
#: Penetration scale (m) of the automatic penalty stiffness under the strand's own load (the
#: load estimate is pessimistic: strands lying on the head sink about 1 mm; stiffer
#: penalties condition the solve badly: 1 mm costs twice the iterations).
PENALTY_DEPTH_M = 3e-3
#: A strand with a node deeper than this inside the head (m) after its solve, past the
#: penalty's sag under the strand's load, is solved again from its clamp line.
TRAPPED_DEPTH_M = PENALTY_DEPTH_M
#: Fractions of the rest curvature of those solves' stages (the last is the strand's own).
CURVATURE_STAGES = (0.25, 0.5, 0.75, 1.0)
#: Below this many strands the serial kernel is faster than the threaded one.
PARALLEL_MIN_STRANDS = 4
MIN_ELEMENTS = 30
#: Default of SignedDistanceObstacle.ramp: the hull offset grows as ramp * arc length from
#: the root (the root sits on the skin);
#: below 1 a strand leaving along the normal is just clear of its hull, so the layers lift the
#: hair near the roots, which is what gives a head of hair its volume (Lee & Ko 2001).
HULL_RAMP = 0.8
#: Negative preconditioned curvature below which a shape counts as unstable.
STABILITY_TOL = 1e-6
MAX_ELEMENTS = 60
#: Largest natural turning angle (rad) of one element when the element count is automatic.
MAX_TURN_PER_ELEMENT = 0.6
#: Largest gravity magnitude accepted, m/s^2 (100 g).
MAX_GRAVITY_M_S2 = 1e3


@dataclass(frozen=True)
class StaticsResult:
    """Rest shapes of S strands.

    Attributes
    ----------
    points : (S, n, 3) float64
        Node positions in metres, root first; n = elements + 1.
    frames : (S, n, 3, 3) float64
        Material frame at each node, columns (d1, d2, d3); d3 is the tangent at the element
        start (at the last node: the tip tangent).
    converged : (S,) bool
        The gradient reached the tolerance (the shape is an equilibrium).
    energy : (S,) float64
        Total energy at the returned shape, joules (gravity potential relative to the root).
    iterations : (S,) int
        L-BFGS iterations summed over the gravity ramp.
    min_curvature : (S,) float64
        Smallest eigenvalue of the preconditioned Hessian (> 0: a minimum; nan: unchecked).
        The solver has already left a saddle it found (up to 3 times); a strand still negative
        here is an equilibrium the check could not confirm as stable (see ``stable``).
    curvatures : (S, elements, 3) float64
        The super-helix unknowns (k1, k2, tau) per element, 1/m.
    element_length_m : (S,) float64
        Arc length of one element, metres.
    """

    points: np.ndarray
    frames: np.ndarray
    converged: np.ndarray
    energy: np.ndarray
    iterations: np.ndarray
    min_curvature: np.ndarray
    curvatures: np.ndarray
    element_length_m: np.ndarray

    @property
    def stable(self) -> np.ndarray:
        """(S,) bool: converged and no negative curvature found (True where unchecked)."""
        return self.converged & ~(self.min_curvature < -STABILITY_TOL)

    @property
    def tips(self) -> np.ndarray:
        """(S, 3) tip positions."""
        return self.points[:, -1]


def _is_int(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _check_options(max_iterations, perturbation, tolerance, check_stability):
    """Validated (max_iterations, perturbation, tolerance) of :func:`solve_statics`."""
    if not _is_int(max_iterations) or not 1 <= max_iterations <= 1_000_000:
        raise ParameterError(f"max_iterations must be an integer in [1, 1000000], got "
                             f"{max_iterations!r}")
    if not isinstance(check_stability, (bool, np.bool_)):
        raise ParameterError(f"check_stability must be True or False, got {check_stability!r}")
    try:
        perturbation = float(perturbation)
    except (TypeError, ValueError):
        perturbation = float("nan")
    if not 0.0 <= perturbation <= 0.1:  # also refuses NaN
        raise ParameterError(f"perturbation must be a number in [0, 0.1], got {perturbation!r}")
    if tolerance is not None:
        try:
            tolerance = float(tolerance)
        except (TypeError, ValueError):
            tolerance = float("nan")
        if not 1e-14 <= tolerance <= 0.1:
            raise ParameterError(f"tolerance must be a number in [1e-14, 0.1], got "
                                 f"{tolerance!r}")
    return int(max_iterations), perturbation, tolerance


def _check_seeds(seed, count: int) -> np.ndarray:
    """(count,) int64 seeds from one int or ``count`` ints, each in [0, 2**63)."""
    values = seed if isinstance(seed, (list, tuple, np.ndarray)) else [seed]
    arr = np.asarray(values, dtype=object).reshape(-1)
    if arr.size not in (1, count) or not all(_is_int(v) and 0 <= v < 2 ** 63 for v in arr):
        raise ParameterError(f"seed must be an integer in [0, 2**63) or {count} of them, got "
                             f"{seed!r}"[:300])
    return np.broadcast_to(np.array([int(v) for v in arr], dtype=np.int64), (count,))


def _as_params(params) -> tuple[StrandParams, ...]:
    if isinstance(params, StrandParams):
        return (params,)
    out = tuple(params)
    for i, p in enumerate(out):
        if not isinstance(p, StrandParams):
            raise ParameterError(f"params[{i}] must be a StrandParams, got {type(p).__name__}")
    if not out:
        raise ParameterError("params is empty: give at least one StrandParams")
    return out


def _as_vectors(name: str, value, count: int, unit: bool) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 1:
        arr = np.broadcast_to(arr, (count, arr.shape[0]))
    if arr.shape != (count, 3):
        raise ParameterError(f"{name} must have shape ({count}, 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} contains NaN or inf")
    arr = np.array(arr)
    if unit:
        norm = np.linalg.norm(arr, axis=1)
        if np.any(norm < 1e-12):
            raise ParameterError(f"{name} has a zero vector (row {int(np.argmin(norm))})")
        arr /= norm[:, None]
    return arr


def default_normals(directions: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """Curl direction at the root when none is given: toward gravity, made perpendicular to
    the clamp direction (hair first bends down); any perpendicular when they are parallel."""
    g = np.asarray(gravity, dtype=np.float64)
    if np.linalg.norm(g) < 1e-12:
        g = np.array([0.0, -1.0, 0.0])
    g = np.broadcast_to(g / np.linalg.norm(g), directions.shape)
    n = g - np.sum(g * directions, axis=1, keepdims=True) * directions
    bad = np.linalg.norm(n, axis=1) < 1e-6
    if np.any(bad):
        alt = np.cross(directions[bad], [1.0, 0.0, 0.0])
        weak = np.linalg.norm(alt, axis=1) < 1e-6
        alt[weak] = np.cross(directions[bad][weak], [0.0, 0.0, 1.0])
        n[bad] = alt
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def auto_elements(params: Sequence[StrandParams]) -> int:
    """Element count: enough that no element turns by more than MAX_TURN_PER_ELEMENT in the
    natural shape, clipped to [MIN_ELEMENTS, MAX_ELEMENTS], and at least the rows of any
    rest-curvature profile (its resolution); strands that all carry profiles are solved at
    their resolution (the largest row count), which their shape model chose."""
    rows = [len(p.rest_curvature) for p in params if p.rest_curvature is not None]
    if len(rows) == len(params):
        return max(rows)
    turn = max(p.curvature_per_m * p.length_m for p in params if p.rest_curvature is None)
    n = int(np.clip(math.ceil(turn / MAX_TURN_PER_ELEMENT), MIN_ELEMENTS, MAX_ELEMENTS))
    return max([n, *rows])


def gravity_ramp(params: Sequence[StrandParams], gravity: np.ndarray) -> np.ndarray:
    """Gravity factors for the continuation: x4 per stage from about gamma = 1 up to 1."""
    g = float(np.linalg.norm(gravity))
    if g == 0.0:
        return np.array([1.0])
    gamma = max(p.gravity_parameter * g / 9.81 for p in params)
    stages = int(np.clip(math.ceil(math.log(max(gamma, 1.0), 4.0)), 1, 6))
    return 4.0 ** -np.arange(stages - 1, -1, -1, dtype=np.float64)


#: Placeholder grid when there is no head; read-only like a DistanceField's values, so the
#: kernel is compiled once for both cases (numba types read-only arrays separately).
_NO_SDF = np.zeros((1, 1, 1))
_NO_SDF.flags.writeable = False


@dataclass(frozen=True)
class _Problem:
    """Per-strand constants of one batch, as the kernel wants them."""

    S: int
    n_el: int
    plist: tuple
    gvec: np.ndarray
    lengths: np.ndarray
    kdiag: np.ndarray
    om0: np.ndarray
    mass: np.ndarray
    R0: np.ndarray
    roots: np.ndarray
    sdf: np.ndarray
    sdf_origin: np.ndarray
    sdf_inv_h: float
    hull: np.ndarray
    kpen: np.ndarray
    spheres: np.ndarray
    total_len: np.ndarray
    anchors: np.ndarray


def _prepare(params, roots, directions, normals, gravity, elements, obstacles,
             ties=None) -> _Problem:
    plist = _as_params(params)
    S = len(plist)
    roots = _as_vectors("roots", roots, S, unit=False)
    directions = _as_vectors("directions", directions, S, unit=True)
    try:
        gvec = np.asarray(gravity, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"gravity must be 3 finite numbers, got {gravity!r}") from None
    if gvec.shape != (3,) or not np.all(np.isfinite(gvec)):
        raise ParameterError(f"gravity must be 3 finite numbers, got {gravity!r}")
    if np.max(np.abs(gvec)) > MAX_GRAVITY_M_S2 or np.linalg.norm(gvec) > MAX_GRAVITY_M_S2:
        raise ParameterError(f"gravity must have a magnitude <= {MAX_GRAVITY_M_S2:g} m/s^2, "
                             f"got {float(np.linalg.norm(gvec)):.3g}")
    if normals is None:
        normals = default_normals(directions, gvec)
    else:
        normals = _as_vectors("normals", normals, S, unit=False)
        normals = normals - np.sum(normals * directions, axis=1, keepdims=True) * directions
        norm = np.linalg.norm(normals, axis=1)
        if np.any(norm < 1e-9):
            raise ParameterError(
                f"normals[{int(np.argmin(norm))}] is parallel to its direction; it must be "
                f"perpendicular to the clamped tangent")
        normals /= norm[:, None]
    if elements is not None and (isinstance(elements, bool)
                                 or not isinstance(elements, (int, np.integer))):
        raise ParameterError(f"elements must be an integer in [2, 1000], got {elements!r}")
    n_el = auto_elements(plist) if elements is None else int(elements)
    if n_el < 2 or n_el > 1000:
        raise ParameterError(f"elements must be in [2, 1000], got {elements!r}")

    # per-strand constants
    lengths = np.array([p.length_m for p in plist]) / n_el
    kdiag = np.array([p.stiffness_nm2 for p in plist])
    om0 = np.ascontiguousarray(np.stack([p.rest_profile(n_el) for p in plist]))  # (S, N, 3)
    k0max = np.max(np.linalg.norm(om0, axis=2), axis=1)  # (S,)
    lin_mass = np.array([p.density_kg_m3 * p.area_m2 for p in plist])  # kg/m
    mass = np.repeat((lin_mass * lengths)[:, None], n_el + 1, axis=1)
    mass[:, 0] = 0.0
    mass[:, -1] *= 0.5
    d1 = normals
    d3 = directions
    d2 = np.cross(d3, d1)
    R0 = np.ascontiguousarray(np.stack([d1, d2, d3], axis=2))  # columns d1, d2, d3

    # obstacles
    sdf = _NO_SDF
    sdf_origin = np.zeros(3)
    sdf_inv_h = 1.0
    offsets = np.zeros(S)
    ramped = None  # the hull's ramp (the obstacle's), HULL_RAMP without one
    spheres = []
    kpen_user = None
    kpen_floor = np.zeros(S)
    n_sdf = 0
    for ob in obstacles:
        if isinstance(ob, SignedDistanceObstacle):
            n_sdf += 1
            if n_sdf > 1:
                raise ParameterError("obstacles: at most one SignedDistanceObstacle")
            sdf, sdf_origin, sdf_inv_h = ob.values, ob.kernel_origin(), 1.0 / ob.spacing_m
            off = np.broadcast_to(np.asarray(ob.offset_m, dtype=np.float64), (S,))
            offsets = np.array(off)
            ramped = ob.ramped
            kpen_floor = np.broadcast_to(np.asarray(ob.min_stiffness_n_m, dtype=np.float64),
                                         (S,))
            kpen_user = ob.stiffness_n_m if ob.stiffness_n_m is not None else kpen_user
        elif isinstance(ob, SphereObstacle):
            spheres.append([*ob.center_m, ob.radius_m])
            kpen_user = ob.stiffness_n_m if ob.stiffness_n_m is not None else kpen_user
        else:
            raise ParameterError(
                f"obstacles: unsupported type {type(ob).__name__}; use "
                f"SignedDistanceObstacle or SphereObstacle")
    spheres = np.array(spheres, dtype=np.float64).reshape(-1, 4)
    s_nodes = np.arange(n_el + 1)[None, :] * lengths[:, None]
    hull = np.minimum(offsets[:, None], HULL_RAMP * s_nodes if ramped is None
                      else ramped(s_nodes))
    hull[:, 0] = offsets  # (the kernel reads a strand's layer offset there: _kernel.hull_at)
    total_len = lengths * n_el
    load = lin_mass * float(np.linalg.norm(gvec)) * total_len
    load += kdiag[:, 1] * (k0max + 1.0 / total_len) / total_len
    if kpen_user is not None:
        kpen = np.full(S, float(kpen_user))
    else:
        kpen = np.maximum(load / PENALTY_DEPTH_M, kpen_floor)
    anchors = anchor_rows(ties, S, n_el, load)

    return _Problem(S, n_el, plist, gvec, lengths, kdiag, om0, mass, R0, roots, sdf,
                    sdf_origin, sdf_inv_h, hull, kpen, spheres, total_len, anchors)


def solve_statics(params, roots, directions, normals=None, *, gravity=(0.0, -9.81, 0.0),
                  elements: int | None = None, obstacles=(), check_stability: bool = True,
                  max_iterations: int = 3000, seed: int = 0,
                  perturbation: float = 1e-6, tolerance: float | None = None,
                  ties=None, initial=None) -> StaticsResult:
    """Static rest shapes of S strands clamped at their roots.

    Parameters
    ----------
    params : StrandParams or sequence of S StrandParams
    roots : (S, 3) array
        Root positions, metres.
    directions : (S, 3) array
        Clamped unit tangent at each root (the scalp normal).
    normals : (S, 3) array, optional
        Unit vectors perpendicular to ``directions``: where the natural curl first turns the
        tangent (the material frame d1 at the root).  Default: toward gravity.
    gravity : (3,) array
        Gravity acceleration, m/s^2.
    elements : int, optional
        Super-helix elements per strand (default: 30-60, by curliness).
    obstacles : sequence of SignedDistanceObstacle / SphereObstacle
        Contact terms (at most one signed distance field, any number of spheres).
    check_stability : bool
        Run the final Lanczos check that each shape is a minimum.
    max_iterations : int
        L-BFGS iteration cap per gravity stage.
    seed : int or (S,) ints
        Seed of the symmetry-breaking perturbation (reproducible).  One int gives every
        strand the same perturbation (so the same parameters give the same shape, alone or in
        a batch); per-strand seeds give, e.g., curls of random handedness over a head.
    tolerance : float, optional
        Convergence tolerance: the estimated distance to the minimum (the preconditioned
        gradient), relative to the strand's load-independent curvature scale
        max(kappa0, 1/L) (default GRADIENT_TOL); a strand counts as converged only below it
        and after at least one accepted step.  1e-5 moves tips by about 0.2 mm on
        a full head and halves the iterations.
    perturbation : float
        Relative size of that perturbation of the natural curvatures (0: none, which keeps
        symmetric set-ups on their symmetric, possibly unstable, branch).
    ties : sequence of S (photohair.strand.tie.Tie or None), optional
        A tie per strand: one node (default the tip) held inside a ball, a bilateral
        constraint imposed as a penalty (a ponytail's guides; ``photohair.style.ponytail``).
    initial : (S, elements, 3) array, optional
        Curvatures (k1, k2, tau) to start from instead of the natural shape: a shape known to
        be close to an equilibrium, e.g. the target whose rest curvature inverse statics
        computed (photohair.strand.inverse).  The solve then starts there under full gravity
        (the gravity ramp is the continuation from the natural shape, not needed here), with
        the same perturbation, tolerance, at least one accepted step and the same stability
        check, so ``converged`` and ``stable`` mean what they mean from the natural shape: the
        result is a checked equilibrium, the one nearest the start.

    Returns
    -------
    StaticsResult
        A strand whose solve did not converge has ``converged[s] == False``; its shape is the
        last iterate and must not be used as a rest shape.
    """
    max_iterations, perturbation, tolerance = _check_options(
        max_iterations, perturbation, tolerance, check_stability)
    pb = _prepare(params, roots, directions, normals, gravity, elements, obstacles, ties)
    S, n_el, om0, total_len = pb.S, pb.n_el, pb.om0, pb.total_len
    # start: natural shape plus a tiny smooth perturbation (breaks symmetric saddles); a
    # function of arc length s / L and of the strand's seed only, so a strand gets the same
    # shape alone or in a batch and at any element count
    seeds = _check_seeds(seed, S)
    phases = np.array([np.random.default_rng(int(sd)).uniform(0, 2 * np.pi, 3) for sd in seeds])
    u = (np.arange(n_el) + 0.5) / n_el
    freq = np.array([2.0, 3.0, 5.0]) * np.pi
    wiggle = np.sin(u[None, :, None] * freq[None, None, :] + phases[:, None, :])
    kscale = np.maximum(np.max(np.linalg.norm(om0, axis=2), axis=1), 1.0 / total_len)
    start, ramp = om0, gravity_ramp(pb.plist, pb.gvec)
    if initial is not None:
        start = np.asarray(initial, dtype=np.float64)
        if start.shape != om0.shape:
            raise ParameterError(f"initial must have shape {om0.shape} (strands, elements, 3), "
                                 f"got {start.shape}")
        if not np.all(np.isfinite(start)):
            raise ParameterError("initial contains NaN or inf")
        ramp = np.ones(1)
    nudge = perturbation * kscale[:, None, None] * wiggle
    out = _run(pb, np.ascontiguousarray(start + nudge), pb.om0, ramp, tolerance,
               max_iterations, check_stability, seeds)
    if pb.sdf.shape[0] > 1:
        # a strand whose start passes through a thin part of the head (an eye socket's floor,
        # an ear) may settle across it: the penalty pushes each node toward its nearest
        # surface, the far side past the part's middle.  It is solved again from its clamp
        # line (outside the head), its rest curvature ramped in, and keeps the shallower
        # of the two equilibria
        depth = np.zeros(S)
        _kernel.deepest_inside(out[0], pb.sdf, pb.sdf_origin, pb.sdf_inv_h, depth)
        trapped = np.nonzero(depth > TRAPPED_DEPTH_M)[0]
        if len(trapped):
            again = _from_clamp_line(pb, trapped, nudge[trapped], tolerance, max_iterations,
                                     check_stability, seeds[trapped])
            redone = np.zeros(len(trapped))
            _kernel.deepest_inside(again[0], pb.sdf, pb.sdf_origin, pb.sdf_inv_h, redone)
            better = trapped[(redone < depth[trapped]) & again[4]]
            for field, new in zip(out, again):
                field[better] = new[np.searchsorted(trapped, better)]
    out_X, out_R, out_e, out_it, out_conv, out_min, out_om = out
    return StaticsResult(points=out_X, frames=out_R, converged=out_conv, energy=out_e,
                         iterations=out_it, min_curvature=out_min, curvatures=out_om,
                         element_length_m=pb.lengths)


def _run(pb: _Problem, om_init, om0, ramp, tolerance, max_iterations, check_stability, seeds,
         rows=None):
    """The kernel's solve of the strands ``rows`` (default all) of ``pb`` from ``om_init``
    with rest curvatures ``om0`` and gravity stages ``ramp``: (points, frames, energy,
    iterations, converged, min_curvature, curvatures)."""
    rows = np.arange(pb.S) if rows is None else rows
    S = len(rows)
    out = (np.zeros((S, pb.n_el + 1, 3)), np.zeros((S, pb.n_el + 1, 3, 3)), np.zeros(S),
           np.zeros(S, dtype=np.int64), np.zeros(S, dtype=np.bool_), np.zeros(S),
           np.zeros_like(om_init))
    solver = _kernel.solve_batch_parallel if S >= PARALLEL_MIN_STRANDS else _kernel.solve_batch_serial
    c = np.ascontiguousarray
    solver(c(om_init), c(om0), pb.kdiag[rows], pb.lengths[rows], c(pb.R0[rows]),
           c(pb.roots[rows]), c(pb.mass[rows]), pb.gvec, pb.sdf, pb.sdf_origin, pb.sdf_inv_h,
           c(pb.hull[rows]), pb.kpen[rows], pb.spheres, c(pb.anchors[rows]), ramp,
           GRADIENT_TOL if tolerance is None else tolerance, max_iterations,
           bool(check_stability), 24, np.ascontiguousarray(seeds % (2 ** 31 - 1)), *out)
    return out


def _from_clamp_line(pb: _Problem, rows, nudge, tolerance, max_iterations, check_stability,
                     seeds):
    """:func:`_run` of the strands ``rows`` from their clamp lines (straight, which leave the
    head), with their rest curvatures ramped in over CURVATURE_STAGES, gravity ramped in at
    the first; the iterations of every stage are counted."""
    om = nudge
    its = np.zeros(len(rows), dtype=np.int64)
    for k, f in enumerate(CURVATURE_STAGES):
        last = k == len(CURVATURE_STAGES) - 1
        ramp = gravity_ramp([pb.plist[i] for i in rows], pb.gvec) if k == 0 else np.ones(1)
        out = _run(pb, om, f * pb.om0[rows], ramp, tolerance, max_iterations,
                   check_stability and last, seeds, rows)
        its += out[3]
        om = out[6]
    out[3][:] = its
    return out


def strand_energies(params, roots, directions, curvatures, normals=None, *,
                    gravity=(0.0, -9.81, 0.0), obstacles=(),
                    ties=None) -> tuple[np.ndarray, np.ndarray]:
    """Energy (J) and node positions of S strands with given super-helix curvatures.

    ``curvatures`` is (S, N, 3), (k1, k2, tau) per element in 1/m (e.g.
    ``StaticsResult.curvatures``, perturbed).  Same conventions as :func:`solve_statics`.
    Returns ``(energy (S,), points (S, N + 1, 3))``.
    """
    om = np.ascontiguousarray(curvatures, dtype=np.float64)
    if om.ndim != 3 or om.shape[2] != 3:
        raise ParameterError(f"curvatures must have shape (S, N, 3), got {om.shape}")
    pb = _prepare(params, roots, directions, normals, gravity, om.shape[1], obstacles, ties)
    if om.shape[0] != pb.S:
        raise ParameterError(f"curvatures has {om.shape[0]} strands, params {pb.S}")
    energy = np.zeros(pb.S)
    points = np.zeros((pb.S, pb.n_el + 1, 3))
    R = np.zeros((pb.n_el + 1, 3, 3))
    DH = np.zeros((pb.n_el, 3, 3))
    AM = np.zeros((pb.n_el, 3, 3))
    grad = np.zeros((pb.n_el, 3))
    for s in range(pb.S):
        energy[s] = _kernel.strand_energy_grad(
            om[s], pb.om0[s], pb.kdiag[s], pb.lengths[s], pb.R0[s], pb.roots[s], pb.mass[s],
            pb.gvec, pb.sdf, pb.sdf_origin, pb.sdf_inv_h, pb.hull[s], pb.kpen[s], pb.spheres,
            points[s], R, DH, AM, grad, False, pb.anchors[s])
    return energy, points


def helix_points(result: StaticsResult, per_element: int = 4) -> np.ndarray:
    """Points along the exact super-helix centrelines, ``per_element`` per element.

    Within element k the centreline is the helix x_k + R_k A(sigma, Omega_k) e3 (see
    ``_kernel``); this samples it at sigma = l j / per_element, so that rendered curls are
    smooth without more elements.  Returns (S, N * per_element + 1, 3) metres, root first.
    """
    return helix_samples(result.points, result.frames, result.curvatures,
                         result.element_length_m, per_element)


def helix_samples(points, frames, curvatures, element_length_m, per_element: int = 4):
    """:func:`helix_points` of chains given as nodes (S, N+1, 3), frames (S, N+1, 3, 3),
    curvatures (S, N, 3) and element lengths (S,)."""
    om = np.asarray(curvatures)
    S, n_el, _ = om.shape
    lengths = np.asarray(element_length_m, dtype=np.float64).reshape(S)
    sig = lengths[:, None] * (np.arange(1, per_element + 1) / per_element)[None, :]  # (S, P)
    w2 = np.sum(om * om, axis=2)  # (S, N)
    w = np.sqrt(w2)
    th = w[:, :, None] * sig[:, None, :]  # (S, N, P)
    small = th < _kernel.SERIES_THETA
    ws = np.where(small, 1.0, w[:, :, None])
    with np.errstate(invalid="ignore", divide="ignore"):
        c1 = np.where(small, sig[:, None, :] ** 2 * (0.5 - th ** 2 / 24.0),
                      2.0 * np.sin(0.5 * th) ** 2 / ws ** 2)
        c2 = np.where(small, sig[:, None, :] ** 3 * (1.0 / 6.0 - th ** 2 / 120.0),
                      (th - np.sin(th)) / ws ** 3)
    # h = sigma e3 + c1 (om x e3) + c2 om x (om x e3)
    o0, o1, o2 = om[..., 0], om[..., 1], om[..., 2]
    u = np.stack([o1, -o0, np.zeros_like(o0)], axis=-1)  # om x e3
    wv = np.stack([o0 * o2, o1 * o2, o2 * o2 - w2], axis=-1)  # om x (om x e3)
    e3 = np.array([0.0, 0.0, 1.0])
    h = (sig[:, None, :, None] * e3 + c1[..., None] * u[:, :, None, :]
         + c2[..., None] * wv[:, :, None, :])  # (S, N, P, 3) in the element's start frame
    Rk = frames[:, :n_el]  # (S, N, 3, 3)
    pts = points[:, :n_el, None, :] + np.einsum("snab,snpb->snpa", Rk, h)
    out = np.concatenate([points[:, :1], pts.reshape(S, n_el * per_element, 3)], axis=1)
    return out

