"""Colour calibration of a comparison render (issue 12, item 5): the render's hair, under the
report's lighting, gets the photo's median hair colour.

The photo's k-means base colour is the colour of lit hair in the photo; rendered with it, the
shading (ambient occlusion, diffuse falloff, highlights) gives a median that is darker or
lighter than the photo's, so the colour metric would measure the lighting, not the colour.
:func:`calibrate_colour` renders, measures the median CIELAB colour of the render's hair
pixels, and scales the three render colours (base, highlight, shadow) in linear RGB by the
per-channel ratio of the photo's median to the render's.  The shading is linear in those
colours (before clipping and the sRGB curve), so one step lands close and a second one corrects
what clipping and the median's nonlinearity leave.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from skimage.color import deltaE_ciede2000

from photohair.photo.colour import lab_to_srgb

__all__ = ["ColourCalibration", "calibrate_colour", "render_colour_of"]

#: Gain limits per step (linear RGB): a calibration does not repaint the hair.
MAX_GAIN = 8.0


@dataclass(frozen=True, eq=False)
class ColourCalibration:
    """What :func:`calibrate_colour` did.

    Attributes
    ----------
    colour : photohair.render.HairColour
        The calibrated render colours.
    render : RenderResult
        The render with them.
    gain_linear : (3,) ndarray
        Total linear-RGB gain applied to the colours given.
    ciede2000_steps : tuple of float
        CIEDE2000 between the render's and the photo's median hair colour, before and after each
        step.
    """

    colour: object
    render: object
    gain_linear: np.ndarray
    ciede2000_steps: tuple

    def to_dict(self) -> dict:
        return {"gain_linear": [float(g) for g in self.gain_linear],
                "ciede2000_steps": [float(d) for d in self.ciede2000_steps],
                "base_srgb": [float(c) for c in self.colour.base_srgb]}


def render_colour_of(colour):
    """A render ``HairColour`` from a photo ``HairColour`` (shadow/base/highlight), a render
    ``HairColour``, or None (the default)."""
    from photohair.render import HairColour as RenderColour

    if colour is None:
        return RenderColour()
    if isinstance(colour, RenderColour):
        return colour
    return RenderColour(tuple(colour.base), tuple(colour.highlight), tuple(colour.shadow))


def _median_lab(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    from photohair.validate.metrics import _median_lab as median

    return median(rgb, mask)


def _scaled(colour, gain):
    from photohair.render import HairColour as RenderColour
    from photohair.render.shading import linear_to_srgb, srgb_to_linear

    def f(c):
        return tuple(float(v) for v in np.clip(linear_to_srgb(srgb_to_linear(np.asarray(c)) * gain), 0.0, 1.0))

    return RenderColour(f(colour.base_srgb), f(colour.highlight_srgb), f(colour.shadow_srgb))


def calibrate_colour(render_fn: Callable, target_lab, colour=None, *, steps: int = 2,
                     tolerance_de: float = 0.5, first_render=None) -> ColourCalibration:
    """Scale the render colours until the render's median hair colour is ``target_lab``.

    Parameters
    ----------
    render_fn : callable(HairColour) -> RenderResult
        Renders the hair with these colours (``rgba`` and ``hair_mask`` at least).
    target_lab : (3,) array
        The photo's median hair colour, CIELAB (D65), as
        :func:`photohair.validate.metrics.colour_difference_ciede2000` measures it.
    colour : HairColour (photo or render), optional
        The starting colours (the photo's k-means colours).
    steps : int
        At most this many re-renders.
    tolerance_de : float
        Stop once the CIEDE2000 difference is below this.
    first_render : RenderResult, optional
        A render with ``colour`` already made (saves one render).

    Returns
    -------
    ColourCalibration
    """
    from photohair.render.shading import srgb_to_linear

    target = np.asarray(target_lab, dtype=np.float64)
    target_lin = srgb_to_linear(np.clip(lab_to_srgb(target[None].astype(np.float32))[0], 1e-4, 1.0))
    colour = render_colour_of(colour)
    render = first_render if first_render is not None else render_fn(colour)
    total = np.ones(3)
    history = []
    for k in range(steps + 1):
        mask = np.asarray(render.hair_mask, bool)
        if not mask.any():
            history.append(float("nan"))
            break
        med = _median_lab(render.rgba[..., :3], mask)
        de = float(deltaE_ciede2000(med, target))
        history.append(de)
        if de <= tolerance_de or k == steps:
            break
        med_lin = srgb_to_linear(np.clip(lab_to_srgb(med[None].astype(np.float32))[0], 1e-4, 1.0))
        gain = np.clip(target_lin / med_lin, 1.0 / MAX_GAIN, MAX_GAIN)
        total = total * gain
        colour = _scaled(colour, gain)
        render = render_fn(colour)
    return ColourCalibration(colour, render, total, tuple(history))
