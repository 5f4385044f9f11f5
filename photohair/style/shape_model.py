"""The shape model on the full head (issue 11): guides that hold the examples' drawn shapes.

``build_hairstyle`` with ``Settings.strand_model == "shape"`` uses these: each guide holds the
examples' blended drawn shapes by its own inverse statics (photohair.strand.inverse), cut guides
keep the remaining part of their shape, examples are shown as their inference solved them, and
the build summary carries the inverse step's numbers.  See docs/sketch.md, "The shape model".
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from photohair.strand.inverse import inverse_rest_curvatures
from photohair.strand.params import LIMITS, clip_profile, resample_profile
from photohair.strand.shape import chain
from photohair.style.clamps import head_frames
from photohair.style.examples import scale_curl
from photohair.style.smoothing import smooth_twice

#: The shape model clamps each root at least this far from the normal toward the drawn flow
#: (20 degrees above the scalp): a clamp along the normal under a stroke drawn along the head
#: asks the first centimetre for a hairpin the forward solve does not follow.
SHAPE_MIN_TILT_DEG = 70.0
#: A guide whose solved shape is farther than this from the shape it holds (mean node distance
#: over its length) is stiffened REACH_STIFFENING times and solved again, at most REACH_ROUNDS
#: times, as an example is (photohair.sketch.inverse): grown to full gravity, a guide softer
#: than its blended shape needs slides off it to another equilibrium (long wavy guides of 2-5x
#: natural stiffness ended 15 % of their length away).
GUIDE_REACH_TOLERANCE = 0.01
REACH_STIFFENING = 4.0
#: The stiffest a guide gets (StrandParams' upper limit of the Young modulus).
_MAX_YOUNG_PA = LIMITS["young_modulus_pa"][1]
REACH_ROUNDS = 2
#: Waves and curls of the examples' shapes: what is left of a head-frame curvature profile
#: after a quadratic Savitzky-Golay fit (applied twice) over this much arc length: curls of
#: 1.5-5 cm and long_wavy's waves of 10-15 cm (a 6 cm window left most of those in the
#: smooth part, where they cancelled: its uncut guides' curliness per quarter 0.08 0.03 0.05
#: 0.05 against 0.08 0.04 0.08 0.08 at 12 cm, their examples' blended 0.10 0.08 0.10 0.09).
WAVE_WINDOW_M = 0.12
#: The most the blended waves are amplified to the examples' mean energy (what is left of
#: waves a quarter wavelength apart at equal shares is not blown up beyond it).
MAX_WAVE_GAIN = 3.0
#: How much the waves of the example of largest weight x wave energy prevail over the
#: others' (:func:`blend_keeping_waves`).
WAVE_SHARPNESS = 8.0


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


def in_head_frame(q, direction, curl, head_d1) -> np.ndarray:
    """Material curvatures q (N, 3) given in the frame whose d1 at the clamp is ``curl``,
    re-expressed in the frame whose d1 is ``head_d1`` (both perpendicular to the clamp
    ``direction``).  Frames transported along one centreline stay a constant rotation apart
    about the tangent, so one 2x2 rotation of (k1, k2) does it; the twist is unchanged."""
    d = np.asarray(direction, dtype=np.float64)
    c1 = np.asarray(curl, dtype=np.float64)
    h1 = np.asarray(head_d1, dtype=np.float64)
    c2, h2 = np.cross(d, c1), np.cross(d, h1)
    rot = np.array([[c1 @ h1, c2 @ h1], [c1 @ h2, c2 @ h2]])
    out = np.array(q, dtype=np.float64)
    out[:, :2] = q[:, :2] @ rot.T
    return out


def mirrored(q) -> np.ndarray:
    """Head-frame curvatures (N, 3) of the mirror image through the sagittal plane x = 0:
    sideways bending and twist change sign, bending toward or away from the head stays."""
    out = np.array(q, dtype=np.float64)
    out[:, 0] *= -1.0
    out[:, 2] *= -1.0
    return out


def hold_blended_shapes(guide_params, weights, ex_params, ex_reports, ex_inferred, ex_roots,
                         ex_normals, ex_dirs, ex_curls, roots_m, normals, dirs, lay_on_head,
                         obstacles=()):
    """The shape model's guides: the examples' drawn shapes (their q*, the curl slider
    applied) blended with the interpolation weights over normalised arc length, each made the
    equilibrium of its guide, at its own root, clamp and weight, by inverse statics.  Returns
    (params, curl normals) of the guides.

    The shapes are blended in the *head frame* (:func:`head_frames`): each example's q* is
    re-expressed with d1 the scalp normal (bending toward the head, away from it, along it), so
    that a guide bends around the head where its example did, whatever side each example's
    curl was read on; on the other half of the head (x of the other sign) a guide takes the
    examples' mirror images (the hairline is mirrored, so is the style).  (Blending the
    examples' rest curvatures instead would carry each example's compensation of its own weight
    and orientation to roots where it is wrong.)

    The blended shape is first laid on the guide's hull (``lay_on_head(params, curls)``: the
    curvatures of the guides solved weightless with the blended shape as their rest shape, so
    that where a shape blended from other roots would pass through the head it bends around
    it), then held under gravity with the pushes of ``obstacles`` (one batch; a distance field may carry the
    guides' hull offsets) where it lies on them,
    as the examples' shapes are; the laid shapes (G, N, 3) are returned with the params and
    curl normals, for the guides' solve to start from.  Stiffness: the examples' blended geometrically (a 100x and a
    1x natural example give 10x); the inverse step uses the inferred stiffness, the guide the
    slider's, so a softer slider makes the guides sag as it makes the example sag."""
    m = len(guide_params[0].rest_curvature)
    ex_h = head_frames(ex_normals, ex_dirs)
    targets = []
    for k, (p, rep, inferred) in enumerate(zip(ex_params, ex_reports, ex_inferred)):
        q = getattr(rep, "target_curvature", None)
        q = p.rest_profile(m) if q is None else resample_profile(np.asarray(q), m)
        if p.curvature_per_m != inferred.curvature_per_m:  # the curl slider
            q = scale_curl(q, inferred.curvature_per_m, p.curvature_per_m)
        targets.append(in_head_frame(q, ex_dirs[k], ex_curls[k], ex_h[k]))
    targets = np.stack(targets)
    side_ex = np.where(np.asarray(ex_roots)[:, 0] > 0.0, 1.0, -1.0)
    side_g = np.where(np.asarray(roots_m)[:, 0] > 0.0, 1.0, -1.0)
    same = side_g[:, None] == side_ex[None, :]  # (G, E)
    W = np.asarray(weights)
    blended = blend_keeping_waves(W, same, targets, [p.length_m for p in ex_params])
    curls = head_frames(normals, dirs)
    e_inferred = np.exp(W @ np.log([p.young_modulus_pa for p in ex_inferred]))
    e_slider = np.exp(W @ np.log([p.young_modulus_pa for p in ex_params]))
    guide_params = [p.replace(young_modulus_pa=float(e_inferred[g]))
                    for g, p in enumerate(guide_params)]
    blended = lay_on_head([p.replace(rest_curvature=clip_profile(blended[g]))
                           for g, p in enumerate(guide_params)], curls)
    q0 = inverse_rest_curvatures(guide_params, roots_m, dirs, blended, curls,
                                 obstacles=obstacles)
    out = [p.replace(rest_curvature=clip_profile(q0[g]), young_modulus_pa=float(e_slider[g]))
           for g, p in enumerate(guide_params)]
    return out, curls, np.asarray(blended)


def split_waves(q, length_m: float, window_m: float = WAVE_WINDOW_M):
    """A curvature profile (M, 3) over ``length_m`` as (smooth part, waves): the smooth part
    :func:`photohair.style.smoothing.smooth_twice` over ``window_m`` of arc length (what a
    ringlet's turns leave in it is under a tenth of them), the waves the rest."""
    q = np.asarray(q, dtype=np.float64)
    smooth = smooth_twice(q[None], max(length_m, 1e-9) / len(q), window_m)[0]
    return smooth, q - smooth


def blend_keeping_waves(weights, same_side, targets, lengths_m) -> np.ndarray:
    """Head-frame profiles (G, M, 3) of the guides from the examples' (E, M, 3) (their
    :func:`mirrored` images where ``same_side`` (G, E) is False): the smooth parts
    (:func:`split_waves`) blended with the ``weights`` (G, E); the waves (in k1, k2; the twist
    is blended) mostly those of one example, the one of largest weight x wave energy (mean
    square): shares (w E)^WAVE_SHARPNESS, normalised, so that they change smoothly from one
    example's to another's across the head, each example's waves turned half a wavelength on
    where they oppose that one's (opposite waves at equal shares would cancel); then scaled to the weighted mean of the examples'
    wave energies (at most MAX_WAVE_GAIN x): a guide between a wavy and a straight example has
    the wavy one's waves at half their energy at equal weights (its curliness 1 - chord / arc,
    quadratic in them, half way).  Waves blended sample by sample with the weights cancel
    where the examples' phases differ (two examples half a wavelength apart: none left), and
    the 12 cm window puts the examples' large bends here too: blended, the bends of curly's
    crown and back examples stood guides up to 13 cm off its back crown, a wedge of hair (at
    sharpness 3, or with all waves summed with square-root weights, part of it came back).
    Over normalised arc length, as the smooth parts (at the same metres instead, with the
    example's waves mirrored back past its end, long_wavy's uncut guides, mostly between the
    8 cm fringe and the 31-48 cm examples, kept less: curliness per quarter 0.04 0.04 0.06
    0.03 against 0.08 0.04 0.08 0.08); a guide rooted at an example's root (weight 1) holds
    exactly that example's profile.  ``lengths_m``: the examples' (the waves' window)."""
    W = np.asarray(weights, dtype=np.float64)
    parts = [split_waves(q, L) for q, L in zip(targets, lengths_m)]
    smooth = np.stack([a for a, _ in parts])
    waves = np.stack([b for _, b in parts])
    waves[..., 2] = 0.0
    smooth[..., 2] = targets[..., 2]
    sm_m = np.stack([mirrored(q) for q in smooth])
    wv_m = np.stack([mirrored(q) for q in waves])
    same = np.asarray(same_side, dtype=bool)
    out = np.einsum("ge,emc->gmc", W * same, smooth) + np.einsum("ge,emc->gmc", W * ~same,
                                                                  sm_m)
    energy = np.mean(np.sum(waves[..., :2] ** 2, axis=2), axis=1)  # (E,) mean square
    share = W * energy  # mostly one example's waves, changing smoothly
    share = np.divide(share, share.max(axis=1, keepdims=True), out=np.zeros_like(share),
                      where=share.max(axis=1, keepdims=True) > 0.0) ** WAVE_SHARPNESS
    share = np.divide(share, share.sum(axis=1, keepdims=True), out=np.zeros_like(share),
                      where=share.sum(axis=1, keepdims=True) > 0.0)
    each = np.where(same[:, :, None, None], waves[None], wv_m[None])  # (G, E, M, 3)
    dom = each[np.arange(len(W)), np.argmax(share, axis=1)]
    sign = np.where(np.einsum("gemc,gmc->ge", each, dom) < 0.0, -1.0, 1.0)  # half a
    wave = np.einsum("ge,gemc->gmc", share * sign, each)  # wavelength on: no cancelling
    got = np.mean(np.sum(wave[..., :2] ** 2, axis=2), axis=1)
    scale = np.sqrt(np.divide(W @ energy, got, out=np.zeros(len(W)), where=got > 0.0))
    return out + wave * np.minimum(scale, MAX_WAVE_GAIN)[:, None, None]


def shape_nodes(params, roots, directions, curls, curvatures) -> np.ndarray:
    """Nodes (G, N+1, 3) of the super-helix chains with curvatures (G, N, 3), clamped at
    ``roots`` along ``directions`` with d1 toward ``curls`` (solve_statics' conventions)."""
    q = np.asarray(curvatures, dtype=np.float64)
    out = np.zeros((len(q), q.shape[1] + 1, 3))
    for g, (p, r, d, c) in enumerate(zip(params, roots, directions, curls)):
        d3 = d / np.linalg.norm(d)
        d1 = c - (c @ d3) * d3
        d1 /= np.linalg.norm(d1)
        out[g] = chain(np.ascontiguousarray(q[g]), p.length_m / len(q[g]),
                       np.stack([d1, np.cross(d3, d1), d3], axis=1), np.asarray(r, float))[0]
    return out


def stiffen_until_held(params, held, result, targets, resolve, free=None):
    """Guides that slid off the shapes they hold, stiffened until they hold them.

    ``params``: G StrandParams whose rest curvature holds the curvatures ``held`` (G, N, 3);
    ``result``: a StaticsResult whose first G strands are theirs; ``targets`` (G, N+1, 3):
    the held shapes' nodes; ``resolve(indices, params)`` solves those guides again (from
    their held shapes).  A guide farther than GUIDE_REACH_TOLERANCE from its shape gets
    REACH_STIFFENING x the stiffness and the rest curvature that holds the same shape at it (q0 - q* scales as 1 / stiffness:
    the pushes of the head do not change); its better solve is kept.  Only the guides of
    ``free`` (G,) bool are stiffened (default all): a guide the user's stiffness slider
    softened is meant to sag off its shape.  Returns (params, result)."""
    params = list(params)
    lengths = np.array([p.length_m for p in params])

    def deviation(points, idx):
        return np.linalg.norm(points - targets[idx], axis=2).mean(axis=1) / lengths[idx]

    off = deviation(result.points[:len(params)], np.arange(len(params)))
    for _ in range(REACH_ROUNDS):
        # never past the stiffest modulus a strand may have (StrandParams' range)
        gain = np.array([min(REACH_STIFFENING, _MAX_YOUNG_PA / p.young_modulus_pa) for p in params])
        idx = np.nonzero((off > GUIDE_REACH_TOLERANCE) & (gain > 1.0 + 1e-9)
                         & (True if free is None else np.asarray(free)))[0]
        if not len(idx):
            break
        stiffer = []
        for g in idx:
            q = resample_profile(np.asarray(held[g]), len(params[g].rest_curvature))
            q0 = np.asarray(params[g].rest_curvature)
            stiffer.append(params[g].replace(
                young_modulus_pa=min(gain[g] * params[g].young_modulus_pa, _MAX_YOUNG_PA),
                rest_curvature=clip_profile(q + (q0 - q) / gain[g])))
        sub = resolve(idx, stiffer)
        new = deviation(sub.points, idx)
        better = new < off[idx]
        result = _replaced(result, idx[better], sub, np.nonzero(better)[0])
        for j in np.nonzero(better)[0]:
            params[idx[j]] = stiffer[j]
        off[idx[better]] = new[better]
    return params, result


def _replaced(result, idx, sub, rows):
    """``result`` with its strands ``idx`` replaced by the strands ``rows`` of ``sub``."""
    changes = {}
    for f in dataclasses.fields(result):
        a = np.array(getattr(result, f.name))
        a[idx] = getattr(sub, f.name)[rows]
        changes[f.name] = a
    return dataclasses.replace(result, **changes)


def example_points(batch, inferred, shape: bool, overridden: bool):
    """An example's strand: in the shape model the one its inference solved (same parameters,
    clamp and hull, solved at the inference's tolerance and seed, so what the user saw while
    drawing), unless sliders changed it; else the batch's."""
    return inferred if shape and not overridden and inferred is not None else batch


def cut_params(params, lengths_m, curvatures, roots, directions, curls, shape):
    """Guides cut to ``lengths_m`` (one per guide in the sequence ``params``).  The paper model:
    the same parameters, shorter.  The shape model: the part of each solved (uncut) guide that
    remains (:func:`truncated_curvatures`) is made the equilibrium of the shorter, lighter
    strand by inverse statics (one batch), so a cut does not make the hair spring up.
    Returns (params, curvatures (S, N, 3) to start their solves from: the kept parts of the
    solved shapes, their equilibria)."""
    cut = [p.truncated(float(L)) for p, L in zip(params, lengths_m)]
    q = np.array(curvatures, dtype=np.float64)
    keep = [k for k, (p, L) in enumerate(zip(params, lengths_m))
            if shape and p.rest_curvature is not None and L < p.length_m]
    if keep:
        q[keep] = truncated_curvatures(q[keep], [params[k].length_m for k in keep],
                                       np.asarray(lengths_m, dtype=np.float64)[keep], q.shape[1])
        q0 = inverse_rest_curvatures([cut[k] for k in keep], np.asarray(roots)[keep],
                                     np.asarray(directions)[keep], q[keep],
                                     np.asarray(curls)[keep])
        for j, k in enumerate(keep):
            cut[k] = cut[k].replace(rest_curvature=clip_profile(q0[j]))
    return cut, q


def truncated_curvatures(q, length_m, cut_m, elements: int) -> np.ndarray:
    """The first ``cut_m`` of a super-helix chain (curvatures q (N, 3) over ``length_m``) as
    ``elements`` equal elements: each new element turns its frame exactly as the stretch of
    the old chain it covers does (the rotations of the overlapped pieces composed, then its
    log), so the frames at the new nodes are the old chain's and no turning is lost; sampling
    the rows instead put a cut wavy guide a quarter of its length off its shape.  A batch:
    q (S, N, 3) with S lengths and cuts gives (S, elements, 3)."""
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 2:
        return truncated_curvatures(q[None], [length_m], [cut_m], elements)[0]
    S, n = q.shape[:2]
    l_old = np.asarray(length_m, dtype=np.float64).reshape(S, 1) / n
    l_new = np.asarray(cut_m, dtype=np.float64).reshape(S, 1) / elements
    a = np.arange(elements)[None, :] * l_new  # (S, elements)
    b = a + l_new
    j0 = np.minimum((a // l_old).astype(np.int64), n - 1)
    rows = np.arange(S)[:, None]
    rot = Rotation.identity(S * elements)
    for p in range(int(np.ceil(np.max(l_new / l_old))) + 1):  # the old pieces a new one covers
        j = np.minimum(j0 + p, n - 1)
        span = np.minimum(b, (j + 1) * l_old) - np.maximum(a, j * l_old)
        span = np.where((j0 + p < n) & (span > 0), span, 0.0)
        rot = rot * Rotation.from_rotvec((span[..., None] * q[rows, j]).reshape(-1, 3))
    return rot.as_rotvec().reshape(S, elements, 3) / l_new[..., None]
