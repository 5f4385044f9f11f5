"""The app's background work: the scalp, the example strands, the full update (paper Section 3.1).

Each example strand is solved "immediately" (about a tenth of a second) after it is drawn, and
the whole head on the update key.  :class:`DerivedJobs` submits that work to worker threads, or
to two worker processes (:mod:`photohair.app.jobs`, what the GUI uses), keyed by what it was
computed from; :meth:`DerivedJobs.poll` applies finished results on the GUI thread and drops a
result whose key is not the current project's any more.

:class:`DerivedJobs` is a part of :class:`~photohair.app.controller.Controller`.
"""

from __future__ import annotations

import concurrent.futures
import concurrent.futures.process
import dataclasses
import functools
import hashlib
import inspect
import os
import time
import traceback
from typing import Any, Callable

import numpy as np

import photohair.app.jobs as jobs  # not via the package: its __init__ imports this module
from photohair.app.actions import guarded as _guarded
from photohair.app.state import ExampleView
from photohair.errors import PhotohairError, StrokeError
from photohair.io import Stroke

__all__ = ["DerivedJobs", "resample_strand"]


def resample_strand(points_m: np.ndarray, n: int) -> np.ndarray:
    """A polyline (k, 3) resampled to ``n`` points evenly in arc length (root and tip kept)."""
    p = np.asarray(points_m, dtype=np.float64)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0:
        return np.repeat(p[:1], n, axis=0)
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, p[:, i]) for i in range(3)], axis=1)


def _points_key(points: np.ndarray) -> str:
    return hashlib.sha1(np.ascontiguousarray(points, dtype=np.float64).tobytes()).hexdigest()[:16]


def _accepts(fn: Callable, name: str) -> bool:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return False
    return name in sig.parameters or any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())


@dataclasses.dataclass
class _Job:
    kind: str            # "scalp", "example", "full"
    key: Any             # what it was computed from (stale test)
    future: concurrent.futures.Future
    submitted_s: float


