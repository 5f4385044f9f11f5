"""Project -> Hairstyle: which build a project gets (paper Section 3; issue 16).

:func:`build_hairstyle` is the one entry point the app, the CLI, batch and the reports call.  A
project with ties or braids gets the tied build (:func:`photohair.style.updo.build_updo`, which
builds its loose hair with the plain build first); every other project gets the plain build of
the paper, :func:`photohair.style.hairstyle.build_loose`.  Both take and return the same things.
"""

from __future__ import annotations

from typing import Callable

from photohair.head import Head
from photohair.head.scalp import Scalp
from photohair.style.hairstyle import Hairstyle, Progress, build_loose
from photohair.style.updo import build_updo, has_updo

__all__ = ["build_hairstyle"]


def build_hairstyle(project, *, head: Head | None = None, progress: Progress | None = None,
                    scalp: Scalp | None = None, overrides: dict | None = None,
                    infer: Callable | None = None) -> Hairstyle:
    """Build the full head of hair of a project (paper Section 3; ties and braids, issue 16).

    Parameters
    ----------
    project : photohair.io.Project
        Strokes in side-view metres: one hairline, 1+ strand strokes, optional volume, cut,
        parting, direction, tie and braid strokes; optional face sphere; settings (guides,
        strands, seed, ...).
    head : Head, optional
        The project's head if already loaded (else loaded from ``project.head_mesh``).
    progress : callable(stage, fraction), optional
    scalp : Scalp, optional
        A scalp already computed from this project's hairline (the app caches it).
    overrides : dict, optional
        ``{stroke_id: {StrandParams field: value}}``: parameters the user set after the
        inference (the app's sliders, "dry/wet, smooth/curly"), applied to those examples.
    infer : callable, optional
        Replaces :func:`photohair.sketch.infer_strand` (same signature), e.g. a memo of it
        when only settings change between builds (``photohair.validate.fit``).

    Raises
    ------
    ScalpError, StrokeError
        With a message naming the stroke and the problem (e.g. a parting off the scalp, a
        direction stroke off the head, a tie without a tail); nothing is modified.
    """
    build = build_updo if has_updo(project) else build_loose
    return build(project, head=head, progress=progress, scalp=scalp, overrides=overrides,
                 infer=infer)
