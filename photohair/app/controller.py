"""The app's actions: plain data in (strokes in view metres, clicks, keys), state out (issue 7).

Paper Section 3.1: the user defines the scalp with a hairline stroke, draws example strands
(each updated "immediately", about a tenth of a second, in the result view), an optional volume
stroke and cuts, and asks for the full head with a key press; issue 16 adds a second fixed
sketch view (the top view, :mod:`photohair.head.views`) and the stroke kinds drawn there or on
the side view: partings and root directions.  Each of those is a method of :class:`Controller`,
which edits the one :class:`~photohair.app.state.AppState` through the pure edits of
:class:`~photohair.io.Project` and keeps undo/redo snapshots.  The controller never imports
Dear PyGui, so all of it is tested without a display.

The controller is split by job: this module holds the state's one edit path (undo/redo
snapshots, the commit of every edit, the change marked), the modes and the keys, the errors
shown, and the library entry points; :mod:`photohair.app.stroke_actions` the sketch edits
(strokes, clicks, selection, the face sphere, parameter overrides);
:mod:`photohair.app.derived` the background work (scalp, example solves, full update) and its
results; :mod:`photohair.app.photo_actions` the photo, landmarks and colour;
:mod:`photohair.app.files` opening, saving, autosave and closing.  Every action catches
photohair's errors into ``state.errors`` without touching the project
(:func:`photohair.app.actions.guarded`).
"""

from __future__ import annotations

import concurrent.futures
import math
import os
import threading
import time
from pathlib import Path
from typing import Callable

from photohair.app.actions import guarded as _guarded
from photohair.app.derived import DerivedJobs
from photohair.app.files import DEFAULT_HEAD_MESH, FileActions, config_dir
from photohair.app.photo_actions import PhotoActions
from photohair.app.state import MAX_UNDO, MODE_KEYS, AppState, ErrorEntry, Mode, Snapshot
from photohair.app.stroke_actions import StrokeActions
from photohair.errors import PhotohairError
from photohair.io import Project, project_from_dict, project_to_dict

__all__ = ["Controller", "ROTATE_STEP_RAD"]

#: Photo rotation step of the rotate keys, radians.
ROTATE_STEP_RAD = math.radians(1.0)


