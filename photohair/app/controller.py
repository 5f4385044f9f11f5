"""The app's actions: plain data in (strokes in side-view metres, clicks, keys), state out (issue 7).

Paper Section 3.1: the user defines the scalp with a hairline stroke, draws example strands
(each updated "immediately", about a tenth of a second, in the result view), an optional volume
stroke and cuts, and asks for the full head with a key press.  Each of those is a method of
:class:`Controller`, which edits the one :class:`~photohair.app.state.AppState` through the pure
edits of :class:`~photohair.io.Project`, keeps undo/redo snapshots, and runs long work (the
scalp, example solves, the full update) on worker threads (:mod:`concurrent.futures`).  Their
results are applied by :meth:`Controller.poll` on the GUI thread, and a result computed from a
project that has changed since is dropped.  The controller never imports Dear PyGui, so all of
it is tested without a display.

Never lose work: every action catches photohair's errors (and unexpected ones) into
``state.errors`` without touching the project; :meth:`Controller.tick` writes the autosave side
file (``photohair.io.write_autosave``) a few seconds after the last change; a newer autosave is
offered on start (``state.recovery_path``); quitting with unsaved changes asks first.

Parameter overrides (the sliders of the parameter panel) are kept per stroke id in
``state.overrides`` and saved in a side file ``NAME.project.json.overrides.json`` beside the
project, because project files of version 1 have no place for them (see docs/app.md).
"""

from __future__ import annotations

import concurrent.futures
import concurrent.futures.process
import dataclasses
import functools
import hashlib
import inspect
import json
import math
import os
import tempfile
import threading
import time
import traceback
from pathlib import Path
from typing import Any, Callable

import numpy as np

from photohair.app.state import (MAX_UNDO, MODE_KEYS, OVERRIDABLE_PARAMS, AppState, ErrorEntry,
                                 ExampleView, Mode, Snapshot)
from photohair.errors import (ExportError, ParameterError, PhotohairError, ProjectFileError,
                              RegistrationError, ReportError, SaveConflictError, StrokeError)
from photohair.io import (FaceSphere, Project, Stroke, discard_autosave, export_hair,
                          file_fingerprint, find_recovery, load_project, project_from_dict,
                          project_to_dict, save_project, write_autosave)
from photohair.samples import SAMPLES_DIR

__all__ = ["Controller", "ROOT_REPLACE_RADIUS_M", "CLICK_RADIUS_M", "AUTOSAVE_DELAY_S",
           "DEFAULT_HEAD_MESH", "config_dir", "overrides_path", "load_recent", "add_recent",
           "initial_registration", "resample_strand"]

#: A new strand stroke whose root is this close to an existing example's root replaces it.
ROOT_REPLACE_RADIUS_M = 0.01
#: A double-click this close to an example root deletes it; a click this close selects it.
CLICK_RADIUS_M = 0.01
#: Autosave after this many seconds without a new change (while there are unsaved changes).
AUTOSAVE_DELAY_S = 3.0
#: How many recent files the File menu lists.
MAX_RECENT = 10
#: Photo rotation step of the rotate keys, radians.
ROTATE_STEP_RAD = math.radians(1.0)
#: The bundled head a new project uses.
DEFAULT_HEAD_MESH = str(SAMPLES_DIR / "heads" / "makehuman" / "makehuman_head_m.obj")


# --------------------------------------------------------------------------------------------
# small helpers (pure)
# --------------------------------------------------------------------------------------------

