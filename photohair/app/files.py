"""The app's files: open, save, recover, autosave, close, export, report (issue 7).

Never lose work: saving is atomic (``photohair.io.save_project``) and refuses to overwrite a file
changed on disk since it was opened (``state.save_conflict``); :meth:`FileActions.tick` writes the
autosave side file a few seconds after the last change; a newer autosave is offered on start
(``state.recovery_path``); quitting with unsaved changes asks first.  The recent-files list lives
in the user's config folder.  Parameter overrides (the sliders) are kept per stroke id in a side
file ``NAME.project.json.overrides.json`` beside the project (docs/app.md).

:class:`FileActions` is a part of :class:`~photohair.app.controller.Controller` (it uses the
controller's state, snapshots and jobs).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from photohair.app.actions import guarded as _guarded
from photohair.app.state import OVERRIDABLE_PARAMS, Snapshot
from photohair.errors import ExportError, ParameterError, ProjectFileError, ReportError, \
    SaveConflictError
from photohair.io import (Project, discard_autosave, export_hair, file_fingerprint,
                          find_recovery, load_project, save_project, write_autosave)
from photohair.io.atomic import atomic_write_bytes
from photohair.samples import SAMPLES_DIR

__all__ = ["FileActions", "DEFAULT_HEAD_MESH", "AUTOSAVE_DELAY_S", "MAX_RECENT", "config_dir",
           "load_recent", "add_recent", "overrides_path"]

#: Autosave after this many seconds without a new change (while there are unsaved changes).
AUTOSAVE_DELAY_S = 3.0
#: How many recent files the File menu lists.
MAX_RECENT = 10
#: The bundled head a new project uses.
DEFAULT_HEAD_MESH = str(SAMPLES_DIR / "heads" / "makehuman" / "makehuman_head_m.obj")


def config_dir() -> Path:
    """The user's photohair config folder (``$PHOTOHAIR_CONFIG_DIR``, else XDG, else ~/.config)."""
    env = os.environ.get("PHOTOHAIR_CONFIG_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "photohair"


def _atomic_write_json(path: Path, data: Any) -> None:
    """One of the app's own files (recent list, overrides), written whole or not at all."""
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, json.dumps(data, indent=1).encode("utf-8"), mode=0o600)


def _write_overrides(project_path, overrides: dict) -> None:
    """The overrides side file of a saved project or autosave; removed when there are none."""
    ov = overrides_path(project_path)
    if overrides:
        _atomic_write_json(ov, overrides)
    elif ov.exists():
        ov.unlink()


def load_recent(folder: Path | None = None) -> list:
    """Recent project files, newest first (missing or unreadable list: empty)."""
    p = Path(folder or config_dir()) / "recent.json"
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    if not isinstance(data, list):
        return []
    return [s for s in data if isinstance(s, str)][:MAX_RECENT]


def add_recent(path: str | os.PathLike, folder: Path | None = None) -> list:
    """Put ``path`` first in the recent-files list (deduplicated, at most MAX_RECENT); returns it."""
    folder = Path(folder or config_dir())
    p = os.path.abspath(os.fspath(path))
    items = [p] + [s for s in load_recent(folder) if s != p]
    items = items[:MAX_RECENT]
    try:
        _atomic_write_json(folder / "recent.json", items)
    except OSError:
        pass  # a read-only config folder must not stop saving the project
    return items


def overrides_path(project_path: str | os.PathLike) -> Path:
    """The side file that keeps the slider overrides of a project file."""
    p = Path(project_path)
    return p.with_name(p.name + ".overrides.json")


