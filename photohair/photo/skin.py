"""The face's skin colour, for the hair mask (issue 12): where the skin lies beside the hair.

Skin shows between the strands of a fringe and on a neck the hair falls over; at the hair mask's
working size those pixels are texture-rich and darker than the open skin, and a model of hair
texture takes them.  Their colour is the face's: :func:`face_skin_model` finds the face with
OpenCV's Haar cascades (frontal, and profile either way round), takes the colour of the middle
of the face (nose, cheeks, mouth: a box inside the detection) where it is not the hair's (outside
the hair seeds' 99.9 % ellipsoid), and
fits one Gaussian in CIELAB to it (trimmed twice at the 95 % ellipsoid, so that eyes, lips and
teeth drop out).  A pixel is skin-coloured (:meth:`SkinModel.skin_coloured`) when it lies inside
the skin's 99 % ellipsoid and outside the hair seeds' 99.9 % one.

The model is refused (None) when no face is found, when the middle of every face found is
mostly hair-coloured (a face under the hair, or a false detection in the hair), or when more
than ``MAX_SEEDS_SKIN_COLOURED`` of the
hair's own seeds are skin-coloured (hair of the skin's colour: the two cannot be told apart by
colour).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["SkinModel", "face_skin_model", "face_boxes"]

#: Chi-square quantiles: the trimming ellipse (2 degrees of freedom, 95 %), the skin's
#: chromaticity ellipse (99 %) and the hair's CIELAB ellipsoid (3 degrees, 99.9 %).
_CHI2_2_95, _CHI2_2_99, _CHI2_3_999 = 5.991, 9.210, 16.266
#: The middle of a face detection the skin is sampled in (fractions of the box: x0, x1, y0, y1).
FACE_MIDDLE = (0.3, 0.7, 0.45, 0.8)
#: The middle of a face must be at least this share not hair-coloured.
MIN_SKIN_SHARE = 0.6
#: The model is refused when more than this share of the hair seeds is skin-coloured.
MAX_SEEDS_SKIN_COLOURED = 0.05
#: Ridges added to the covariances (chromaticity units squared; CIELAB units squared): JPEG's
#: flat skin and black hair have tiny spreads.
_RIDGE, _LAB_RIDGE = 1e-4, 1.0
#: Below this L* a colour's chromaticity is noise: no pixel that dark is skin-coloured.
MIN_SKIN_LIGHTNESS = 20.0

_CASCADES: dict = {}


def _cascade(name: str) -> cv2.CascadeClassifier:
    if name not in _CASCADES:
        _CASCADES[name] = cv2.CascadeClassifier(cv2.data.haarcascades + name)
    return _CASCADES[name]


def face_boxes(rgb) -> list[tuple[int, int, int, int]]:
    """Faces in an (H, W, 3) uint8 image, ``(x, y, w, h)`` boxes: OpenCV's frontal cascade and its
    profile cascade on the image and on its mirror (the profile one is trained on faces looking
    left), boxes at least a tenth of the short side."""
    grey = cv2.cvtColor(np.ascontiguousarray(rgb[..., :3]), cv2.COLOR_RGB2GRAY)
    w_img = grey.shape[1]
    min_px = max(20, min(grey.shape) // 10)
    out = []
    for name, flips in (("haarcascade_frontalface_default.xml", (False,)), ("haarcascade_profileface.xml", (False, True))):
        cc = _cascade(name)
        if cc.empty():  # pragma: no cover - the contrib wheel ships them
            continue
        for flip in flips:
            found = cc.detectMultiScale(cv2.flip(grey, 1) if flip else grey, 1.1, 5, minSize=(min_px, min_px))
            for x, y, w, h in np.asarray(found, int).reshape(-1, 4):
                out.append((int(w_img - x - w) if flip else int(x), int(y), int(w), int(h)))
    return out


def chromaticity(lab: np.ndarray) -> np.ndarray:
    """(..., 2) ``(a*, b*) / (L* + 16)`` of CIELAB colours (..., 3): unchanged by shading (a
    colour's X, Y, Z scaled alike scale L* + 16, a* and b* by the same cube root), so the skin in
    shadow has the lit skin's."""
    return lab[..., 1:] / (lab[..., :1] + 16.0)


class _Gaussian:
    def __init__(self, x: np.ndarray, ridge: float = _RIDGE):
        self.mean = x.mean(axis=0)
        self._inv = np.linalg.inv(np.cov(x, rowvar=False) + ridge * np.eye(x.shape[1]))

    def mahalanobis2(self, x: np.ndarray) -> np.ndarray:
        d = x - self.mean
        return np.einsum("...i,ij,...j->...", d, self._inv, d)


@dataclass(frozen=True, eq=False)
class SkinModel:
    """The face's skin colour and the hair seeds' colour (CIELAB Gaussians), and the face box
    ``(x, y, w, h)`` (pixels of the image it was found in) the skin was sampled in."""

    skin: _Gaussian
    hair: _Gaussian
    face_box: tuple[int, int, int, int]

    def skin_coloured(self, lab: np.ndarray) -> np.ndarray:
        """(...) bool of CIELAB colours (..., 3): inside the skin's 99 % ellipsoid and outside the
        hair seeds' 99.9 % one."""
        return ((self.skin.mahalanobis2(chromaticity(lab)) < _CHI2_2_99) & (self.hair.mahalanobis2(lab) > _CHI2_3_999)
                & (lab[..., 0] >= MIN_SKIN_LIGHTNESS))


def face_skin_model(rgb, lab, hair_seeds) -> SkinModel | None:
    """The skin model of a photo (module docstring), or None where it cannot be had.

    Parameters
    ----------
    rgb : (h, w, 3) uint8
        The photo (at the hair mask's working size).
    lab : (h, w, 3) float
        Its CIELAB colours (:func:`photohair.photo.colour.srgb_to_lab`).
    hair_seeds : (h, w) bool
        The sure-hair pixels: their colours are the hair's Gaussian, and pixels inside its
        99.9 % ellipsoid are kept out of the skin's sample.
    """
    if hair_seeds.sum() < 10:
        return None
    lab = np.asarray(lab, np.float64)
    chroma = chromaticity(lab)
    hair = _Gaussian(lab[hair_seeds], _LAB_RIDGE)
    hairy = (hair.mahalanobis2(lab) < _CHI2_3_999) | (lab[..., 0] < MIN_SKIN_LIGHTNESS)
    best = None
    x0f, x1f, y0f, y1f = FACE_MIDDLE
    for x, y, w, h in face_boxes(rgb):
        middle = np.zeros(hair_seeds.shape, bool)
        middle[y + int(y0f * h):y + int(y1f * h), x + int(x0f * w):x + int(x1f * w)] = True
        skin = middle & ~hairy & ~hair_seeds
        if skin.sum() < max(MIN_SKIN_SHARE * middle.sum(), 20):
            continue
        if best is None or w * h > best[0]:
            best = (w * h, skin, (x, y, w, h))
    if best is None:
        return None
    px = chroma[best[1]]
    g = _Gaussian(px)
    for _ in range(2):
        keep = g.mahalanobis2(px) < _CHI2_2_95
        if keep.sum() < 20:
            return None
        px = px[keep]
        g = _Gaussian(px)
    model = SkinModel(g, hair, best[2])
    if model.skin_coloured(lab[hair_seeds]).mean() > MAX_SEEDS_SKIN_COLOURED:
        return None
    return model