class DerivedJobs:
    """Scalp, examples and full updates on workers (a part of the Controller)."""

    def _make_pools(self) -> None:
        """Start (or restart, after a worker process died) the two worker processes."""
        import multiprocessing
        ctx = multiprocessing.get_context("spawn")
        self._progress_q = ctx.Queue()
        me = os.getpid()  # the workers end themselves when this process dies (even kill -9)
        self._qp = concurrent.futures.ProcessPoolExecutor(
            1, mp_context=ctx, initializer=jobs.init_worker,
            initargs=(None, jobs.NICE_QUICK, me))
        self._fp = concurrent.futures.ProcessPoolExecutor(
            1, mp_context=ctx, initializer=jobs.init_worker,
            initargs=(self._progress_q, jobs.NICE_FULL, me))
        head_path = self.state.project.head_mesh
        self._qp.submit(jobs.warm_up, head_path)
        self._fp.submit(jobs.warm_up, head_path)

    # --- derived data: scalp and example strands (worker threads) -----------------------
    def _scalp_key(self):
        h = self.state.project.hairline
        if h is None:
            return None
        return (self.state.project.head_mesh, _points_key(h.points))

    def _example_key(self, stroke: Stroke) -> tuple:
        ov = self.state.overrides.get(stroke.id, {})
        return (stroke.id, _points_key(stroke.points), self.state.scalp_key,
                tuple(sorted(ov.items())), self.state.project.settings.strand_model)

    def _submit(self, pool, kind: str, key, fn, *args, **kwargs) -> None:
        if self.synchronous:
            fut: concurrent.futures.Future = concurrent.futures.Future()
            try:
                fut.set_result(fn(*args, **kwargs))
            except BaseException as exc:  # noqa: BLE001 - handed to poll like a worker's
                fut.set_exception(exc)
        else:
            try:
                fut = pool.submit(fn, *args, **kwargs)
            except concurrent.futures.process.BrokenProcessPool:
                # a worker process died (out of memory, a crash in native code): start new
                # ones and try once more; the project itself is never in a worker
                self.report_error("worker", "a worker process died; restarted it")
                qp_dead = pool is self._qp
                self._make_pools()
                pool = self._qp if qp_dead else self._fp
                fut = pool.submit(fn, *args, **kwargs)
        self._jobs.append(_Job(kind, key, fut, self.clock()))
        if self.synchronous:
            self.poll()

    def _pending(self, kind: str, key=None) -> bool:
        return any(j.kind == kind and (key is None or j.key == key) and not j.future.done()
                   for j in self._jobs)

    def _sync_derived(self) -> None:
        """Start the jobs the current project needs (scalp, then examples) and drop old results."""
        st = self.state
        key = self._scalp_key()
        if key != st.scalp_key:
            st.scalp, st.scalp_key = None, None
            st.examples.clear()
            if key is not None and not self._pending("scalp", key):
                if self.processes:
                    self._submit(self._qp, "scalp", key, jobs.scalp_job, st.project.head_mesh,
                                 st.project.hairline.points)
                else:
                    self._submit(self._quick, "scalp", key, self._compute_scalp,
                                 st.project.hairline.points)
            return
        if st.scalp is None:
            return
        wanted = {s.id: self._example_key(s) for s in st.project.strand_strokes}
        for sid in list(st.examples):
            if sid not in wanted or st.examples[sid].key != wanted[sid]:
                del st.examples[sid]
        for s in st.project.strand_strokes:
            k = wanted[s.id]
            if s.id not in st.examples and not self._pending("example", k):
                ov = dict(st.overrides.get(s.id, {}))
                if self.processes:
                    self._submit(self._qp, "example", k, jobs.example_job, k,
                                 st.project.head_mesh, st.scalp, s.points, ov)
                else:
                    self._submit(self._quick, "example", k, self._compute_example, k, s.points,
                                 ov, st.scalp)

    def _compute_scalp(self, points):
        return self._scalp_of(self.head(), points)

    def _compute_example(self, key, points, overrides, scalp) -> ExampleView:
        t0 = time.perf_counter()
        head = self.head()
        solve = self._style("solve_example")
        base_key = key[:3] + key[4:]  # the strand model too
        if len(key) > 4 and _accepts(solve, "model"):  # the project's strand model
            solve = functools.partial(solve, model=key[4])
        if overrides and _accepts(solve, "overrides"):
            ex = solve(head, scalp, points, overrides=overrides)
            params, pts = ex.params, np.asarray(ex.points_m, dtype=np.float64)
            inferred = self._inferred.get(base_key)
            if inferred is None:
                # the inferred values are those of the overridden params minus the overrides:
                # read them back from the report where it has them
                inferred = params
        else:
            ex = solve(head, scalp, points)
            inferred = ex.params
            self._inferred[base_key] = inferred
            params, pts = inferred, np.asarray(ex.points_m, dtype=np.float64)
            if overrides:
                params = inferred.replace(**overrides)
                pts = self._resolve_with(params, pts, head)
        report = ex.report.to_dict() if hasattr(ex.report, "to_dict") else dict(ex.report or {})
        return ExampleView(key[0], key, pts, params, inferred, report,
                           time.perf_counter() - t0)

    @staticmethod
    def _resolve_with(params, pts: np.ndarray, head) -> np.ndarray:
        """Solve one strand with other parameters from the same root and root direction."""
        from photohair.strand import SignedDistanceObstacle, solve_statics
        root = pts[0]
        d = pts[1] - pts[0]
        d = d / max(np.linalg.norm(d), 1e-12)
        obstacles = ()
        try:
            sdf = head.distance_field
            obstacles = (SignedDistanceObstacle(sdf.origin, sdf.spacing_m, sdf.values),)
        except (AttributeError, PhotohairError):
            pass
        res = solve_statics(params, root[None], d[None], obstacles=obstacles)
        return res.points[0]

    # --- full update --------------------------------------------------------------------
    @_guarded("update")
    def update_all(self) -> bool:
        """Build the whole head of hair in a worker (the paper's update key); progress shown."""
        st = self.state
        if st.project.hairline is None:
            raise StrokeError("draw the hairline (mode H) and at least one example strand "
                              "(mode S) before updating the whole head")
        if not st.project.strand_strokes:
            raise StrokeError("draw at least one example strand (mode S) before updating")
        if self._pending("full", st.revision):
            return False
        if self.processes:
            scalp = st.scalp if st.scalp_key == self._scalp_key() else None
            st.progress = ("starting", 0.0)
            st.status = "updating the whole head..."
            self._submit(self._fp, "full", st.revision, jobs.build_job, st.project, scalp,
                         st.revision, {k: dict(v) for k, v in st.overrides.items()})
            return True
        build = self._style("build_hairstyle")
        project = st.project
        overrides = {k: dict(v) for k, v in st.overrides.items()}
        scalp = st.scalp if st.scalp_key == self._scalp_key() else None
        st.progress = ("starting", 0.0)
        st.status = "updating the whole head..."

        def progress(stage: str, fraction: float) -> None:
            st.progress = (str(stage), float(fraction))

        def run():
            kwargs: dict = {"progress": progress}
            if _accepts(build, "head"):
                kwargs["head"] = self.head()
            if scalp is not None and _accepts(build, "scalp"):
                kwargs["scalp"] = scalp
            if overrides and _accepts(build, "overrides"):
                kwargs["overrides"] = overrides
            return build(project, **kwargs)

        self._submit(self._full, "full", st.revision, run)
        return True

    @property
    def busy(self) -> bool:
        """Whether any worker job is still running."""
        return any(not j.future.done() for j in self._jobs)

    def poll(self) -> bool:
        """Apply finished worker results on the calling (GUI) thread; True if anything changed.

        A result computed for a project (scalp, stroke, overrides, revision) that is not the
        current one any more is dropped.
        """
        st = self.state
        changed = False
        if self.processes:
            import queue
            while True:
                try:
                    token, stage, fraction = self._progress_q.get_nowait()
                except (queue.Empty, OSError, ValueError):
                    break
                if token == st.revision and self._pending("full", token):
                    st.progress = (stage, fraction)
        done = [j for j in self._jobs if j.future.done()]
        if not done:
            return False
        self._jobs = [j for j in self._jobs if j not in done]
        resync = False
        for job in done:
            exc = job.future.exception()
            if job.kind == "scalp":
                if job.key != self._scalp_key():
                    continue  # stale
                if exc is not None:
                    self._job_error("scalp", exc)
                    continue
                if job.future.result() is None:
                    continue
                st.scalp, st.scalp_key = job.future.result(), job.key
                resync = changed = True
            elif job.kind == "example":
                s = self._stroke_or_none(job.key[0])
                if s is None or self._example_key(s) != job.key:
                    continue  # stale: the stroke, the scalp or its overrides changed
                if exc is not None:
                    self._job_error("example strand", exc)
                    continue
                st.examples[s.id] = job.future.result()
                changed = True
            elif job.kind == "full":
                if job.key != st.revision:
                    st.progress = None
                    st.status = "the full update was dropped: the project changed meanwhile " \
                                "(press U again)"
                    changed = True
                    continue
                st.progress = None
                if exc is not None:
                    self._job_error("update", exc)
                    continue
                st.hairstyle, st.hairstyle_revision = job.future.result(), job.key
                st.status = "whole head updated"
                changed = True
        if resync:
            self._sync_derived()
        if changed:
            for cb in list(self.on_change):
                cb()
        return changed

    def _message(self, exc: PhotohairError) -> str:
        """An error's message; over a photo, its places also in photo pixels."""
        from photohair.validate.photo_project import photo_px_error
        return photo_px_error(exc, self.state.registration)

    def _job_error(self, what: str, exc: BaseException) -> None:
        if isinstance(exc, PhotohairError):
            self.report_error(what, self._message(exc))
        else:
            self.report_error(what, f"{type(exc).__name__}: {exc}")
            traceback.print_exception(exc)

    def _stroke_or_none(self, sid: str):
        for s in self.state.project.strokes:
            if s.id == sid:
                return s
        return None

    def wait_idle(self, timeout_s: float = 30.0) -> bool:
        """Block until every worker job is finished and applied (scripts, tests, benchmarks)."""
        end = time.monotonic() + timeout_s
        while True:
            self.poll()
            if not self._jobs:
                return True
            if time.monotonic() > end:
                return False
            concurrent.futures.wait([j.future for j in self._jobs], timeout=0.05,
                                    return_when=concurrent.futures.FIRST_COMPLETED)

    def shutdown(self) -> None:
        """Stop the worker threads (running jobs finish; their results are dropped)."""
        self._quick.shutdown(wait=False, cancel_futures=True)
        self._full.shutdown(wait=False, cancel_futures=True)
        if self.processes:
            for pool in (self._qp, self._fp):
                procs = list(getattr(pool, "_processes", {}).values())
                pool.shutdown(wait=False, cancel_futures=True)
                for proc in procs:   # a running solve's result would be dropped anyway
                    if proc.is_alive():
                        proc.terminate()

    # --- what the result view draws -----------------------------------------------------
    def result_strands(self, nodes: int = 32, max_strands: int = 4000) -> np.ndarray:
        """The strands to render: the full head if current (or being rebuilt), else the examples.

        Returns (S, nodes, 3) metres (the examples resampled to a common node count).
        """
        st = self.state
        if st.hairstyle is not None and (st.hairstyle_current or not st.examples):
            hs = st.hairstyle
            strands = np.asarray(hs.strands_m if len(hs.strands_m) else hs.guides_m)
            if len(strands) > max_strands:
                idx = np.linspace(0, len(strands) - 1, max_strands).astype(int)
                strands = strands[idx]
            return strands
        ex = st.example_strands()
        if not ex:
            return np.zeros((0, nodes, 3))
        return np.stack([resample_strand(p, nodes) for p in ex])
