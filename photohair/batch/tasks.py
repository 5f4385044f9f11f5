"""One project of a batch: the task record and the work a worker does for it (issue 15).

A :class:`BatchTask` is a small frozen, picklable record (kind, project file, output folder,
options) that the local process pool and a Dask cluster ship to their workers alike.
:func:`execute` runs it and returns one row of the results table as a flat dict; it never raises
for a problem of the project (a bad file, a missing mesh, a failed step): the row then has
``status="failed"`` and the error's message, so one project never stops the others.

Each project's outputs go to ``OUT/<name>/`` through :func:`photohair.io.atomic.atomic_output_dir`
(issue 14): written in a staging folder beside it and swapped in whole with a completion marker
that records the project digest, the photohair version and the options.  The row itself is
stored in the marker (``meta["batch_record"]``), so a re-run that finds the outputs complete and
up to date (:func:`up_to_date`) reuses the row without redoing the work, and a batch killed
half-way loses nothing that finished.
"""

from __future__ import annotations

import hashlib
import os
import socket
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from photohair.cli_options import DEFAULT_FORMATS

__all__ = ["KINDS", "BatchTask", "execute", "up_to_date", "task_params", "skipped_record",
           "THUMBNAIL_NAME"]

#: What a batch can do to each project.
KINDS = ("build", "report", "fit")
#: The small picture of each project that the HTML index shows.
THUMBNAIL_NAME = "thumbnail.png"
#: Thumbnail height in pixels.
THUMBNAIL_PX = 160
#: Render strands drawn in a build's thumbnail (a subset: the picture is 160 px tall).
THUMBNAIL_STRANDS = 1500
#: The metrics of a report copied into the table (keys of report.json's "metrics").
REPORT_METRICS = ("silhouette_iou", "boundary_f_score", "orientation_deg", "colour_ciede2000",
                  "chamfer_px", "ssim")


@dataclass(frozen=True)
class BatchTask:
    """One project to process.

    Attributes
    ----------
    kind : {"build", "report", "fit"}
    project : str
        Absolute path of the project file.
    name : str
        Unique name in the batch: the outputs go to ``out_dir = OUT/<name>``.
    out_dir : str
        Absolute path of the project's output folder.
    formats : tuple of str
        Export formats of a build.
    settings : tuple of (key, value)
        Project setting overrides (``guides``, ``strands``, ``seed``), applied before the work.
    thumbnail : bool
        Write ``thumbnail.png`` for the HTML index.
    budget_s : float
        Time budget of a fit, seconds.
    max_evaluations : int, optional
        At most this many evaluations in a fit (None: the budget alone stops it).
    min_converged : float
        Fraction of guides that must converge for a build to be ok (photohair build's policy).
    """

    kind: str
    project: str
    name: str
    out_dir: str
    formats: tuple = DEFAULT_FORMATS
    settings: tuple = ()
    thumbnail: bool = True
    budget_s: float = 60.0
    min_converged: float = 0.5
    max_evaluations: int | None = None

    @property
    def settings_dict(self) -> dict:
        return dict(self.settings)


# --------------------------------------------------------------------------------------------
# fingerprints: what makes complete outputs up to date


_SHA_CACHE: dict = {}


