"""``photohair.batch.run``: many projects, one table of results (issue 15).

The steps: check the output folder and lock it (a second batch on the same ``OUT`` stops at
once), expand the inputs into project files and name them, skip those whose complete outputs are
present and up to date (unless ``force``), run the rest on the local process pool or on a Dask
cluster, and write ``batch.csv``, ``batch.json`` and ``index.html`` after each finished project
and at the end.  Rows come back in the inputs' order, whatever order the workers finished in.

Without a scheduler the batch runs on :mod:`photohair.batch.local`'s process pool rather than a
Dask ``LocalCluster``: the pool needs no optional dependency, starts in the time its workers take
to import (a LocalCluster also starts a scheduler, nannies and a dashboard), and shares the
same task function and warm-up, so a batch gives the same outputs on either.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Callable, Mapping

from photohair.batch.inputs import expand_inputs, project_names
from photohair.batch.progress import BatchProgress
from photohair.batch.tasks import KINDS, BatchTask, skipped_record, up_to_date
from photohair.cli_options import DEFAULT_FORMATS, OVERRIDES, check_formats
from photohair.errors import BatchError

__all__ = ["run", "fit_available", "exit_code"]

#: Settings a batch may override on every project.
OVERRIDABLE = tuple(OVERRIDES)
#: Seconds between rewrites of the table while the batch runs.
TABLE_PERIOD_S = 2.0


def fit_available() -> bool:
    """Whether this photohair has the photo fit (``photohair fit``, issue 12)."""
    import importlib.util

    return importlib.util.find_spec("photohair.validate.fit") is not None


def _check_out(out) -> Path:
    raw = Path(out).expanduser()
    if str(out).strip() == "":
        raise BatchError("the output folder (-o) is empty; give a folder name")
    path = raw.resolve()
    if path.exists() and not path.is_dir():
        raise BatchError(f"-o {raw}: exists and is not a folder; choose a folder for the batch")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BatchError(f"-o {raw}: cannot create it ({exc.strerror or exc})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise BatchError(f"-o {raw}: the folder is not writable")
    return path


def _frame(rows: list[dict], as_frame: bool | None):
    if as_frame is False:
        return rows
    try:
        import pandas  # noqa: F401
    except ImportError:
        if as_frame:
            raise BatchError("as_frame=True needs pandas, which is not installed") from None
        return rows
    from photohair.batch.table import data_frame

    return data_frame(rows)


def exit_code(rows) -> int:
    """0 when no project failed (skipped ones count as done), else 1."""
    if hasattr(rows, "to_dict"):
        rows = rows.to_dict("records")
    return 1 if any(r.get("status") not in ("ok", "skipped") for r in rows) else 0


def run(inputs, out, kind: str = "build", workers: int | None = None,
        scheduler: str | None = None, *, force: bool = False, formats=None,
        settings: Mapping[str, Any] | None = None, thumbnails: bool = True,
        budget_s: float = 60.0, max_evaluations: int | None = None,
        min_converged: float = 0.5,
        progress: Callable[[BatchProgress], None] | None = None,
        as_frame: bool | None = None):
    """Build, report or fit many projects; one output folder each and one table of results.

    Parameters
    ----------
    inputs : str, path or sequence
        Project files, folders (searched recursively for ``*.project.json``) or glob patterns.
    out : path-like
        The batch folder: ``OUT/<name>/`` per project, ``OUT/batch.csv``, ``OUT/batch.json`` and
        ``OUT/index.html``.
    kind : {"build", "report", "fit"}
        What to do to each project (the ``photohair build`` / ``report`` / ``fit`` outputs).
    workers : int, optional
        Local worker processes (default: the cores); ignored with ``scheduler``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://HOST:PORT``) to run the tasks on.
    force : bool
        Redo projects whose outputs are complete and up to date (skipped otherwise).
    formats : sequence of str, optional
        Export formats of a build (default: usdc, hair, ply, obj), checked as ``photohair
        build`` checks them (:func:`photohair.cli_options.check_formats`).
    settings : mapping, optional
        Overrides of ``guides``, ``strands``, ``seed`` applied to every project.
    thumbnails : bool
        Write each project's ``thumbnail.png`` for the index.
    budget_s : float
        Time budget of each project's fit, seconds (``kind="fit"``).
    max_evaluations : int, optional
        At most this many evaluations in each project's fit (``kind="fit"``); None: the
        budget alone stops it.
    min_converged : float
        Fraction of a build's guides that must converge, else the project failed (its outputs
        are kept for inspection; ``photohair build --min-converged``).
    progress : callable(BatchProgress), optional
        Called after each finished (or skipped) project.
    as_frame : bool, optional
        Return a pandas DataFrame (True), a list of dicts (False) or a DataFrame when pandas is
        installed (None, the default).

    Returns
    -------
    list of dict or pandas.DataFrame
        One row per project, in the inputs' order (the DataFrame:
        :func:`photohair.batch.table.data_frame`, the columns of ``batch.csv``; the dicts
        also hold the ``traceback`` of an unexpected failure).

    Raises
    ------
    BatchError
        Bad kind, options or inputs, an unusable output folder, an unreachable Dask cluster or
        one whose workers do not share this file system; raised before any project is run.
    OutputLockedError
        Another batch is writing ``out`` now.
    """
    import photohair
    from photohair.batch.table import write_index, write_tables
    from photohair.io.atomic import output_lock

    if kind not in KINDS:
        raise BatchError(f"unknown batch kind {kind!r}; choose from {', '.join(KINDS)}")
    if kind == "fit" and not fit_available():
        raise BatchError("batch fit: this photohair has no photo fit yet (`photohair fit` comes "
                         "with issue 12); run `photohair batch report` or `build` meanwhile")
    settings = dict(settings or {})
    bad = sorted(set(settings) - set(OVERRIDABLE))
    if bad:
        raise BatchError(f"cannot override {', '.join(bad)} in a batch; only "
                         f"{', '.join(OVERRIDABLE)}")
    for k, v in settings.items():
        if not isinstance(v, int) or isinstance(v, bool) or (k != "seed" and v < 1) or v < 0:
            raise BatchError(f"--{k} must be a {'non-negative' if k == 'seed' else 'positive'} "
                             f"integer, got {v!r}")
    fmts = check_formats(DEFAULT_FORMATS if formats is None else formats, BatchError)
    if kind == "fit" and not (isinstance(budget_s, (int, float)) and budget_s > 0):
        raise BatchError(f"--budget must be a positive number of seconds, got {budget_s!r}")
    if max_evaluations is not None and (not isinstance(max_evaluations, int)
                                        or isinstance(max_evaluations, bool)
                                        or max_evaluations < 1):
        raise BatchError(f"--max-evaluations must be a positive integer, got {max_evaluations!r}")
    if not (isinstance(min_converged, (int, float)) and 0.0 <= min_converged <= 1.0):
        raise BatchError(f"--min-converged must be a fraction in [0, 1], got {min_converged!r}")
    if workers is not None and (not isinstance(workers, int) or isinstance(workers, bool)
                                or workers < 1):
        raise BatchError(f"--workers must be a positive integer, got {workers!r}")
    out_dir = _check_out(out)
    paths = expand_inputs(inputs, exclude=out_dir)

    with output_lock(out_dir):
        names = project_names(paths)
        tasks = [BatchTask(kind=kind, project=str(p), name=n, out_dir=str(out_dir / n),
                           formats=fmts, settings=tuple(sorted(settings.items())),
                           thumbnail=bool(thumbnails), budget_s=float(budget_s),
                           max_evaluations=max_evaluations if kind == "fit" else None,
                           min_converged=float(min_converged))
                 for p, n in zip(paths, names)]
        index = {t: i for i, t in enumerate(tasks)}
        rows: list[dict | None] = [None] * len(tasks)
        prog = BatchProgress(total=len(tasks))
        from photohair.batch.local import available_cores

        n_workers = workers or available_cores()
        meta: dict[str, Any] = {
            "kind": kind, "photohair_version": photohair.__version__,
            "inputs": [str(i) for i in ([inputs] if isinstance(inputs, (str, os.PathLike))
                                        else inputs)],
            "executor": f"dask {scheduler}" if scheduler else f"process pool, {n_workers} workers",
            "scheduler": scheduler, "workers": None if scheduler else n_workers,
            "force": bool(force), "settings": settings,
            "formats": list(fmts) if kind == "build" else None,
            "budget_s": float(budget_s) if kind == "fit" else None,
            "max_evaluations": max_evaluations if kind == "fit" else None,
            "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        t0 = time.perf_counter()
        last_write = [0.0]

        def table_rows() -> list[dict]:
            return [r if r is not None else {"name": t.name, "kind": kind, "status": "not run",
                                             "project": t.project, "output": t.out_dir}
                    for t, r in zip(tasks, rows)]

        def write(final: bool = False) -> None:
            now = time.perf_counter()
            if not final and now - last_write[0] < TABLE_PERIOD_S:
                return
            last_write[0] = now
            done = table_rows()
            counts = {s: sum(r.get("status") == s for r in done)
                      for s in ("ok", "failed", "skipped", "not run")}
            meta.update(counts=counts, wall_s=now - t0, finished=final)
            write_tables(out_dir, done, meta)
            write_index(out_dir, done, meta)

        def on_row(task: BatchTask, row: dict) -> None:
            rows[index[task]] = row
            prog.add(row)
            if progress is not None:
                progress(prog)
            write()

        todo = []
        for t in tasks:
            stored = None if force else up_to_date(t)
            if stored is not None:
                on_row(t, skipped_record(t, stored))
            else:
                todo.append(t)
        warm = todo[0].project if todo else None
        try:
            if scheduler:
                from photohair.batch.distributed import run_dask

                info = run_dask(todo, on_row, scheduler=scheduler, out_dir=out_dir,
                                warm_project=warm)
                meta["workers"] = info.get("workers")
            elif todo:
                from photohair.batch.local import run_pool

                run_pool(todo, on_row, workers=n_workers, warm_project=warm)
        finally:
            write(final=True)
    return _frame(table_rows(), as_frame)