def config_dir() -> Path:
    """The user's photohair config folder (``$PHOTOHAIR_CONFIG_DIR``, else XDG, else ~/.config)."""
    env = os.environ.get("PHOTOHAIR_CONFIG_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "photohair"


def _atomic_write_json(path: Path, data: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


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


def initial_registration(photo_width_px: int, photo_height_px: int, head_height_m: float = 0.26):
    """A first placement of a new photo: centred on the head, the head about half its height.

    Landmark clicks (or hand alignment) refine it; it only has to put the photo near the head.
    """
    from photohair.photo import Registration
    scale = 0.5 * photo_height_px / max(head_height_m, 1e-3)
    return Registration(scale, 0.0, (0.5 * (photo_width_px - 1), 0.5 * (photo_height_px - 1)),
                        False)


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


# --------------------------------------------------------------------------------------------
# the controller
# --------------------------------------------------------------------------------------------

def _guarded(action: str):
    """Decorator: errors of an action go into ``state.errors``; the project is left as it was."""
    def wrap(fn):
        @functools.wraps(fn)
        def inner(self, *args, **kwargs):
            try:
                return fn(self, *args, **kwargs)
            except PhotohairError as exc:
                self.report_error(action, self._message(exc))
            except (OSError, ValueError, TypeError, KeyError, RuntimeError) as exc:
                self.report_error(action, f"{type(exc).__name__}: {exc}")
                traceback.print_exc()
            return None
        return inner
    return wrap


@dataclasses.dataclass
class _Job:
    kind: str            # "scalp", "example", "full"
    key: Any             # what it was computed from (stale test)
    future: concurrent.futures.Future
    submitted_s: float


class Controller:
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
                 processes: bool = False):
        self.state = state or AppState(project=Project(DEFAULT_HEAD_MESH))
        self._solve_example = solve_example
        self._build_hairstyle = build_hairstyle
        self._scalp_fn = scalp_from_hairline
        self._load_head_fn = load_head
        self.config_folder = Path(config_folder) if config_folder else config_dir()
        self.clock = clock
        self.synchronous = synchronous
        self._quick = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="photohair-solve")
        self._full = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="photohair-build")
        self._jobs: list[_Job] = []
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

    def _make_pools(self) -> None:
        """Start (or restart, after a worker process died) the two worker processes."""
        import multiprocessing
        from photohair.app import jobs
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
        if st.selected_id not in ids:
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

    # --- strokes ------------------------------------------------------------------------
    def _snap(self, points: np.ndarray, kind: str) -> np.ndarray:
        from photohair.photo import snap_stroke
        reg = self.state.registration
        px = reg.to_pixels(points)
        allowed = None
        mesh = self.head().mesh
        if kind == "hairline" and getattr(mesh, "faces", None) is not None:
            # never off the head's outline nor onto the ear
            from photohair.photo.headmask import hairline_allowed_px
            allowed = hairline_allowed_px(mesh, reg, self.state.photo.rgb.shape)
        snapped = snap_stroke(self.state.photo, px, kind, allowed_mask=allowed)
        return reg.to_side_view(snapped)

    def _can_snap(self, kind: str) -> bool:
        return (kind in ("strand", "hairline", "volume") and self.state.photo is not None
                and self.state.registration is not None)

    @_guarded("stroke")
    def add_stroke(self, points_uv, *, unsnapped: bool = False) -> str | None:
        """A stroke released on the canvas, in side-view metres, in the current mode.

        hairline: replaces the scalp.  strand: a new example, or the replacement of the example
        whose root is within ``ROOT_REPLACE_RADIUS_M``.  volume: replaces the volume stroke.
        cut: a new cut.  face_sphere: centre at the first point, radius to the last.  With a
        registered photo, strand/hairline/volume strokes snap to it unless ``unsnapped`` (the
        modifier key); the raw stroke is kept in ``Stroke.raw_points``.

        Returns the new stroke's id (None for the face sphere or when refused).
        """
        st = self.state
        pts = np.asarray(points_uv, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise StrokeError(f"a stroke needs at least 2 (u, v) points, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise StrokeError("the stroke has NaN or infinite points")
        mode = st.mode
        if mode is Mode.FACE_SPHERE:
            self.set_face_sphere(pts[0], float(np.linalg.norm(pts[-1] - pts[0])))
            return None
        if mode in (Mode.LANDMARKS, Mode.PHOTO):
            return None  # drags in these modes are handled by click / photo_drag
        kind = mode.value
        if kind == "strand" and st.project.hairline is None:
            raise StrokeError("draw the hairline first (mode H): example strands grow from the "
                              "scalp it bounds (paper Section 3.2)")
        raw = None
        if self._can_snap(kind) and not unsnapped:
            raw = pts
            pts = self._snap(pts, kind)
        stroke = Stroke(kind, pts, raw_points=raw)
        project = st.project
        label = f"{kind} stroke"
        if kind == "strand":
            old = self._example_near(pts[0], ROOT_REPLACE_RADIUS_M)
            if old is not None:
                project = project.replace_stroke(old, stroke)
                label = "replaced example strand"
            else:
                project = project.with_stroke(stroke)
            st.selected_id = stroke.id
        else:
            project = project.with_stroke(stroke)
        self.end_gesture()
        self._commit(project, label=label)
        if kind == "strand":
            st.selected_id = stroke.id
        return stroke.id

    def _example_near(self, point_uv, radius_m: float) -> str | None:
        strokes = self.state.project.strand_strokes
        if not strokes:
            return None
        roots = np.array([s.points[0] for s in strokes])
        d = np.linalg.norm(roots - np.asarray(point_uv, dtype=np.float64), axis=1)
        i = int(np.argmin(d))
        return strokes[i].id if d[i] <= radius_m else None

    @_guarded("click")
    def click(self, point_uv, *, double: bool = False) -> bool:
        """A click (press and release without moving) on the canvas at ``point_uv`` metres.

        strand mode: a double-click near a root deletes that example, a click selects it.
        landmarks mode: places the current landmark on the photo and re-registers.
        """
        st = self.state
        p = np.asarray(point_uv, dtype=np.float64).reshape(2)
        if st.mode is Mode.LANDMARKS:
            self.place_landmark(p)
            return True
        sid = self._example_near(p, CLICK_RADIUS_M)
        if sid is None:
            return False
        if double and st.mode is Mode.STRAND:
            return bool(self.delete_example(sid))
        st.selected_id = sid
        st.status = "selected example strand"
        return True

    @_guarded("delete")
    def delete_example(self, stroke_id: str) -> bool:
        """Delete one example strand (or any stroke) by id."""
        project = self.state.project.without_stroke(stroke_id)
        self.end_gesture()
        self._commit(project, label="deleted stroke")
        return True

    def select(self, stroke_id: str | None) -> None:
        """Select an example (its parameters are shown in the panel)."""
        self.state.selected_id = stroke_id

    # --- face sphere --------------------------------------------------------------------
    @_guarded("face sphere")
    def set_face_sphere(self, centre_uv, radius_m: float, enabled: bool = True) -> bool:
        """Place the push-back sphere at a side-view point (x = 0) with this radius."""
        c = np.asarray(centre_uv, dtype=np.float64).reshape(2)
        radius = max(float(radius_m), 0.01)
        sphere = FaceSphere((0.0, float(c[1]), float(c[0])), radius, enabled)
        self.end_gesture()
        self._commit(self.state.project.with_face_sphere(sphere), label="face sphere")
        return True

    def _landmark_sphere(self):
        """The push-back sphere placed from the head's landmarks (None without them)."""
        from photohair.photo.headmask import face_sphere_from_landmarks
        try:
            centre, radius = face_sphere_from_landmarks(self.head().landmarks)
        except (KeyError, ValueError):
            return None
        return FaceSphere(tuple(centre), float(radius), True)

    @_guarded("face sphere")
    def toggle_face_sphere(self) -> bool:
        """Enable or disable the push-back sphere."""
        fs = self.state.project.face_sphere
        if fs is None:  # placed from the head's landmarks by default (drag one in mode F to change it)
            sphere = self._landmark_sphere()
            if sphere is None:
                raise ParameterError("there is no face sphere yet and the head has no nose/chin/forehead "
                                     "landmarks: drag one in mode F (press at its centre, release at "
                                     "its radius)")
            self._commit(self.state.project.with_face_sphere(sphere), label="face sphere from landmarks")
            return True
        sphere = dataclasses.replace(fs, enabled=not fs.enabled)
        self._commit(self.state.project.with_face_sphere(sphere), label="face sphere on/off")
        return True

    # --- parameter overrides ------------------------------------------------------------
    @_guarded("parameter")
    def set_override(self, name: str, value: float, stroke_id: str | None = None) -> bool:
        """Override one inferred parameter of an example (the sliders); one undo step per drag."""
        sid = stroke_id or self.state.selected_id
        if sid is None:
            raise ParameterError("select an example strand first (click its root in mode S)")
        if name not in OVERRIDABLE_PARAMS:
            raise ParameterError(f"{name} cannot be overridden; choose one of "
                                 f"{', '.join(OVERRIDABLE_PARAMS)}")
        lo, hi = OVERRIDABLE_PARAMS[name]
        v = float(value)
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ParameterError(f"{name} must be in [{lo:g}, {hi:g}], got {value}")
        self.state.project.stroke(sid)
        ov = {k: dict(x) for k, x in self.state.overrides.items()}
        ov.setdefault(sid, {})[name] = v
        self._commit(None, overrides=ov, label=f"set {name}", gesture=f"override:{sid}:{name}")
        return True

    @_guarded("parameter")
    def clear_overrides(self, stroke_id: str | None = None) -> bool:
        """Go back to the inferred parameters of an example."""
        sid = stroke_id or self.state.selected_id
        if sid is None or sid not in self.state.overrides:
            return False
        ov = {k: dict(x) for k, x in self.state.overrides.items() if k != sid}
        self.end_gesture()
        self._commit(None, overrides=ov, label="reset parameters")
        return True

    # --- photo --------------------------------------------------------------------------
    @_guarded("open photo")
    def open_photo(self, path: str | os.PathLike) -> bool:
        """Load a photo under the canvas (first placement centred on the head; refine with L/P)."""
        from photohair.photo import load_photo
        photo = load_photo(path)
        block = self.state.project.photo
        reg = initial_registration(photo.width_px, photo.height_px,
                                   float(np.ptp(self.head().mesh.vertices[:, 1])))
        if block is None:
            project = self.state.project.with_photo(image=os.path.abspath(os.fspath(path)),
                                                    registration=reg.to_dict())
        else:
            project = self.state.project.with_photo(image=os.path.abspath(os.fspath(path)),
                                                    registration=reg.to_dict(),
                                                    landmarks_px={}, landmark_weights={})
        if project.face_sphere is None:  # a photo of long hair needs it; placed from the landmarks
            sphere = self._landmark_sphere()
            project = project.with_face_sphere(sphere) if sphere is not None else project
        self.state.photo = photo
        self.end_gesture()
        self._commit(project, label="opened photo")
        return True

    def _load_project_photo(self) -> None:
        block = self.state.project.photo
        self.state.photo = None
        if block is None:
            return
        from photohair.photo import load_photo
        try:
            self.state.photo = load_photo(block.image)
        except PhotohairError as exc:
            self.report_error("open photo", f"{exc} (the project is open without its photo)")

    def _set_registration(self, reg, label: str, gesture: str | None = None) -> None:
        project = self.state.project.with_photo(registration=reg.to_dict())
        self._commit(project, label=label, gesture=gesture)

    def _need_registration(self):
        reg = self.state.registration
        if reg is None:
            raise RegistrationError("open a photo first (File > Open photo)")
        return reg

    @_guarded("align photo")
    def photo_drag(self, transform, dx_px: float, dy_px: float) -> bool:
        """Move the photo by a screen drag (one undo step per drag; end it with end_gesture)."""
        self._need_registration()
        reg = transform.with_registration(self.state.registration).photo_dragged(dx_px, dy_px)
        self._set_registration(reg, "moved photo", gesture="photo_drag")
        return True

    @_guarded("align photo")
    def photo_scale(self, transform, factor: float, pivot_screen_px) -> bool:
        """Scale the photo on screen about the cursor (mouse wheel in mode P)."""
        self._need_registration()
        reg = transform.with_registration(self.state.registration).photo_scaled_about(
            factor, pivot_screen_px)
        self._set_registration(reg, "scaled photo", gesture="photo_scale")
        return True

    @_guarded("align photo")
    def photo_rotate(self, angle_rad: float, pivot_px=None) -> bool:
        """Turn the photo by ``angle_rad`` (clockwise on screen) about a photo pixel (its centre)."""
        reg = self._need_registration()
        if pivot_px is None:
            ph = self.state.photo
            pivot_px = ((ph.width_px - 1) / 2, (ph.height_px - 1) / 2) if ph else \
                reg.to_pixels([0.0, 0.0])
        from photohair.app.transform import CanvasTransform
        t = CanvasTransform(2, 2, (0.0, 0.0), 1000.0, reg)
        pivot_screen = t.photo_to_screen(np.asarray(pivot_px, dtype=np.float64))
        self._set_registration(t.photo_rotated_about(angle_rad, pivot_screen), "rotated photo",
                               gesture="photo_rotate")
        return True

    @_guarded("align photo")
    def photo_mirror(self) -> bool:
        """Flip the photo left-right about the head's centre (face looking the other way)."""
        reg = self._need_registration()
        self.end_gesture()
        self._set_registration(reg.mirrored((0.0, 0.0)), "mirrored photo")
        return True

    def landmark_names(self) -> list:
        """The head's landmark names (the order ``next_landmark`` cycles through)."""
        try:
            return list(self.head().landmarks)
        except PhotohairError:
            return []

    def next_landmark(self) -> str:
        """Choose the next landmark to click."""
        names = self.landmark_names() or [self.state.landmark_name]
        i = names.index(self.state.landmark_name) if self.state.landmark_name in names else -1
        self.state.landmark_name = names[(i + 1) % len(names)]
        self.state.status = f"click the {self.state.landmark_name.replace('_', ' ')} on the photo"
        return self.state.landmark_name

    @_guarded("landmark")
    def place_landmark(self, point_uv, name: str | None = None) -> bool:
        """Mark where a head landmark is on the photo; from 2 landmarks the photo is re-registered."""
        from photohair.photo import register_landmarks
        reg = self._need_registration()
        name = name or self.state.landmark_name
        px = reg.to_pixels(np.asarray(point_uv, dtype=np.float64).reshape(2))
        block = self.state.project.photo
        landmarks = dict(block.landmarks_px)
        landmarks[name] = (float(px[0]), float(px[1]))
        changes: dict = {"landmarks_px": landmarks}
        model = self.head().landmarks
        fit = None
        if len(set(landmarks) & set(model)) >= 2:
            fit = register_landmarks(model, landmarks, block.landmark_weights or None)
            changes["registration"] = fit.registration.to_dict()
        self.end_gesture()
        self._commit(self.state.project.with_photo(**changes), label=f"landmark {name}")
        self.next_landmark()
        if fit is not None and len(landmarks) >= 3 and self.state.photo is not None:
            from photohair.photo.profile import check_profile_view
            check = check_profile_view(self.state.photo, landmark_rms_px=fit.rms_px,
                                       registration=fit.registration, head=self.head())
            if check.far_from_profile:
                self.report_error("photo view", check.message)
        return True

    # --- colour -------------------------------------------------------------------------
    @_guarded("colour")
    def set_colour(self, rgb) -> bool:
        """Set the hair colour by hand (sRGB 0..1; the picker / eyedropper)."""
        c = tuple(float(x) for x in np.asarray(rgb, dtype=np.float64).reshape(-1)[:3])
        self._commit(self.state.project.with_settings(hair_colour=c), label="hair colour",
                     gesture="colour")
        return True

    @_guarded("colour")
    def pick_colour(self, point_uv, radius_px: int = 2) -> bool:
        """Eyedropper: the hair colour from the photo around a canvas point (mean of a small patch)."""
        reg = self._need_registration()
        ph = self.state.photo
        if ph is None:
            raise RegistrationError("the photo file could not be loaded")
        x, y = np.round(reg.to_pixels(np.asarray(point_uv, dtype=np.float64).reshape(2)))
        x, y = int(x), int(y)
        if not (0 <= x < ph.width_px and 0 <= y < ph.height_px):
            raise ParameterError("the eyedropper is outside the photo: click on the hair")
        patch = ph.rgb[max(y - radius_px, 0):y + radius_px + 1,
                       max(x - radius_px, 0):x + radius_px + 1].reshape(-1, 3)
        return bool(self.set_colour(patch.mean(axis=0) / 255.0))

    @_guarded("colour")
    def colour_from_photo(self) -> bool:
        """Take the hair colour from the photo, in the hair found from the strand strokes."""
        from photohair.photo import extract_hair_colour, hair_mask
        reg = self._need_registration()
        if self.state.photo is None:
            raise RegistrationError("the photo file could not be loaded")
        strokes = [reg.to_pixels(s.points) for s in self.state.project.strand_strokes]
        if not strokes:
            raise StrokeError("trace at least one strand stroke over the photo's hair first")
        mask = hair_mask(self.state.photo, strokes)
        hc = extract_hair_colour(self.state.photo, mask)
        block = {k: list(getattr(hc, k)) for k in ("shadow", "base", "highlight")}
        block["source"] = "photo"
        project = self.state.project.with_photo(hair_colour=block).with_settings(hair_colour=None)
        self.end_gesture()
        self._commit(project, label="colour from photo")
        return True

    def hair_colour(self) -> tuple:
        """The colour the result view uses: manual, else the photo's, else the hairstyle's."""
        st = self.state
        if st.project.settings.hair_colour is not None:
            return tuple(st.project.settings.hair_colour)
        if st.project.photo is not None and st.project.photo.hair_colour is not None:
            return tuple(st.project.photo.hair_colour["base"])
        if st.hairstyle is not None and getattr(st.hairstyle, "colour", None) is not None:
            return tuple(np.asarray(st.hairstyle.colour, dtype=float).reshape(-1)[:3])
        return (0.30, 0.20, 0.12)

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
                    from photohair.app import jobs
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
                    from photohair.app import jobs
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
            from photohair.app import jobs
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
        ov_file = Path(rec).with_name(Path(rec).name + ".overrides.json")
        overrides = _read_overrides(rec) if ov_file.exists() else {}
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
        ov = overrides_path(target)
        if st.overrides:
            _atomic_write_json(ov, st.overrides)
        elif ov.exists():
            ov.unlink()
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
        ov = Path(p).with_name(Path(p).name + ".overrides.json")
        if st.overrides:
            _atomic_write_json(ov, st.overrides)
        elif ov.exists():
            ov.unlink()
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
