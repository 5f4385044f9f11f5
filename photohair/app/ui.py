"""The Dear PyGui window: the paper's two viewports, built in one place (issue 7, Section 3.1).

"Throughout the process two viewports are provided.  One is a fixed side view input area where
strokes are entered.  The other is a result view where the camera position can be freely
altered by the user."  :func:`build_ui` makes the whole window from declarative Dear PyGui
calls: the side-view canvas (the head rendered once from photohair.render's
:class:`~photohair.render.SideViewCamera`, or its mesh silhouette when no renderer is available;
the photo under it with an opacity slider; the strokes drawn with a drawlist), the result view
(a texture rendered by a :class:`~photohair.render.RenderWorker` on its own thread and GL context
from an :class:`~photohair.render.OrbitCamera`; drag orbits, wheel zooms, right/middle drag pans),
mode buttons and keys, the parameter panel of the selected example, colour, progress, menus, a
help overlay, and the error area.  Callbacks are thin: each calls one
:class:`~photohair.app.controller.Controller` method.  :func:`run` is the frame loop: it never
waits for a worker, so the window keeps drawing while a full update runs.

Mouse handling is done by polling in :meth:`AppUI.frame` (press, drag and release edges of each
button over each view), so it is the same code path for a user, for xdotool in the GUI test,
and for :meth:`AppUI.inject_stroke`.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from photohair.app.controller import Controller
from photohair.app.state import MODE_KEYS, OVERRIDABLE_PARAMS, Mode
from photohair.app.transform import CanvasTransform
from photohair.errors import PhotohairError

__all__ = ["AppUI", "build_ui", "run", "SHORTCUTS", "silhouette_image"]

#: What the help overlay lists (key, what it does).
SHORTCUTS = (
    ("H", "hairline mode: one stroke around the scalp, forehead to nape (redraw to change)"),
    ("S", "strand mode: draw example strands from the root down; click a root to select it"),
    ("double-click", "on an example's root (strand mode): delete it"),
    ("V", "volume mode: the outline of the whole hairdo"),
    ("C", "cut mode: a line where the hair is cut"),
    ("F", "face sphere: press at its centre, release at its radius"),
    ("L", "landmarks: click the nose tip, chin, ... on the photo (N: next landmark)"),
    ("P", "photo alignment: drag = move, wheel = scale about the cursor, Q/E = rotate, M = mirror"),
    ("Shift + draw", "draw without snapping to the photo"),
    ("Alt + click", "eyedropper: take the hair colour from the photo there"),
    ("U", "update the whole head of hair (runs in the background)"),
    ("Delete", "delete the selected example"),
    ("Ctrl+Z / Ctrl+Y", "undo / redo (Ctrl+Shift+Z also redoes)"),
    ("Ctrl+S", "save"),
    ("wheel / right drag", "on the canvas: zoom about the cursor / pan"),
    ("drag / wheel / right drag", "on the result view: orbit / zoom / pan"),
    ("F1 or ?", "show or hide this help"),
)

CANVAS_PX = 620
RESULT_PX = 480
HEAD_TEXTURE_PX = 512
PHOTO_TEXTURE_MAX_PX = 1024
FRAME_CAP_S = 1.0 / 60.0

_MODE_HINTS = {
    Mode.HAIRLINE: "Hairline: redraw it to change the scalp",
    Mode.STRAND: "Strand: draw root first. Click a root: select; double-click: delete",
    Mode.VOLUME: "Volume: draw the outline of the whole hairdo",
    Mode.CUT: "Cut: draw a line where the hair ends",
    Mode.LANDMARKS: "Landmarks: click the green-named point on the photo (N: next)",
    Mode.PHOTO: "Photo: drag moves, wheel scales, Q/E rotate, M mirrors",
    Mode.FACE_SPHERE: "Face sphere: press at its centre, release at its radius",
}

_STROKE_COLOURS = {"hairline": (255, 150, 40, 255), "strand": (70, 160, 255, 255),
                   "volume": (190, 110, 255, 255), "cut": (255, 70, 70, 255)}
_SELECTED = (90, 255, 140, 255)


def silhouette_image(mesh, window_uv_min, window_uv_max, size_px: int) -> np.ndarray:
    """The head's side-view silhouette as an RGBA float image (the renderer-free fallback).

    Every triangle is projected to ``(u, v) = (z, y)`` and filled with ``cv2.fillConvexPoly``
    (one call per triangle: ``fillPoly`` on many overlapping polygons cancels their overlaps).
    Returns (size, size, 4) float32 in 0..1: grey where the head is, transparent elsewhere.
    """
    import cv2
    lo, hi = np.asarray(window_uv_min, float), np.asarray(window_uv_max, float)
    v = np.asarray(mesh.vertices)[:, [2, 1]]
    px = np.empty_like(v)
    px[:, 0] = (v[:, 0] - lo[0]) / (hi[0] - lo[0]) * size_px
    px[:, 1] = (hi[1] - v[:, 1]) / (hi[1] - lo[1]) * size_px
    tris = np.round(px[np.asarray(mesh.faces)] * 4).astype(np.int32)  # 2 bits of sub-pixel
    mask = np.zeros((size_px, size_px), np.uint8)
    for tri in tris:
        cv2.fillConvexPoly(mask, tri, 255, lineType=cv2.LINE_8, shift=2)
    img = np.zeros((size_px, size_px, 4), np.float32)
    img[mask > 0] = (0.62, 0.55, 0.52, 1.0)
    return img


def _rgba_float(rgba_u8: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(rgba_u8, dtype=np.float32).reshape(-1) / 255.0


@dataclass
class _Drag:
    button: int
    start_px: np.ndarray
    last_px: np.ndarray
    points: list = field(default_factory=list)
    moved: bool = False


@dataclass
class _Orbit:
    azimuth_rad: float = -math.pi / 2 + 0.6
    elevation_rad: float = 0.15
    distance_m: float = 0.95
    target_m: tuple = (0.0, -0.06, 0.0)


class AppUI:
    """The window's items and view state (pan/zoom, orbit); ``frame()`` runs once per frame.

    Built by :func:`build_ui`; all project state is in ``controller.state``.
    """

    def __init__(self, controller: Controller, *, use_renderer: bool = True):
        self.c = controller
        from photohair.app.photo_tools import PhotoTools
        self.tools = PhotoTools(controller)  # propose / fit to photo
        self._fit_shown = False
        self.use_renderer = use_renderer
        self.ids: dict = {}
        self.head_window = ((-0.2, -0.26), (0.2, 0.14))   # side-view box of the head texture
        self.transform = CanvasTransform.fit(*self.head_window, CANVAS_PX, CANVAS_PX,
                                             margin=0.02)
        self.orbit = _Orbit()
        self.drag: _Drag | None = None
        self.result_drag: _Drag | None = None
        self.last_left_down = False
        self.worker = None
        self.render_future = None
        self.render_wanted = True
        self.render_key = None
        self.head_future = None
        self.photo_key = None
        self.drawn_key = None
        self.panel_key = None
        self.frame_times: list = []
        self.help_shown = False
        self.quit_requested = False
        self.terminate_requested = False
        self.pending_click = None
        self.pending_save_then_close = False
        self.last_frame_s = time.perf_counter()
        self.probe_path = os.environ.get("PHOTOHAIR_APP_PROBE")
        self.last_probe_s = 0.0
        self.stroke_release_s: dict = {}
        self.latencies_s: list = []

    # --- rendering (RenderWorker thread) -------------------------------------------------
    def _start_renderer(self) -> None:
        if not self.use_renderer:
            return
        try:
            from photohair.render import RenderWorker
            self.worker = RenderWorker()
        except Exception as exc:  # noqa: BLE001 - any failure: fall back to the silhouette
            self.worker = None
            self.c.report_error("renderer", f"no offscreen renderer ({exc}); the canvas shows "
                                            f"the head's silhouette and the result view is off")

    def _head_texture(self) -> None:
        """The side-view head texture: silhouette now, the rendered head when it arrives."""
        import dearpygui.dearpygui as dpg
        lo, hi = self.head_window
        try:
            head = self.c.head()
        except PhotohairError as exc:
            self.c.report_error("head", str(exc))
            return
        dpg.set_value(self.ids["head_tex"], silhouette_image(head.mesh, lo, hi,
                                                             HEAD_TEXTURE_PX).reshape(-1))
        if self.worker is not None:
            from photohair.render import SideViewCamera
            cam = SideViewCamera(lo[0], hi[0], lo[1], hi[1], HEAD_TEXTURE_PX, HEAD_TEXTURE_PX)
            self.head_future = self.worker.submit(np.zeros((0, 2, 3)), cam, head=head.mesh,
                                                  supersample=2)

    def _request_result_render(self) -> None:
        if self.worker is None:
            return
        if self.render_future is not None and not self.render_future.done():
            return  # one at a time; the newest view is rendered when this one is done
        from photohair.render import HairColour, OrbitCamera
        o = self.orbit
        key = (o.azimuth_rad, o.elevation_rad, o.distance_m, o.target_m, self.c.state.revision,
               len(self.c.state.examples), id(self.c.state.hairstyle), self.c.hair_colour())
        if key == self.render_key:
            self.render_wanted = False
            return
        try:
            head = self.c.head()
        except PhotohairError:
            return
        cam = OrbitCamera(o.azimuth_rad, o.elevation_rad, o.distance_m, RESULT_PX, RESULT_PX,
                          target_m=o.target_m)
        strands = self.c.result_strands()
        dragging = self.result_drag is not None
        hs = self.c.state.hairstyle
        width = 1.2e-4 if (hs is None or not self.c.state.hairstyle_current) else 8e-5
        if hs is None or not (self.c.state.hairstyle_current or not self.c.state.examples):
            width = 1.5e-3  # a few example strands: draw them thick enough to see
        self.render_future = self.worker.submit(
            strands, cam, head=head.mesh, widths_m=width,
            colour=HairColour.from_base(self.c.hair_colour()),
            supersample=1 if dragging else 2)
        self.render_key = key
        self.render_wanted = False

    def _collect_renders(self) -> None:
        import dearpygui.dearpygui as dpg
        if self.head_future is not None and self.head_future.done():
            try:
                res = self.head_future.result()
                dpg.set_value(self.ids["head_tex"], _rgba_float(res.rgba))
            except Exception as exc:  # noqa: BLE001
                self.c.report_error("renderer", f"side view: {exc}")
            self.head_future = None
        if self.render_future is not None and self.render_future.done():
            try:
                res = self.render_future.result()
                img = res.rgba.astype(np.float32) / 255.0
                a = img[..., 3:4]
                bg = np.array([0.16, 0.17, 0.19], np.float32)
                img[..., :3] = img[..., :3] * a + bg * (1 - a)
                img[..., 3] = 1.0
                dpg.set_value(self.ids["result_tex"], img.reshape(-1))
                self.hair_pixels = int(res.hair_mask.sum())
            except Exception as exc:  # noqa: BLE001
                self.c.report_error("renderer", f"result view: {exc}")
                self.worker = None if isinstance(exc, PhotohairError) else self.worker
            self.render_future = None
            self._request_result_render()

    # --- photo texture ----------------------------------------------------------------------
    def _sync_photo_texture(self) -> None:
        import cv2
        import dearpygui.dearpygui as dpg
        ph = self.c.state.photo
        key = id(ph) if ph is not None else None
        if key == self.photo_key:
            return
        self.photo_key = key
        if "photo_tex" in self.ids:
            dpg.delete_item(self.ids.pop("photo_tex"))
        if ph is None:
            return
        rgb = ph.rgb
        f = min(1.0, PHOTO_TEXTURE_MAX_PX / max(rgb.shape[:2]))
        if f < 1.0:
            rgb = cv2.resize(rgb, (int(rgb.shape[1] * f), int(rgb.shape[0] * f)),
                             interpolation=cv2.INTER_AREA)
        h, w = rgb.shape[:2]
        rgba = np.concatenate([rgb, np.full((h, w, 1), 255, np.uint8)], axis=2)
        self.ids["photo_tex"] = dpg.add_static_texture(w, h, _rgba_float(rgba),
                                                       parent=self.ids["textures"])
        self.drawn_key = None

    # --- the canvas drawing ------------------------------------------------------------------
    def _draw_canvas(self) -> None:
        import dearpygui.dearpygui as dpg
        st = self.c.state
        t = self.transform.with_registration(st.registration)
        key = (st.revision, t, st.selected_id, st.scalp_key, st.mode, self.photo_key,
               len(st.examples), id(st.hairstyle),
               dpg.get_value(self.ids["opacity"]), self.drag is not None and len(self.drag.points),
               st.landmark_name)
        if key == self.drawn_key:
            return
        self.drawn_key = key
        layer = self.ids["canvas_layer"]
        dpg.delete_item(layer, children_only=True)
        lo, hi = self.head_window
        dpg.draw_image(self.ids["head_tex"], t.uv_to_screen([lo[0], hi[1]]).tolist(),
                       t.uv_to_screen([hi[0], lo[1]]).tolist(), parent=layer)
        if "photo_tex" in self.ids and st.registration is not None:
            ph = st.photo
            c = t.photo_corners_screen(ph.width_px, ph.height_px)
            alpha = int(255 * float(dpg.get_value(self.ids["opacity"])))
            dpg.draw_image_quad(self.ids["photo_tex"], *[p.tolist() for p in c],
                                color=(255, 255, 255, alpha), parent=layer)
        for s in st.project.strokes:
            colour = _SELECTED if s.id == st.selected_id else _STROKE_COLOURS[s.kind]
            pts = t.uv_to_screen(s.points).tolist()
            if s.raw_points is not None:
                dpg.draw_polyline(t.uv_to_screen(s.raw_points).tolist(),
                                  color=colour[:3] + (90,), thickness=1, parent=layer)
            dpg.draw_polyline(pts, color=colour, thickness=2.5, parent=layer)
            if s.kind == "strand":
                dpg.draw_circle(pts[0], 4, color=colour, fill=colour, parent=layer)
                if s.id not in st.examples:
                    dpg.draw_text([pts[0][0] + 6, pts[0][1] - 16], "solving...", size=13,
                                  color=(255, 255, 255, 200), parent=layer)
        fs = st.project.face_sphere
        if fs is not None:
            cen = t.uv_to_screen([fs.center_m[2], fs.center_m[1]]).tolist()
            dpg.draw_circle(cen, fs.radius_m * t.px_per_m,
                            color=(255, 255, 0, 200 if fs.enabled else 70), thickness=1.5,
                            parent=layer)
        if st.photo is not None and st.registration is not None and (
                st.mode is Mode.LANDMARKS or st.project.photo.landmarks_px):
            try:
                model = self.c.head().landmarks
            except PhotohairError:
                model = {}
            for name, px in st.project.photo.landmarks_px.items():
                p = t.photo_to_screen(np.asarray(px)).tolist()
                dpg.draw_line([p[0] - 5, p[1] - 5], [p[0] + 5, p[1] + 5], color=(255, 60, 60),
                              thickness=2, parent=layer)
                dpg.draw_line([p[0] - 5, p[1] + 5], [p[0] + 5, p[1] - 5], color=(255, 60, 60),
                              thickness=2, parent=layer)
            if st.mode is Mode.LANDMARKS:
                for name, uv in model.items():
                    p = t.uv_to_screen(np.asarray(uv)).tolist()
                    col = (0, 255, 0) if name == st.landmark_name else (0, 160, 0)
                    dpg.draw_circle(p, 3, color=col, fill=col, parent=layer)
                    dpg.draw_text([p[0] + 5, p[1] - 7], name, size=12, color=col, parent=layer)
        if self.drag is not None and len(self.drag.points) > 1 and self.drag.button == 0:
            dpg.draw_polyline([list(p) for p in self.drag.points], color=(255, 255, 255, 220),
                              thickness=2, parent=layer)
        hint = self._hint()
        if hint:
            dpg.draw_text([8, CANVAS_PX - 22], hint, size=14, color=(230, 230, 230, 230),
                          parent=layer)

    def _hint(self) -> str:
        st = self.c.state
        if st.project.hairline is None:
            return "1. Draw the hairline (mode H): forehead -> over the ear -> nape"
        if not st.project.strand_strokes:
            return "2. Draw example strands (mode S) from the root down"
        if st.hairstyle is None:
            return "3. Press U to grow the whole head of hair"
        return _MODE_HINTS.get(st.mode, "")

    # --- panels -----------------------------------------------------------------------------
    def _update_panels(self) -> None:
        import dearpygui.dearpygui as dpg
        st = self.c.state
        dpg.set_viewport_title(st.title)
        dpg.set_value(self.ids["mode"], _mode_label(st.mode))
        if st.progress is not None:
            stage, f = st.progress
            dpg.set_value(self.ids["progress"], f)
            dpg.configure_item(self.ids["progress"], overlay=f"{stage} {100 * f:.0f}%")
        else:
            done = st.hairstyle_current
            dpg.set_value(self.ids["progress"], 1.0 if done else 0.0)
            dpg.configure_item(self.ids["progress"],
                               overlay="whole head up to date" if done else
                               ("whole head out of date: press U" if st.hairstyle else "press U"))
        fps = 1.0 / np.median(self.frame_times[-30:]) if self.frame_times else 0.0
        examples = f"{len(st.examples)}/{len(st.project.strand_strokes)} examples solved"
        dpg.set_value(self.ids["status"], f"{st.status}   |   {examples}   |   {fps:.0f} fps")
        errs = st.errors[-3:]
        dpg.set_value(self.ids["errors"], "\n".join(f"{e.action}: {e.message}" for e in errs))
        dpg.configure_item(self.ids["errors_group"], show=bool(errs))
        dpg.configure_item(self.ids["photo_controls"], show=st.photo is not None)
        dpg.configure_item(self.ids["undo"], enabled=self.c.can_undo)
        dpg.configure_item(self.ids["redo"], enabled=self.c.can_redo)
        dpg.configure_item(self.ids["recovery"], show=st.recovery_path is not None)
        if st.recovery_path:
            dpg.set_value(self.ids["recovery_text"],
                          f"An autosave newer than the project was found:\n{st.recovery_path}\n"
                          f"Recover it (your unsaved work from last time)?")
        dpg.configure_item(self.ids["close_prompt"], show=st.close_requested)
        dpg.configure_item(self.ids["conflict_prompt"], show=st.save_conflict is not None)
        key = (st.selected_id, st.selected_id in st.examples and id(st.examples[st.selected_id]),
               json.dumps(st.overrides.get(st.selected_id or "", {})))
        if key != self.panel_key:
            self.panel_key = key
            self._update_param_panel()

    def _update_param_panel(self) -> None:
        import dearpygui.dearpygui as dpg
        st = self.c.state
        ex = st.examples.get(st.selected_id) if st.selected_id else None
        dpg.configure_item(self.ids["params_group"], show=ex is not None)
        if ex is None:
            dpg.set_value(self.ids["params_text"],
                          "Select an example strand (click its root in mode S)\n"
                          "to see and change what was inferred from it.")
            return
        rep = ex.report or {}
        inf = ex.inferred
        lines = [f"inferred length      {100 * inf.length_m:.1f} cm",
                 f"natural curvature    {inf.curvature_per_m:.1f} 1/m",
                 f"ellipticity          {inf.ellipticity:.3f}",
                 f"stiffness (Young)    {inf.young_modulus_pa / 1e9:.2f} GPa",
                 f"fit used             {rep.get('fit_method', '?')}"
                 f" ({rep.get('curvature_source', '?')})",
                 f"straight             {rep.get('straight', '?')}",
                 f"solve time           {1000 * ex.solve_s:.0f} ms"]
        if rep.get("strand_model") == "shape":  # how far natural hair follows the drawing
            lines += [f"shape error          {100 * rep.get('shape_error', 0.0):.2f} % of L",
                      f"stiffness needed     x{rep.get('stiffness_factor', 1.0):.1f} natural",
                      f"const-kappa0 resid.  {rep.get('parametric_residual', 0.0):.2f}"
                      f" (0: natural hair holds it)"]
        dpg.set_value(self.ids["params_text"], "\n".join(lines))
        for name, item in self.ids["sliders"].items():
            value = getattr(ex.params, name)
            dpg.set_value(item, _to_slider(name, value))

    # --- input --------------------------------------------------------------------------------
    def _mouse_in(self, item) -> np.ndarray | None:
        import dearpygui.dearpygui as dpg
        pos = np.asarray(dpg.get_mouse_pos(local=False), float)
        lo = np.asarray(dpg.get_item_rect_min(item), float)
        size = np.asarray(dpg.get_item_rect_size(item), float)
        p = pos - lo
        if np.all(p >= 0) and np.all(p < size):
            return p
        return None

    def _poll_canvas(self) -> None:
        import dearpygui.dearpygui as dpg
        down = [dpg.is_mouse_button_down(b) for b in (0, 1, 2)]
        p = self._mouse_in(self.ids["canvas"])
        modal = (self.c.state.close_requested or self.c.state.recovery_path is not None
                 or self.c.state.save_conflict is not None)
        if self.drag is None:
            hovered = dpg.is_item_hovered(self.ids["canvas"])
            if p is not None and not modal and hovered:
                for b in (0, 1, 2):
                    if down[b]:
                        self.drag = _Drag(b, p.copy(), p.copy(), [tuple(p)])
                        self.pending_click = None
                        break
            if self.drag is None and self.pending_click is not None:
                # pressed and released between two frames: the poll never saw it down
                q, self.pending_click = self.pending_click, None
                if self.c.state.mode is not Mode.PHOTO and not modal:
                    self.c.click(self.transform.screen_to_uv(q))
            return
        d = self.drag
        cur = np.asarray(dpg.get_mouse_pos(local=False), float) - \
            np.asarray(dpg.get_item_rect_min(self.ids["canvas"]), float)
        if np.linalg.norm(cur - d.start_px) > 3:
            d.moved = True
        delta = cur - d.last_px
        if down[d.button]:
            if np.any(delta != 0):
                if d.button == 0 and self.c.state.mode is Mode.PHOTO:
                    self.c.photo_drag(self.transform, float(delta[0]), float(delta[1]))
                elif d.button == 0:
                    d.points.append(tuple(cur))
                else:
                    self.transform = self.transform.panned(float(delta[0]), float(delta[1]))
                d.last_px = cur
            return
        # released
        self.drag = None
        if d.button != 0:
            return
        self.c.end_gesture()
        mode = self.c.state.mode
        if mode is Mode.PHOTO:
            return
        if not d.moved:
            alt = dpg.is_key_down(dpg.mvKey_LAlt) or dpg.is_key_down(dpg.mvKey_RAlt)
            if alt and self.c.state.photo is not None:
                self.c.pick_colour(self.transform.screen_to_uv(d.start_px))  # eyedropper
            else:
                self.c.click(self.transform.screen_to_uv(d.start_px))
            return
        shift = dpg.is_key_down(dpg.mvKey_LShift) or dpg.is_key_down(dpg.mvKey_RShift)
        self.submit_stroke(np.array(d.points), unsnapped=shift)

    def submit_stroke(self, points_px: np.ndarray, *, unsnapped: bool = False) -> str | None:
        """A stroke released on the canvas (canvas pixels): to side-view metres, to the controller."""
        uv = self.transform.screen_to_uv(np.asarray(points_px, float))
        t0 = time.perf_counter()
        sid = self.c.add_stroke(uv, unsnapped=unsnapped)
        if sid is not None:
            self.stroke_release_s[sid] = t0
        return sid

    def inject_stroke(self, points_uv, *, unsnapped: bool = False) -> str | None:
        """Draw a stroke given in side-view metres through the same path as the mouse."""
        return self.submit_stroke(self.transform.uv_to_screen(np.asarray(points_uv, float)),
                                  unsnapped=unsnapped)

    def _poll_result(self) -> None:
        import dearpygui.dearpygui as dpg
        down = [dpg.is_mouse_button_down(b) for b in (0, 1, 2)]
        if self.result_drag is None:
            p = self._mouse_in(self.ids["result"])
            if p is not None and dpg.is_item_hovered(self.ids["result"]):
                for b in (0, 1, 2):
                    if down[b]:
                        self.result_drag = _Drag(b, p.copy(), p.copy())
                        break
            return
        d = self.result_drag
        cur = np.asarray(dpg.get_mouse_pos(local=False), float) - \
            np.asarray(dpg.get_item_rect_min(self.ids["result"]), float)
        if not down[d.button]:
            self.result_drag = None
            self.render_wanted = True
            self.render_key = None  # full-quality render of the final view
            return
        dx, dy = cur - d.last_px
        d.last_px = cur
        if dx == 0 and dy == 0:
            return
        o = self.orbit
        if d.button == 0:
            o.azimuth_rad -= 0.01 * dx
            o.elevation_rad = float(np.clip(o.elevation_rad + 0.01 * dy, -1.4, 1.4))
        else:
            # pan in the camera plane
            right = np.array([math.cos(o.azimuth_rad), 0.0, -math.sin(o.azimuth_rad)])
            scale = o.distance_m * 0.0012
            t = np.asarray(o.target_m) - scale * dx * right + scale * dy * np.array([0, 1, 0])
            o.target_m = tuple(float(x) for x in t)
        self.render_wanted = True

    def on_wheel(self, delta: float) -> None:
        """Mouse wheel: zoom the canvas / scale the photo (mode P) / zoom the result view."""
        factor = 1.1 ** float(delta)
        p = self._mouse_in(self.ids["canvas"])
        if p is not None:
            if self.c.state.mode is Mode.PHOTO and self.c.state.registration is not None:
                self.c.photo_scale(self.transform, factor, p)
            else:
                self.transform = self.transform.zoomed_about(factor, p)
            return
        if self._mouse_in(self.ids["result"]) is not None:
            self.orbit.distance_m = float(np.clip(self.orbit.distance_m / factor, 0.2, 5.0))
            self.render_wanted = True

    def on_key(self, key_code: int) -> None:
        """Key press: F1/? help, otherwise the controller's shortcuts."""
        import dearpygui.dearpygui as dpg
        name = _KEY_NAMES.get(key_code)
        if name is None:
            return
        ctrl = dpg.is_key_down(dpg.mvKey_LControl) or dpg.is_key_down(dpg.mvKey_RControl)
        shift = dpg.is_key_down(dpg.mvKey_LShift) or dpg.is_key_down(dpg.mvKey_RShift)
        if name == "F1" or (name == "SLASH" and shift):
            self.toggle_help()
            return
        if name == "ESCAPE" and self.help_shown:
            self.toggle_help()
            return
        self.c.press_key(name, ctrl=ctrl, shift=shift)

    def on_click(self) -> None:
        """Left click handler: remembered in case the frame poll misses a very short click."""
        import dearpygui.dearpygui as dpg
        if self.drag is not None:
            return  # the frame poll saw this press: it is handled as a drag or click there
        p = self._mouse_in(self.ids["canvas"])
        if p is not None and dpg.is_item_hovered(self.ids["canvas"]):
            self.pending_click = p

    def on_double_click(self) -> None:
        p = self._mouse_in(self.ids["canvas"])
        if p is not None:
            self.c.click(self.transform.screen_to_uv(p), double=True)

    def toggle_fit(self) -> None:
        """The "Fit to photo" button: start a fit, or cancel the running one."""
        if self.tools.fitting:
            self.tools.cancel()
        else:
            self.tools.start_fit()

    def toggle_help(self) -> None:
        import dearpygui.dearpygui as dpg
        self.help_shown = not self.help_shown
        dpg.configure_item(self.ids["help"], show=self.help_shown)

    # --- per frame ----------------------------------------------------------------------------
    def frame(self) -> None:
        """One frame of work (never blocks on a worker)."""
        now = time.perf_counter()
        self.frame_times.append(now - self.last_frame_s)
        del self.frame_times[:-600]
        self.last_frame_s = now
        before = set(self.c.state.examples)
        self.c.tick()
        if self.tools.poll() or self.tools.fitting != self._fit_shown:
            self._fit_shown = self.tools.fitting
            import dearpygui.dearpygui as dpg
            if "fit" in self.ids:
                dpg.set_item_label(self.ids["fit"], "Cancel fit" if self._fit_shown else "Fit to photo")
        for sid in set(self.c.state.examples) - before:
            if sid in self.stroke_release_s:
                self.latencies_s.append(now - self.stroke_release_s.pop(sid))
        import dearpygui.dearpygui as dpg
        left = dpg.is_mouse_button_down(0)
        if self.last_left_down and not left and self.drag is None:
            self.c.end_gesture()   # end of a slider drag: the next change is a new undo step
        self.last_left_down = left
        self._poll_canvas()
        self._poll_result()
        self._collect_renders()
        self._sync_photo_texture()
        self._draw_canvas()
        self._update_panels()
        self._request_result_render()
        if self.probe_path and now - self.last_probe_s > 0.25:
            self.last_probe_s = now
            self.write_probe(self.probe_path)

    def write_probe(self, path: str) -> None:
        """Write where things are and what is shown (for the GUI test and the benchmark)."""
        import dearpygui.dearpygui as dpg
        st = self.c.state
        ft = np.asarray(self.frame_times[-120:] or [0.0])
        data = {
            "canvas_rect": [*dpg.get_item_rect_min(self.ids["canvas"]),
                            *dpg.get_item_rect_size(self.ids["canvas"])],
            "result_rect": [*dpg.get_item_rect_min(self.ids["result"]),
                            *dpg.get_item_rect_size(self.ids["result"])],
            "centre_uv_m": list(self.transform.centre_uv_m), "px_per_m": self.transform.px_per_m,
            "strokes": len(st.project.strokes), "examples": len(st.examples),
            "selected": st.selected_id, "mode": st.mode.value, "status": st.status,
            "hairstyle_current": st.hairstyle_current, "busy": self.c.busy,
            "rendering": self.render_future is not None,
            "hair_pixels": getattr(self, "hair_pixels", 0),
            "median_frame_s": float(np.median(ft)), "max_frame_s": float(ft.max()),
            "errors": [e.message for e in st.errors], "latencies_s": self.latencies_s[-20:],
        }
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(data, f)
        os.replace(tmp, path)

    def close(self) -> None:
        if self.worker is not None:
            try:
                self.worker.close()
            except Exception:  # noqa: BLE001
                pass
        self.c.shutdown()


