"""A batch on a Dask cluster across machines (issue 15), with ``dask.distributed`` only.

``--scheduler tcp://HOST:PORT`` connects a :class:`distributed.Client` to an existing cluster
(started with ``dask scheduler`` and ``dask worker`` on each machine, or any Dask deployment) and
runs the same :func:`photohair.batch.tasks.execute` on its workers: no scheduler or socket
protocol of photohair's own.  ``pip install photohair[distributed]`` brings Dask.

**Shared file system.**  Tasks carry paths, not data: every worker must read the project files
and the files they name (head mesh, photo) and write the output folder, under the same paths as
the machine that starts the batch (an NFS/SMB/Lustre mount at the same place everywhere).
:func:`check_shared_filesystem` tests that up front: the client writes a probe file into the
output folder and each worker must read it back, write beside it and see every project file; a
worker that cannot gets a :class:`~photohair.errors.BatchError` naming it and what it misses,
before any work starts.

Each worker is prepared by :class:`PhotohairWorkerPlugin` (its thread budget: the worker
machine's cores shared by the workers on it; the warm-up project); the first task on a worker
warms the pipeline, later ones find it warm.  Run workers with ``--nthreads 1`` and one worker
process per core (``dask worker --nworkers N --nthreads 1``) for the same layout as the local pool.
"""

from __future__ import annotations

import os
import uuid
from collections import Counter
from pathlib import Path
from typing import Callable

from photohair.batch.tasks import BatchTask, execute
from photohair.errors import BatchError

__all__ = ["run_dask", "check_shared_filesystem", "PhotohairWorkerPlugin", "INSTALL_HINT"]

INSTALL_HINT = "pip install 'photohair[distributed]' (dask.distributed)"
#: Seconds to wait for the scheduler to answer and for at least one worker.
CONNECT_TIMEOUT_S = 20


def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise BatchError(f"--scheduler needs dask.distributed, which is not installed: "
                         f"{INSTALL_HINT}") from exc
    return distributed


try:  # the plugin base class when Dask is there; a plain object otherwise (never used then)
    from distributed.diagnostics.plugin import WorkerPlugin as _PluginBase
except ImportError:  # pragma: no cover - exercised only without the extra
    _PluginBase = object


class PhotohairWorkerPlugin(_PluginBase):
    """Prepares each Dask worker for photohair tasks: numba/BLAS thread budget, warm-up project.

    Parameters
    ----------
    threads_by_host : dict
        ``{host: numba threads per worker}`` (the host's cores over its workers).
    warm_project : str, optional
        Project file whose tiny build warms the worker on its first task.
    """

    name = "photohair-batch"

    def __init__(self, threads_by_host: dict, warm_project: str | None = None):
        self.threads_by_host = dict(threads_by_host)
        self.warm_project = warm_project

    def setup(self, worker) -> None:
        from photohair.batch.worker import configure

        host = _host_of(getattr(worker, "address", ""))
        configure(self.threads_by_host.get(host), self.warm_project)


def _host_of(address: str) -> str:
    a = address.split("://", 1)[-1]
    return a.rsplit(":", 1)[0] if ":" in a else a


def _worker_cores() -> int:
    from photohair.batch.local import available_cores

    return available_cores()


def _probe(probe_path: str, token: str, out_dir: str, projects: list) -> list:
    """Run on each worker: what this worker cannot see or write (empty list: all good)."""
    problems = []
    try:
        with open(probe_path, encoding="utf-8") as f:
            if f.read().strip() != token:
                problems.append(f"{probe_path} has other content here (another file system "
                                f"mounted at the same path?)")
    except OSError as exc:
        problems.append(f"cannot read the output folder's probe file {probe_path} "
                        f"({exc.strerror or exc})")
    mine = Path(out_dir) / f".photohair-batch-probe-{token}-{os.getpid()}"
    try:
        mine.write_text(token, encoding="utf-8")
        mine.unlink()
    except OSError as exc:
        problems.append(f"cannot write into the output folder {out_dir} ({exc.strerror or exc})")
    missing = [p for p in projects if not os.path.isfile(p)]
    if missing:
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        problems.append(f"cannot see {len(missing)} of the {len(projects)} project files: "
                        f"{', '.join(missing[:3])}{more}")
    return problems


