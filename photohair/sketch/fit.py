"""Section 2.4: inferring ellipticity, stiffness and mass per unit volume.

Wither et al. (2007), Section 2.4.

*Ellipticity* comes from where the curls sit: the median interior inflection point's position
along the principal axis, as a fraction ``f`` of the stroke's extent, is mapped linearly from
``f = 0.5 -> e = 0.3`` (curls evenly spread, African hair) to ``f = 0.7 -> e = 0`` (curls only
toward the tip, European hair), clamped to [0, 0.3].

*Stiffness* is the only parameter found by optimisation: the span (root-tip distance) of a
simulated strand of the inferred length and curvature is matched to the drawn span.  The
simulated strand is rooted at the stroke's first point, embedded in the sagittal plane
``(u, v) -> (x, y, z) = (0, v, u)``, clamped along the stroke's initial direction, and hangs
under gravity -Y.  The span compared is the simulated strand's root-tip distance *projected
onto the side-view plane* (its y and z), because that is what the user saw and drew; the
x offset a helix takes is invisible in the side view.  The search runs over ``x = log E`` in
[E_MIN_PA, E_MAX_PA] and minimises ``|span_sim - span_drawn| / span_drawn + PENALTY |x - log
E_natural|``: the linear penalty makes the most natural stiffness win among near-equal spans.
A coarse sweep of ``COARSE_CANDIDATES`` stiffnesses is solved in one batched ``solve_statics``
call; where the span crosses the drawn value between two candidates, the crossing is first
guessed from a monotone (PCHIP) interpolant of the sweep, then refined by Illinois regula falsi
(a bracketing secant method) on single solves until the span matches to 0.5 %.

*Mass* is fitted when no stiffness matches the span within ``SPAN_TOLERANCE``: the curls drawn
are too big for any natural hair to hold up (paper Figure 4g).  The same search then runs over
the density, from the natural value down to ``DENSITY_MIN_FRACTION`` of it, at the stiffness
found; lighter hair holds bigger curls.  (In the statics only ``rho / E`` matters, so this
continues the stiffness search past its upper bound with E kept at a plausible value.)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from photohair.strand.statics import auto_elements
from photohair.strand.params import NATURAL_DENSITY_KG_M3, NATURAL_YOUNG_MODULUS_PA, StrandParams

#: Median inflection position (fraction of the extent) that maps to e = E_AT_EVEN / e = 0.
MEDIAN_EVEN_FRACTION = 0.5
MEDIAN_TIP_FRACTION = 0.7
#: Ellipticity of evenly distributed curls (paper: real hair 0 .. ~0.2, scale clamped to 0.3).
ELLIPTICITY_EVEN = 0.3
#: Stiffness search range, pascals.  Natural hair is 1.5-4 GPa; styling products stiffen curls
#: well beyond, the paper lets the fit set "much higher values than natural hair".
E_MIN_PA = 0.5e9
E_MAX_PA = 100e9
#: Lightest density the mass fit may use, as a fraction of natural hair's.
DENSITY_MIN_FRACTION = 1e-3
#: Candidates in the batched coarse sweep (log-spaced, the natural value added).
COARSE_CANDIDATES = 6
#: Elements of the strands solved during the search: spans agree with the solver's default
#: (30-60 elements) to ~0.3 % at half the cost; the chosen strand is solved again at full count.
SEARCH_ELEMENTS = 20
SEARCH_MAX_TURN_PER_ELEMENT_RAD = 1.0
#: Samples per super-helix element of the dense centreline (for measuring and drawing).
DENSE_PER_ELEMENT = 4
#: Penalty per e-fold away from the natural value, in units of relative span error: a stiffness
#: e times the natural one must improve the span match by 2% to be preferred (1% let nearly
#: straight long strokes, whose root bend costs a few % of span, fit 20x natural stiffness).
PENALTY_PER_LOG = 0.02
#: Relative span error accepted as a match; above it the mass fit is tried.
SPAN_TOLERANCE = 0.02
#: Relative span error at which the refinement stops, and its most single solves.
SPAN_MATCH = 0.005
MAX_REFINE_SOLVES = 5


@dataclass(frozen=True)
class SpanFit:
    """Result of the span matching (paper Section 2.4).

    Attributes
    ----------
    method : str
        ``"stiffness"``, ``"mass"`` or ``"none"`` (natural E and rho matched best).
    young_modulus_pa, density_kg_m3 : float
        Fitted values.
    span_drawn_m, span_simulated_m : float
        Drawn and simulated (side-view projected) root-tip distance, metres.
    relative_error : float
        ``|span_sim - span_drawn| / span_drawn``.
    solves : int
        Strands solved during the search.
    iterations : int
        Solver iterations of the chosen strand.
    converged : bool
        Whether the solver converged on the chosen strand.
    points_m : ndarray, shape (n, 3)
        The chosen simulated strand's nodes, metres, root first.
    dense_points_m : ndarray, shape (m, 3)
        The same strand sampled along its exact super-helix elements (``helix_points``).
    search_s : float
        Wall time of the search, seconds.
    final_s : float
        Wall time of the final solve at full resolution, seconds (0 if none was needed).
    """

    method: str
    young_modulus_pa: float
    density_kg_m3: float
    span_drawn_m: float
    span_simulated_m: float
    relative_error: float
    solves: int
    iterations: int
    converged: bool
    points_m: np.ndarray
    dense_points_m: np.ndarray
    search_s: float
    final_s: float


def infer_ellipticity(position_fraction: float | None) -> float:
    """Ellipticity from the median inflection position (fraction of the principal extent).

    Parameters
    ----------
    position_fraction : float or None
        Position of the median interior inflection point along the principal axis, 0 at the
        root end of the extent, 1 at the tip end.  None (no curls): 0.

    Returns
    -------
    float
        e in [0, ELLIPTICITY_EVEN].
    """
    if position_fraction is None or not math.isfinite(position_fraction):
        return 0.0
    t = (MEDIAN_TIP_FRACTION - position_fraction) / (MEDIAN_TIP_FRACTION - MEDIAN_EVEN_FRACTION)
    return float(np.clip(t, 0.0, 1.0) * ELLIPTICITY_EVEN)


def embed_side_view(uv) -> np.ndarray:
    """Side-view ``(u, v)`` (..., 2) -> world ``(0, v, u)`` (..., 3) in the sagittal plane."""
    uv = np.asarray(uv, dtype=np.float64)
    out = np.zeros(uv.shape[:-1] + (3,))
    out[..., 1] = uv[..., 1]
    out[..., 2] = uv[..., 0]
    return out


def projected_span_m(points_m: np.ndarray) -> np.ndarray:
    """Root-tip distance of strands (S, n, 3) projected on the side view (y, z), metres, (S,)."""
    d = points_m[:, -1, 1:] - points_m[:, 0, 1:]
    return np.linalg.norm(d, axis=-1)


class _SpanModel:
    """Solves strands that differ only in E or rho and records every evaluation."""

    def __init__(self, base: StrandParams, root, direction, normal, elements, obstacles=()):
        from photohair.strand import helix_points, solve_statics  # imported on use

        self.obstacles = tuple(obstacles)
        self._solve = solve_statics
        self._dense = lambda res: helix_points(res, per_element=DENSE_PER_ELEMENT)
        self.base = base
        self.root, self.direction, self.normal = root, direction, normal
        self.elements = elements
        self.solves = 0
        self.records: list[tuple[float, float, float, object, int]] = []  # E, rho, span, pts, it

    def spans(self, young: np.ndarray, density: np.ndarray) -> np.ndarray:
        young = np.atleast_1d(np.asarray(young, dtype=np.float64))
        density = np.broadcast_to(np.asarray(density, dtype=np.float64), young.shape)
        params = [self.base.replace(young_modulus_pa=float(e), density_kg_m3=float(r))
                  for e, r in zip(young, density)]
        s = len(params)
        res = self._solve(params, np.repeat(self.root[None], s, 0),
                          np.repeat(self.direction[None], s, 0),
                          np.repeat(self.normal[None], s, 0), elements=self.elements,
                          obstacles=self.obstacles)
        spans = projected_span_m(np.asarray(res.points))
        self.last_dense = self._dense(res)
        self.solves += s
        for i in range(s):
            self.records.append((float(young[i]), float(density[i]), float(spans[i]),
                                 (np.asarray(res.points[i]), bool(res.converged[i]),
                                  self.last_dense[i]),
                                 int(res.iterations[i])))
        return spans


def _search(model: _SpanModel, span_drawn: float, lo: float, hi: float, natural: float,
            make, field: int) -> int:
    """1-D penalised span search over log values in [lo, hi]; returns the best record index.

    ``make(x)`` maps a log value to the (young, density) pair to solve; ``field`` says which
    of the two is searched (0: young, 1: density).
    """
    start = len(model.records)
    xs = np.linspace(lo, hi, COARSE_CANDIDATES)
    xs = np.unique(np.append(xs, natural))
    pairs = [make(x) for x in xs]
    spans = model.spans(np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs]))
    err = spans - span_drawn
    score = np.abs(err) / span_drawn + PENALTY_PER_LOG * np.abs(xs - natural)
    # Refine at the sign change of the span error closest (in score) to the best candidate.
    crossings = np.nonzero(np.sign(err[:-1]) * np.sign(err[1:]) < 0)[0]
    best = int(np.argmin(score))
    # (no refinement when the best candidate already matches: e.g. a straight strand hanging
    # freely, whose span does not depend on E, keeps exactly the natural value)
    if len(crossings) and abs(err[best]) > SPAN_MATCH * span_drawn:
        j = crossings[np.argmin(np.abs(crossings + 0.5 - best))]

        def f(x):
            return float(model.spans(*map(np.atleast_1d, make(x)))[0]) - span_drawn

        # First guess: the root of a monotone (PCHIP) interpolant of the coarse spans, free of
        # solves; then Illinois regula falsi on single solves, stopped when the span matches to
        # SPAN_MATCH (it keeps a bracket, so it cannot leave [a, b]).
        a, b, fa, fb = xs[j], xs[j + 1], err[j], err[j + 1]
        order = np.argsort(xs)
        interp = PchipInterpolator(xs[order], err[order])
        try:
            x1 = brentq(lambda x: float(interp(x)), a, b, xtol=1e-4)
        except ValueError:
            x1 = a + (b - a) * fa / (fa - fb)
        f1 = f(x1)
        side = 0
        for _ in range(MAX_REFINE_SOLVES - 1):
            if abs(f1) <= SPAN_MATCH * span_drawn:
                break
            if np.sign(f1) == np.sign(fa):
                a, fa = x1, f1
                if side == -1:
                    fb *= 0.5  # Illinois: halve the stale end's value
                side = -1
            else:
                b, fb = x1, f1
                if side == 1:
                    fa *= 0.5
                side = 1
            x1 = a + (b - a) * fa / (fa - fb)
            f1 = f(x1)
    recs = model.records[start:]
    xr = np.array([math.log(r[field]) for r in recs])
    sr = np.array([r[2] for r in recs])
    total = np.abs(sr - span_drawn) / span_drawn + PENALTY_PER_LOG * np.abs(xr - natural)
    return start + int(np.argmin(total))


def _make_young(x: float) -> tuple[float, float]:
    e = math.exp(x)
    if math.isclose(e, NATURAL_YOUNG_MODULUS_PA, rel_tol=1e-12):
        e = NATURAL_YOUNG_MODULUS_PA
    return e, NATURAL_DENSITY_KG_M3


def fit_span(base: StrandParams, root_m, direction, normal, span_drawn_m: float, *,
             elements: int | None = None, search_elements: int | None = SEARCH_ELEMENTS,
             fit_stiffness: bool = True, obstacles=()) -> SpanFit:
    """Fit stiffness (then, if needed, mass per unit volume) so the simulated span matches.

    Parameters
    ----------
    base : StrandParams
        Length, curvature and ellipticity already inferred; E and rho are overwritten.
    root_m, direction, normal : array_like, shape (3,)
        World root (metres), unit clamp direction and unit curl normal (perpendicular to it);
        see :func:`embed_side_view` for the side-view embedding.
    span_drawn_m : float
        Root-tip distance of the drawn stroke, metres.
    elements : int, optional
        Elements of the final simulated strand (the solver's default if None).
    search_elements : int, optional
        Elements of the strands solved during the search (None: as ``elements``).  Coarser
        strands halve the search time; the final strand is solved again at ``elements``.
    fit_stiffness : bool
        False: solve once at natural E and rho and report it as method ``"none"``.
    obstacles : sequence, optional
        Contact terms of the simulated strands (``photohair.strand`` obstacles): an example
        drawn on a head is fitted lying on that head, as it will hang.

    Returns
    -------
    SpanFit
    """
    t0 = time.perf_counter()
    root = np.asarray(root_m, dtype=np.float64)
    direction = np.asarray(direction, dtype=np.float64)
    normal = np.asarray(normal, dtype=np.float64)
    if search_elements is not None:  # never coarser than 1 rad of natural turn per element,
        # nor finer than the final strand (kinky strands would need 100+ elements otherwise)
        search_elements = max(int(search_elements),
                              math.ceil(base.curvature_per_m * base.length_m
                                        / SEARCH_MAX_TURN_PER_ELEMENT_RAD))
        search_elements = min(search_elements, int(elements) if elements is not None
                              else auto_elements([base]))
    model = _SpanModel(base, root, direction, normal,
                       elements if search_elements is None else search_elements, obstacles)
    nat_e = math.log(NATURAL_YOUNG_MODULUS_PA)
    if not fit_stiffness:
        model.spans(np.array([NATURAL_YOUNG_MODULUS_PA]), NATURAL_DENSITY_KG_M3)
        best, method = 0, "none"
    else:
        best = _search(model, span_drawn_m, math.log(E_MIN_PA), math.log(E_MAX_PA), nat_e,
                       _make_young, 0)
        method = "stiffness"
        err = abs(model.records[best][2] - span_drawn_m) / span_drawn_m
        if err > SPAN_TOLERANCE and model.records[best][2] > span_drawn_m:
            young = model.records[best][0]
            nat_r = math.log(NATURAL_DENSITY_KG_M3)

            def make_rho(x, _e=young):
                return _e, math.exp(x)

            best_r = _search(model, span_drawn_m, nat_r + math.log(DENSITY_MIN_FRACTION), nat_r,
                             nat_r, make_rho, 1)
            err_r = abs(model.records[best_r][2] - span_drawn_m) / span_drawn_m
            if err_r < err:
                best, method = best_r, "mass"
        if method == "stiffness" and math.isclose(model.records[best][0],
                                                  NATURAL_YOUNG_MODULUS_PA, rel_tol=1e-9):
            method = "none"  # the natural stiffness matched best: nothing was changed
    e_pa, rho, span, (pts, conv, dense), it = model.records[best]
    t1 = time.perf_counter()
    final_elements = auto_elements([base]) if elements is None else int(elements)
    if search_elements is not None and search_elements != final_elements:
        final = _SpanModel(base, root, direction, normal, elements, obstacles)
        final.spans(np.array([e_pa]), rho)
        _, _, span, (pts, conv, dense), it = final.records[0]
        model.solves += 1
    t2 = time.perf_counter()
    return SpanFit(method=method, young_modulus_pa=e_pa, density_kg_m3=rho,
                   span_drawn_m=float(span_drawn_m), span_simulated_m=span,
                   relative_error=abs(span - span_drawn_m) / span_drawn_m, solves=model.solves,
                   iterations=it, converged=conv, points_m=pts, dense_points_m=dense,
                   search_s=t1 - t0,
                   final_s=t2 - t1)
