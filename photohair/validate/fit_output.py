"""A fit's output, whole or absent (issue 12, item 2): ``FITTED.project.json``, ``FITTED.fit.json``
and ``FITTED.fit.png`` beside each other in the user's folder.

The three files are one output: the report's numbers are the fitted project's, the overlay is
its render.  Each is written atomically, but a run killed between two of them would leave a new
fitted project beside an old report.  :func:`write_fit` therefore commits them together:

1. each file is written, fsynced, to a staging name beside its target
   (``.FITTED.fit-staging.<suffix>``);
2. a commit journal ``.FITTED.fit-commit.json`` listing the renames is written atomically: the
   commit point (before it, the old files are whole and the staging files are garbage; after
   it, the new ones are, as soon as the renames are finished);
3. the old report is removed (while the staged one waits), the renames run (overlay, project,
   report last), the folder is fsynced and the journal removed.

So a reader that opens the files at any moment, even ``FITTED.fit.json`` directly between two
renames, finds the old report with the old files, no report (the files changing), or the new
report with the new files: never a report beside files it does not describe.

:func:`recover_fit` finishes a commit a killed run left (its journal) or discards the staging
files of one killed before its commit point; :func:`write_fit` and :func:`read_fit` call it
first, under the output's lock.  The report lists the SHA-256 of the project and overlay it
describes (``files``); :func:`read_fit` checks them, so a report read beside a project it does
not describe (edited since, or copied over) raises :class:`~photohair.errors.OutputError`
instead of giving numbers that are not that file's.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from photohair.errors import OutputError

__all__ = ["fit_paths", "write_fit", "read_fit", "recover_fit", "JOURNAL_TAG", "STAGING_TAG"]

#: Infix of the staging files (``.FITTED.fit-staging.project.json``, ...).
STAGING_TAG = ".fit-staging"
#: Suffix of the commit journal (``.FITTED.fit-commit.json``).
JOURNAL_TAG = ".fit-commit.json"
_SUFFIXES = {"project": ".project.json", "json": ".fit.json", "png": ".fit.png"}
#: Commit order of the renames: the report, which describes the others, last (the old report
#: is removed before the first).
_ORDER = ("png", "project", "json")


def _stem(out: Path) -> str:
    return out.name[: -len(".project.json")] if out.name.endswith(".project.json") else out.stem


def fit_paths(out_path) -> dict:
    """``{"project", "json", "png"}``: the three files of the fit whose project is ``out_path``."""
    out = Path(out_path)
    stem = _stem(out)
    return {"project": out, "json": out.with_name(stem + ".fit.json"), "png": out.with_name(stem + ".fit.png")}


def _staging(out: Path, key: str) -> Path:
    return out.with_name(f".{_stem(out)}{STAGING_TAG}{_SUFFIXES[key]}")


def _journal(out: Path) -> Path:
    return out.with_name(f".{_stem(out)}{JOURNAL_TAG}")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def recover_fit(out_path) -> str:
    """Finish or discard what a killed :func:`write_fit` left beside ``out_path``.

    Returns ``"finished"`` (a journal was found: its renames done, the new output is whole),
    ``"discarded"`` (staging files without a journal removed: the old output is whole) or
    ``"clean"`` (nothing left).  Call it under the output's lock (:func:`write_fit` and
    :func:`read_fit` do)."""
    from photohair.io.atomic import glob_escape

    out = Path(out_path)
    journal = _journal(out)
    # the temp files of the staging files or journal being written when it was killed
    for name in [_staging(out, k).name for k in _SUFFIXES] + [journal.name]:
        for p in out.parent.glob(f".{glob_escape(name)}.*.tmp"):
            p.unlink(missing_ok=True)
    if journal.exists():
        try:
            moves = json.loads(journal.read_text())["moves"]
        except (OSError, ValueError, KeyError, TypeError) as exc:  # the journal is written atomically
            raise OutputError(f"{journal}: the commit journal of a killed fit is unreadable ({exc}); "
                              f"remove it and its staging files and run the fit again") from None
        report = fit_paths(out)["json"]
        if any(d == report.name and s is not None and out.with_name(s).exists() for s, d in moves):
            report.unlink(missing_ok=True)  # the new one is not in place yet: no report meanwhile
        for src, dst in moves:
            dst = out.with_name(dst)
            if src is None:  # a file the new output does not have
                dst.unlink(missing_ok=True)
            elif out.with_name(src).exists():
                os.replace(out.with_name(src), dst)
        _fsync_dir(out.parent)
        journal.unlink()
        return "finished"
    left = [p for p in (_staging(out, k) for k in _SUFFIXES) if p.exists()]
    for p in left:
        p.unlink()
    return "discarded" if left else "clean"


def write_fit(result, project_path, out_path, *, source_path=None) -> dict:
    """Save a fit: the fitted project at ``out_path`` (never over ``source_path``), and beside it
    ``<name>.fit.json`` (before/after numbers, parameters, evaluations, time, and the SHA-256 of
    the two other files) and ``<name>.fit.png`` (before | after overlays), as one output:
    a run killed at any point leaves the old three files or the new three (see the module
    docstring).  Returns the paths written (``png`` None without an overlay; an old overlay
    is then removed with the rest of the old output)."""
    import cv2

    from photohair.io import save_project
    from photohair.io.atomic import atomic_write_bytes, output_lock
    from photohair.io.safe_save import atomic_write_text, resolve_save_target

    out = Path(out_path)
    if source_path is not None and out.resolve() == Path(source_path).resolve():
        raise OutputError(f"-o {out}: the fit never overwrites the project it fits; give another file name")
    if not out.parent.is_dir():
        raise OutputError(f"-o {out}: folder {out.parent} does not exist")
    resolve_save_target(out)  # refuses a folder or device at -o (a symlink there is replaced)
    paths = fit_paths(out)
    with output_lock(out):
        recover_fit(out)
        stage = {k: _staging(out, k) for k in _SUFFIXES}
        moves = []
        if result.overlay_rgb is not None:
            ok, png = cv2.imencode(".png", cv2.cvtColor(result.overlay_rgb, cv2.COLOR_RGB2BGR))
            if not ok:
                raise OutputError("the fit's overlay could not be encoded as PNG")
            atomic_write_bytes(stage["png"], png.tobytes())
            moves.append([stage["png"].name, paths["png"].name])
        else:
            moves.append([None, paths["png"].name])
        save_project(result.project, stage["project"])  # paths relative to the same folder
        files = {"project": {"name": paths["project"].name, "sha256": _sha256(stage["project"])},
                 "png": ({"name": paths["png"].name, "sha256": _sha256(stage["png"])}
                         if result.overlay_rgb is not None else None)}
        data = {"project": str(source_path) if source_path else None, "fitted": str(Path(out_path)),
                **result.to_dict(), "files": files}
        atomic_write_text(stage["json"], json.dumps(data, indent=1))
        moves += [[stage["project"].name, paths["project"].name], [stage["json"].name, paths["json"].name]]
        assert [m[1] for m in moves] == [paths[k].name for k in _ORDER]
        atomic_write_text(_journal(out), json.dumps({"moves": moves}))  # the commit point
        recover_fit(out)
    return {"project": Path(out_path), "json": paths["json"],
            "png": paths["png"] if result.overlay_rgb is not None else None}


def read_fit(out_path) -> dict:
    """The report of the fit whose project is ``out_path`` (finishing a killed write first).

    Raises
    ------
    OutputError
        No report there, or the project or overlay beside it is not the one it describes (the
        fitted project edited since, or a file copied over it).
    """
    from photohair.io.atomic import output_lock

    out = Path(out_path)
    with output_lock(out):  # no write_fit between the files read here
        recover_fit(out)
        return _checked_report(fit_paths(out), out)


def _checked_report(paths: dict, out: Path) -> dict:
    if not paths["json"].exists():
        raise OutputError(f"{paths['json']}: no fit report here (run `photohair fit ... -o {out.name}`)")
    try:
        data = json.loads(paths["json"].read_text())
        files = data["files"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise OutputError(f"{paths['json']}: not a fit report ({exc})") from None
    for key in ("project", "png"):
        want = files.get(key)
        if want is None:
            if key == "png" and paths["png"].exists():
                raise OutputError(f"{paths['png']} is not from the fit {paths['json'].name} describes "
                                  f"(that fit wrote no overlay)")
            continue
        if not paths[key].exists() or _sha256(paths[key]) != want["sha256"]:
            raise OutputError(f"{paths[key]} is not the file {paths['json'].name} describes (changed since "
                              f"the fit, or written by something else): its numbers are not that file's")
    return data