def _mode_label(mode: Mode) -> str:
    return f"{mode.value.replace('_', ' ')} ({MODE_KEYS[mode]})"


def _to_slider(name: str, value: float) -> float:
    if name == "length_m":
        return 100.0 * value
    if name == "young_modulus_pa":
        return value / 1e9
    return value


def _from_slider(name: str, value: float) -> float:
    if name == "length_m":
        return value / 100.0
    if name == "young_modulus_pa":
        return value * 1e9
    return value


def _key_names() -> dict:
    import dearpygui.dearpygui as dpg
    out = {}
    for ch in "ABCDEFGHIJKLMNOPQRSTUVWXYZ":
        out[getattr(dpg, f"mvKey_{ch}")] = ch
    for name, attr in (("F1", "mvKey_F1"), ("DELETE", "mvKey_Delete"),
                       ("BACKSPACE", "mvKey_Back"), ("ESCAPE", "mvKey_Escape"),
                       ("SLASH", "mvKey_Slash")):
        out[getattr(dpg, attr)] = name
    return out


_KEY_NAMES: dict = {}


def build_ui(controller: Controller, *, use_renderer: bool = True, width: int = 1480,
             height: int = 900) -> AppUI:
    """Create the Dear PyGui context, viewport and every window item, in one place.

    Parameters
    ----------
    controller : Controller
        The app's actions and state.
    use_renderer : bool
        Render the head and the result view with photohair.render (off: silhouette only).
    width, height : int
        Viewport size in pixels.

    Returns
    -------
    AppUI
    """
    import dearpygui.dearpygui as dpg
    _KEY_NAMES.update(_key_names())
    ui = AppUI(controller, use_renderer=use_renderer)
    c = controller
    ids = ui.ids
    dpg.create_context()
    dpg.create_viewport(title=c.state.title, width=width, height=height, x_pos=0, y_pos=0,
                        disable_close=True, vsync=False)
    with dpg.texture_registry() as ids["textures"]:
        ids["head_tex"] = dpg.add_dynamic_texture(
            HEAD_TEXTURE_PX, HEAD_TEXTURE_PX, np.zeros(HEAD_TEXTURE_PX ** 2 * 4, np.float32))
        bg = np.tile(np.array([0.16, 0.17, 0.19, 1.0], np.float32), RESULT_PX * RESULT_PX)
        ids["result_tex"] = dpg.add_dynamic_texture(RESULT_PX, RESULT_PX, bg)

    def file_dialog(tag: str, label: str, exts, callback, default: str = ""):
        with dpg.file_dialog(label=label, directory_selector=False, show=False, modal=True,
                             width=700, height=420, callback=lambda s, a: callback(
                                 a["file_path_name"]), default_filename=default) as d:
            for e in exts:
                dpg.add_file_extension(e)
        ids[tag] = d

    def save_then(path):
        c.save_as(path)
        if ui.pending_save_then_close and not c.state.dirty:
            ui.quit_requested = True
        ui.pending_save_then_close = False

    file_dialog("dlg_open", "Open project", [".json", ".*"], lambda p: c.open(p))
    file_dialog("dlg_save", "Save project as", [".json"], save_then, "hair.project")
    file_dialog("dlg_photo", "Open photo", [".jpg", ".jpeg", ".png", ".*"],
                lambda p: c.open_photo(p))
    file_dialog("dlg_export", "Export hair (.usdc, .usda, .hair, .ply, .obj)",
                [".usdc", ".usda", ".hair", ".ply", ".obj", ".*"], lambda p: c.export(p), "hair")
    with dpg.file_dialog(label="Report folder", directory_selector=True, show=False, modal=True,
                         width=700, height=420,
                         callback=lambda s, a: c.make_report(a["file_path_name"])) as d:
        ids["dlg_report"] = d

    def show(tag):
        return lambda *_: dpg.configure_item(ids[tag], show=True)

    def save(*_):
        if c.state.project_path:
            c.save()
        else:
            dpg.configure_item(ids["dlg_save"], show=True)

    def quit_(*_):
        if c.request_close():
            ui.quit_requested = True

    def rebuild_recent():
        dpg.delete_item(ids["recent_menu"], children_only=True)
        items = c.recent_files()
        if not items:
            dpg.add_menu_item(label="(none yet)", enabled=False, parent=ids["recent_menu"])
        for p in items:
            dpg.add_menu_item(label=p, parent=ids["recent_menu"],
                              callback=lambda s, a, u: c.open(u), user_data=p)

    with dpg.window(tag="main", no_scrollbar=True) as ids["main"]:
        with dpg.menu_bar():
            with dpg.menu(label="File"):
                dpg.add_menu_item(label="New", callback=lambda *_: c.new())
                dpg.add_menu_item(label="Open...", callback=show("dlg_open"))
                with dpg.menu(label="Open recent") as ids["recent_menu"]:
                    pass
                dpg.add_menu_item(label="Open photo...", callback=show("dlg_photo"))
                dpg.add_separator()
                dpg.add_menu_item(label="Save", shortcut="Ctrl+S", callback=save)
                dpg.add_menu_item(label="Save As...", callback=show("dlg_save"))
                dpg.add_separator()
                dpg.add_menu_item(label="Export hair...", callback=show("dlg_export"))
                dpg.add_menu_item(label="Make report..." if c.report_available() else
                                  "Make report (not in this build)",
                                  enabled=c.report_available(), callback=show("dlg_report"))
                dpg.add_separator()
                dpg.add_menu_item(label="Quit", callback=quit_)
            with dpg.menu(label="Edit"):
                ids["undo"] = dpg.add_menu_item(label="Undo", shortcut="Ctrl+Z",
                                                callback=lambda *_: c.undo())
                ids["redo"] = dpg.add_menu_item(label="Redo", shortcut="Ctrl+Y",
                                                callback=lambda *_: c.redo())
            with dpg.menu(label="Help"):
                dpg.add_menu_item(label="Shortcuts (F1)", callback=lambda *_: ui.toggle_help())
        with dpg.group(horizontal=True):
            for mode in Mode:
                dpg.add_button(label=_mode_label(mode)[0].upper() + _mode_label(mode)[1:],
                               callback=lambda s, a, u: c.set_mode(u), user_data=mode)
            dpg.add_spacer(width=12)
            dpg.add_button(label="Update whole head (U)", callback=lambda *_: c.update_all())
            ids["progress"] = dpg.add_progress_bar(default_value=0.0, width=260, overlay="")
            dpg.add_button(label="Help (F1)", callback=lambda *_: ui.toggle_help())
        with dpg.group(horizontal=True):
            dpg.add_text("Mode:")
            ids["mode"] = dpg.add_text("", color=(120, 220, 255))
            dpg.add_spacer(width=20)
            with dpg.group(horizontal=True) as ids["photo_controls"]:
                ids["opacity"] = dpg.add_slider_float(label="photo opacity", min_value=0.0,
                                                      max_value=1.0, default_value=0.6,
                                                      width=140)
                dpg.add_button(label="Mirror photo (M)", callback=lambda *_: c.photo_mirror())
                dpg.add_button(label="Next landmark (N)", callback=lambda *_: c.next_landmark())
                dpg.add_button(label="Propose from photo", callback=lambda *_: ui.tools.propose())
                ids["fit"] = dpg.add_button(label="Fit to photo", callback=lambda *_: ui.toggle_fit())
            dpg.add_button(label="Face sphere on/off",
                           callback=lambda *_: c.toggle_face_sphere())
        with dpg.group(horizontal=True):
            with dpg.child_window(width=CANVAS_PX + 16, height=CANVAS_PX + 40, no_scrollbar=True):
                dpg.add_text("Side view: draw here (fixed view; wheel zooms, right-drag pans)")
                with dpg.drawlist(width=CANVAS_PX, height=CANVAS_PX) as ids["canvas"]:
                    dpg.draw_rectangle([0, 0], [CANVAS_PX, CANVAS_PX], fill=(40, 42, 48),
                                       color=(40, 42, 48))
                    ids["canvas_layer"] = dpg.add_draw_layer()
            with dpg.child_window(width=RESULT_PX + 16, height=CANVAS_PX + 40, no_scrollbar=True):
                dpg.add_text("Result: drag to orbit, wheel to zoom, right-drag to pan")
                ids["result"] = dpg.add_image(ids["result_tex"], width=RESULT_PX,
                                              height=RESULT_PX)
            with dpg.child_window(width=-1, height=CANVAS_PX + 40):
                dpg.add_text("Selected example", color=(120, 220, 255))
                ids["params_text"] = dpg.add_text("", wrap=300)
                with dpg.group() as ids["params_group"]:
                    ids["sliders"] = {}
                    labels = {"length_m": ("length (cm)", 100, "%.1f"),
                              "curvature_per_m": ("curvature (1/m)", 1, "%.1f"),
                              "ellipticity": ("ellipticity", 1, "%.3f"),
                              "young_modulus_pa": ("stiffness (GPa)", 1e-9, "%.2f")}
                    for name, (lo, hi) in OVERRIDABLE_PARAMS.items():
                        label, k, fmt = labels[name]
                        ids["sliders"][name] = dpg.add_slider_float(
                            label=label, min_value=lo * k, max_value=hi * k, format=fmt,
                            width=150, user_data=name,
                            callback=lambda s, a, u: c.set_override(u, _from_slider(u, a)))
                    dpg.add_button(label="Back to inferred values",
                                   callback=lambda *_: c.clear_overrides())
                    dpg.add_button(label="Delete this example (Del)",
                                   callback=lambda *_: c.delete_example(c.state.selected_id))
                dpg.add_separator()
                dpg.add_text("Hair colour", color=(120, 220, 255))
                ids["colour"] = dpg.add_color_edit(
                    default_value=[int(255 * x) for x in c.hair_colour()] + [255],
                    no_alpha=True, width=180,
                    callback=lambda s, a: c.set_colour(_colour01(a)))
                dpg.add_button(label="From the photo", callback=lambda *_: c.colour_from_photo())
        with dpg.group(horizontal=True):
            ids["status"] = dpg.add_text("")
        with dpg.group(horizontal=True) as ids["errors_group"]:
            ids["errors"] = dpg.add_text("", color=(255, 110, 110), wrap=1100)
            dpg.add_button(label="Dismiss", callback=lambda *_: c.clear_errors())

    with dpg.window(label="Shortcuts", show=False, modal=False, width=760, height=580,
                    pos=(200, 120), no_collapse=True,
                    on_close=lambda *_: setattr(ui, "help_shown", False)) as ids["help"]:
        dpg.add_text("photohair: sketch a few strands over the side view, get a whole head of "
                     "hair (Wither et al. 2007)", wrap=720)
        dpg.add_separator()
        with dpg.table(header_row=False, borders_innerH=True):
            dpg.add_table_column(width_fixed=True, init_width_or_weight=190)
            dpg.add_table_column()
            for k, what in SHORTCUTS:
                with dpg.table_row():
                    dpg.add_text(k, color=(120, 220, 255))
                    dpg.add_text(what, wrap=520)

    with dpg.window(label="Recover unsaved work?", show=False, modal=True, no_close=True,
                    width=560, height=120, pos=(420, 260)) as ids["recovery"]:
        ids["recovery_text"] = dpg.add_text("", wrap=540)
        with dpg.group(horizontal=True):
            dpg.add_button(label="Recover", callback=lambda *_: c.recover())
            dpg.add_button(label="Open the saved file", callback=lambda *_: c.decline_recovery())

    def close_choice(choice):
        if choice == "save" and c.state.project_path is None:
            ui.pending_save_then_close = True
            c.state.close_requested = False
            dpg.configure_item(ids["dlg_save"], show=True)
            return
        if c.resolve_close(choice):
            ui.quit_requested = True

    with dpg.window(label="Unsaved changes", show=False, modal=True, no_close=True, width=460,
                    height=120, pos=(500, 300)) as ids["close_prompt"]:
        dpg.add_text("The project has unsaved changes. Save them before quitting?")
        with dpg.group(horizontal=True):
            dpg.add_button(label="Save", callback=lambda *_: close_choice("save"))
            dpg.add_button(label="Discard", callback=lambda *_: close_choice("discard"))
            dpg.add_button(label="Cancel", callback=lambda *_: close_choice("cancel"))

    def conflict_choice(choice):
        if choice == "save_as":
            c.state.save_conflict = None
            dpg.configure_item(ids["dlg_save"], show=True)
            return
        c.resolve_save_conflict(choice)

    with dpg.window(label="The file changed on disk", show=False, modal=True, no_close=True,
                    width=520, height=130, pos=(480, 300)) as ids["conflict_prompt"]:
        dpg.add_text("The project file was changed by another program since you opened it. "
                     "Overwrite those changes with yours, or save yours under another name?",
                     wrap=500)
        with dpg.group(horizontal=True):
            dpg.add_button(label="Overwrite", callback=lambda *_: conflict_choice("overwrite"))
            dpg.add_button(label="Save As...", callback=lambda *_: conflict_choice("save_as"))
            dpg.add_button(label="Cancel", callback=lambda *_: conflict_choice("cancel"))

    with dpg.handler_registry():
        dpg.add_mouse_wheel_handler(callback=lambda s, a: ui.on_wheel(a))
        dpg.add_key_press_handler(callback=lambda s, a: ui.on_key(a))
        dpg.add_mouse_double_click_handler(button=0, callback=lambda *_: ui.on_double_click())
        dpg.add_mouse_click_handler(button=0, callback=lambda *_: ui.on_click())

    dpg.set_exit_callback(quit_)
    dpg.setup_dearpygui()
    dpg.show_viewport()
    dpg.set_primary_window(ids["main"], True)
    rebuild_recent()
    ui.rebuild_recent = rebuild_recent
    ui._start_renderer()
    ui._head_texture()
    c.on_change.append(lambda: setattr(ui, "render_wanted", True))
    return ui


