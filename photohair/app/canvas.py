"""The sketch canvases: one per fixed view (side, top), each a drawlist with its own pan and zoom.

Paper Section 3.1: strokes are entered on "a fixed side view input area"; issue 16 adds the top
view (:mod:`photohair.head.views`, ``(u, v) = (x, -z)``: seen from above, the face toward the
bottom) for partings and root directions over the whole scalp.  A :class:`SketchCanvas` draws
the head (the side view: rendered by photohair.render, its silhouette until then; the top view:
the mesh shaded by painter's order), the photo under the side view, the strokes drawn in its
view, the scalp's outline in the top view; it turns mouse drags into strokes of its view and
clicks into selections, through the controller.  The same code serves the user, xdotool in the
GUI test and :meth:`SketchCanvas.inject_stroke`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from photohair.app.state import MODE_KEYS, VIEW_MODES, Mode
from photohair.app.transform import CanvasTransform
from photohair.errors import PhotohairError

__all__ = ["SketchCanvas", "silhouette_image", "shaded_view_image", "VIEW_WINDOWS",
           "CANVAS_PX", "HEAD_TEXTURE_PX"]

CANVAS_PX = 620
HEAD_TEXTURE_PX = 512
#: The box of each view's plane the head texture covers, metres: ((u_min, v_min), (u_max, v_max)).
VIEW_WINDOWS = {"side": ((-0.2, -0.26), (0.2, 0.14)), "top": ((-0.15, -0.17), (0.15, 0.13))}

_STROKE_COLOURS = {"hairline": (255, 150, 40, 255), "strand": (70, 160, 255, 255),
                   "volume": (190, 110, 255, 255), "cut": (255, 70, 70, 255),
                   "parting": (255, 240, 90, 255), "direction": (60, 230, 230, 255),
                   "tie": (255, 120, 200, 255), "braid": (200, 160, 120, 255)}
SELECTED = (90, 255, 140, 255)

_MODE_HINTS = {
    Mode.HAIRLINE: "Hairline: redraw it to change the scalp",
    Mode.STRAND: "Strand: draw root first. Click a root: select; double-click: delete",
    Mode.VOLUME: "Volume: draw the outline of the whole hairdo",
    Mode.CUT: "Cut: draw a line where the hair is cut",
    Mode.LANDMARKS: "Landmarks: click the green-named point on the photo (N: next)",
    Mode.PHOTO: "Photo: drag moves, wheel scales, Q/E rotate, M mirrors",
    Mode.FACE_SPHERE: "Face sphere: press at its centre, release at its radius",
    Mode.PARTING: "Parting: draw it on the scalp. Click: select; double-click: delete",
    Mode.DIRECTION: "Direction: draw the way hair leaves the scalp. Click: select",
    Mode.TIE: "Tie: press at its centre, release at its radius; strands drawn from it are its tail",
    Mode.BRAID: "Braid: draw it root first, from a tie (or the scalp). Click: select",
}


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


def shaded_view_image(mesh, view: str, window_uv_min, window_uv_max, size_px: int) -> np.ndarray:
    """The head seen in a sketch view, shaded, as an RGBA float image (no renderer needed).

    Triangles facing the camera are projected to the view's ``(u, v)`` and filled far to near
    (painter's order along the view direction), each with a Lambert shade of its normal under a
    light from the camera; (size, size, 4) float32 in 0..1, transparent where there is no head.
    """
    import cv2
    from photohair.head.views import VIEW_DIRECTIONS, to_view
    lo, hi = np.asarray(window_uv_min, float), np.asarray(window_uv_max, float)
    uv = to_view(np.asarray(mesh.vertices, dtype=np.float64), view)
    px = np.empty_like(uv)
    px[:, 0] = (uv[:, 0] - lo[0]) / (hi[0] - lo[0]) * size_px
    px[:, 1] = (hi[1] - uv[:, 1]) / (hi[1] - lo[1]) * size_px
    faces = np.asarray(mesh.faces)
    look = VIEW_DIRECTIONS[view]
    normals = np.asarray(mesh.face_normals)
    facing = normals @ look < 0
    depth = np.asarray(mesh.triangles_center) @ look
    order = np.flatnonzero(facing)[np.argsort(-depth[facing])]  # far first
    shade = np.clip(-(normals[order] @ look), 0.0, 1.0)
    tris = np.round(px[faces[order]] * 4).astype(np.int32)
    grey = np.zeros((size_px, size_px), np.float32)
    mask = np.zeros((size_px, size_px), np.uint8)
    for tri, s in zip(tris, shade):
        cv2.fillConvexPoly(grey, tri, float(0.25 + 0.75 * s), lineType=cv2.LINE_8, shift=2)
        cv2.fillConvexPoly(mask, tri, 255, lineType=cv2.LINE_8, shift=2)
    img = np.zeros((size_px, size_px, 4), np.float32)
    on = mask > 0
    base = np.array([0.66, 0.58, 0.54], np.float32)
    img[on, :3] = grey[on, None] * base
    img[on, 3] = 1.0
    return img


def rgba_float(rgba_u8: np.ndarray) -> np.ndarray:
    """A uint8 RGBA image as the flat float32 list Dear PyGui textures take."""
    return np.ascontiguousarray(rgba_u8, dtype=np.float32).reshape(-1) / 255.0


@dataclass
class Drag:
    """A mouse gesture on a view: which button, where it started, the points so far."""

    button: int
    start_px: np.ndarray
    last_px: np.ndarray
    points: list = field(default_factory=list)
    moved: bool = False


def _arrow_head(tip, prev, size_px: float = 9.0):
    d = np.asarray(tip, float) - np.asarray(prev, float)
    n = np.linalg.norm(d)
    if n < 1e-6:
        return None
    d /= n
    side = np.array([-d[1], d[0]])
    back = np.asarray(tip) - size_px * d
    return [list(back + 0.5 * size_px * side), list(tip), list(back - 0.5 * size_px * side)]


class SketchCanvas:
    """One fixed sketch view of the app: its drawlist, head texture, pan/zoom and gestures.

    Parameters
    ----------
    ui : AppUI
        The window (its controller, ``ids``, modal state and renderer).
    view : {"side", "top"}
    """

    def __init__(self, ui, view: str):
        self.ui = ui
        self.c = ui.c
        self.view = view
        self.window = VIEW_WINDOWS[view]
        self.transform = CanvasTransform.fit(*self.window, CANVAS_PX, CANVAS_PX, margin=0.02)
        self.drag: Drag | None = None
        self.pending_click = None
        self.drawn_key = None
        self.head_future = None
        self.ids: dict = {}

    # --- items ------------------------------------------------------------------------------
    def add_texture(self, registry) -> None:
        import dearpygui.dearpygui as dpg
        self.ids["head_tex"] = dpg.add_dynamic_texture(
            HEAD_TEXTURE_PX, HEAD_TEXTURE_PX, np.zeros(HEAD_TEXTURE_PX ** 2 * 4, np.float32),
            parent=registry)

    def add_drawlist(self) -> None:
        import dearpygui.dearpygui as dpg
        with dpg.drawlist(width=CANVAS_PX, height=CANVAS_PX) as self.ids["canvas"]:
            dpg.draw_rectangle([0, 0], [CANVAS_PX, CANVAS_PX], fill=(40, 42, 48),
                               color=(40, 42, 48))
            self.ids["layer"] = dpg.add_draw_layer()

    @property
    def item(self):
        return self.ids["canvas"]

    def active(self) -> bool:
        """Whether this view's tab is the one shown."""
        return self.ui.active_view() == self.view

    def _t(self) -> CanvasTransform:
        reg = self.c.state.registration if self.view == "side" else None
        return self.transform.with_registration(reg)

    # --- head texture ---------------------------------------------------------------------
    def head_texture(self) -> None:
        """The head under the canvas: side view silhouette now and the render when it comes;
        top view shaded by painter's order."""
        import dearpygui.dearpygui as dpg
        lo, hi = self.window
        try:
            head = self.c.head()
        except PhotohairError as exc:
            self.c.report_error("head", str(exc))
            return
        if self.view != "side":
            img = shaded_view_image(head.mesh, self.view, lo, hi, HEAD_TEXTURE_PX)
            dpg.set_value(self.ids["head_tex"], img.reshape(-1))
            return
        dpg.set_value(self.ids["head_tex"], silhouette_image(head.mesh, lo, hi,
                                                             HEAD_TEXTURE_PX).reshape(-1))
        if self.ui.worker is not None:
            from photohair.render import SideViewCamera
            cam = SideViewCamera(lo[0], hi[0], lo[1], hi[1], HEAD_TEXTURE_PX, HEAD_TEXTURE_PX)
            self.head_future = self.ui.worker.submit(np.zeros((0, 2, 3)), cam, head=head.mesh,
                                                     supersample=2)

    def collect(self) -> None:
        import dearpygui.dearpygui as dpg
        if self.head_future is not None and self.head_future.done():
            try:
                res = self.head_future.result()
                dpg.set_value(self.ids["head_tex"], rgba_float(res.rgba))
            except Exception as exc:  # noqa: BLE001
                self.c.report_error("renderer", f"{self.view} view: {exc}")
            self.head_future = None

    # --- drawing --------------------------------------------------------------------------
    def draw(self) -> None:
        import dearpygui.dearpygui as dpg
        st = self.c.state
        t = self._t()
        ui = self.ui
        key = (st.revision, t, st.selected_id, st.scalp_key, st.mode, ui.photo_key,
               len(st.examples), id(st.hairstyle), dpg.get_value(ui.ids["opacity"]),
               self.drag is not None and len(self.drag.points), st.landmark_name)
        if key == self.drawn_key:
            return
        self.drawn_key = key
        layer = self.ids["layer"]
        dpg.delete_item(layer, children_only=True)
        lo, hi = self.window
        dpg.draw_image(self.ids["head_tex"], t.uv_to_screen([lo[0], hi[1]]).tolist(),
                       t.uv_to_screen([hi[0], lo[1]]).tolist(), parent=layer)
        if self.view == "side":
            self._draw_photo(t, layer)
        else:
            self._draw_scalp_outline(t, layer)
        for s in st.project.strokes:
            if s.view != self.view:
                continue
            colour = SELECTED if s.id == st.selected_id else _STROKE_COLOURS[s.kind]
            pts = t.uv_to_screen(self.c.shown_points(s)).tolist()  # on a turned photo: on it
            if s.raw_points is not None:
                dpg.draw_polyline(t.uv_to_screen(s.raw_points).tolist(),
                                  color=colour[:3] + (90,), thickness=1, parent=layer)
            if len(pts) > 1:
                dpg.draw_polyline(pts, color=colour, thickness=2.5, parent=layer)
            if s.kind == "strand":
                dpg.draw_circle(pts[0], 4, color=colour, fill=colour, parent=layer)
                if s.id not in st.examples:
                    dpg.draw_text([pts[0][0] + 6, pts[0][1] - 16], "solving...", size=13,
                                  color=(255, 255, 255, 200), parent=layer)
            elif s.kind == "direction" and len(pts) > 1:
                head = _arrow_head(pts[-1], pts[max(0, len(pts) - 4)])
                if head is not None:
                    dpg.draw_triangle(*head, color=colour, fill=colour, parent=layer)
            elif s.kind == "parting":
                for p in (pts[0], pts[-1]):
                    dpg.draw_circle(p, 3, color=colour, fill=colour, parent=layer)
            elif s.kind == "tie":
                r = float(s.params.get("radius_m", 0.015)) * t.px_per_m
                dpg.draw_circle(pts[0], r, color=colour, thickness=2, parent=layer)
                for d in ((-5, -5, 5, 5), (-5, 5, 5, -5)):
                    dpg.draw_line([pts[0][0] + d[0], pts[0][1] + d[1]],
                                  [pts[0][0] + d[2], pts[0][1] + d[3]], color=colour,
                                  thickness=1.5, parent=layer)
            elif s.kind == "braid" and len(pts) > 1:  # the plait's width as a band
                w = float(s.params.get("width_m", 0.03)) * t.px_per_m
                dpg.draw_polyline(pts, color=colour[:3] + (70,), thickness=w, parent=layer)
        if self.view == "side":
            self._draw_side_extras(t, layer)
        if self.drag is not None and len(self.drag.points) > 1 and self.drag.button == 0:
            dpg.draw_polyline([list(p) for p in self.drag.points], color=(255, 255, 255, 220),
                              thickness=2, parent=layer)
        hint = self.hint()
        if hint:
            dpg.draw_text([8, CANVAS_PX - 22], hint, size=14, color=(230, 230, 230, 230),
                          parent=layer)

    def _draw_photo(self, t, layer) -> None:
        import dearpygui.dearpygui as dpg
        st = self.c.state
        ids = self.ui.ids
        if "photo_tex" in ids and st.registration is not None:
            ph = st.photo
            c = t.photo_corners_screen(ph.width_px, ph.height_px)
            alpha = int(255 * float(dpg.get_value(ids["opacity"])))
            dpg.draw_image_quad(ids["photo_tex"], *[p.tolist() for p in c],
                                color=(255, 255, 255, alpha), parent=layer)

    def _draw_scalp_outline(self, t, layer) -> None:
        """The hairline's contour on the head, seen in this view (where partings may go)."""
        import dearpygui.dearpygui as dpg
        from photohair.head.views import to_view
        contour = getattr(self.c.state.scalp, "contour_m", None)
        if contour is None:
            return
        pts = t.uv_to_screen(to_view(np.asarray(contour), self.view)).tolist()
        dpg.draw_polyline(pts + pts[:1], color=(255, 150, 40, 150), thickness=1.5,
                          parent=layer)

    def _draw_side_extras(self, t, layer) -> None:
        import dearpygui.dearpygui as dpg
        st = self.c.state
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

    def hint(self) -> str:
        st = self.c.state
        if self.view != "side":
            if st.mode not in VIEW_MODES[self.view]:
                keys = " or ".join(f"{m.value} ({MODE_KEYS[m]})" for m in VIEW_MODES[self.view])
                return f"Top view: choose {keys} to draw here"
            return _MODE_HINTS.get(st.mode, "")
        if st.project.hairline is None:
            return "1. Draw the hairline (mode H): forehead -> over the ear -> nape"
        if not st.project.strand_strokes:
            return "2. Draw example strands (mode S) from the root down"
        if st.hairstyle is None:
            return "3. Press U to grow the whole head of hair"
        return _MODE_HINTS.get(st.mode, "")

    # --- input ----------------------------------------------------------------------------
    def poll(self) -> None:
        """Press, drag and release edges of the mouse over this view (once per frame)."""
        import dearpygui.dearpygui as dpg
        ui = self.ui
        down = [dpg.is_mouse_button_down(b) for b in (0, 1, 2)]
        p = ui.mouse_in(self.item)
        if self.drag is None:
            hovered = dpg.is_item_hovered(self.item)
            if p is not None and not ui.modal() and hovered:
                for b in (0, 1, 2):
                    if down[b]:
                        self.drag = Drag(b, p.copy(), p.copy(), [tuple(p)])
                        self.pending_click = None
                        break
            if self.drag is None and self.pending_click is not None:
                # pressed and released between two frames: the poll never saw it down
                q, self.pending_click = self.pending_click, None
                if self.c.state.mode is not Mode.PHOTO and not ui.modal():
                    self.c.click(self.transform.screen_to_uv(q), view=self.view)
            return
        d = self.drag
        cur = np.asarray(dpg.get_mouse_pos(local=False), float) - \
            np.asarray(dpg.get_item_rect_min(self.item), float)
        if np.linalg.norm(cur - d.start_px) > 3:
            d.moved = True
        delta = cur - d.last_px
        photo_mode = self.c.state.mode is Mode.PHOTO and self.view == "side"
        if down[d.button]:
            if np.any(delta != 0):
                if d.button == 0 and photo_mode:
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
        if photo_mode:
            return
        if not d.moved:
            alt = dpg.is_key_down(dpg.mvKey_LAlt) or dpg.is_key_down(dpg.mvKey_RAlt)
            if alt and self.c.state.photo is not None and self.view == "side":
                self.c.pick_colour(self.transform.screen_to_uv(d.start_px))  # eyedropper
            else:
                self.c.click(self.transform.screen_to_uv(d.start_px), view=self.view)
            return
        shift = dpg.is_key_down(dpg.mvKey_LShift) or dpg.is_key_down(dpg.mvKey_RShift)
        self.submit_stroke(np.array(d.points), unsnapped=shift)

    def submit_stroke(self, points_px: np.ndarray, *, unsnapped: bool = False) -> str | None:
        """A stroke released on the canvas (canvas pixels): to view metres, to the controller."""
        uv = self.transform.screen_to_uv(np.asarray(points_px, float))
        t0 = time.perf_counter()
        sid = self.c.add_stroke(uv, view=self.view, unsnapped=unsnapped)
        if sid is not None:
            self.ui.stroke_release_s[sid] = t0
        return sid

    def inject_stroke(self, points_uv, *, unsnapped: bool = False) -> str | None:
        """Draw a stroke given in this view's metres through the same path as the mouse."""
        return self.submit_stroke(self.transform.uv_to_screen(np.asarray(points_uv, float)),
                                  unsnapped=unsnapped)

    def wheel(self, factor: float) -> bool:
        """Mouse wheel over this view: zoom (scale the photo in mode P); True if it was here."""
        p = self.ui.mouse_in(self.item)
        if p is None:
            return False
        st = self.c.state
        if self.view == "side" and st.mode is Mode.PHOTO and st.registration is not None:
            self.c.photo_scale(self.transform, factor, p)
        else:
            self.transform = self.transform.zoomed_about(factor, p)
        return True

    def remember_click(self) -> None:
        """A click the frame poll may miss (pressed and released between two frames)."""
        import dearpygui.dearpygui as dpg
        if self.drag is not None:
            return
        p = self.ui.mouse_in(self.item)
        if p is not None and dpg.is_item_hovered(self.item):
            self.pending_click = p

    def double_click(self) -> None:
        p = self.ui.mouse_in(self.item)
        if p is not None:
            self.c.click(self.transform.screen_to_uv(p), view=self.view, double=True)
