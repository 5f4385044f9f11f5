"""Synthetic hair pictures with known ground truth, for tests and benchmarks (issue 6, part 3-4).

Pictures where the exact strand centrelines, the hair/background edge and the hair colour are
known, so that snapping and colour extraction can be measured (mean distance in pixels to the
truth, CIEDE2000 to the true colour).  Also the "hand" noise model used to perturb a true
curve into what a user would trace: a smooth random offset along the curve normal.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["strand_image", "edge_image", "hand_noise", "textured_hair_image", "hair_over_cloth_image"]


def _polyline_normals(pts: np.ndarray) -> np.ndarray:
    t = np.gradient(pts, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True) + 1e-12
    return np.column_stack([-t[:, 1], t[:, 0]])


def strand_image(width_px: int = 480, height_px: int = 200, *, spacing_px: float = 14.0,
                 amplitude_px: float = 12.0, period_px: float = 260.0, seed: int = 0):
    """Bright wavy strands on a dark textured background.

    Returns
    -------
    image : (H, W) uint8
    curves : list of (n, 2) float64
        Dense (0.25 px) centrelines of the strands, pixels.
    """
    rng = np.random.default_rng(seed)
    bg = rng.normal(0.25, 0.06, (height_px, width_px)).astype(np.float32)
    bg = cv2.GaussianBlur(bg, (0, 0), 1.2)
    img = bg.copy()
    x = np.arange(0, width_px, 0.25)
    curves = []
    y0s = np.arange(spacing_px, height_px - spacing_px + 1e-9, spacing_px)
    for y0 in y0s:
        phase = rng.uniform(0, 0.6)
        y = y0 + amplitude_px * np.sin(2 * np.pi * x / period_px + phase)
        c = np.column_stack([x, y])
        curves.append(c)
        layer = np.zeros_like(img)
        cv2.polylines(layer, [np.round(c * 16).astype(np.int32)], False, float(rng.uniform(0.45, 0.6)),
                      thickness=2, lineType=cv2.LINE_AA, shift=4)
        img = np.maximum(img, bg + layer)
    img += rng.normal(0, 0.02, img.shape).astype(np.float32)
    return np.clip(img * 255, 0, 255).astype(np.uint8), curves


def edge_image(width_px: int = 480, height_px: int = 240, *, amplitude_px: float = 20.0, seed: int = 0):
    """Dark textured hair (top) against a bright, slightly noisy background (bottom).

    Returns
    -------
    image : (H, W) uint8
    curve : (n, 2) float64
        The dense hair/background boundary, pixels.
    """
    rng = np.random.default_rng(seed)
    x = np.arange(0, width_px, 0.25)
    yb = height_px / 2 + amplitude_px * np.sin(2 * np.pi * x / (1.3 * width_px) + 0.4)
    yy, xx = np.mgrid[0:height_px, 0:width_px].astype(np.float32)
    boundary = np.interp(xx, x, yb).astype(np.float32)
    inside = np.clip(boundary - yy + 0.5, 0, 1)  # anti-aliased step
    hair = rng.normal(0.2, 0.05, (height_px, width_px)).astype(np.float32)
    streaks = cv2.GaussianBlur(rng.normal(0, 0.08, (height_px, width_px)).astype(np.float32), (0, 0), sigmaX=6, sigmaY=0.8)
    hair += streaks * 3
    back = rng.normal(0.75, 0.04, (height_px, width_px)).astype(np.float32)
    img = inside * hair + (1 - inside) * back
    return np.clip(img * 255, 0, 255).astype(np.uint8), np.column_stack([x, yb])


def hand_noise(curve: np.ndarray, *, rms_px: float = 3.5, wavelength_px: float = 60.0, jitter_px: float = 0.4,
               step_px: float = 2.0, trim_px: float = 6.0, seed: int = 0) -> np.ndarray:
    """Perturb a dense true curve into a traced stroke: smooth normal offsets of a given RMS.

    The curve is resampled every ``step_px``, ``trim_px`` is cut from both ends, and each point
    is moved along the normal by a sum of random sinusoids (wavelengths around
    ``wavelength_px``) scaled to ``rms_px``, plus white jitter of ``jitter_px``.
    """
    rng = np.random.default_rng(seed)
    seg = np.linalg.norm(np.diff(curve, axis=0), axis=1)
    s = np.concatenate([[0], np.cumsum(seg)])
    si = np.arange(trim_px, s[-1] - trim_px, step_px)
    pts = np.column_stack([np.interp(si, s, curve[:, 0]), np.interp(si, s, curve[:, 1])])
    off = np.zeros(len(si))
    for _ in range(4):
        lam = wavelength_px * rng.uniform(0.6, 1.6)
        off += rng.normal() * np.sin(2 * np.pi * si / lam + rng.uniform(0, 2 * np.pi))
    off *= rms_px / (np.sqrt(np.mean(off ** 2)) + 1e-12)
    off += rng.normal(0, jitter_px, len(si))
    return pts + off[:, None] * _polyline_normals(pts)


def textured_hair_image(base_rgb, *, width_px: int = 320, height_px: int = 240, background_rgb=(0.35, 0.55, 0.8),
                        seed: int = 0):
    """Strands of a known colour (shaded around ``base_rgb``) in an ellipse on another background.

    Returns
    -------
    image : (H, W, 3) uint8 sRGB
    mask : (H, W) bool
        The exact hair region.
    """
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:height_px, 0:width_px].astype(np.float32)
    cx, cy, ax, ay = width_px * 0.5, height_px * 0.5, width_px * 0.33, height_px * 0.36
    mask = ((xx - cx) / ax) ** 2 + ((yy - cy) / ay) ** 2 <= 1.0
    # strand shading: streaks along a diagonal flow, symmetric around 1 (base), +-25 %
    streak = cv2.GaussianBlur(rng.normal(0, 1, (height_px, width_px)).astype(np.float32), (0, 0), sigmaX=8, sigmaY=0.7)
    streak /= streak.std() + 1e-9
    shade = np.clip(1.0 + 0.12 * streak, 0.6, 1.4)
    base = np.asarray(base_rgb, np.float32)
    bgc = np.asarray(background_rgb, np.float32)
    bgn = cv2.GaussianBlur(rng.normal(0, 0.04, (height_px, width_px)).astype(np.float32), (0, 0), 3)
    img = np.where(mask[..., None], np.clip(base[None, None] * shade[..., None], 0, 1),
                   np.clip(bgc[None, None] + bgn[..., None], 0, 1))
    return np.round(img * 255).astype(np.uint8), mask


def flow_strand_image(angle_fn, width_px: int = 256, height_px: int = 256, *, n_strands: int = 900,
                      length_px: float = 40.0, seed: int = 0):
    """Hair-like strands of known direction: short bright curves that follow a direction field.

    Each strand starts at a random pixel and is integrated (0.5 px steps, both ways) along
    ``angle_fn(x, y) -> radians`` (undirected, pixel coordinates, y down), drawn anti-aliased
    1-2 px wide with a random brightness over a dark textured background.  Two calls with the
    same field and different seeds give different strands with the same directions.

    Returns
    -------
    image : (H, W) uint8
    angle_rad : (H, W) float64
        The field's direction at every pixel, in [0, pi).
    """
    rng = np.random.default_rng(seed)
    bg = cv2.GaussianBlur(rng.normal(0.2, 0.05, (height_px, width_px)).astype(np.float32), (0, 0), 1.0)
    img = bg.copy()
    steps = int(length_px / 1.0)
    for _ in range(n_strands):
        p = rng.uniform([0, 0], [width_px, height_px])
        pts = [p.copy()]
        for sign in (1.0, -1.0):
            q, prev = p.copy(), None
            for _k in range(steps // 2):
                a = float(angle_fn(q[0], q[1]))
                d = np.array([np.cos(a), np.sin(a)]) * sign
                if prev is not None and d @ prev < 0:
                    d = -d
                q = q + 1.0 * d
                prev = d
                pts.append(q.copy()) if sign > 0 else pts.insert(0, q.copy())
        c = np.round(np.array(pts) * 16).astype(np.int32)
        cv2.polylines(img, [c], False, float(rng.uniform(0.5, 0.9)), thickness=int(rng.integers(1, 3)),
                      lineType=cv2.LINE_AA, shift=4)
    img += rng.normal(0, 0.02, img.shape).astype(np.float32)
    yy, xx = np.mgrid[0:height_px, 0:width_px]
    ang = np.mod(np.vectorize(angle_fn)(xx.astype(float), yy.astype(float)), np.pi)
    return np.clip(img * 255, 0, 255).astype(np.uint8), ang


def hair_over_cloth_image(*, width_px: int = 240, height_px: int = 320, ribbed: bool = True, seed: int = 0):
    """Dark-brown wavy hair falling from a grey backdrop over a black sweater of nearly its colour.

    The photo case colour alone cannot solve (issue 12): a lock of hair (its region a wavy
    band, exact) hangs down the left of the picture; its upper part lies over a grey backdrop,
    its lower part over a near-black sweater (right and bottom) whose colour is the hair's
    shadow's (CIEDE76 about 3 from it), flat or with a regular vertical rib (4 px period,
    low contrast).  The hair is drawn as hundreds of thin (1 px, antialiased) wavy strands, a
    one in eight lit in warm highlights, over its dark base; backdrop and sweater carry sensor noise.

    Returns
    -------
    image : (H, W, 3) uint8 sRGB
    hair : (H, W) bool
        The exact hair region.
    strokes : list of (n, 2) float64
        Three strand strokes a user would trace, down the hair's upper part (over the backdrop
        and just onto the sweater: the top third of the lock).
    """
    rng = np.random.default_rng(seed)
    h, w = height_px, width_px
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    img = np.empty((h, w, 3), np.float32)
    img[:] = (0.36, 0.36, 0.38)  # the backdrop
    cloth = (yy > 0.3 * h + 0.25 * xx) | (xx > 0.55 * w)
    sweater = np.array((0.045, 0.04, 0.05), np.float32)
    rib = 0.012 * np.sin(2 * np.pi * xx / 4.0)[..., None] if ribbed else 0.0
    img = np.where(cloth[..., None], sweater + rib, img)
    # the lock: a band 0.32 w wide whose centre waves down the picture
    centre = 0.3 * w + 0.06 * w * np.sin(2 * np.pi * yy / (0.7 * h))
    half = 0.16 * w * (1.0 - 0.3 * yy / h)
    hair = (np.abs(xx - centre) < half) & (yy < 0.92 * h)
    base = np.array((0.03, 0.022, 0.018), np.float32)
    img = np.where(hair[..., None], base, img)
    strands = np.zeros((h, w, 3), np.float32)
    ys = np.arange(0, h, 2.0)
    for _ in range(360):
        off = rng.uniform(-1, 1)
        phase, amp = rng.uniform(0, 2 * np.pi), rng.uniform(2, 6)
        c = 0.3 * w + 0.06 * w * np.sin(2 * np.pi * ys / (0.7 * h))
        x = c + off * 0.16 * w * (1.0 - 0.3 * ys / h) + amp * np.sin(2 * np.pi * ys / rng.uniform(40, 90) + phase)
        lit = rng.random() < 0.12
        col = rng.uniform(0.2, 0.35) * np.array((1.0, 0.72, 0.5)) if lit else rng.uniform(0.07, 0.14) * np.array(
            (1.0, 0.75, 0.55))
        pts = np.round(np.column_stack([x, ys]) * 16).astype(np.int32)
        cv2.polylines(strands, [pts], False, tuple(float(v) for v in col), 1, cv2.LINE_AA, shift=4)
    img = np.where(hair[..., None] & (strands.sum(axis=2, keepdims=True) > 0), np.maximum(img, strands), img)
    img += rng.normal(0.0, 0.008, img.shape).astype(np.float32)
    image = np.clip(np.round(img * 255), 0, 255).astype(np.uint8)
    strokes = []
    for off in (-0.5, 0.0, 0.5):
        y = np.linspace(0.04 * h, 0.34 * h, 40)
        x = 0.3 * w + 0.06 * w * np.sin(2 * np.pi * y / (0.7 * h)) + off * 0.16 * w * (1.0 - 0.3 * y / h)
        strokes.append(np.column_stack([x, y]))
    return image, hair, strokes
