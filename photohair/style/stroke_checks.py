"""A stroke checked on the head as soon as it is drawn (issue 16), as the build would check it.

The app calls :func:`check_stroke` when the user releases a parting, direction, tie or braid
stroke, so that a stroke the build would refuse is refused at once, with the build's own message
(:mod:`photohair.style.partings`, :mod:`photohair.style.directions`,
:mod:`photohair.style.ponytail`, :mod:`photohair.style.braid`).
"""

from __future__ import annotations

from photohair.style.directions import direction_samples
from photohair.style.partings import parting_lines

__all__ = ["check_stroke"]


def check_stroke(head, scalp, stroke) -> None:
    """Refuse a parting off the scalp, a direction stroke off the head, a tie inside (or far
    from) the head, a braid without a root (no tie and not on the scalp) (StrokeError naming the
    stroke and where), as the build would; other kinds pass.  The app calls it when a stroke is
    drawn."""
    if stroke.kind == "parting":
        parting_lines(head, scalp, [stroke])
    elif stroke.kind == "direction":
        direction_samples(head, [stroke])
    elif stroke.kind == "tie":
        from photohair.style.ponytail import place_tie  # the tied styles' modules, on use
        place_tie(stroke, head)
    elif stroke.kind == "braid" and stroke.params.get("tie_id") is None and scalp is not None:
        from photohair.style.braid import braid_root
        braid_root(stroke, head, scalp, {})
