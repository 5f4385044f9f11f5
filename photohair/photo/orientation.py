"""Orientation fields of hair images (issue 6, parts 3 and 5; the flow the paper's strokes follow).

Two estimators of the local direction of hair in an image, both returning an
:class:`OrientationField` whose ``angle_rad`` is the direction *along* the strands (or along an
edge), measured in pixel coordinates as ``atan2(dy, dx)`` with y down, folded into [0, pi):

* ``"structure_tensor"`` (fast, for interactive snapping on a region of interest): Sobel
  gradients, their outer product smoothed by a Gaussian of ``sigma_px``; the strand direction
  is perpendicular to the dominant gradient, coherence is (l1 - l2) / (l1 + l2).
* ``"gabor"`` (the quality estimator for reports and metrics, as in hair-capture work since
  Paris et al. 2004 and HairStep's HairSale): a bank of ``n_orientations`` quadrature Gabor
  filters (cv2.getGaborKernel); the orientation of the strongest response, refined by a
  parabola through its neighbours; confidence (max - mean) / max of the responses.

The same function serves the photo and the render, so the orientation agreement metric in
:mod:`photohair.validate.metrics` compares like with like.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from photohair.errors import PhotoError

__all__ = ["OrientationField", "orientation_field", "to_grey_float", "structure_tensor"]


@dataclass(frozen=True, eq=False)
class OrientationField:
    """Local hair direction over an image or a region of it.

    Attributes
    ----------
    angle_rad : (h, w) float32
        Direction along the strands, atan2(dy, dx) in pixel coordinates (y down), in [0, pi).
    coherence : (h, w) float32
        Reliability in [0, 1] (0: isotropic or flat, 1: a single clear direction).
    energy : (h, w) float32
        Strength of the oriented structure (gradient energy or Gabor magnitude), >= 0.
    origin_px : tuple of 2 ints
        (x0, y0) of the field's top-left pixel in the full image.
    method : str
        ``"structure_tensor"`` or ``"gabor"``.
    """

    angle_rad: np.ndarray
    coherence: np.ndarray
    energy: np.ndarray
    origin_px: tuple[int, int]
    method: str


def to_grey_float(image) -> np.ndarray:
    """Return an image (Photo, grey or RGB array, uint8/uint16/float) as (H, W) float32 in 0..1."""
    a = image.rgb if hasattr(image, "rgb") else np.asarray(image)
    if a.ndim == 3 and a.shape[2] in (3, 4):
        a = a[:, :, :3]
        if a.dtype == np.uint8:
            return cv2.cvtColor(np.ascontiguousarray(a), cv2.COLOR_RGB2GRAY).astype(np.float32) / 255.0
        a = a.astype(np.float32)
        if a.max(initial=0) > 1.0:
            a = a / (65535.0 if a.max() > 255 else 255.0)
        return cv2.cvtColor(np.ascontiguousarray(a), cv2.COLOR_RGB2GRAY)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim != 2 or a.size == 0:
        raise PhotoError(f"image must be (H, W) or (H, W, 3) and non-empty, got shape {a.shape}")
    if a.dtype == np.uint8:
        return a.astype(np.float32) / 255.0
    if a.dtype == np.uint16:
        return a.astype(np.float32) / 65535.0
    a = a.astype(np.float32)
    if not np.all(np.isfinite(a)):
        raise PhotoError("image contains NaN or inf")
    return a / 255.0 if a.max(initial=0) > 1.0 else a


def _fold(angle) -> np.ndarray:
    """Fold angles into [0, pi) as float32 (guarding against float32 rounding up to pi)."""
    a = np.mod(np.asarray(angle, dtype=np.float64), np.pi).astype(np.float32)
    a[a >= np.float32(np.pi)] = 0.0
    return a


def structure_tensor(g: np.ndarray, window_sigma_px: float, gradient_sigma_px: float = 0.0):
    """The structure tensor of a float32 (H, W) image: ``(jxx, jxy, jyy)``, each (H, W) float32,
    the outer products of the Sobel gradients (per pixel: divided by 8, so a unit ramp has
    gradient 1) smoothed by a Gaussian of ``window_sigma_px``; with ``gradient_sigma_px`` > 0 the
    image is smoothed by that Gaussian first (the gradient's scale).  The one structure tensor of
    the project: :func:`orientation_field` and the hair mask's texture features."""
    if gradient_sigma_px > 0:
        g = cv2.GaussianBlur(g, (0, 0), gradient_sigma_px)
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3) / 8.0
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3) / 8.0
    return tuple(cv2.GaussianBlur(a, (0, 0), window_sigma_px) for a in (gx * gx, gx * gy, gy * gy))


def _structure_tensor(g: np.ndarray, sigma_px: float):
    jxx, jxy, jyy = structure_tensor(g, sigma_px)
    grad_dir = 0.5 * np.arctan2(2.0 * jxy, jxx - jyy)
    angle = _fold(grad_dir + np.pi / 2)
    tr = jxx + jyy
    diff = np.sqrt((jxx - jyy) ** 2 + 4.0 * jxy ** 2)
    coh = np.where(tr > 1e-10, diff / np.maximum(tr, 1e-10), 0.0).astype(np.float32)
    return angle, np.clip(coh, 0, 1), np.sqrt(np.maximum(tr, 0)).astype(np.float32)


