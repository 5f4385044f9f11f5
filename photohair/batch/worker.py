"""Warm batch workers: what every project needs, loaded once per worker process (issue 15).

A cold ``photohair build`` spends ~3 s before its first useful step: importing numpy, scipy,
trimesh, OpenCV and photohair (~1.8 s), loading the compiled numba kernels from their on-disk
cache (~0.5 s), creating an EGL context (~0.4 s) and reading the head mesh and its distance
field (~0.3 s).  A batch worker pays that once: :func:`configure` (the process pool's
initializer, or the Dask worker plugin's ``setup``) sets the thread budget before numpy and numba
are imported, and :func:`warm_up` imports the pipeline, builds one tiny hairstyle of the batch's
first project (which loads its head into the head cache and every kernel the build calls) and
creates the GL context of the thread that will render.  :func:`ensure_warm`, called by each task,
makes that thread's GL context and numba thread count on first use (Dask runs tasks on its own
executor threads; the GL context and numba's thread count are per thread).

A worker of the local pool also watches its parent (:mod:`photohair.parent_watch`): when the
batch process dies (killed, crashed), the worker exits within a second instead of running on.
"""

from __future__ import annotations

import os
import sys
import threading
import time

from photohair.parent_watch import die_with_parent

__all__ = ["configure", "warm_up", "ensure_warm", "state", "init_pool_worker"]

_STATE: dict = {"configured": False, "warm": False, "numba_threads": None, "warm_s": None,
                "warm_project": None}
_local = threading.local()
_lock = threading.Lock()

#: Environment variables that cap the threads of BLAS/OpenMP libraries in a worker.
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def state() -> dict:
    """A copy of this process's worker state (configured, warm, numba_threads, warm_s)."""
    return dict(_STATE, pid=os.getpid())


def configure(numba_threads: int | None = None, warm_project: str | None = None) -> None:
    """Set this worker's thread budget and warm-up project (before numpy/numba are imported).

    Parameters
    ----------
    numba_threads : int, optional
        Threads of the compiled statics kernel (and of BLAS) in this process; with N workers on
        C cores, C // N keeps the machine busy without oversubscribing it.  None: leave numba's
        default (all cores).
    warm_project : str, optional
        A project file whose tiny build warms the head cache and the kernels.
    """
    with _lock:
        if numba_threads:
            n = str(int(numba_threads))
            for var in _THREAD_VARS:
                os.environ[var] = n
            if "numba" not in sys.modules:
                os.environ["NUMBA_NUM_THREADS"] = n
        _STATE.update(configured=True, numba_threads=numba_threads, warm_project=warm_project)


def _set_numba_threads() -> None:
    n = _STATE.get("numba_threads")
    if not n:
        return
    import numba

    numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))


def _warm_process() -> None:
    with _lock:
        if _STATE["warm"]:
            return
        t0 = time.perf_counter()
        import photohair.io  # noqa: F401
        import photohair.style  # noqa: F401
        import photohair.validate.report  # noqa: F401

        _set_numba_threads()
        path = _STATE.get("warm_project")
        if path:
            try:
                from photohair.io import load_project
                from photohair.style import build_hairstyle

                build_hairstyle(load_project(path).with_settings(guides=8, strands=40))
            except Exception:  # a broken first project: its own task reports why
                pass
        _STATE["warm"] = True
        _STATE["warm_s"] = time.perf_counter() - t0


def _warm_thread() -> None:
    if getattr(_local, "ready", False):
        return
    _set_numba_threads()
    try:
        from photohair.render.context import get_renderer

        get_renderer(64, 64)
    except Exception:  # no GL here: a task that renders reports the RenderError itself
        pass
    _local.ready = True


def warm_up(*, gl: bool = True) -> float:
    """Import the pipeline, warm the kernels and the head cache (a tiny build of the warm-up
    project) and, with ``gl``, this thread's GL context; returns the seconds it took."""
    t0 = time.perf_counter()
    _warm_process()
    if gl:
        _warm_thread()
    return time.perf_counter() - t0


def ensure_warm() -> None:
    """Warm this process (once) and this thread (its numba thread count and GL context, once
    per thread); what each task calls first."""
    if not _STATE["warm"]:
        _warm_process()
    _warm_thread()


def init_pool_worker(numba_threads: int | None, warm_project: str | None,
                     parent_pid: int | None = None) -> None:
    """Initializer of the local process pool's workers: watch the parent (``parent_pid``, the
    batch process, given so that a parent that died before this ran is noticed too), configure,
    warm up."""
    die_with_parent(parent_pid)
    configure(numba_threads, warm_project)
    warm_up(gl=True)
