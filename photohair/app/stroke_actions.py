"""The app's sketch edits: strokes, clicks and selection, the face sphere, parameter overrides.

What the user does on a sketch view (issue 7, paper Section 3.1; the top view and its stroke
kinds, issue 16): a stroke released in the current mode (:meth:`StrokeActions.add_stroke`:
the hairline, example strands, volume and cut strokes, partings, root directions, ties,
braids, snapped to a registered photo), clicks that select or delete, the sliders of a
selected stroke or example, and the push-back sphere.  Each edit goes through the
controller's one commit (:meth:`~photohair.app.controller.Controller._commit`: an undo step,
the change marked), and a stroke the build would refuse is refused when drawn
(:func:`photohair.style.check_stroke`).  A mixin of :class:`~photohair.app.controller.Controller`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from photohair.app.actions import guarded as _guarded
from photohair.app.state import MODE_KEYS, OVERRIDABLE_PARAMS, STROKE_MODES, VIEW_MODES, Mode
from photohair.errors import ParameterError, StrokeError
from photohair.io import FaceSphere, Stroke

__all__ = ["StrokeActions", "ROOT_REPLACE_RADIUS_M", "CLICK_RADIUS_M", "MIN_TIE_RADIUS_M",
           "MAX_TAIL_WIDTH_M"]

#: A new strand stroke whose root is this close to an existing example's root replaces it.
ROOT_REPLACE_RADIUS_M = 0.01
#: A double-click this close to an example root deletes it; a click this close selects it
#: (and a click this close to a parting or direction stroke of the view selects that stroke).
CLICK_RADIUS_M = 0.01
#: Smallest tie radius a press-and-release places (a click without a drag), metres.
MIN_TIE_RADIUS_M = 0.005
#: The widest tail a tie's ``tail_width_m`` may give (the project schema's bound), metres.
MAX_TAIL_WIDTH_M = 0.5
#: Samples of the ``tail_width_m`` profile the tail-width slider writes (even fractions).
TAIL_WIDTH_SAMPLES = 16
#: Side-view stroke kinds that lie off the sagittal plane over a turned head's photo, each by
#: its own rule (photohair.photo.turned); the others lie on it.
TURNED_KINDS = ("hairline", "strand", "volume", "cut")


class StrokeActions:
    """The sketch edits of :class:`~photohair.app.controller.Controller` (see the module)."""

    # --- strokes ------------------------------------------------------------------------
    def _snap(self, points: np.ndarray, kind: str, placed: str | None = None) -> np.ndarray:
        """``points`` snapped to the photo as a ``kind`` stroke, then placed in the side view
        by the turned-photo rule of ``placed`` (default ``kind``; "tail": a tie's tail)."""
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
        # over a turned head's photo each kind takes its own depth (photohair.photo.turned)
        from photohair.head.body import body_for_head
        from photohair.photo.turned import stroke_to_side_view
        kind = placed or kind
        body = body_for_head(self.head(), self.state.project.body) if kind == "strand" and reg.yaw_rad else None
        return stroke_to_side_view(snapped, kind, reg, self.head(), body)

    def _turned(self, kind: str, view: str = "side"):
        """The registration when a ``kind`` stroke on ``view`` is placed by the turned-photo
        rules (a side-view stroke of TURNED_KINDS over a photo of a head turned from the
        profile), else None."""
        reg = self.state.registration
        if view != "side" or kind not in TURNED_KINDS or reg is None or reg.yaw_rad == 0.0:
            return None
        return reg

    def shown_points(self, stroke) -> np.ndarray:
        """Where a stroke shows on its view's canvas: over a turned head's photo, where it lies
        on the photo (:func:`photohair.photo.turned.side_view_to_photo`, the way the report and
        the comparison see it, mapped to the canvas as the photo is), so that a stroke stays on
        the hair it was drawn on; else its own points.  (The canvas maps the photo through the
        sagittal plane; a strand lies in its root's plane, a hairline on the scalp.)"""
        pts = np.asarray(stroke.points, dtype=np.float64)
        kind = "tail" if (stroke.params or {}).get("tie_id") else stroke.kind
        reg = self._turned(kind, stroke.view)
        if reg is None:
            return pts
        key = (stroke.id, kind, pts.tobytes(), repr(reg.to_dict()))
        cache = self.__dict__.setdefault("_shown_cache", {})
        if key not in cache:
            from photohair.photo.turned import side_view_to_photo
            if len(cache) > 512:
                cache.clear()
            from photohair.head.body import body_for_head
            body = body_for_head(self.head(), self.state.project.body) if kind == "strand" else None
            px = side_view_to_photo(pts, kind, reg, self.head(), body)
            cache[key] = np.asarray(reg.to_side_view(px), dtype=np.float64).reshape(-1, 2)
        return cache[key]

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
        braid); a braid elsewhere must start on the scalp (checked when drawn).  With a
        registered photo, strand/hairline/volume strokes snap to it unless ``unsnapped`` (the
        modifier key); the raw stroke is kept in ``Stroke.raw_points``.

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
        from photohair.style.ponytail import tie_holding

        tie = tie_holding(st.project, pts[0], view) if kind in ("strand", "braid") else None
        placed = "tail" if tie is not None else kind  # a tail hangs from its tie, on its plane
        raw = None
        if self._can_snap(kind) and not unsnapped:
            raw = pts
            pts = self._snap(pts, kind, placed)
        elif self._turned(placed, view) is not None:  # drawn on a turned head's photo
            from photohair.photo.turned import stroke_to_side_view
            reg = self._turned(placed, view)
            pts = stroke_to_side_view(reg.to_pixels(pts), placed, reg, self.head())
        stroke = Stroke(kind, pts, raw_points=raw, view=view)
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

    # --- a tie's tail width ---------------------------------------------------------------
    def _tie(self, stroke_id: str | None):
        sid = stroke_id or self.state.selected_id
        stroke = None if sid is None else self._stroke_or_none(sid)
        if stroke is None or stroke.kind != "tie":
            raise ParameterError("select a tie first (click its circle in mode T)")
        return stroke

    def _drawn_tail_widths(self, tie) -> np.ndarray | None:
        """Side-view widths (m) along the tail that the build gives a tie without a
        ``tail_width_m`` profile (its tail strokes' spread, photohair.style.tail_outline);
        None when no tail stroke leaves it."""
        from photohair.style.tail_outline import tail_axis, target_half_widths
        tails = [np.asarray(s.points, dtype=np.float64) for s in self.state.project.strand_strokes
                 if (s.params or {}).get("tie_id") == tie.id]
        if not tails:
            return None
        return 2.0 * target_half_widths(tail_axis(tails), float(tie.params.get("radius_m", 0.015)))

    def tail_width_m(self, stroke_id: str | None = None) -> float | None:
        """The mean side-view width (m) of a tie's tail as the build makes it: of its
        ``tail_width_m`` profile (e.g. what ``fit`` measured on the photo), else of its tail
        strokes' spread; None without tail strokes (the panel's slider shows it)."""
        tie = self._tie(stroke_id)
        given = tie.params.get("tail_width_m")
        w = np.asarray(given, dtype=np.float64) if given is not None else \
            self._drawn_tail_widths(tie)
        return None if w is None else float(w.mean())

    @_guarded("tail width")
    def set_tail_width(self, width_m: float | None, stroke_id: str | None = None) -> bool:
        """Set the width of a tie's tail (the panel's slider; one undo step per drag): its
        ``tail_width_m`` profile (or, where it has none, its tail strokes' spread) scaled to the
        mean ``width_m``, so the profile keeps its shape (the taper drawn or measured); None:
        back to the tail strokes' spread.

        Raises ParameterError (shown, nothing changed): no tie selected, no tail stroke to
        take the shape from, a width outside (0, MAX_TAIL_WIDTH_M]."""
        tie = self._tie(stroke_id)
        if width_m is None:
            new = tie.with_params(tail_width_m=None)
        else:
            w = float(width_m)
            if not (0.0 < w <= MAX_TAIL_WIDTH_M):
                raise ParameterError(f"a tail width must be in (0, {100 * MAX_TAIL_WIDTH_M:.0f}] cm,"
                                     f" got {100 * w:.1f} cm")
            given = tie.params.get("tail_width_m")
            base = np.asarray(given, dtype=np.float64) if given is not None else \
                self._drawn_tail_widths(tie)
            if base is None:
                raise ParameterError("draw the tail first: strand strokes from the tie (mode S, "
                                     "starting in its circle); the width scales their spread")
            if given is None:  # the drawn spread, at a few even fractions
                base = np.interp(np.linspace(0.0, 1.0, TAIL_WIDTH_SAMPLES),
                                 np.linspace(0.0, 1.0, len(base)), base)
            profile = np.clip(base * (w / base.mean()), 1e-4, MAX_TAIL_WIDTH_M)
            new = tie.with_params(tail_width_m=[float(x) for x in profile])
        self._commit(self.state.project.replace_stroke(tie.id, new),
                     label="set tie tail width", gesture=f"param:{tie.id}:tail_width_m")
        return True

    def _example_near(self, point_uv, radius_m: float, shown: bool = False) -> str | None:
        """The example whose root is nearest a point, within ``radius_m``: of its points, or
        ``shown`` on the canvas (a click; :meth:`shown_points`)."""
        strokes = self.state.project.strand_strokes
        if not strokes:
            return None
        roots = np.array([(self.shown_points(s) if shown else s.points)[0] for s in strokes])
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
        sid = self._example_near(p, CLICK_RADIUS_M, shown=True) if view == "side" else None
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
        if fs is None:  # from the head's landmarks by default (drag one in mode F to change it)
            sphere = self._landmark_sphere()
            if sphere is None:
                raise ParameterError("there is no face sphere yet and the head has no "
                                     "nose/chin/forehead landmarks: drag one in mode F (press "
                                     "at its centre, release at its radius)")
            self._commit(self.state.project.with_face_sphere(sphere),
                         label="face sphere from landmarks")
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

