"""Local execution of a batch: a pool of warm worker processes on this machine (issue 15).

:class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start method (no fork of a
process that holds threads, numba's thread pool or a GL context), ``N`` workers each initialised
once by :func:`photohair.batch.worker.init_pool_worker` (imports, kernels, head cache, one EGL
context) and given ``cores // N`` numba threads.  This is the default when no Dask scheduler is
named: it needs nothing beyond the standard library, starts in the time the workers take to
import, and a task costs one pickle of a small record each way.

A worker that dies (a segfault in a driver, the out-of-memory killer) breaks the pool: the
unfinished tasks are run again on a fresh pool, and a task left unfinished by two such deaths is
reported failed ("the worker process died") so that one poison project cannot stop the batch.
On an interrupt the queued tasks are cancelled and the workers terminated; each worker also exits
by itself when the batch process disappears (it watches its parent).
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Callable

from photohair.batch.tasks import BatchTask, execute
from photohair.batch.worker import init_pool_worker

__all__ = ["available_cores", "run_pool", "MAX_ATTEMPTS"]

#: How many worker deaths a task may be caught in before it is reported failed.
MAX_ATTEMPTS = 2


def available_cores() -> int:
    """The cores this process may run on (CPU affinity, else the CPU count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _died_row(task: BatchTask, exc: BaseException) -> dict:
    return {"name": task.name, "kind": task.kind, "status": "failed", "project": task.project,
            "output": task.out_dir, "error": f"the worker process died while running it ({exc})",
            "error_type": type(exc).__name__, "wall_s": None}


def _terminate(pool: ProcessPoolExecutor) -> None:
    for p in list((getattr(pool, "_processes", None) or {}).values()):
        try:
            p.terminate()
        except Exception:
            pass


def run_pool(tasks: list[BatchTask], on_row: Callable[[BatchTask, dict], None], *,
             workers: int, warm_project: str | None = None) -> None:
    """Run ``tasks`` on ``workers`` warm processes, calling ``on_row(task, row)`` as each ends.

    Parameters
    ----------
    tasks : list of BatchTask
    on_row : callable(task, row)
        Called in this process, in completion order.
    workers : int
        Worker processes (at least 1; at most one per task is started).
    warm_project : str, optional
        Project file whose tiny build warms each worker (the batch's first project).
    """
    if not tasks:
        return
    workers = max(1, min(int(workers), len(tasks)))
    threads = max(1, available_cores() // workers)
    ctx = multiprocessing.get_context("spawn")
    attempts = {t: 0 for t in tasks}
    pending = list(tasks)
    while pending:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                   initializer=init_pool_worker,
                                   initargs=(threads, warm_project, os.getpid()))
        broken: list[BatchTask] = []
        futures: dict = {}
        try:
            futures = {pool.submit(execute, t): t for t in pending}
            for fut in as_completed(futures):
                task = futures[fut]
                try:
                    row = fut.result()
                except BrokenProcessPool as exc:
                    attempts[task] += 1
                    if attempts[task] >= MAX_ATTEMPTS:
                        on_row(task, _died_row(task, exc))
                    else:
                        broken.append(task)
                    continue
                except Exception as exc:  # an unpicklable result or the like: one failed row
                    row = _died_row(task, exc)
                    row["error"] = f"{type(exc).__name__}: {exc}"
                on_row(task, row)
        except BaseException:
            for f in futures:
                f.cancel()
            _terminate(pool)
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        pending = broken
