"""The photo's hair mask, seeded by the strokes traced over the hair (issue 6 part 4, issue 12).

Colour alone cannot tell dark-brown hair from a black sweater: what hair has and the sweater
lacks is fine, oriented texture (strands a pixel or two wide, highlights between shadows), where
fabric is smooth or a regular rib, and skin and backdrops are smooth.  :func:`hair_mask` runs
two GrabCuts (Rother et al. 2004), the second in a feature space of colour and that texture:

1. **colour** (cv2.grabCut, at a reduced size, long side ``work_long_side_px``): pixels along
   the strokes that have the hair's colour (:func:`photohair.photo.colour.hair_coloured`) are
   sure hair, their neighbourhood probable hair, everything else probable not-hair, optional
   background strokes sure not-hair; the components touching the sure hair are kept;
2. **colour and texture**, when the photo is a photograph of textured hair: near the strokes
   fewer than ``GATE_NOISE_FREE_SHARE`` of the 2x2 pixel blocks are exactly flat (a render's
   shading leaves most flat, a photograph's sensor noise and strands almost none:
   :func:`_noise_free_share`), and the sure-hair pixels' median fine-texture log energy is at
   least ``GATE_LOG_ENERGY`` (a blurred photo keeps step 1's mask).  Per pixel CIELAB colour
   and the fine texture's energy, coherence and fineness (:func:`hair_features`, measured
   before the reduction); a Gaussian mixture each for hair and not-hair (``GMM_COMPONENTS``
   full-covariance components, k-means then hard EM, as GrabCut fits its colour models)
   started from step 1's labels; first ``SPREAD_ITERATIONS`` refits to the per-pixel likelier
   label (the components touching the sure hair kept: the hair model spreads to the hair
   step 1 lost to a clothing of its colour), then ``TEXTURE_CUTS`` graph cuts (scipy's
   max-flow) of the mixtures' log-likelihoods with GrabCut's contrast-sensitive smoothness
   (``GAMMA``) on the colour, each after a refit.  The face's skin colour
   (:func:`photohair.photo.skin.face_skin_model`: a Haar face detection, where one is found
   and its skin is not the hair's colour) is sure not-hair in this step: without it the
   texture model fills the skin between a fringe's strands and the neck the hair falls over,
   whose texture at the working size is the hair's.  The hair is what either step found,
   less the skin;
3. the mask upsampled and refined at full size by a guided filter (cv2.ximgproc.guidedFilter)
   with the photo as guide.

How it does on real photos (no exact mask: independent annotations of four photos,
tests/data/photo_hair_annotations/) and on the synthetic side views (exact masks):
``benchmarks/hair_mask.py`` and docs/photo.md.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, maximum_flow

from photohair.errors import StrokeError

__all__ = ["hair_mask", "hair_features", "TEXTURE_LONG_SIDE_PX", "GATE_LOG_ENERGY", "GATE_NOISE_FREE_SHARE", "GMM_COMPONENTS",
           "SPREAD_ITERATIONS", "TEXTURE_CUTS", "GAMMA"]

#: The texture is measured on the photo reduced to this long side (px), before the reduction to
#: the working size: a strand is 1-3 px wide there on a head-and-shoulders photo.
TEXTURE_LONG_SIDE_PX = 1024
#: Scales of the fine-texture structure tensor at that size (px): gradient smoothing, and the
#: window it is integrated over; and the coarser gradient smoothing of the fineness.
GRADIENT_SIGMA_PX, WINDOW_SIGMA_PX, COARSE_SIGMA_PX = 0.7, 2.0, 2.5
#: Noise floor of the structure tensor's trace (CIELAB L* units squared per px^2): flat regions'
#: log energy saturates at its log (-3.0) instead of following JPEG noise.
ENERGY_FLOOR = 0.05
#: Step 2 runs on a photograph: near the strokes (within ``NOISE_RADIUS_FRAC`` of the long
#: side) fewer than ``GATE_NOISE_FREE_SHARE`` of the 2x2 blocks have a zero diagonal detail.
#: Measured: the synthetic side views 0.75-0.92 (bob01 0.92, long01 0.82, ponytail01 0.90,
#: short01 0.75; photo_bob_synthetic 0.84, photo_ponytail_synthetic 0.80); the photos 0.05-0.14
#: (flickr_acani_08 0.05, flickr_acani_20 0.14, skimage_astronaut 0.05, the sailor 0.12): the
#: gate sits a factor 1.9 below the renders and 2.9 above the photos.  (It replaces a gate on
#: the seeds' fineness, 1.5, which photographed hair passed by 0.2 or missed by 0.07: the sailor
#: 1.49, the astronaut 1.43, against 1.28 for photo_ponytail_synthetic.)
GATE_NOISE_FREE_SHARE = 0.4
NOISE_RADIUS_FRAC = 0.02
#: ... and the sure-hair pixels' median fine-texture log energy is at least ``GATE_LOG_ENERGY``
#: (0.75: an RMS gradient of 1.5 L* per px; a blurred photo has none): the photos' seeds 1.4-2.6.
GATE_LOG_ENERGY = 0.75
#: Gaussian components of each of the hair and not-hair models.
GMM_COMPONENTS = 5
#: Step 2 stops when hair or not-hair holds fewer pixels than this (no model to fit).
MIN_MODEL_PIXELS = 100
#: Samples each mixture is fitted on (a fixed random subset of its pixels).
MAX_FIT_SAMPLES = 20000
#: Refits to the per-pixel likelier label before the graph cuts.
SPREAD_ITERATIONS = 2
#: Graph cuts of the colour-and-texture models, each after a refit.
TEXTURE_CUTS = 1
#: Weight of the smoothness term (GrabCut's 50).
GAMMA = 50.0
#: Fixed-point scale of the graph's capacities (scipy's max-flow takes integers).
_CAP_SCALE = 32.0
_SURE = 1 << 22


def hair_features(rgb, size_hw) -> np.ndarray:
    """(h, w, 6) float32 features of an (H, W, 3) 8-bit sRGB photo at the size ``size_hw``:
    CIELAB L*, a*, b* (of the photo reduced by area averaging); then, measured on the photo at
    ``TEXTURE_LONG_SIDE_PX`` and averaged over the pixels a reduced pixel covers, the fine
    texture's log energy (natural log of the trace of L*'s structure tensor, gradients at
    ``GRADIENT_SIGMA_PX``, ``ENERGY_FLOOR`` added), its coherence (0 for isotropic detail, 1
    for one direction) and its fineness (log energy at ``GRADIENT_SIGMA_PX`` minus that at
    ``COARSE_SIGMA_PX``: strands a pixel or two wide lose their gradient when smoothed so, a
    step edge between two regions keeps it)."""
    from photohair.photo.colour import srgb_lightness, srgb_to_lab
    from photohair.photo.orientation import structure_tensor

    h, w = rgb.shape[:2]
    hs, ws = size_hw
    small = rgb if (hs, ws) == (h, w) else cv2.resize(rgb, (ws, hs), interpolation=cv2.INTER_AREA)
    lab = srgb_to_lab(small / 255.0).astype(np.float32)
    ts = min(1.0, TEXTURE_LONG_SIDE_PX / max(h, w))
    mid = rgb if ts >= 1 else cv2.resize(rgb, (max(int(round(w * ts)), 1), max(int(round(h * ts)), 1)),
                                         interpolation=cv2.INTER_AREA)
    L = srgb_lightness(mid)
    jxx, jxy, jyy = structure_tensor(L, WINDOW_SIGMA_PX, GRADIENT_SIGMA_PX)
    trace = jxx + jyy + ENERGY_FLOOR
    coherence = np.sqrt((jxx - jyy) ** 2 + 4 * jxy ** 2) / trace
    cxx, _, cyy = structure_tensor(L, WINDOW_SIGMA_PX, COARSE_SIGMA_PX)
    fineness = np.log(trace) - np.log(cxx + cyy + ENERGY_FLOOR)
    tex = [c if c.shape == (hs, ws) else cv2.resize(np.ascontiguousarray(c), (ws, hs), interpolation=cv2.INTER_AREA)
           for c in (np.log(trace), coherence, fineness)]
    return np.dstack([lab] + tex).astype(np.float32)


class _Mixture:
    """A Gaussian mixture with full covariances, fitted as GrabCut fits its colour models: k-means
    for the start, then each sample assigned to its likeliest component and the components
    re-estimated (on at most ``MAX_FIT_SAMPLES`` samples, a fixed random subset)."""

    def __init__(self, x: np.ndarray, k: int, ridge: np.ndarray, seed: int = 0):
        if len(x) > MAX_FIT_SAMPLES:
            x = x[np.random.default_rng(seed).choice(len(x), MAX_FIT_SAMPLES, replace=False)]
        k = max(1, min(k, len(x) // 10))
        cv2.setRNGSeed(seed)
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 10, 0.1)
        _, lab, _ = cv2.kmeans(x.astype(np.float32), k, None, crit, 1, cv2.KMEANS_PP_CENTERS)
        self.ridge = ridge
        self._fit(x, lab.ravel(), k)
        self._fit(x, np.argmax(self._component_ll(x), axis=0), k)

    def _fit(self, x, lab, k):
        self.w, self.mu, self.whiten, self.logdet = [], [], [], []
        for c in range(k):
            xc = x[lab == c]
            if len(xc) < x.shape[1] + 1:
                continue
            cov = np.cov(xc, rowvar=False) + np.diag(self.ridge)
            chol = np.linalg.cholesky(cov)
            self.w.append(len(xc) / len(x))
            self.mu.append(xc.mean(axis=0))
            self.whiten.append(np.linalg.inv(chol).T)  # |(x - mu) @ whiten|^2 = Mahalanobis^2
            self.logdet.append(2.0 * np.sum(np.log(np.diag(chol))))

    def _component_ll(self, x):
        out = np.empty((len(self.mu), len(x)))
        for i, (w, mu, wh, ld) in enumerate(zip(self.w, self.mu, self.whiten, self.logdet)):
            z = np.einsum("ij,jk->ik", x - mu, wh)  # (not BLAS: its threads thrash on a busy machine)
            out[i] = np.log(w) - 0.5 * (np.einsum("ij,ij->i", z, z) + ld)
        return out

    def log_likelihood(self, x):
        return np.logaddexp.reduce(self._component_ll(x), axis=0)


def _smoothness(lab: np.ndarray):
    """GrabCut's contrast-sensitive pairwise weights on the 8-neighbour grid: for each of the
    four offsets (right, down, down-right, down-left), ``GAMMA / distance * exp(-beta |dz|^2)``
    with ``beta = 1 / (2 <|dz|^2>)`` (CIELAB distances)."""
    h, w = lab.shape[:2]
    idx = np.arange(h * w).reshape(h, w)
    pairs = [(idx[:, :-1], idx[:, 1:], lab[:, :-1] - lab[:, 1:], 1.0),
             (idx[:-1, :], idx[1:, :], lab[:-1, :] - lab[1:, :], 1.0),
             (idx[:-1, :-1], idx[1:, 1:], lab[:-1, :-1] - lab[1:, 1:], np.sqrt(2.0)),
             (idx[:-1, 1:], idx[1:, :-1], lab[:-1, 1:] - lab[1:, :-1], np.sqrt(2.0))]
    d2 = [np.sum(dz.astype(np.float64) ** 2, axis=-1) for _, _, dz, _ in pairs]
    mean = sum(float(x.sum()) for x in d2) / max(sum(x.size for x in d2), 1)
    beta = 1.0 / (2.0 * mean) if mean > 0 else 0.0
    a = np.concatenate([p[0].ravel() for p in pairs])
    b = np.concatenate([p[1].ravel() for p in pairs])
    wgt = np.concatenate([GAMMA / dist * np.exp(-beta * x).ravel() for x, (_, _, _, dist) in zip(d2, pairs)])
    return a, b, wgt


def _graph_cut(cost_fg, cost_bg, sure_fg, sure_bg, edges) -> np.ndarray:
    """Minimum cut of the unary costs (per pixel, labelling it hair / not hair) and the pairwise
    weights ``edges``: (n,) bool, True on hair."""
    n = cost_fg.size
    s, t = n, n + 1
    a, b, wgt = edges
    diff = (cost_bg - cost_fg).ravel()
    src_cap = np.clip(diff, 0, None) * _CAP_SCALE  # cut when the pixel is labelled not hair
    snk_cap = np.clip(-diff, 0, None) * _CAP_SCALE
    src_cap[sure_fg.ravel()] = _SURE
    snk_cap[sure_bg.ravel()] = _SURE
    src_cap[sure_bg.ravel()] = 0
    snk_cap[sure_fg.ravel()] = 0
    pw = np.maximum(np.round(wgt * _CAP_SCALE), 1).astype(np.int64)
    node = np.arange(n)
    rows = np.concatenate([a, b, np.full(n, s), node])
    cols = np.concatenate([b, a, node, np.full(n, t)])
    caps = np.concatenate([pw, pw, np.round(src_cap), np.round(snk_cap)]).astype(np.int32)
    keep = caps > 0
    g = csr_matrix((caps[keep], (rows[keep], cols[keep])), shape=(n + 2, n + 2))
    flow = maximum_flow(g, s, t, method="dinic").flow
    residual = (g - flow).tocsr()
    residual.data = (residual.data > 0).astype(np.int8)
    residual.eliminate_zeros()
    reach = breadth_first_order(residual, s, directed=True, return_predecessors=False)
    out = np.zeros(n + 2, bool)
    out[reach] = True
    return out[:n]


def _noise_free_share(rgb, strokes) -> float:
    """The share of the 2x2 pixel blocks near the strokes (within ``NOISE_RADIUS_FRAC`` of the
    long side) whose diagonal detail (the Haar wavelet's HH: ``(a - b - c + d) / 2`` of the
    grey levels) is exactly 0: a render's shading leaves most blocks flat, a photograph's
    sensor noise and fine detail almost none."""
    from photohair.photo.colour import _draw

    h, w = rgb.shape[:2]
    h2, w2 = h // 2 * 2, w // 2 * 2
    if h2 == 0 or w2 == 0:
        return 1.0
    near = cv2.distanceTransform((~_draw(strokes, (h, w), 1.0, 1)).astype(np.uint8), cv2.DIST_L2, 3)
    near = near[:h2:2, :w2:2] <= NOISE_RADIUS_FRAC * max(h, w)
    g = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)[:h2, :w2].astype(np.int16)
    hh = g[0::2, 0::2] - g[0::2, 1::2] - g[1::2, 0::2] + g[1::2, 1::2]
    return float((hh[near] == 0).mean()) if near.any() else 1.0


def _touching(m, seeds):
    """The connected components (8-neighbour) of ``m`` that hold a seed."""
    n, comp = cv2.connectedComponents(m.astype(np.uint8), connectivity=8)
    keep = np.unique(comp[seeds & m])
    return np.isin(comp, keep[keep > 0])


def _colour_grabcut(small, sure_fg, sure_bg, probable, iterations: int) -> np.ndarray:
    """Step 1: cv2.grabCut on the reduced photo, the components touching the sure hair."""
    gc = np.where(probable, cv2.GC_PR_FGD, cv2.GC_PR_BGD).astype(np.uint8)
    gc[sure_fg] = cv2.GC_FGD
    gc[sure_bg] = cv2.GC_BGD
    if not np.any((gc == cv2.GC_PR_BGD) | (gc == cv2.GC_BGD)):
        gc[0, :] = gc[-1, :] = gc[:, 0] = gc[:, -1] = cv2.GC_PR_BGD  # need some background
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    cv2.setRNGSeed(0)
    cv2.grabCut(cv2.cvtColor(small, cv2.COLOR_RGB2BGR), gc, None, bgd, fgd, iterations, cv2.GC_INIT_WITH_MASK)
    return _touching((gc == cv2.GC_FGD) | (gc == cv2.GC_PR_FGD), sure_fg)


def _texture_grabcut(feats, start, sure_fg, sure_bg) -> np.ndarray:
    """Step 2: the colour-and-texture models from ``start``, spread, then cut (module docstring)."""
    hs, ws = start.shape
    x = feats.reshape(-1, feats.shape[-1]).astype(np.float64)
    ridge = 1e-3 * np.maximum(x.var(axis=0), 1e-6)
    edges = _smoothness(feats[..., :3])
    label = start
    for it in range(SPREAD_ITERATIONS + TEXTURE_CUTS):
        lab = label.ravel()
        if min(lab.sum(), (~lab).sum()) < MIN_MODEL_PIXELS:  # too few pixels for a model
            break
        cost_fg = -_Mixture(x[lab], GMM_COMPONENTS, ridge).log_likelihood(x)
        cost_bg = -_Mixture(x[~lab], GMM_COMPONENTS, ridge).log_likelihood(x)
        if it < SPREAD_ITERATIONS:
            new = ((cost_fg < cost_bg) | sure_fg.ravel()) & ~sure_bg.ravel()
        else:
            new = _graph_cut(cost_fg, cost_bg, sure_fg, sure_bg, edges)
        label = _touching(new.reshape(hs, ws), sure_fg)
    return label


def hair_mask(image, strand_strokes_px, *, background_strokes_px=None, seed_radius_px: float = 3.0,
              probable_radius_frac: float = 0.03, work_long_side_px: int = 400, iterations: int = 3,
              texture: bool = True, skin: bool = True, refine: bool = True) -> np.ndarray:
    """Segment the hair of a photo, seeded by the strokes traced over it (see the module docstring).

    Parameters
    ----------
    image : Photo or (H, W, 3) array
    strand_strokes_px : sequence of (n, 2) arrays
        Strokes drawn over hair (photo pixels); their hair-coloured pixels, dilated by
        ``seed_radius_px`` (at working resolution), are sure hair.
    background_strokes_px : sequence of (n, 2) arrays, optional
        Strokes drawn over non-hair (face, background); sure background.
    seed_radius_px : float
        Dilation of the stroke seeds at working resolution.
    probable_radius_frac : float
        Pixels within this fraction of the working long side from a stroke start as probable
        hair; the rest as probable background.
    work_long_side_px : int
        Long side of the reduced image the segmentation runs on.
    iterations : int
        Iterations of the colour GrabCut (step 1).
    texture : bool
        Run step 2 (colour and texture) when the photo shows textured hair; False: colour only.
    skin : bool
        In step 2, keep the face's skin colour out of the hair (:mod:`photohair.photo.skin`);
        False: without it.
    refine : bool
        Refine the upsampled mask at full size with a guided filter.

    Returns
    -------
    (H, W) bool
        True on hair.

    Raises
    ------
    StrokeError
        Without any strand stroke, or with strokes outside the image.
    """
    from photohair.photo.colour import _draw, _rgb_uint8, _stroke_list, hair_coloured
    from photohair.photo.skin import face_skin_model

    rgb = _rgb_uint8(image)
    h, w = rgb.shape[:2]
    fg = _stroke_list(strand_strokes_px, "strand_strokes_px")
    bg = _stroke_list(background_strokes_px, "background_strokes_px")
    if not fg:
        raise StrokeError("hair_mask needs at least one strand stroke drawn over the hair")
    allp = np.vstack(fg)
    if not np.any((allp[:, 0] >= 0) & (allp[:, 0] < w) & (allp[:, 1] >= 0) & (allp[:, 1] < h)):
        raise StrokeError(f"no strand stroke point lies inside the {w}x{h} photo")
    scale = min(1.0, work_long_side_px / max(h, w))
    ws, hs = max(int(round(w * scale)), 1), max(int(round(h * scale)), 1)
    small = cv2.resize(rgb, (ws, hs), interpolation=cv2.INTER_AREA) if scale < 1 else rgb.copy()
    scl = 0.5 * (ws / w + hs / h)
    drawn = _draw(fg, (hs, ws), scl, 1)
    dist = cv2.distanceTransform((~drawn).astype(np.uint8), cv2.DIST_L2, 5)
    sure_fg = (dist <= seed_radius_px) & hair_coloured(small, drawn)
    sure_bg = np.zeros_like(sure_fg)
    if bg:
        bd = cv2.distanceTransform((~_draw(bg, (hs, ws), scl, 1)).astype(np.uint8), cv2.DIST_L2, 5)
        sure_bg = bd <= seed_radius_px
    probable = dist <= probable_radius_frac * max(hs, ws)
    m = _colour_grabcut(small, sure_fg, sure_bg, probable, iterations)
    if texture and sure_fg.any() and _noise_free_share(rgb, fg) < GATE_NOISE_FREE_SHARE:
        feats = hair_features(rgb, (hs, ws))
        if float(np.median(feats[..., 3][sure_fg])) >= GATE_LOG_ENERGY:
            model = face_skin_model(small, feats[..., :3], sure_fg) if skin else None
            skin_bg = np.zeros_like(sure_fg) if model is None else (
                model.skin_coloured(feats[..., :3]) & (dist > 2 * seed_radius_px))
            start = m & ~skin_bg
            m = _touching(start | _texture_grabcut(feats, start, sure_fg, (sure_bg | skin_bg) & ~sure_fg), sure_fg)
    if scale >= 1 or not refine:
        return cv2.resize(m.astype(np.uint8), (w, h), interpolation=cv2.INTER_NEAREST).astype(bool) if scale < 1 else m
    soft = cv2.resize(m.astype(np.float32), (w, h), interpolation=cv2.INTER_LINEAR)
    radius = max(int(round(2.0 / scale)), 2)
    guide = rgb.astype(np.float32) / 255.0
    ref = cv2.ximgproc.guidedFilter(guide, soft, radius, 1e-2)
    return ref > 0.5