def check_shared_filesystem(client, out_dir: Path, projects: list[str]) -> None:
    """Check that every worker of ``client`` reads and writes the batch's paths as we do.

    Raises
    ------
    BatchError
        Naming each worker that cannot read the probe file written into ``out_dir``, write into
        ``out_dir`` or see the project files, and explaining the shared-file-system assumption.
    """
    token = uuid.uuid4().hex
    probe = Path(out_dir) / f".photohair-batch-probe-{token}"
    probe.write_text(token, encoding="utf-8")
    try:
        answers = client.run(_probe, str(probe), token, str(out_dir), list(projects))
    finally:
        probe.unlink(missing_ok=True)
    bad = {w: p for w, p in answers.items() if p}
    if bad:
        lines = "; ".join(f"worker {w}: " + ", ".join(p) for w, p in sorted(bad.items()))
        raise BatchError(
            f"{len(bad)} of the {len(answers)} Dask workers do not see this batch's files. "
            f"photohair batch assumes a shared file system: the project files, the meshes and "
            f"photos they name, and the output folder must be reachable by every worker under "
            f"the same paths as here (mount the share at the same place on every machine). "
            f"{lines}")


def _connect(scheduler: str):
    distributed = _import_distributed()
    try:
        client = distributed.Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise BatchError(f"cannot connect to the Dask scheduler {scheduler!r}: {exc}. Give "
                         f"--scheduler as tcp://HOST:PORT of a running `dask scheduler`") from exc
    return distributed, client


def run_dask(tasks: list[BatchTask], on_row: Callable[[BatchTask, dict], None], *,
             scheduler: str, out_dir: Path, warm_project: str | None = None) -> dict:
    """Run ``tasks`` on the Dask cluster at ``scheduler``; ``on_row(task, row)`` as each ends.

    Returns facts about the cluster (``workers``, ``threads``) for the batch's table.

    Raises
    ------
    BatchError
        Dask missing, scheduler unreachable, no worker, or the shared-file-system check failed.
    """
    distributed, client = _connect(scheduler)
    try:
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
        except (TimeoutError, OSError) as exc:
            raise BatchError(f"the Dask scheduler {scheduler} has no worker (waited "
                             f"{CONNECT_TIMEOUT_S} s): start some with `dask worker "
                             f"{scheduler}`") from exc
        workers = client.scheduler_info().get("workers", {})
        check_shared_filesystem(client, out_dir, [t.project for t in tasks])
        cores = client.run(_worker_cores)
        per_host = Counter(_host_of(w) for w in workers)
        threads_by_host = {}
        for w in workers:
            h = _host_of(w)
            threads_by_host[h] = max(1, int(cores.get(w, 1)) // max(1, per_host[h]))
        client.register_plugin(PhotohairWorkerPlugin(threads_by_host, warm_project),
                               name="photohair-batch")
        if not tasks:
            return {"workers": len(workers)}
        run_id = uuid.uuid4().hex[:8]
        futures = client.map(execute, tasks, pure=False,
                             key=[f"photohair-{t.kind}-{t.name}-{run_id}" for t in tasks])
        by_key = {f.key: t for f, t in zip(futures, tasks)}
        try:
            for fut in distributed.as_completed(futures):
                task = by_key[fut.key]
                try:
                    row = fut.result()
                except Exception as exc:  # a worker lost mid-task more often than allowed
                    row = {"name": task.name, "kind": task.kind, "status": "failed",
                           "project": task.project, "output": task.out_dir,
                           "error": f"the Dask task failed: {type(exc).__name__}: {exc}",
                           "error_type": type(exc).__name__, "wall_s": None}
                on_row(task, row)
        except BaseException:
            client.cancel(futures)
            raise
        return {"workers": len(workers),
                "threads": sum(int(i.get("nthreads", 0)) for i in workers.values())}
    finally:
        client.close()
