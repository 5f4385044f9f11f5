"""The paper's strand model (Section 2.4): constant natural curvature, stiffness fitted to the span.

``Settings.strand_model == "paper"``: the stroke's reading (length, kappa0, e) is kept and the
Young's modulus (then the density) is searched so that a simulated strand hanging from the
clamp has the drawn span (photohair.sketch.fit).  A stroke that hangs straight and curls only at
its tip (a *tip hook*, not in the paper) gets kappa0 from a circle fitted at the tip of the
simulated strand, or from a grid search over natural strands (photohair.sketch.hook), whichever
looks more like the drawing.  The default ("shape") model replaces all of this by one inverse
step (photohair.sketch.inverse).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from photohair.sketch.fit import PENALTY_PER_LOG, SpanFit, fit_span
from photohair.sketch.helix import tip_curvature_per_m
from photohair.sketch.hook import describe, fit_hook_grid, mismatch, score
from photohair.strand.params import StrandParams

#: Rounds of the tip-hook circle correction, and the hook-curvature agreement that ends it.
HOOK_CORRECTION_ROUNDS = 3
HOOK_TOLERANCE = 0.03
#: Side-view mismatch (photohair.sketch.hook) below which the circle reading is kept without
#: the grid search (about 100-130 more solves): its box terms are then within a few % of the span.
HOOK_GOOD_MISMATCH = 0.05


@dataclass(frozen=True)
class PaperFit:
    """The paper model's strand: parameters, the span fit that solved it, how a tip hook was
    read ("" if none, "circle" or "grid") and its side-view mismatch, solves and final-solve
    seconds."""

    params: StrandParams
    fit: SpanFit
    hook_reading: str
    hook_mismatch: float | None
    solves: int
    final_s: float


def fit_paper(m, base: StrandParams, root, direction, normal, span_drawn: float, *,
              elements=None, obstacles=()) -> PaperFit:
    """The paper's inference for a measured stroke ``m`` (photohair.sketch.StrokeMeasurement):
    ``base`` (length, kappa0, e) with E and rho fitted to ``span_drawn`` (metres)."""
    fit = fit_span(base, root, direction, normal, span_drawn, elements=elements,
                   obstacles=obstacles)
    solves, final_s = fit.solves, fit.final_s
    hook_reading, hook_mis = "", None
    if m.helix.curvature_source == "tip_hook":
        fit, base, hook_reading, hook_mis, extra, extra_s = read_tip_hook(
            m, base, fit, root, direction, normal, span_drawn, elements, obstacles)
        solves += extra
        final_s += extra_s
    params = base.replace(young_modulus_pa=fit.young_modulus_pa,
                          density_kg_m3=fit.density_kg_m3)
    return PaperFit(params=params, fit=fit, hook_reading=hook_reading, hook_mismatch=hook_mis,
                    solves=solves, final_s=final_s)


def read_tip_hook(m, base: StrandParams, fit: SpanFit, root, direction, normal,
                  span_drawn: float, elements, obstacles):
    """The two readings of a tip hook; the one whose side view matches the drawing better.

    *Circle*: the circle fitted to a drawn hook averages a curvature that only reaches kappa0 at
    the free end, so a circle is fitted to the same arc length at the tip of the simulated
    strand and kappa0 rescaled until the two agree (the bias of the measurement cancels), each
    round a new span fit.  *Grid*: the most natural strand whose side view looks like the
    drawing, searched over length, kappa0 and e (photohair.sketch.hook), then the span fit.
    They are compared by :func:`photohair.sketch.hook.score` (descriptor mismatch plus the
    penalty on unnatural stiffness); the grid is skipped when the circle reading already
    matches to ``HOOK_GOOD_MISMATCH``.  Returns (fit, params, reading, mismatch, solves, final_s).
    """
    pts = m.stroke.points_m
    window = m.helix.tip_window_m
    drawn = describe(pts, window)
    solves, final_s = 0, 0.0
    k_drawn = tip_curvature_per_m(pts, window)
    for _ in range(HOOK_CORRECTION_ROUNDS):
        k_sim = tip_curvature_per_m(fit.points_m[:, [2, 1]], window)
        if k_sim <= 0.0 or k_drawn <= 0.0:
            break
        ratio = k_drawn / k_sim
        if abs(ratio - 1.0) < HOOK_TOLERANCE:
            break
        ratio = float(np.clip(ratio, 0.5, 2.0))
        base = base.replace(curvature_per_m=base.curvature_per_m * ratio)
        fit = fit_span(base, root, direction, normal, span_drawn, elements=elements,
                       obstacles=obstacles)
        solves += fit.solves
        final_s += fit.final_s
    params = base.replace(young_modulus_pa=fit.young_modulus_pa, density_kg_m3=fit.density_kg_m3)
    mis = mismatch(describe(fit.dense_points_m[:, [2, 1]], window), drawn)
    if mis <= HOOK_GOOD_MISMATCH:
        return fit, base, "circle", mis, solves, final_s
    grid = fit_hook_grid(pts, window, m.stroke.length_m, m.curvature_per_m, root, direction,
                         normal, obstacles)
    fit_g = fit_span(grid.params, root, direction, normal, span_drawn, elements=elements,
                     obstacles=obstacles)
    solves += grid.solves + fit_g.solves
    final_s += fit_g.final_s
    params_g = grid.params.replace(young_modulus_pa=fit_g.young_modulus_pa,
                                   density_kg_m3=fit_g.density_kg_m3)
    mis_g = mismatch(describe(fit_g.dense_points_m[:, [2, 1]], window), drawn)
    if score(mis_g, params_g, PENALTY_PER_LOG) < score(mis, params, PENALTY_PER_LOG):
        return fit_g, grid.params, "grid", mis_g, solves, final_s
    return fit, base, "circle", mis, solves, final_s
