"""Pictures of the validation report (issue 6): hair-mask differences, orientation maps with
their hue key, curves drawn over an image, and images as data URIs for a self-contained page."""

from __future__ import annotations

import base64

import cv2
import numpy as np

from photohair.errors import ReportError

__all__ = ["mask_difference_image", "orientation_image", "outline_agreement_image", "PHOTO_ONLY_RGB",
           "RENDER_ONLY_RGB", "BOTH_RGB", "OUTLINE_RGB"]

#: Colours of the mask-difference picture (sRGB 0..255): photo only, render only, both.
PHOTO_ONLY_RGB = (235, 110, 20)
RENDER_ONLY_RGB = (30, 120, 240)
BOTH_RGB = (250, 250, 250)


def mask_difference_image(photo_rgb, photo_mask, render_mask) -> np.ndarray:
    """Photo-only, render-only and common hair pixels in three colours over the dimmed photo.

    Returns
    -------
    (H, W, 3) uint8
        ``PHOTO_ONLY_RGB`` where only the photo has hair, ``RENDER_ONLY_RGB`` where only the
        render has, ``BOTH_RGB`` where both do; elsewhere the photo at 35 % brightness.
    """
    pm, rm = np.asarray(photo_mask, bool), np.asarray(render_mask, bool)
    out = (np.asarray(photo_rgb, np.float32) * 0.35).astype(np.uint8)
    out[pm & ~rm] = PHOTO_ONLY_RGB
    out[rm & ~pm] = RENDER_ONLY_RGB
    out[pm & rm] = BOTH_RGB
    return out


#: Colours of the outline-agreement picture: the photo's outline matched / missed, the render's
#: outline matched / missed (within the boundary F's tolerance of the other outline or not).
OUTLINE_RGB = {"photo_matched": (40, 220, 40), "photo_missed": (255, 40, 40),
               "render_matched": (0, 255, 255), "render_missed": (60, 120, 255)}


def outline_agreement_image(photo_rgb, photo_mask, render_mask, *, tolerance_px: float = 2.0,
                            closing_px: int = 3, scale: int = 2) -> np.ndarray:
    """Where the boundary F-score's matches hold and fail: both closed outlines over the dimmed
    photo, each pixel coloured by whether the other outline lies within ``tolerance_px``
    (``OUTLINE_RGB``: photo outline green / red, render outline cyan / blue), enlarged
    ``scale`` times (nearest neighbour) so that one-pixel outlines can be seen.

    Returns
    -------
    (H * scale, W * scale, 3) uint8
    """
    from photohair.validate.metrics import _distance_to, _outlines

    _, _, br, bp = _outlines(render_mask, photo_mask, closing_px)
    out = (np.asarray(photo_rgb, np.float32)[..., :3] * 0.45).astype(np.uint8)
    d_to_r, d_to_p = _distance_to(br), _distance_to(bp)
    out[bp & (d_to_r <= tolerance_px)] = OUTLINE_RGB["photo_matched"]
    out[bp & (d_to_r > tolerance_px)] = OUTLINE_RGB["photo_missed"]
    out[br & (d_to_p <= tolerance_px)] = OUTLINE_RGB["render_matched"]
    out[br & (d_to_p > tolerance_px)] = OUTLINE_RGB["render_missed"]
    s = max(1, int(scale))
    return out if s == 1 else cv2.resize(out, None, fx=s, fy=s, interpolation=cv2.INTER_NEAREST)


def orientation_image(angle_rad, coherence, mask) -> np.ndarray:
    """Orientation map: hue = strand angle (0..180 degrees), value = coherence, black outside mask.

    Returns
    -------
    (H, W, 3) uint8 sRGB
    """
    a = np.nan_to_num(np.asarray(angle_rad, np.float32)) % np.pi
    m = np.asarray(mask, bool)
    hsv = np.zeros(a.shape + (3,), np.uint8)
    hsv[..., 0] = np.round(a / np.pi * 179).astype(np.uint8)
    hsv[..., 1] = 230
    hsv[..., 2] = np.where(m, np.round(80 + 175 * np.clip(np.asarray(coherence, np.float32), 0, 1)), 0).astype(np.uint8)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)


def _hue_wheel(size_px: int = 96) -> np.ndarray:
    y, x = np.mgrid[0:size_px, 0:size_px] - (size_px - 1) / 2
    ang = np.mod(np.arctan2(y, x), np.pi)  # y down, as the fields
    r = np.hypot(x, y)
    img = orientation_image(ang, np.ones_like(ang), (r < size_px / 2) & (r > size_px / 5))
    img[(r >= size_px / 2) | (r <= size_px / 5)] = 255
    return img


def _draw_curves(rgb, curves, colour, thickness=2) -> np.ndarray:
    out = np.ascontiguousarray(rgb).copy()
    for c in curves:
        p = np.round(np.asarray(c) * 16).astype(np.int32)
        cv2.polylines(out, [p], False, colour, thickness, cv2.LINE_AA, shift=4)
    return out


def _data_uri(rgb, fmt: str = "png", quality: int = 90) -> str:
    bgr = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR)
    if fmt == "jpeg":
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
        mime = "image/jpeg"
    else:
        ok, buf = cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, 6])
        mime = "image/png"
    if not ok:  # pragma: no cover - OpenCV encoders do not fail on uint8 RGB
        raise ReportError(f"could not encode a {fmt} image of shape {np.shape(rgb)}")
    return f"data:{mime};base64," + base64.b64encode(buf.tobytes()).decode("ascii")


def _on_grey(rgba) -> np.ndarray:
    a = rgba[..., 3:4].astype(np.float32) / 255.0
    return np.round(rgba[..., :3] * a + 232.0 * (1 - a)).astype(np.uint8)