_GABOR_CACHE: dict = {}


def _gabor_bank(n: int, wavelength_px: float):
    key = (n, round(wavelength_px, 4))
    if key not in _GABOR_CACHE:
        sigma = 0.5 * wavelength_px
        half = int(np.ceil(3 * sigma / 0.5))  # gamma 0.5 stretches the support along the strand
        ks = 2 * half + 1
        bank = []
        for k in range(n):
            theta = k * np.pi / n
            even = cv2.getGaborKernel((ks, ks), sigma, theta, wavelength_px, 0.5, 0.0, ktype=cv2.CV_32F)
            odd = cv2.getGaborKernel((ks, ks), sigma, theta, wavelength_px, 0.5, np.pi / 2, ktype=cv2.CV_32F)
            even -= even.mean()
            odd -= odd.mean()
            norm = np.abs(even).sum()
            bank.append((even / norm, odd / norm))
        _GABOR_CACHE[key] = (bank, half)
    return _GABOR_CACHE[key]


def _gabor(g: np.ndarray, n: int, wavelength_px: float):
    bank, _ = _gabor_bank(n, wavelength_px)
    resp = np.empty((n,) + g.shape, np.float32)
    for k, (even, odd) in enumerate(bank):
        e = cv2.filter2D(g, cv2.CV_32F, even, borderType=cv2.BORDER_REFLECT)
        o = cv2.filter2D(g, cv2.CV_32F, odd, borderType=cv2.BORDER_REFLECT)
        resp[k] = np.sqrt(e * e + o * o)
    k = np.argmax(resp, axis=0)
    rk = np.take_along_axis(resp, k[None], 0)[0]
    rm = np.take_along_axis(resp, ((k - 1) % n)[None], 0)[0]
    rp = np.take_along_axis(resp, ((k + 1) % n)[None], 0)[0]
    den = rm - 2 * rk + rp
    delta = np.where(den < -1e-12, 0.5 * (rm - rp) / np.where(den < -1e-12, den, -1.0), 0.0)
    theta = (k + np.clip(delta, -0.5, 0.5)) * (np.pi / n)
    angle = _fold(theta + np.pi / 2)  # stripes' normal -> strand direction
    mean = resp.mean(axis=0)
    conf = np.where(rk > 1e-8, (rk - mean) / np.maximum(rk, 1e-8), 0.0).astype(np.float32)
    return angle, np.clip(conf, 0, 1), rk.astype(np.float32)


def orientation_field(image, *, method: str = "structure_tensor", sigma_px: float = 2.0,
                      roi=None, n_orientations: int = 12, wavelength_px: float = 4.0) -> OrientationField:
    """Estimate the local hair (or edge) direction of an image.

    Parameters
    ----------
    image : Photo or (H, W[, 3]) array
    method : {"structure_tensor", "gabor"}
        Fast structure tensor (interactive) or Gabor filter bank (quality).
    sigma_px : float
        Integration scale of the structure tensor in pixels (ignored by "gabor").
    roi : (x0, y0, x1, y1), optional
        Region of interest in pixels (x1, y1 exclusive); the field covers only it, computed
        with a margin so that its border is not affected by the crop.
    n_orientations : int
        Number of Gabor orientations over [0, pi) (8..16 is typical).
    wavelength_px : float
        Gabor wavelength: about twice the strand spacing in pixels.

    Returns
    -------
    OrientationField

    Raises
    ------
    PhotoError
        On a bad image, method or region of interest.
    """
    g = to_grey_float(image)
    h, w = g.shape
    if method not in ("structure_tensor", "gabor"):
        raise PhotoError(f"orientation method must be 'structure_tensor' or 'gabor', got {method!r}")
    if method == "structure_tensor" and not sigma_px > 0:
        raise PhotoError(f"sigma_px must be > 0, got {sigma_px}")
    if method == "gabor" and (n_orientations < 4 or not wavelength_px >= 2):
        raise PhotoError(f"gabor needs n_orientations >= 4 and wavelength_px >= 2, got {n_orientations}, {wavelength_px}")
    if roi is None:
        x0, y0, x1, y1 = 0, 0, w, h
    else:
        x0, y0, x1, y1 = (int(round(v)) for v in roi)
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
        if x1 <= x0 or y1 <= y0:
            raise PhotoError(f"region of interest {roi} does not overlap the {w}x{h} image")
    margin = int(np.ceil(4 * sigma_px)) + 4 if method == "structure_tensor" else _gabor_bank(n_orientations, wavelength_px)[1] + 1
    mx0, my0, mx1, my1 = max(x0 - margin, 0), max(y0 - margin, 0), min(x1 + margin, w), min(y1 + margin, h)
    sub = np.ascontiguousarray(g[my0:my1, mx0:mx1])
    if method == "structure_tensor":
        angle, coh, energy = _structure_tensor(sub, sigma_px)
    else:
        angle, coh, energy = _gabor(sub, n_orientations, wavelength_px)
    sl = (slice(y0 - my0, y1 - my0), slice(x0 - mx0, x1 - mx0))
    return OrientationField(np.ascontiguousarray(angle[sl]), np.ascontiguousarray(coh[sl]),
                            np.ascontiguousarray(energy[sl]), (x0, y0), method)
