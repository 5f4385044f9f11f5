"""The app's long work as plain functions for a worker *process* (issue 7: never freeze the window).

The strand solver's kernels hold Python's global interpreter lock while they run, so a full
update (paper Section 3.1: "a few seconds ... for the 40 guide strands") on a thread of the GUI
process would stall the window's frame loop for seconds.  The app therefore runs the scalp
(Section 3.2), the example solves (Section 3.4's "immediate" update) and the full update in
worker processes (``spawn``; one for the quick jobs, one for the full update), and only arrays
cross the process boundary.  Each process keeps its own head cache (mesh, distance field).
Progress of a full update comes back through a queue set up by :func:`init_worker`.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from photohair.app.state import ExampleView, HairstyleView
from photohair.parent_watch import die_with_parent

__all__ = ["init_worker", "warm_up", "scalp_job", "example_job", "build_job", "head_for"]

_HEADS: dict = {}
_INFERRED: dict = {}
_PROGRESS: Any = None
#: The examples' inferences of this worker's earlier full updates (photohair.sketch.memo).
_MEMO: Any = None


#: Scheduling niceness of the worker processes: the window's frame loop comes first, then the
#: quick jobs (the live preview of a stroke), then the full update.
NICE_QUICK = 0
NICE_FULL = 4


def init_worker(progress_queue=None, nice: int = 0, parent_pid: int | None = None) -> None:
    """Process initializer: die with the app, remember the progress queue, lower the priority."""
    global _PROGRESS
    if parent_pid is not None:
        die_with_parent(parent_pid)
    _PROGRESS = progress_queue
    if nice:
        try:
            os.nice(nice)
        except OSError:
            pass


def head_for(path: str):
    """The head of a mesh path, loaded once per process (the bundled head through default_head)."""
    if path not in _HEADS:
        from photohair.app.files import DEFAULT_HEAD_MESH
        from photohair.head import default_head, load_head
        same = os.path.abspath(path) == os.path.abspath(DEFAULT_HEAD_MESH)
        _HEADS[path] = default_head() if same else load_head(path)
    return _HEADS[path]


def warm_up(head_path: str) -> float:
    """Load the head, its distance field and the solver kernels (the first solve is slower)."""
    t0 = time.perf_counter()
    head = head_for(head_path)
    head.distance_field
    from photohair.strand import StrandParams, solve_statics
    solve_statics(StrandParams(length_m=0.05), np.zeros((1, 3)), np.array([[0.0, -1.0, 0.0]]),
                  elements=4, check_stability=False)
    return time.perf_counter() - t0


def scalp_job(head_path: str, points: np.ndarray):
    """The scalp of a hairline stroke (Section 3.2)."""
    from photohair.head import scalp_from_hairline
    return scalp_from_hairline(head_for(head_path), points)


def example_job(key: tuple, head_path: str, scalp, points: np.ndarray,
                overrides: dict | None) -> ExampleView:
    """One example stroke -> its solved strand on the head, with the user's overrides applied."""
    from photohair.style import solve_example
    t0 = time.perf_counter()
    head = head_for(head_path)
    base = key[:3] + key[4:]  # the strand model too
    model = key[4] if len(key) > 4 else "paper"
    if overrides and base in _INFERRED:
        ex = solve_example(head, scalp, points, overrides=overrides, model=model)
        inferred = _INFERRED[base]
    else:
        ex = solve_example(head, scalp, points, model=model)
        inferred = _INFERRED[base] = ex.params
        if overrides:
            ex = solve_example(head, scalp, points, overrides=overrides, model=model)
    report = ex.report.to_dict() if hasattr(ex.report, "to_dict") else dict(ex.report or {})
    report = {k: v for k, v in report.items() if not isinstance(v, list) or len(v) < 8}
    return ExampleView(key[0], key, np.asarray(ex.points_m, dtype=np.float64), ex.params,
                       inferred, report, time.perf_counter() - t0)


def build_job(project, scalp, token: int, overrides: dict | None = None) -> HairstyleView:
    """The full head of hair (Section 3) of a project, reduced to what the app shows; the
    examples an earlier update of this worker inferred from the same inputs are reused."""
    from photohair.style import build_hairstyle

    def progress(stage: str, fraction: float) -> None:
        if _PROGRESS is not None:
            _PROGRESS.put((token, str(stage), float(fraction)))

    global _MEMO
    if _MEMO is None:
        from photohair.sketch.memo import InferenceMemo
        _MEMO = InferenceMemo()
    hs = build_hairstyle(project, head=head_for(project.head_mesh), scalp=scalp,
                         progress=progress, overrides=overrides or None, infer=_MEMO)
    summary = hs.summary() if hasattr(hs, "summary") else {}
    return HairstyleView(np.asarray(hs.guides_m), np.asarray(hs.strands_m),
                         hs.strand_widths_m, tuple(float(c) for c in hs.colour),
                         dict(hs.timings), summary)
