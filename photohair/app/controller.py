"""The app's actions: plain data in (strokes in view metres, clicks, keys), state out (issue 7).

Paper Section 3.1: the user defines the scalp with a hairline stroke, draws example strands
(each updated "immediately", about a tenth of a second, in the result view), an optional volume
stroke and cuts, and asks for the full head with a key press; issue 16 adds a second fixed
sketch view (the top view, :mod:`photohair.head.views`) and the stroke kinds drawn there or on
the side view: partings and root directions.  Each of those is a method of :class:`Controller`,
which edits the one :class:`~photohair.app.state.AppState` through the pure edits of
:class:`~photohair.io.Project` and keeps undo/redo snapshots.  The controller never imports
Dear PyGui, so all of it is tested without a display.

The controller is split by job: this module holds the edits (strokes, clicks, keys, undo, the
face sphere, parameter overrides); :mod:`photohair.app.derived` the background work (scalp,
example solves, full update) and its results; :mod:`photohair.app.photo_actions` the photo,
landmarks and colour; :mod:`photohair.app.files` opening, saving, autosave and closing.  Every
action catches photohair's errors into ``state.errors`` without touching the project
(:func:`photohair.app.actions.guarded`).
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import os
import threading
import time
from pathlib import Path
from typing import Callable

import numpy as np

from photohair.app.actions import guarded as _guarded
from photohair.app.derived import DerivedJobs, resample_strand
from photohair.app.files import (AUTOSAVE_DELAY_S, DEFAULT_HEAD_MESH, FileActions, add_recent,
                                 config_dir, load_recent, overrides_path)
from photohair.app.files import _read_overrides  # noqa: F401  (tests read it from here)
from photohair.app.photo_actions import PhotoActions, initial_registration
from photohair.app.state import (MAX_UNDO, MODE_KEYS, OVERRIDABLE_PARAMS, STROKE_MODES,
                                 VIEW_MODES, AppState, ErrorEntry, Mode, Snapshot)
from photohair.errors import ParameterError, PhotohairError, StrokeError
from photohair.io import FaceSphere, Project, Stroke, project_from_dict, project_to_dict

__all__ = ["Controller", "ROOT_REPLACE_RADIUS_M", "CLICK_RADIUS_M", "AUTOSAVE_DELAY_S",
           "DEFAULT_HEAD_MESH", "config_dir", "overrides_path", "load_recent", "add_recent",
           "initial_registration", "resample_strand"]

#: A new strand stroke whose root is this close to an existing example's root replaces it.
ROOT_REPLACE_RADIUS_M = 0.01
#: A double-click this close to an example root deletes it; a click this close selects it
#: (and a click this close to a parting or direction stroke of the view selects that stroke).
CLICK_RADIUS_M = 0.01
#: Smallest tie radius a press-and-release places (a click without a drag), metres.
MIN_TIE_RADIUS_M = 0.005
#: Photo rotation step of the rotate keys, radians.
ROTATE_STEP_RAD = math.radians(1.0)


class Controller(DerivedJobs, PhotoActions, FileActions):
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

    def _check_stroke(self, stroke: Stroke) -> None:
        """Refuse a parting off the scalp or a direction stroke off the head when it is drawn
        (the library's own check, :func:`photohair.style.check_stroke`; a parting waits for the
        scalp, and the full update checks again)."""
        fn = self._check_stroke_fn
        if fn is None:
            from photohair.style import check_stroke as fn
        if stroke.kind == "parting" and self.state.scalp is None:
            return
        fn(self.head(), self.state.scalp, stroke)

    @_guarded("stroke")
    def add_stroke(self, points_uv, *, view: str = "side", unsnapped: bool = False) -> str | None:
        """A stroke released on a sketch view's canvas, in that view's metres, in the current mode.

        hairline: replaces the scalp.  strand: a new example, or the replacement of the example
        whose root is within ``ROOT_REPLACE_RADIUS_M``.  volume: replaces the volume stroke.
        cut: a new cut.  parting, direction: a new stroke of that kind in ``view``, checked on
        the head at once (a parting off the scalp, a direction stroke off the head are refused)
        and selected, so that its parameters show.  face_sphere: centre at the first point,
        radius to the last.  tie (issue 16): the same gesture places a ponytail's tie
        (:meth:`add_tie`).  A strand or braid stroke starting inside a tie's circle belongs to
        that tie (``params["tie_id"]``: a tail stroke, never replacing another, or the tie's
        braid); a braid elsewhere must start on the scalp (checked when drawn).  With a registered photo, strand/hairline/volume strokes snap to it
        unless ``unsnapped`` (the modifier key); the raw stroke is kept in
        ``Stroke.raw_points``.

        Parameters
        ----------
        points_uv : (n, 2) array_like
            Side view ``(u, v) = (z, y)`` or top view ``(u, v) = (x, -z)``, metres.
        view : {"side", "top"}
            The canvas it was drawn on; the top view takes parting and direction strokes.

        Returns the new stroke's id (None for the face sphere or when refused).
        """
        st = self.state
        if view not in VIEW_MODES:
            raise StrokeError(f"unknown sketch view {view!r}; expected one of "
                              f"{', '.join(map(repr, VIEW_MODES))}")
        pts = np.asarray(points_uv, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise StrokeError(f"a stroke needs at least 2 (u, v) points, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise StrokeError("the stroke has NaN or infinite points")
        mode = st.mode
        if mode not in VIEW_MODES[view]:
            keys = ", ".join(f"{m.value} ({MODE_KEYS[m]})" for m in VIEW_MODES[view])
            raise StrokeError(f"the {view} view takes {keys} strokes; draw {mode.value} "
                              f"strokes on the side view")
        if mode is Mode.FACE_SPHERE:
            self.set_face_sphere(pts[0], float(np.linalg.norm(pts[-1] - pts[0])))
            return None
        if mode is Mode.TIE:
            return self.add_tie(pts[0], float(np.linalg.norm(pts[-1] - pts[0])), view=view)
        if mode not in STROKE_MODES:
            return None  # drags in these modes are handled by click / photo_drag
        kind = mode.value
        if kind in ("strand", "parting", "direction", "braid") and st.project.hairline is None:
            raise StrokeError(f"draw the hairline first (mode H): {kind} strokes are drawn on "
                              f"the scalp it bounds (paper Section 3.2)")
        raw = None
        if self._can_snap(kind) and not unsnapped:
            raw = pts
            pts = self._snap(pts, kind)
        stroke = Stroke(kind, pts, raw_points=raw, view=view)
        from photohair.style.ponytail import tie_holding

        tie = tie_holding(st.project, pts[0], view) if kind in ("strand", "braid") else None
        if tie is not None:  # a tail stroke, or a braid from the tie
            stroke = stroke.with_params(tie_id=tie)
        if kind in ("parting", "direction", "braid"):
            self._check_stroke(stroke)
        project = st.project
        label = f"{kind} stroke"
        if kind == "strand" and tie is None:
            old = self._example_near(pts[0], ROOT_REPLACE_RADIUS_M)
            if old is not None:
                project = project.replace_stroke(old, stroke)
                label = "replaced example strand"
            else:
                project = project.with_stroke(stroke)
        else:
            project = project.with_stroke(stroke)
        self.end_gesture()
        self._commit(project, label=label)
        if kind in ("strand", "parting", "direction", "braid"):
            st.selected_id = stroke.id
        return stroke.id

    @_guarded("tie")
    def add_tie(self, centre_uv, radius_m: float, *, view: str = "side") -> str | None:
        """A ponytail's tie at a view point with this radius (at least ``MIN_TIE_RADIUS_M``),
        checked on the head at once (a tie inside the head is refused) and selected."""
        radius = float(np.clip(radius_m, MIN_TIE_RADIUS_M, 0.1))
        stroke = Stroke("tie", np.asarray(centre_uv, dtype=np.float64).reshape(1, 2), view=view,
                        params={"radius_m": radius})
        self._check_stroke(stroke)
        self.end_gesture()
        self._commit(self.state.project.with_stroke(stroke), label="tie")
        self.state.selected_id = stroke.id
        return stroke.id

    def _example_near(self, point_uv, radius_m: float) -> str | None:
        strokes = self.state.project.strand_strokes
        if not strokes:
            return None
        roots = np.array([s.points[0] for s in strokes])
        d = np.linalg.norm(roots - np.asarray(point_uv, dtype=np.float64), axis=1)
        i = int(np.argmin(d))
        return strokes[i].id if d[i] <= radius_m else None

    def _line_stroke_near(self, point_uv, view: str, radius_m: float) -> str | None:
        """The parting or direction stroke of ``view`` passing closest to a point, if close."""
        p = np.asarray(point_uv, dtype=np.float64)
        best, best_d = None, radius_m
        project = self.state.project
        for s in project.partings + project.direction_strokes + project.braids:
            if s.view != view:
                continue
            a, b = s.points[:-1], s.points[1:]
            ab = b - a
            t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(
                np.einsum("ij,ij->i", ab, ab), 1e-18), 0.0, 1.0)
            d = float(np.min(np.linalg.norm(a + t[:, None] * ab - p, axis=1)))
            if d <= best_d:
                best, best_d = s.id, d
        return best

    @_guarded("click")
    def click(self, point_uv, *, view: str = "side", double: bool = False) -> bool:
        """A click (press and release without moving) on a view's canvas at ``point_uv`` metres.

        strand mode: a double-click near a root deletes that example, a click selects it.
        parting and direction modes: a click near a stroke of that view selects it (its
        parameters show in the panel), a double-click deletes it.  landmarks mode: places the
        current landmark on the photo and re-registers.
        """
        st = self.state
        p = np.asarray(point_uv, dtype=np.float64).reshape(2)
        if st.mode is Mode.LANDMARKS and view == "side":
            self.place_landmark(p)
            return True
        sid = self._example_near(p, CLICK_RADIUS_M) if view == "side" else None
        what = "example strand"
        if st.mode is Mode.TIE:
            from photohair.style.ponytail import tie_holding

            sid, what = tie_holding(st.project, p, view), "tie"
        elif sid is None or st.mode in (Mode.PARTING, Mode.DIRECTION, Mode.BRAID):
            line = self._line_stroke_near(p, view, CLICK_RADIUS_M)
            if line is not None:
                sid, what = line, f"{st.project.stroke(line).kind} stroke"
        if sid is None:
            return False
        if double and st.mode in (Mode.STRAND, Mode.PARTING, Mode.DIRECTION, Mode.TIE,
                                  Mode.BRAID):
            return bool(self.delete_example(sid))
        st.selected_id = sid
        st.status = f"selected {what}"
        return True

    @_guarded("delete")
    def delete_example(self, stroke_id: str) -> bool:
        """Delete one example strand (or any stroke) by id."""
        project = self.state.project.without_stroke(stroke_id)
        self.end_gesture()
        self._commit(project, label="deleted stroke")
        return True

    def select(self, stroke_id: str | None) -> None:
        """Select a stroke (an example's inferred parameters, or a parting's or direction
        stroke's own parameters, are shown in the panel)."""
        self.state.selected_id = stroke_id

    @_guarded("stroke parameter")
    def set_stroke_param(self, name: str, value: float, stroke_id: str | None = None) -> bool:
        """Change a parameter of a parting or direction stroke (the panel's sliders: a
        parting's ``angle_deg``, ``falloff_m``, ``gap_m``; a direction stroke's ``tilt_deg``);
        one undo step per drag.  Out-of-range values are refused with the schema's message."""
        sid = stroke_id or self.state.selected_id
        if sid is None:
            raise ParameterError("select a parting or direction stroke first (click it in "
                                 "mode R or D)")
        stroke = self.state.project.stroke(sid)
        if name not in stroke.params:
            known = ", ".join(stroke.params) or "none"
            raise ParameterError(f"a {stroke.kind} stroke has no parameter {name!r} "
                                 f"(it has {known})")
        new = stroke.with_params(**{name: value})
        self._commit(self.state.project.replace_stroke(sid, new),
                     label=f"set {stroke.kind} {name}", gesture=f"param:{sid}:{name}")
        return True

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

