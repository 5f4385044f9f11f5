"""Tip hooks: explain a stroke that hangs straight and curls only at its tip by a natural strand.

Not in the paper; see docs/sketch.md.  A curly hair of natural stiffness hangs straight under
its weight and keeps its curl only near the free end (Miller et al. 2014's "localised helix").
Drawn from the side, such a strand is a straight stroke ending in one hook: there are no
interior inflection points, so the paper's half-helix segments and its median-inflection
ellipticity map have nothing to measure, and the hook itself is often a 3D curl whose depth
the side view hides.  A tip hook is therefore read the way the paper reads every example, as
the most natural strand whose *look* matches, here by a batched search:

1. candidates: a grid of lengths (the drawn 2D length and up to ``max(LENGTH_FACTORS)`` times
   it, for depth hidden in the hook), natural curvatures (around the circle fitted to the drawn
   hook) and ellipticities, all at natural stiffness and density, solved in one batched
   ``solve_statics`` call (hanging in the same frame, against the same obstacles as the span fit);
2. each simulated strand is projected on the side view and compared with the drawn stroke by
   coarse descriptors (:func:`describe`): 2D arc length, the tip's offset from the root, the
   bounding box of the whole stroke and of its tip window, all relative to the drawn span.
   These survive the hand jitter and the smoothing that blur a hook's curvature;
3. a local stencil search around the best few candidates; the caller then fits the stiffness to
   the span (paper Section 2.4) from there and keeps this reading if it matches the drawing
   better than the circle-based one (:func:`score`, the same penalty on unnatural stiffness).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from photohair.sketch.helix import tip_curvature_per_m
from photohair.strand.params import NATURAL_DENSITY_KG_M3, NATURAL_YOUNG_MODULUS_PA, StrandParams

#: Coarse grid: factors of the drawn 2D length, and of the drawn hook's circle curvature
#: (log-spaced: the circle of a blurred or foreshortened hook is off by up to 2x either way).
LENGTH_FACTORS = (1.0, 1.1)
CURVATURE_FACTORS = tuple(float(x) for x in np.geomspace(0.5, 1.8, 6))
#: Ellipticities tried (the paper's range, 0 .. 0.3).
ELLIPTICITIES = (0.0, 0.15, 0.3)
#: Local refinement: the best REFINE_STARTS candidates, each with a 3 x 3 x 3 stencil of these
#: relative steps in length and curvature and absolute step in ellipticity, then once more
#: around the best at half the steps.  (A 3 x 8 x 4 coarse grid with 3 starts reads the round
#: trip no better, 86 / 90 over three jitter seeds either way, at 1.7x the solves.)
REFINE_STARTS = 2
REFINE_STEPS = (0.03, 0.06, 0.05)
#: Elements of the candidate strands (the chosen one is solved again finely by the span fit).
ELEMENTS = 20
#: Weight of the relative difference of the hook circles' curvatures in the mismatch (the
#: circle is blurred by jitter and smoothing, so it only breaks ties between the box terms).
CURVATURE_WEIGHT = 0.3
#: Samples per super-helix element of the projected candidates.
DENSE_PER_ELEMENT = 4


@dataclass(frozen=True)
class HookDescriptors:
    """Coarse side-view descriptors of a stroke (all in metres, side-view (u, v)).

    Attributes
    ----------
    arc_length_m : float
        2D arc length.
    tip_offset_m : ndarray, shape (2,)
        Tip minus root.
    extent_m : ndarray, shape (2,)
        Bounding-box size of the whole stroke.
    tip_extent_m : ndarray, shape (2,)
        Bounding-box size of the last ``window_m`` of arc length (the hook).
    tip_curvature_per_m : float
        Curvature of the circle fitted to that window, 1/m.
    """

    arc_length_m: float
    tip_offset_m: np.ndarray
    extent_m: np.ndarray
    tip_extent_m: np.ndarray
    tip_curvature_per_m: float


def describe(points_uv: np.ndarray, window_m: float) -> HookDescriptors:
    """Descriptors of a side-view polyline (n, 2), root first; ``window_m``: the hook's arc."""
    q = np.asarray(points_uv, dtype=np.float64)
    s = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))))
    keep = s >= s[-1] - window_m
    keep[-2:] = True
    return HookDescriptors(arc_length_m=float(s[-1]), tip_offset_m=q[-1] - q[0],
                           extent_m=np.ptp(q, axis=0), tip_extent_m=np.ptp(q[keep], axis=0),
                           tip_curvature_per_m=tip_curvature_per_m(q, window_m))