def _finite_or_none(value) -> float | None:
    """A JSON number as a finite float, or None (booleans, huge integers, text, inf)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        v = float(value)
    except OverflowError:
        return None
    return v if math.isfinite(v) else None


def _read_overrides(project_path) -> dict:
    p = overrides_path(project_path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    out: dict = {}
    if isinstance(data, dict):
        for sid, values in data.items():
            if isinstance(values, dict):
                ok = {k: _finite_or_none(v) for k, v in values.items()
                      if k in OVERRIDABLE_PARAMS}
                ok = {k: v for k, v in ok.items() if v is not None}
                if ok:
                    out[str(sid)] = ok
    return out


class FileActions:
    """Open, save, recover, autosave, close, export and report (a part of the Controller)."""

    # --- files --------------------------------------------------------------------------
    def _reset(self, project: Project, path: str | None, *, dirty: bool = False,
               overrides: dict | None = None) -> None:
        st = self.state
        self._jobs.clear()
        st.project, st.project_path = project, path
        st.overrides = overrides or {}
        st.undo_stack.clear()
        st.redo_stack.clear()
        st.selected_id = None
        st.scalp = st.scalp_key = None
        st.examples.clear()
        st.hairstyle, st.hairstyle_revision = None, -1
        st.progress = None
        st.close_requested = False
        st.revision += 1
        st.autosaved_revision = -1
        self.end_gesture()
        self._saved = self._snapshot("saved")
        if dirty:
            self._saved = Snapshot({}, {}, "unsaved")
        st.dirty = dirty
        st.last_change_s = self.clock()
        self._load_project_photo()
        self._sync_derived()

    @_guarded("new")
    def new(self, head_mesh: str | None = None) -> bool:
        """Start an untitled project on a head (the bundled one by default)."""
        self._reset(Project(head_mesh or DEFAULT_HEAD_MESH), None)
        self.state.status = "new project: draw the hairline (H)"
        return True

    @_guarded("open")
    def open(self, path: str | os.PathLike) -> bool:
        """Open a project file; a newer autosave beside it is offered (``state.recovery_path``)."""
        path = os.path.abspath(os.fspath(path))
        seen = file_fingerprint(path)  # before reading: a change after it is a conflict
        project = load_project(path)
        self._reset(project, path, overrides=_read_overrides(path))
        self.state.file_fingerprint = seen
        rec = find_recovery(path)
        self.state.recovery_path = os.fspath(rec) if rec is not None else None
        add_recent(path, self.config_folder)
        from photohair.io import missing_files
        for problem in missing_files(project):
            where, what = problem if isinstance(problem, tuple) else ("", problem)
            self.report_error("open", f"{where}: {what}" if where else str(what))
        self.state.status = f"opened {os.path.basename(path)}"
        return True

    def check_recovery(self, path: str | os.PathLike | None = None) -> str | None:
        """The autosave to offer for ``path`` (or the untitled autosave), or None."""
        p = path or self.state.project_path or self.untitled_path()
        rec = find_recovery(p)
        self.state.recovery_path = os.fspath(rec) if rec is not None else None
        return self.state.recovery_path

    @_guarded("recover")
    def recover(self) -> bool:
        """Restore the autosave offered in ``state.recovery_path`` (unsaved until Save)."""
        rec = self.state.recovery_path
        if rec is None:
            return False
        project = load_project(rec)
        target = self.state.project_path
        overrides = _read_overrides(rec) if overrides_path(rec).exists() else {}
        self._reset(project, target, dirty=True, overrides=overrides)
        self.state.recovery_path = None
        self.state.status = "recovered the autosave: save to keep it"
        return True

    def decline_recovery(self) -> None:
        """Keep the project as saved; the autosave stays until the next autosave replaces it."""
        self.state.recovery_path = None

    def _changed_on_disk(self, target: str) -> bool:
        """True when the project file was changed by someone else since it was opened/saved:
        its mtime or size moved and its content hash differs from the one recorded."""
        st = self.state
        if st.project_path is None or os.path.abspath(st.project_path) != target:
            return False  # Save As to another file: the file dialog asked about overwriting
        seen = st.file_fingerprint
        now = file_fingerprint(target)
        if seen is None or now is None:
            return False  # not there when opened, or deleted since: nothing to lose
        if now[:2] == seen[:2]:
            return False
        return now[2] != seen[2]  # touched but the same bytes: no conflict

    @_guarded("save")
    def save(self, path: str | os.PathLike | None = None, *, overwrite: bool = False) -> bool:
        """Save (atomically) to ``path`` or the current file; clears the dirty flag and autosave.

        When the file changed on disk since it was opened (another program or another photohair
        saved it), nothing is written: ``state.save_conflict`` is set, the UI asks, and
        ``save(overwrite=True)`` (or :meth:`resolve_save_conflict`) overwrites it.
        """
        st = self.state
        target = os.fspath(path) if path is not None else st.project_path
        if target is None:
            raise ProjectFileError("the project has no file yet: use File > Save As")
        target = os.path.abspath(target)
        if not overwrite and self._changed_on_disk(target):
            st.save_conflict = target
            raise SaveConflictError(
                f"{os.path.basename(target)} was changed on disk since it was opened; "
                f"overwrite it, or save your version under another name (Save As)")
        save_project(st.project, target)
        st.save_conflict = None
        st.file_fingerprint = file_fingerprint(target)
        _write_overrides(target, st.overrides)
        if st.project_path and os.path.abspath(st.project_path) != target:
            pass  # Save As: the old file's autosave stays with it
        discard_autosave(target)
        if st.project_path is None:
            self._discard_untitled_autosave()
        st.project_path = target
        self._saved = self._snapshot("saved")
        st.dirty = False
        st.close_requested = False
        add_recent(target, self.config_folder)
        st.status = f"saved {os.path.basename(target)}"
        return True

    def save_as(self, path: str | os.PathLike) -> bool:
        """Save to a new file and keep working on it."""
        return bool(self.save(path))

    def recent_files(self) -> list:
        """The File > Recent list."""
        return load_recent(self.config_folder)

    @_guarded("export")
    def export(self, path: str | os.PathLike) -> list | None:
        """Export the last full update (USD, .hair, PLY or OBJ by extension)."""
        hs = self.state.hairstyle
        if hs is None:
            raise ExportError("nothing to export yet: update the whole head first (U)")
        if getattr(hs, "head", None) is not None and hasattr(hs.head, "translation_m"):
            from photohair.io.hairstyle_export import export_hairstyle
            # in the head mesh file's own frame, one colour per strand, like photohair build
            paths = export_hairstyle(path, hs, base_colour_srgb=self.hair_colour())
        else:
            widths = getattr(hs, "strand_widths_m", None)
            if widths is None:
                widths = self.state.project.settings.strand_width_m
            strands = hs.strands_m if len(hs.strands_m) else hs.guides_m
            paths = export_hair(path, strands, guides=hs.guides_m, widths_m=widths,
                                colours=self.hair_colour())
        self.state.status = f"exported {', '.join(os.path.basename(str(p)) for p in paths)}"
        return paths

    def report_available(self) -> bool:
        """Whether photohair.validate.report.make_report exists in this build."""
        try:
            from photohair.validate.report import make_report  # noqa: F401
        except ImportError:
            return False
        return True

    @_guarded("report")
    def make_report(self, out_dir: str | os.PathLike) -> Any:
        """Write the validation report of the saved project into ``out_dir``."""
        try:
            from photohair.validate.report import make_report
        except ImportError as exc:
            raise ReportError("the validation report is not available in this build") from exc
        if self.state.project_path is None or self.state.dirty:
            raise ReportError("save the project first: the report is made from the saved file")
        out_dir = self._report_folder(out_dir)
        result = make_report(self.state.project_path, os.fspath(out_dir))
        self.state.status = f"report written to {out_dir}"
        return result

    @staticmethod
    def _report_folder(chosen: str | os.PathLike) -> Path:
        """The folder the report replaces: the chosen one, or ``photohair-report`` inside it
        when it holds the user's own files (the report folder is replaced as a whole)."""
        from photohair.io.atomic import MARKER_NAME, OUTPUT_NAME_PATTERNS
        import re
        chosen = Path(chosen)
        own = re.compile("|".join(f"(?:{p})" for p in OUTPUT_NAME_PATTERNS))
        if chosen.is_dir() and not (chosen / MARKER_NAME).is_file() and any(
                not own.fullmatch(e.name) for e in chosen.iterdir()):
            return chosen / "photohair-report"
        return chosen

    # --- autosave and closing -----------------------------------------------------------
    def untitled_path(self) -> Path:
        """The file an untitled project autosaves beside (in the config folder)."""
        return self.config_folder / "untitled.project.json"

    def _discard_untitled_autosave(self) -> None:
        try:
            discard_autosave(self.untitled_path())
        except OSError:
            pass

    def autosave_target(self) -> Path:
        return Path(self.state.project_path) if self.state.project_path else self.untitled_path()

    def tick(self) -> bool:
        """Per-frame housekeeping: apply worker results, autosave when due.  True if autosaved."""
        self.poll()
        st = self.state
        if not st.dirty or st.autosaved_revision == st.revision:
            return False
        if self.clock() - st.last_change_s < AUTOSAVE_DELAY_S:
            return False
        return bool(self.autosave_now())

    @_guarded("autosave")
    def autosave_now(self) -> bool:
        """Write the autosave side file now (atomically), with the overrides beside it."""
        st = self.state
        target = self.autosave_target()
        target.parent.mkdir(parents=True, exist_ok=True)
        p = write_autosave(st.project, target)
        _write_overrides(p, st.overrides)
        st.autosaved_revision = st.revision
        return True

    def request_close(self) -> bool:
        """The window's close button / Quit: True if it may close now, else the prompt shows."""
        if not self.state.dirty:
            return True
        self.state.close_requested = True
        return False

    def resolve_save_conflict(self, choice: str) -> bool:
        """Answer the changed-on-disk prompt: ``"overwrite"`` or ``"cancel"`` (the UI offers
        Save As itself); True when the project was saved."""
        st = self.state
        target, st.save_conflict = st.save_conflict, None
        if choice == "cancel" or target is None:
            return False
        if choice == "overwrite":
            return bool(self.save(target, overwrite=True))
        raise ParameterError(f"save conflict choice must be overwrite or cancel, got {choice!r}")

    def resolve_close(self, choice: str) -> bool:
        """Answer the close prompt: ``"save"``, ``"discard"`` or ``"cancel"``; True to close.

        "save" on an untitled project cannot close (the UI asks for a file name first).
        """
        st = self.state
        if choice == "cancel":
            st.close_requested = False
            return False
        if choice == "save":
            if st.project_path is None:
                return False
            return bool(self.save()) and not st.dirty
        if choice == "discard":
            try:
                discard_autosave(self.autosave_target())
            except OSError:
                pass
            st.close_requested = False
            return True
        raise ParameterError(f"close choice must be save, discard or cancel, got {choice!r}")