def _file_sha256(path: str) -> str | None:
    """SHA-256 of a file (None when unreadable), cached by path, size and modification time:
    a batch of projects on one head mesh hashes it once per process."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    key = (os.path.abspath(path), st.st_size, st.st_mtime_ns)
    if key not in _SHA_CACHE:
        h = hashlib.sha256()
        try:
            with open(path, "rb") as f:
                for chunk in iter(lambda: f.read(1 << 20), b""):
                    h.update(chunk)
        except OSError:
            return None
        if len(_SHA_CACHE) > 256:
            _SHA_CACHE.clear()
        _SHA_CACHE[key] = h.hexdigest()
    return _SHA_CACHE[key]


def task_params(task: BatchTask, project) -> dict:
    """The options and input files that shape a task's outputs (stored in the marker).

    The project digest covers what the user drew and chose; this adds the kind's options and
    the SHA-256 of the files the project points to (head mesh, photo), so an edited mesh or
    photo makes the outputs stale too.
    """
    files = {"head_mesh": _file_sha256(str(project.head_mesh))}
    if project.photo is not None:
        files["photo"] = _file_sha256(str(project.photo.image))
    params: dict[str, Any] = {"batch_kind": task.kind, "settings": task.settings_dict,
                              "input_files_sha256": files, "thumbnail": bool(task.thumbnail)}
    if task.kind == "build":
        params["formats"] = list(task.formats)
        params["min_converged"] = float(task.min_converged)
    if task.kind == "fit":
        params["budget_s"] = float(task.budget_s)
        if task.max_evaluations is not None:
            params["max_evaluations"] = int(task.max_evaluations)
    return params


def _fingerprint(task: BatchTask):
    """(project, digest, params) of a task; raises what loading the project raises."""
    from photohair.io import load_project
    from photohair.io.project_file import project_digest

    project = load_project(task.project, require_files=task.kind != "build")
    if task.settings:
        project = project.with_settings(**task.settings_dict)
    return project, project_digest(project), task_params(task, project)


def up_to_date(task: BatchTask) -> dict | None:
    """The stored row of a task whose complete outputs are present and up to date, else None.

    Up to date: the completion marker names this kind, this project digest, these options and
    input files, and this photohair version, and every file it lists is there with its size.
    A project that cannot be loaded is never up to date (the worker then reports why), nor one
    whose stored row is not ``ok`` (a build whose guides did not converge).
    """
    import photohair
    from photohair.io.atomic import is_complete, read_marker

    if not (Path(task.out_dir) / ".photohair-complete.json").is_file():
        return None
    try:
        _project, digest, params = _fingerprint(task)
    except Exception:
        return None
    if not is_complete(task.out_dir, kind=task.kind, project_sha256=digest, params=params,
                       version=photohair.__version__, verify="size"):
        return None
    marker = read_marker(task.out_dir) or {}
    record = marker.get("batch_record")
    if not isinstance(record, dict) or record.get("status") != "ok":
        return None  # outputs kept for inspection of a failed build are redone
    return dict(record)


def skipped_record(task: BatchTask, stored: dict) -> dict:
    """The row of a task skipped because its outputs are up to date (the stored row, marked)."""
    row = dict(stored)
    row.update(status="skipped", previous_status=stored.get("status"), wall_s=0.0,
               name=task.name, project=task.project, output=task.out_dir)
    return row


# --------------------------------------------------------------------------------------------
# the work


def _base_record(task: BatchTask) -> dict:
    return {"name": task.name, "kind": task.kind, "status": "running", "project": task.project,
            "output": task.out_dir, "error": "", "error_type": "", "wall_s": None,
            "worker": f"{socket.gethostname()}:{os.getpid()}"}


def _save_thumbnail(rgb, path: Path) -> None:
    import cv2
    import numpy as np

    rgb = np.ascontiguousarray(rgb[..., :3])
    h, w = rgb.shape[:2]
    size = (max(1, round(w * THUMBNAIL_PX / h)), THUMBNAIL_PX)
    small = cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)
    if not cv2.imwrite(str(path), cv2.cvtColor(small, cv2.COLOR_RGB2BGR)):
        raise OSError(f"cannot write {path}")


def _build_thumbnail(hs, path: Path) -> None:
    """A three-quarter view of a built head of hair (a strand subset, on light grey)."""
    import numpy as np

    from photohair.render import HairColour, OrbitCamera, render_hair

    strands = np.asarray(hs.strands_m)
    widths = np.asarray(hs.strand_widths_m)
    step = max(1, len(strands) // THUMBNAIL_STRANDS)
    strands, widths = strands[::step], widths[::step] * np.sqrt(step)
    pts = strands.reshape(-1, 3)
    head_lo, head_hi = hs.head.bounds_m
    lo, hi = np.minimum(pts.min(0), head_lo), np.maximum(pts.max(0), head_hi)
    extent = float(np.max(hi - lo))
    cam = OrbitCamera(azimuth_rad=-np.pi / 4, elevation_rad=0.12, distance_m=2.6 * extent,
                      width_px=THUMBNAIL_PX, height_px=THUMBNAIL_PX,
                      target_m=tuple(0.5 * (lo + hi)), yfov_rad=0.45)
    res = render_hair(strands, cam, head=hs.head.mesh, widths_m=widths,
                      colour=HairColour.from_base(hs.colour), light_dir="key", with_mask=False)
    a = res.rgba[..., 3:4].astype(np.float32) / 255.0
    rgb = np.round(res.rgba[..., :3] * a + 236.0 * (1.0 - a)).astype(np.uint8)
    _save_thumbnail(rgb, path)


def _guide_counts(hs) -> dict:
    return {"guides": int(len(hs.guide_params)), "guides_converged": int(hs.guide_converged.sum()),
            "guides_stable": int(hs.guide_stable.sum()), "guides_cut": int(hs.cut.sum()),
            "strands": int(len(hs.strands_m))}


def _run_build(task: BatchTask, project, out) -> dict:
    from photohair.io.build import write_build

    built = write_build(project, out, formats=task.formats, project_path=task.project,
                        min_converged=task.min_converged)
    t = built.summary["timings_s"]
    row = {**_guide_counts(built.hairstyle), "build_s": t.get("total_s"),
           "solve_s": t.get("solve_s"), "export_s": t.get("export_s"),
           "main_file": "summary.json"}
    if task.thumbnail:
        _build_thumbnail(built.hairstyle, out.file(THUMBNAIL_NAME))
        row["thumbnail"] = THUMBNAIL_NAME
    if built.problem:
        row["warning" if built.ok else "error"] = built.problem
    if not built.ok:  # outputs kept for inspection (marker ok = false), the project failed
        row["status"] = "failed"
        row["error_type"] = "NotConverged"
    return row


def _run_report(task: BatchTask, project, out) -> dict:
    from photohair.validate.report import build_hairstyle, write_report

    built = {}

    def build(project, *, head=None, progress=None):
        built["hs"] = build_hairstyle(project, head=head, progress=None)
        return built["hs"]

    result = write_report(task.project, out.staging, settings=task.settings_dict or None,
                         build=build)
    row = {**_guide_counts(built["hs"]), "main_file": "report.html",
           "build_s": result.timings_s.get("build"), "report_s": result.timings_s.get("total")}
    metrics = result.data.get("metrics", {})
    for k in REPORT_METRICS:
        v = metrics.get(k)
        row[k] = float(v) if v is not None else None
    if task.thumbnail:
        _save_thumbnail(result.comparison.render_rgb, out.file(THUMBNAIL_NAME))
        row["thumbnail"] = THUMBNAIL_NAME
    return row


def _run_fit(task: BatchTask, project, out) -> dict:
    """``photohair fit`` into the project's folder: ``<name>.project.json`` (the fitted project,
    its paths relative to the folder), ``<name>.fit.json`` and ``<name>.fit.png``."""
    from photohair.validate.fit import fit_project, write_fit

    res = fit_project(project, budget_s=task.budget_s, max_evaluations=task.max_evaluations)
    paths = write_fit(res, task.project, out.file(f"{task.name}.project.json"),
                      source_path=task.project)
    row = {"main_file": Path(paths["png"]).name, "fitted_project": Path(paths["project"]).name,
           "fit_s": float(res.elapsed_s), "fit_evaluations": int(res.evaluations),
           "fit_stopped": res.stopped}
    for k in ("silhouette_iou", "boundary_f_score", "orientation_deg"):
        row[f"{k}_before"] = float(res.before[k])
        row[k] = float(res.after[k])
    if task.thumbnail and res.overlay_rgb is not None:
        _save_thumbnail(res.overlay_rgb, out.file(THUMBNAIL_NAME))
        row["thumbnail"] = THUMBNAIL_NAME
    return row


_RUNNERS = {"build": _run_build, "report": _run_report, "fit": _run_fit}


def execute(task: BatchTask) -> dict:
    """Do one task in this process and return its row (never raises for the project's errors).

    The row has ``status`` ``"ok"`` or ``"failed"`` (with ``error``, the message, and
    ``error_type``), ``wall_s``, the worker, the guide counts and the kind's numbers.
    """
    from photohair.batch.worker import ensure_warm, state as worker_state
    from photohair.io.atomic import atomic_output_dir

    ensure_warm()
    t0 = time.perf_counter()
    row = _base_record(task)
    try:
        runner = _RUNNERS.get(task.kind)
        if runner is None:
            raise NotImplementedError(f"batch kind {task.kind!r} is not available")
        project, digest, params = _fingerprint(task)
        with atomic_output_dir(task.out_dir, kind=task.kind, project_sha256=digest,
                               params=params) as out:
            row["status"] = "ok"
            row.update(runner(task, project, out))
            row["wall_s"] = time.perf_counter() - t0
            out.meta["batch_record"] = row
    except Exception as exc:  # one project's failure is a row of the table, never a crash
        from photohair.errors import PhotohairError

        row["status"] = "failed"
        row["error"] = str(exc) or type(exc).__name__
        row["error_type"] = type(exc).__name__
        if not isinstance(exc, (PhotohairError, OSError)):
            row["traceback"] = "".join(traceback.format_exception(exc)[-6:])
    row["wall_s"] = time.perf_counter() - t0
    row["worker_warm_s"] = worker_state().get("warm_s")
    return row