def _colour01(value) -> tuple:
    v = np.asarray(value, dtype=float).reshape(-1)[:3]
    if v.max() > 1.0:
        v = v / 255.0
    return tuple(float(x) for x in np.clip(v, 0, 1))


def run(ui: AppUI, *, max_frames: int | None = None, on_frame=None) -> int:
    """The frame loop (capped at 60 fps); returns 0 when the window closes.

    Parameters
    ----------
    ui : AppUI
    max_frames : int, optional
        Stop after this many frames (benchmarks, tests).
    on_frame : callable, optional
        ``on_frame(ui, frame_index)`` after each frame's work (benchmarks, screenshots).
    """
    import signal
    import dearpygui.dearpygui as dpg

    def on_term(signum, frame):
        # session ending / kill: keep the work in the autosave, then leave without asking
        ui.terminate_requested = True

    try:
        signal.signal(signal.SIGTERM, on_term)
    except ValueError:
        pass  # not the main thread
    n = 0
    try:
        while dpg.is_dearpygui_running() and not ui.quit_requested:
            if ui.terminate_requested:
                if ui.c.state.dirty:
                    ui.c.autosave_now()
                break
            t0 = time.perf_counter()
            ui.frame()
            dpg.render_dearpygui_frame()
            if on_frame is not None:
                on_frame(ui, n)
            n += 1
            if max_frames is not None and n >= max_frames:
                break
            spare = FRAME_CAP_S - (time.perf_counter() - t0)
            if spare > 0:
                time.sleep(spare)
    finally:
        ui.close()
        dpg.destroy_context()
    return 0