class Controller(StrokeActions, DerivedJobs, PhotoActions, FileActions):
    """Actions of the desktop app on one :class:`AppState`.

    Parameters
    ----------
    state : AppState, optional
        Default: a new untitled project on the bundled head.
    solve_example : callable, optional
        ``solve_example(head, scalp, points_uv) -> ExampleStrand`` (``.params``, ``.report``,
        ``.points_m``); default :func:`photohair.style.solve_example`.
    build_hairstyle : callable, optional
        ``build_hairstyle(project, *, head=None, progress=None) -> Hairstyle``; default
        :func:`photohair.style.build_hairstyle`.
    scalp_from_hairline : callable, optional
        Default :func:`photohair.head.scalp_from_hairline`.
    load_head : callable, optional
        ``path -> Head``; default :func:`photohair.head.load_head` (the bundled head through
        :func:`photohair.head.default_head`).
    check_stroke : callable, optional
        ``check_stroke(head, scalp, stroke)`` raising StrokeError for a parting off the scalp
        or a direction stroke off the head; default :func:`photohair.style.check_stroke`.
    config_folder : path, optional
        Where ``recent.json`` lives (default :func:`config_dir`).
    clock : callable
        Monotonic seconds (tests pass a fake clock to drive the autosave).
    synchronous : bool
        Run jobs on the calling thread (tests, scripts).
    processes : bool
        Run the scalp, example solves and full updates in two worker processes
        (:mod:`photohair.app.jobs`; what the GUI uses, so the solver never holds the GUI
        process's interpreter lock) with the library's own functions; the stand-in arguments
        above are then not used.  Default: worker threads.
    """

    def __init__(self, state: AppState | None = None, *, solve_example: Callable | None = None,
                 build_hairstyle: Callable | None = None,
                 scalp_from_hairline: Callable | None = None, load_head: Callable | None = None,
                 config_folder: str | os.PathLike | None = None,
                 clock: Callable[[], float] = time.monotonic, synchronous: bool = False,
                 processes: bool = False, check_stroke: Callable | None = None):
        self.state = state or AppState(project=Project(DEFAULT_HEAD_MESH))
        self._check_stroke_fn = check_stroke
        self._solve_example = solve_example
        self._build_hairstyle = build_hairstyle
        self._scalp_fn = scalp_from_hairline
        self._load_head_fn = load_head
        self.config_folder = Path(config_folder) if config_folder else config_dir()
        self.clock = clock
        self.synchronous = synchronous
        self._quick = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="photohair-solve")
        self._full = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="photohair-build")
        self._jobs: list = []
        self.processes = bool(processes) and not synchronous
        if self.processes:
            self._make_pools()
        self._heads: dict = {}
        self._inferred: dict = {}   # (stroke id, points, scalp) -> inferred StrandParams
        self._head_lock = threading.Lock()
        self._gesture: str | None = None
        self._saved = self._snapshot("saved")
        self.state.last_change_s = self.clock()
        self.on_change: list = []   # callbacks (no arguments) run after results are applied
        self._sync_derived()

    # --- library entry points (lazy, replaceable) ---------------------------------------
    def _style(self, name: str) -> Callable:
        fn = {"solve_example": self._solve_example,
              "build_hairstyle": self._build_hairstyle}[name]
        if fn is not None:
            return fn
        try:
            import photohair.style as style
            return getattr(style, name)
        except (ImportError, AttributeError) as exc:
            raise PhotohairError(f"photohair.style.{name} is not available in this build "
                                 f"({exc}); the hair cannot be solved") from exc

    def head(self):
        """The head of the current project (loaded once per mesh path, thread-safe)."""
        path = self.state.project.head_mesh
        with self._head_lock:
            if path not in self._heads:
                if self._load_head_fn is not None:
                    self._heads[path] = self._load_head_fn(path)
                else:
                    from photohair.head import default_head, load_head
                    same = os.path.abspath(path) == os.path.abspath(DEFAULT_HEAD_MESH)
                    self._heads[path] = default_head() if same else load_head(path)
            return self._heads[path]

    def _scalp_of(self, head, points):
        fn = self._scalp_fn
        if fn is None:
            from photohair.head import scalp_from_hairline as fn
        return fn(head, points)

    # --- errors -------------------------------------------------------------------------
    def report_error(self, action: str, message: str) -> None:
        """Show an error in the window (kept in ``state.errors``; the project is not touched)."""
        self.state.errors.append(ErrorEntry(time.time(), action, message))
        del self.state.errors[:-20]
        self.state.status = f"{action} failed: {message.splitlines()[0]}"

    def clear_errors(self) -> None:
        """Dismiss the errors shown."""
        self.state.errors.clear()

    # --- snapshots, undo/redo -----------------------------------------------------------
    def _snapshot(self, label: str = "") -> Snapshot:
        return Snapshot(project_to_dict(self.state.project),
                        {k: dict(v) for k, v in self.state.overrides.items()}, label)

    def _restore(self, snap: Snapshot) -> None:
        self.state.project = project_from_dict(snap.project)
        self.state.overrides = {k: dict(v) for k, v in snap.overrides.items()}

    def _commit(self, project: Project | None = None, *, label: str,
                overrides: dict | None = None, gesture: str | None = None) -> None:
        """Make an edit: push the undo snapshot (once per gesture), apply, mark the change."""
        if gesture is None or gesture != self._gesture:
            self.state.undo_stack.append(self._snapshot(label))
            del self.state.undo_stack[:-MAX_UNDO]
        self._gesture = gesture
        self.state.redo_stack.clear()
        if project is not None:
            self.state.project = project
        if overrides is not None:
            self.state.overrides = overrides
        self._changed(label)

    def end_gesture(self) -> None:
        """End a drag or wheel gesture: the next edit starts a new undo step."""
        self._gesture = None

    def _changed(self, label: str) -> None:
        st = self.state
        st.revision += 1
        st.last_change_s = self.clock()
        st.dirty = self._snapshot() != self._saved_cmp()
        st.status = label
        ids = {s.id for s in st.project.strand_strokes}
        st.overrides = {k: v for k, v in st.overrides.items() if k in ids}
        if st.selected_id not in {s.id for s in st.project.strokes}:
            st.selected_id = None
        self._sync_derived()

    def _saved_cmp(self) -> Snapshot:
        return Snapshot(self._saved.project, self._saved.overrides, "")

    @property
    def can_undo(self) -> bool:
        return bool(self.state.undo_stack)

    @property
    def can_redo(self) -> bool:
        return bool(self.state.redo_stack)

    @_guarded("undo")
    def undo(self) -> bool:
        """Undo the last edit (strokes, photo alignment, settings, overrides)."""
        if not self.state.undo_stack:
            self.state.status = "nothing to undo"
            return False
        self.end_gesture()
        snap = self.state.undo_stack.pop()
        self.state.redo_stack.append(self._snapshot(snap.label))
        self._restore(snap)
        self._changed(f"undid {snap.label}")
        return True

    @_guarded("redo")
    def redo(self) -> bool:
        """Redo the last undone edit."""
        if not self.state.redo_stack:
            self.state.status = "nothing to redo"
            return False
        self.end_gesture()
        snap = self.state.redo_stack.pop()
        self.state.undo_stack.append(self._snapshot(snap.label))
        self._restore(snap)
        self._changed(f"redid {snap.label}")
        return True

    # --- modes and keys -----------------------------------------------------------------
    def set_mode(self, mode: Mode | str) -> None:
        """Switch what strokes and clicks on the canvas do."""
        self.end_gesture()
        self.state.mode = Mode(mode)
        self.state.status = f"mode: {self.state.mode.value}"

    def press_key(self, key: str, *, ctrl: bool = False, shift: bool = False) -> bool:
        """Handle a shortcut (``"H"``, ``"U"``, ``"Z"`` with ctrl ...); True if it did something.

        See :data:`photohair.app.ui.SHORTCUTS` for the list the help overlay shows.
        """
        k = key.upper()
        if ctrl:
            if k == "Z":
                return bool(self.redo() if shift else self.undo())
            if k == "Y":
                return bool(self.redo())
            if k == "S" and self.state.project_path:
                return bool(self.save())
            return False
        for mode, mk in MODE_KEYS.items():
            if k == mk:
                self.set_mode(mode)
                return True
        if k == "U":
            return bool(self.update_all())
        if k in ("DELETE", "BACKSPACE") and self.state.selected_id:
            return bool(self.delete_example(self.state.selected_id))
        if self.state.mode is Mode.PHOTO and self.state.registration is not None:
            if k == "M":
                return bool(self.photo_mirror())
            if k in ("Q", "E"):
                sign = -1.0 if k == "Q" else 1.0
                return bool(self.photo_rotate(sign * ROTATE_STEP_RAD, None))
        if self.state.mode is Mode.LANDMARKS and k == "N":
            self.next_landmark()
            return True
        return False