def mismatch(sim: HookDescriptors, drawn: HookDescriptors) -> float:
    """Dimensionless distance between two descriptor sets (0: identical).

    Relative arc-length error plus the tip-offset, extent and tip-extent differences divided by
    the drawn span (the root-tip distance).
    """
    span = max(float(np.linalg.norm(drawn.tip_offset_m)), 1e-9)
    return (abs(sim.arc_length_m / max(drawn.arc_length_m, 1e-12) - 1.0)
            + float(np.linalg.norm(sim.tip_offset_m - drawn.tip_offset_m)) / span
            + float(np.linalg.norm(sim.extent_m - drawn.extent_m)) / span
            + float(np.linalg.norm(sim.tip_extent_m - drawn.tip_extent_m)) / span
            + CURVATURE_WEIGHT * abs(sim.tip_curvature_per_m
                                     / max(drawn.tip_curvature_per_m, 1e-9) - 1.0))


def score(mismatch_value: float, params: StrandParams, penalty_per_log: float) -> float:
    """Mismatch plus the paper's linear penalty per e-fold of unnatural stiffness and density."""
    return (mismatch_value
            + penalty_per_log * abs(math.log(params.young_modulus_pa / NATURAL_YOUNG_MODULUS_PA))
            + penalty_per_log * abs(math.log(params.density_kg_m3 / NATURAL_DENSITY_KG_M3)))


@dataclass(frozen=True)
class HookGridFit:
    """Best natural-stiffness candidate of the tip-hook search.

    Attributes
    ----------
    params : StrandParams
        Length, curvature and ellipticity found (natural E and rho).
    mismatch : float
        Its :func:`mismatch` to the drawn stroke.
    solves : int
        Candidate strands solved.
    """

    params: StrandParams
    mismatch: float
    solves: int


def _solve_candidates(params, root, direction, normal, obstacles, drawn, window_m):
    from photohair.strand import helix_points, solve_statics  # imported on use

    s = len(params)
    res = solve_statics(params, np.repeat(root[None], s, 0), np.repeat(direction[None], s, 0),
                        np.repeat(normal[None], s, 0), elements=ELEMENTS,
                        obstacles=tuple(obstacles))
    dense = helix_points(res, per_element=DENSE_PER_ELEMENT)
    return np.array([mismatch(describe(dense[i][:, [2, 1]], window_m), drawn)
                     for i in range(s)])


def fit_hook_grid(stroke_uv: np.ndarray, window_m: float, length_m: float,
                  curvature_per_m: float, root_m, direction, normal,
                  obstacles=()) -> HookGridFit:
    """Search lengths, curvatures and ellipticities at natural stiffness for a drawn tip hook.

    Parameters
    ----------
    stroke_uv : ndarray, shape (n, 2)
        The prepared stroke, side-view metres, root first.
    window_m : float
        Arc length of the hook at the tip (``HelixFit.tip_window_m``).
    length_m, curvature_per_m : float
        The drawn 2D length and the drawn hook's circle curvature (the grid's centre).
    root_m, direction, normal : array_like, shape (3,)
        World root, clamp direction and curl normal of the simulated strands.
    obstacles : sequence, optional
        Contact terms, as for the span fit.

    Returns
    -------
    HookGridFit
    """
    root = np.asarray(root_m, dtype=np.float64)
    direction = np.asarray(direction, dtype=np.float64)
    normal = np.asarray(normal, dtype=np.float64)
    drawn = describe(stroke_uv, window_m)
    coarse = [StrandParams(length_m * a, curvature_per_m * b, e)
              for a in LENGTH_FACTORS for b in CURVATURE_FACTORS for e in ELLIPTICITIES]
    mis = _solve_candidates(coarse, root, direction, normal, obstacles, drawn, window_m)
    solves = len(coarse)
    starts = [coarse[i] for i in np.argsort(mis)[:REFINE_STARTS]]
    best, best_mis = coarse[int(np.argmin(mis))], float(np.min(mis))
    for scale in (1.0, 0.5):
        dl, dk, de = (scale * x for x in REFINE_STEPS)
        cands = []
        for p in starts:
            for a in (-dl, 0.0, dl):
                for b in (-dk, 0.0, dk):
                    for c in (-de, 0.0, de):
                        e = float(np.clip(p.ellipticity + c, 0.0, max(ELLIPTICITIES)))
                        q = StrandParams(p.length_m * (1 + a), p.curvature_per_m * (1 + b), e)
                        if q not in cands:
                            cands.append(q)
        m2 = _solve_candidates(cands, root, direction, normal, obstacles, drawn, window_m)
        solves += len(cands)
        j = int(np.argmin(m2))
        if m2[j] < best_mis:
            best, best_mis = cands[j], float(m2[j])
        starts = [best]
    return HookGridFit(params=best, mismatch=best_mis, solves=solves)
