"""The outputs of a build: exports, the guides' solver status and ``summary.json`` (issues 4, 14, 15).

:func:`write_build` is what ``photohair build`` and each project of ``photohair batch build`` do
inside their atomic output folder (:func:`photohair.io.atomic.atomic_output_dir`): build the
hairstyle, write the chosen exports (in the head mesh file's own frame by default, with one
colour per strand: :mod:`photohair.io.hairstyle_export`), record each guide's solver status in the USD guides, and
write ``summary.json`` with the convergence verdict (:func:`convergence_verdict`, the policy of
docs/io.md: any unconverged guide is a warning, fewer than ``min_converged`` of them converged
fails the build, its outputs kept for inspection and marked ``"ok": false``).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

__all__ = ["BuildOutputs", "write_build", "convergence_verdict", "in_photo_pixels",
           "DEFAULT_MIN_CONVERGED"]

#: Fraction of guides that must converge for a build to be ok.
DEFAULT_MIN_CONVERGED = 0.5


@dataclass(frozen=True, eq=False)
class BuildOutputs:
    """What :func:`write_build` wrote.

    Attributes
    ----------
    hairstyle : photohair.style.Hairstyle
    summary : dict
        The content of ``summary.json``.
    files : list of Path
        The export files, at their final place (``out.final``).
    ok : bool
        The convergence verdict.
    problem : str
        Why not every guide converged ("" when all did).
    """

    hairstyle: object
    summary: dict
    files: list
    ok: bool
    problem: str


def convergence_verdict(summary: dict, min_fraction: float) -> tuple[bool, str]:
    """``(ok, message)`` of a build's guide convergence (the policy, docs/io.md).

    Every guide's status is in the summary (``guide_converged``, ``guide_stable``) and in the
    USD guides (``primvars:photohair:converged`` / ``:stable``).  Any unconverged guide gives a
    warning; fewer than ``min_fraction`` converged makes the build fail (exit status 3), its
    outputs still written for inspection but marked ``"ok": false``.
    """
    n = summary["guides"]
    conv = summary["guides_converged"]
    if conv == n:
        return True, ""
    bad = [i for i, c in enumerate(summary["guide_converged"]) if not c]
    which = ", ".join(map(str, bad[:8])) + (" ..." if len(bad) > 8 else "")
    text = (f"{n - conv} of {n} guides did not converge (guides {which}); their shapes are the "
            f"solver's last iterate, not a rest shape; check the face sphere, volume and cut "
            f"strokes and the example strokes")
    if conv < min_fraction * n:
        return False, text + f" (fewer than {min_fraction:.0%} converged: the build failed)"
    return True, text


def in_photo_pixels(project, exc):
    """A build error of a photo project, its places also given in photo pixels (issue 12)."""
    if getattr(exc, "point_uv", None) is None or project.photo is None or project.photo.registration is None:
        return exc
    from photohair.photo import Registration
    from photohair.validate.photo_project import photo_px_error

    return type(exc)(photo_px_error(exc, Registration.from_dict(project.photo.registration)))


def write_build(project, out, *, formats, project_path=None,
                min_converged: float = DEFAULT_MIN_CONVERGED,
                progress: Callable[[str, float], None] | None = None, frame: str = "head",
                up_axis: str = "Y", units: str = "m") -> BuildOutputs:
    """Build ``project`` and write its outputs into the atomic output ``out``.

    Parameters
    ----------
    project : Project
        With any overrides already applied.
    out : photohair.io.atomic.AtomicOutput
        Files go to ``out.file(name)``; ``out.meta["ok"]`` gets the verdict.
    formats : sequence of str
        Export formats (``usdc``, ``usda``, ``abc``, ``hair``, ``ply``, ``obj``), checked by the
        caller.
    project_path : path-like, optional
        Recorded in the summary.
    min_converged : float
        Fraction of guides that must converge for ``ok``.
    progress : callable(stage, fraction), optional
    frame, up_axis, units : str
        Where the exports put the hair (:func:`photohair.io.hairstyle_export.export_frame`):
        by default the head mesh file's own frame, +Y up, metres; recorded in the summary.

    Raises
    ------
    PhotohairError
        What the build raises; for a registered photo project with the places of the problem
        also given in photo pixels (:func:`in_photo_pixels`).
    """
    from photohair.errors import PhotohairError
    from photohair.io.hairstyle_export import export_frame, export_hairstyle
    from photohair.style import build_hairstyle

    try:
        hs = build_hairstyle(project, progress=progress)
    except PhotohairError as exc:  # a photo project's user thinks in photo pixels
        raise in_photo_pixels(project, exc) from exc
    t = time.perf_counter()
    where = export_frame(hs, frame, up_axis, units, head_mesh=project.head_mesh)
    files = []
    for fmt in formats:
        written = export_hairstyle(out.file(f"hair.{fmt}"), hs, where)
        files += [out.final(Path(p).name) for p in written]
    if any(f.startswith("usd") for f in formats):
        from photohair.io.status import annotate_usd_guides

        for fmt in formats:
            if fmt.startswith("usd"):
                annotate_usd_guides(out.file(f"hair.{fmt}"), hs.guide_converged, hs.guide_stable)
    summary = hs.summary()
    summary["timings_s"]["export_s"] = time.perf_counter() - t
    summary["project"] = str(Path(project_path).resolve()) if project_path is not None else None
    summary["frame"] = where
    summary["files"] = [str(f) for f in files]
    ok, problem = convergence_verdict(summary, min_converged)
    summary["ok"] = ok
    out.meta["ok"] = ok
    out.file("summary.json").write_text(json.dumps(summary, indent=1))
    return BuildOutputs(hs, summary, files, ok, problem)
