"""Hair colour from a photograph (paper Section 4: "the hair colour can be taken from the photo";
issue 6, part 4), and the colour test of the hair mask's seeds.

The hair mask itself is :func:`photohair.photo.hairmask.hair_mask` (colour and texture GrabCut
seeded by the strokes); :func:`hair_coloured` decides which stroke pixels are its sure seeds.

:func:`extract_hair_colour` clusters the mask's pixels in CIELAB with k-means (cv2.kmeans,
k = 3) and orders the centres by lightness into shadow / base / highlight, which drive the
renderer's hair colour and specular tint; :func:`manual_colour` builds the same from an
eyedropper colour.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import cv2
import numpy as np
from skimage import color as skcolor

from photohair.errors import PhotoError, StrokeError

__all__ = ["HairColour", "hair_coloured", "extract_hair_colour", "manual_colour", "srgb_to_lab", "lab_to_srgb",
           "srgb_lightness"]


def srgb_to_lab(rgb) -> np.ndarray:
    """sRGB in 0..1 (..., 3) -> CIELAB (D65, 2 degree observer; L in 0..100), float64, by the
    CIE formulas (skimage.color.rgb2lab: OpenCV's float conversion interpolates a table and is
    up to 0.5 CIEDE76 off for dark colours, its 8-bit one up to 2.3)."""
    a = np.clip(np.asarray(rgb, dtype=np.float64), 0, 1)
    return skcolor.rgb2lab(a.reshape(-1, 3)).reshape(a.shape)


#: CIE Y of an sRGB colour: the second row of skimage's sRGB -> XYZ matrix (D65), which
#: :func:`srgb_to_lab` applies.
_Y_FROM_LINEAR_RGB = np.array([0.212671, 0.715160, 0.072169])
#: sRGB decoding of the 256 8-bit values (IEC 61966-2-1, as skimage.color.rgb2xyz decodes).
_C = np.arange(256) / 255.0
_LINEAR_FROM_U8 = np.where(_C > 0.04045, ((_C + 0.055) / 1.055) ** 2.4, _C / 12.92)


def srgb_lightness(rgb_u8) -> np.ndarray:
    """CIELAB L* (0..100, float32) of 8-bit sRGB (..., 3): the L* of :func:`srgb_to_lab`, by the
    same CIE formulas (decoding, Y, then L*), through a 256-entry decoding table; L* alone
    needs Y alone, which makes it 10x faster than the full conversion on a photo (the hair
    mask's texture measures L*'s gradients at 1024 px)."""
    a = np.asarray(rgb_u8)
    if a.dtype != np.uint8:
        raise PhotoError(f"srgb_lightness takes 8-bit sRGB, got {a.dtype}")
    lut = _LINEAR_FROM_U8[:, None] * _Y_FROM_LINEAR_RGB[None, :]  # (256, 3): each channel's share of Y
    y = lut[a[..., 0], 0] + lut[a[..., 1], 1] + lut[a[..., 2], 2]
    f = np.where(y > 0.008856, np.cbrt(y), 7.787 * y + 16.0 / 116.0)
    return (116.0 * f - 16.0).astype(np.float32)


def lab_to_srgb(lab) -> np.ndarray:
    """CIELAB (..., 3) -> sRGB in 0..1 (clipped to the gamut), the inverse of :func:`srgb_to_lab`."""
    a = np.asarray(lab, dtype=np.float64)
    with warnings.catch_warnings():  # out of gamut: clipped, as documented
        warnings.simplefilter("ignore", UserWarning)
        rgb = skcolor.lab2rgb(a.reshape(-1, 3))
    return np.clip(rgb, 0, 1).reshape(a.shape)


def _rgb_uint8(image) -> np.ndarray:
    a = image.rgb if hasattr(image, "rgb") else np.asarray(image)
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    if a.ndim != 3 or a.shape[2] not in (3, 4) or a.shape[0] == 0 or a.shape[1] == 0:
        raise PhotoError(f"image must be (H, W, 3) RGB (or grey), got shape {a.shape}")
    a = a[:, :, :3]
    if a.dtype != np.uint8:
        f = a.astype(np.float64)
        f = f / 65535.0 if a.dtype == np.uint16 else f if f.max(initial=0) <= 1.0 else f / 255.0
        a = np.clip(np.round(f * 255), 0, 255).astype(np.uint8)
    return np.ascontiguousarray(a)


@dataclass(frozen=True)
class HairColour:
    """Three hair colours, sRGB in 0..1, ordered by lightness.

    Attributes
    ----------
    shadow, base, highlight : tuple of 3 floats
        sRGB colours in 0..1 (the k-means centres, darkest to lightest).
    source : {"photo", "manual"}
    fractions : tuple of 3 floats
        Share of the hair pixels in each cluster (shadow, base, highlight); for a manual
        colour (0, 1, 0).
    """

    shadow: tuple
    base: tuple
    highlight: tuple
    source: str = "photo"
    fractions: tuple = (0.0, 1.0, 0.0)

    def __post_init__(self):
        for name in ("shadow", "base", "highlight"):
            v = np.asarray(getattr(self, name), dtype=np.float64).reshape(-1)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v < -1e-9) or np.any(v > 1 + 1e-9):
                raise PhotoError(f"HairColour.{name} must be 3 sRGB values in 0..1, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(x) for x in np.clip(v, 0, 1)))
        if self.source not in ("photo", "manual"):
            raise PhotoError(f"HairColour.source must be 'photo' or 'manual', got {self.source!r}")
        object.__setattr__(self, "fractions", tuple(float(x) for x in self.fractions))

    @property
    def lab(self) -> np.ndarray:
        """(3, 3) CIELAB of shadow, base, highlight (rows)."""
        return srgb_to_lab(np.array([self.shadow, self.base, self.highlight]))

    def to_dict(self) -> dict:
        """JSON-safe dict (colours as sRGB 0..1 lists)."""
        return {"shadow": list(self.shadow), "base": list(self.base), "highlight": list(self.highlight),
                "source": self.source, "fractions": list(self.fractions)}

    @classmethod
    def from_dict(cls, d) -> "HairColour":
        """Inverse of :meth:`to_dict`."""
        try:
            return cls(tuple(d["shadow"]), tuple(d["base"]), tuple(d["highlight"]), d.get("source", "photo"),
                       tuple(d.get("fractions", (0.0, 1.0, 0.0))))
        except (KeyError, TypeError) as exc:
            raise PhotoError(f"hair colour block is malformed: {exc!r}") from exc


def _stroke_list(strokes, name: str):
    if strokes is None:
        return []
    if isinstance(strokes, np.ndarray) and strokes.ndim == 2:
        strokes = [strokes]
    out = []
    for k, s in enumerate(strokes):
        a = np.asarray(s, dtype=np.float64)
        if a.ndim == 1 and a.shape == (2,):
            a = a[None]
        if a.ndim != 2 or a.shape[1] != 2 or len(a) == 0 or not np.all(np.isfinite(a)):
            raise StrokeError(f"{name}[{k}] must be a finite (n, 2) array of pixels, got shape {a.shape}")
        out.append(a)
    return out


def _draw(strokes, shape, scale: float, thickness: int) -> np.ndarray:
    canvas = np.zeros(shape, np.uint8)
    for s in strokes:
        p = np.round(s * scale * 16).astype(np.int32)
        if len(p) == 1:
            cv2.circle(canvas, tuple(int(v) for v in p[0]), max(thickness // 2, 1) * 16, 255, -1, shift=4)
        else:
            cv2.polylines(canvas, [p], False, 255, thickness=thickness, lineType=cv2.LINE_8, shift=4)
    return canvas > 0


#: A stroke pixel is sure hair when its colour lies within this many times the strokes' median
#: colour spread (CIEDE76 from their median colour) of that median; a colour outlier (a stroke
#: drawn a few pixels past the hair's edge, over the background or the skin) is only probable
#: hair, and grabCut decides.
SEED_SPREAD_FACTOR = 3.0
#: The least colour distance (CIEDE76) a sure seed may have from the strokes' median colour.
SEED_MIN_DELTA_E = 10.0


def hair_coloured(rgb, drawn) -> np.ndarray:
    """(H, W) bool: the pixels of ``rgb`` ((H, W, 3) 8-bit sRGB) whose colour is the hair's, as
    the strokes ``drawn`` ((H, W) bool, the pixels they cover) show it: within ``max(SEED_MIN_DELTA_E, SEED_SPREAD_FACTOR *
    spread)`` (CIEDE76) of the stroke pixels' median CIELAB colour (:func:`srgb_to_lab`, as
    every colour of this module), ``spread`` the median distance of the stroke pixels to it.

    A user traces strands over the hair, but near its outline a stroke slips past it onto the
    background or the skin; those pixels seeded as sure hair force the segmentation to fill
    the gap between the stroke and the hair.  The median and its spread come from the stroke
    pixels themselves (most lie on the hair), so dark, blond or highlighted hair all keep
    their seeds; only the clear outliers become probable hair."""
    drawn = np.asarray(drawn, bool)
    if not drawn.any():
        return np.zeros(drawn.shape, bool)
    lab = srgb_to_lab(_rgb_uint8(rgb) / 255.0)
    ref = np.median(lab[drawn], axis=0)
    de = np.linalg.norm(lab - ref, axis=2)
    return de <= max(SEED_MIN_DELTA_E, SEED_SPREAD_FACTOR * float(np.median(de[drawn])))


def extract_hair_colour(image, mask, *, k: int = 3, max_samples: int = 20000, seed: int = 0) -> HairColour:
    """Shadow, base and highlight colours of the hair: k-means in CIELAB over the mask.

    Parameters
    ----------
    image : Photo or (H, W, 3) array
    mask : (H, W) bool
        Hair pixels (e.g. from :func:`hair_mask`).
    k : int
        Number of clusters; 3 (shadow/base/highlight).  With k > 3 the darkest, middle and
        lightest clusters are returned.
    max_samples : int
        Pixels drawn at random (fixed seed) from the mask for the clustering.
    seed : int

    Returns
    -------
    HairColour
        ``source="photo"``; ``fractions`` the clusters' share of the sampled pixels.

    Raises
    ------
    PhotoError
        If the mask does not match the image or holds fewer than ``k`` pixels.
    """
    rgb = _rgb_uint8(image)
    msk = np.asarray(mask).astype(bool)
    if msk.shape != rgb.shape[:2]:
        raise PhotoError(f"mask shape {msk.shape} does not match the image {rgb.shape[:2]}")
    if k < 3:
        raise PhotoError(f"k must be >= 3 for shadow/base/highlight, got {k}")
    px = rgb[msk]
    if len(px) < k:
        raise PhotoError(f"the hair mask holds {len(px)} pixels, fewer than k={k}; draw strokes over the hair")
    if len(px) > max_samples:
        px = px[np.random.default_rng(seed).choice(len(px), max_samples, replace=False)]
    lab = srgb_to_lab(px.astype(np.float32) / 255.0).astype(np.float32)
    cv2.setRNGSeed(seed)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 0.05)
    _, labels, centres = cv2.kmeans(lab, k, None, crit, 3, cv2.KMEANS_PP_CENTERS)
    order = np.argsort(centres[:, 0])
    counts = np.bincount(labels.ravel(), minlength=k).astype(np.float64) / len(labels)
    pick = [order[0], order[len(order) // 2], order[-1]]
    srgb = lab_to_srgb(centres[pick])
    return HairColour(tuple(srgb[0]), tuple(srgb[1]), tuple(srgb[2]), "photo", tuple(counts[pick]))


def manual_colour(rgb, *, shadow_lightness: float = 0.6, highlight_lift: float = 0.35) -> HairColour:
    """Hair colour from an eyedropper pick (the manual override of :func:`extract_hair_colour`).

    Parameters
    ----------
    rgb : 3 floats in 0..1, 3 ints in 0..255, or a "#rrggbb" string
        The base colour.
    shadow_lightness : float
        Shadow L* = base L* times this.
    highlight_lift : float
        Highlight L* = base L* + this * (100 - base L*), chroma halved.

    Returns
    -------
    HairColour
        ``source="manual"``.
    """
    if isinstance(rgb, str):
        s = rgb.lstrip("#")
        if len(s) != 6:
            raise PhotoError(f"hex colour must look like '#rrggbb', got {rgb!r}")
        try:
            base = np.array([int(s[i:i + 2], 16) for i in (0, 2, 4)], np.float64) / 255.0
        except ValueError as exc:
            raise PhotoError(f"hex colour must look like '#rrggbb', got {rgb!r}") from exc
    else:
        a = np.asarray(rgb)
        if a.shape != (3,) or not np.all(np.isfinite(a.astype(np.float64))):
            raise PhotoError(f"colour must be 3 numbers, got {rgb!r}")
        if a.dtype.kind in "iu":
            if np.any(a < 0) or np.any(a > 255):
                raise PhotoError(f"integer colour must be in 0..255, got {rgb!r}")
            base = a.astype(np.float64) / 255.0
        else:
            base = a.astype(np.float64)
            if np.any(base < 0) or np.any(base > 1):
                raise PhotoError(f"float colour must be in 0..1 (use ints for 0..255), got {rgb!r}")
    lab = srgb_to_lab(base)
    sh = lab.copy()
    sh[0] *= shadow_lightness
    hi = lab.copy()
    hi[0] = lab[0] + highlight_lift * (100 - lab[0])
    hi[1:] *= 0.5
    return HairColour(tuple(lab_to_srgb(sh)), tuple(base), tuple(lab_to_srgb(hi)), "manual", (0.0, 1.0, 0.0))
