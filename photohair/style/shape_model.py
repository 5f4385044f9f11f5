"""The shape model on the full head (issue 11): guides that hold the examples' drawn shapes.

``build_hairstyle`` with ``Settings.strand_model == "shape"`` uses these: each guide holds the
examples' blended drawn shapes by its own inverse statics (photohair.strand.inverse), cut guides
keep the remaining part of their shape, examples are shown as their inference solved them, and
the build summary carries the inverse step's numbers.  See docs/sketch.md, "The shape model".
"""

from __future__ import annotations

import numpy as np

from photohair.strand.inverse import inverse_rest_curvature
from photohair.strand.params import NATURAL_YOUNG_MODULUS_PA, clip_profile, resample_profile
from photohair.style.examples import scale_curl

#: The shape model clamps each root at least this far from the normal toward the drawn flow
#: (20 degrees above the scalp): a clamp along the normal under a stroke drawn along the head
#: asks the first centimetre for a hairpin the forward solve does not follow.
SHAPE_MIN_TILT_DEG = 70.0
#: Largest stiffness (times natural hair's) a guide of the shape model takes from its examples:
#: a shape held by a stiffer strand at one root sticks out rigidly from another.
GUIDE_MAX_STIFFNESS = 1.0


def shape_feedback(report) -> dict:
    """The shape model's numbers of one example (absent in the paper model)."""
    if getattr(report, "strand_model", "paper") != "shape":
        return {"strand_model": "paper"}
    keys = ("shape_error", "stiffness_factor", "stable", "max_rest_change_per_m",
            "contact_force_n", "parametric_curvature_per_m", "parametric_young_modulus_pa",
            "parametric_residual", "elements")
    out = {"strand_model": "shape"}
    for k in keys:
        v = getattr(report, k, None)
        out[k] = None if v is None else (bool(v) if isinstance(v, bool) else float(v))
    return out


def hold_blended_shapes(guide_params, weights, ex_params, ex_reports, ex_inferred, roots_m,
                         dirs, curls):
    """The shape model's guides: the examples' drawn shapes (their q*, in the material frame
    over normalised arc length, the curl slider applied) blended with the interpolation
    weights, each made the equilibrium of its guide, at its own root, clamp and weight, by
    inverse statics.  (Blending the examples' rest curvatures instead would carry each
    example's compensation of its own weight and orientation to roots where it is wrong.)"""
    m = len(guide_params[0].rest_curvature)
    targets = []
    for p, rep, inferred in zip(ex_params, ex_reports, ex_inferred):
        q = getattr(rep, "target_curvature", None)
        q = p.rest_profile(m) if q is None else resample_profile(np.asarray(q), m)
        if p.curvature_per_m != inferred.curvature_per_m:  # the curl slider
            q = scale_curl(q, inferred.curvature_per_m, p.curvature_per_m)
        targets.append(q)
    blended = np.einsum("ge,emc->gmc", np.asarray(weights), np.stack(targets))
    out = []
    for g, p in enumerate(guide_params):
        p = p.replace(young_modulus_pa=min(p.young_modulus_pa,
                                           GUIDE_MAX_STIFFNESS * NATURAL_YOUNG_MODULUS_PA))
        inv = inverse_rest_curvature(p, roots_m[g], dirs[g], blended[g], curls[g],
                                     check_stability=False)
        out.append(p.replace(rest_curvature=clip_profile(inv.rest_curvature)))
    return out


def example_points(batch, inferred, shape: bool, overridden: bool):
    """An example's strand: in the shape model the one its inference solved (same parameters,
    clamp and hull, solved at the inference's tolerance and seed, so what the user saw while
    drawing), unless sliders changed it; else the batch's."""
    return inferred if shape and not overridden and inferred is not None else batch


def cut_params(params, length_m, curvatures, root, direction, curl, shape):
    """A guide cut to ``length_m``.  The paper model: the same parameters, shorter.  The shape
    model: the part of the solved (uncut) guide that remains is made the equilibrium of the
    shorter, lighter strand by inverse statics, so a cut does not make the hair spring up."""
    cut = params.truncated(length_m)
    if not shape or params.rest_curvature is None or length_m >= params.length_m:
        return cut
    q = np.asarray(curvatures)
    n = len(q)
    u = (length_m / params.length_m) * (np.arange(n) + 0.5) / n
    q_cut = q[np.minimum((u * n).astype(int), n - 1)]
    inv = inverse_rest_curvature(cut, root, direction, q_cut, curl, check_stability=False)
    return cut.replace(rest_curvature=clip_profile(inv.rest_curvature))
