"""The Dear PyGui window: the paper's viewports, built in one place (issue 7, Section 3.1; issue 16).

"Throughout the process two viewports are provided.  One is a fixed side view input area where
strokes are entered.  The other is a result view where the camera position can be freely
altered by the user."  :func:`build_ui` makes the whole window from declarative Dear PyGui
calls: the fixed sketch views in two tabs, the side view and the top view (issue 16), each a
:class:`~photohair.app.canvas.SketchCanvas` (the head, the photo under the side view with an
opacity slider, the strokes of that view drawn with a drawlist), the result view
(:class:`~photohair.app.result_view.ResultView`: a texture rendered by a
:class:`~photohair.render.RenderWorker` on its own thread and GL context from an
:class:`~photohair.render.OrbitCamera`; drag orbits, wheel zooms, right/middle drag pans),
mode buttons and keys, the parameter panel of the selected example (or of the selected parting
or direction stroke) and the colour (:func:`~photohair.app.panels.add_selected_panel`),
progress, menus, a help overlay, and the error area.  Callbacks are thin: each calls one
:class:`~photohair.app.controller.Controller` method.  :func:`run` is the frame loop: it never
waits for a worker, so the window keeps drawing while a full update runs.

Mouse handling is done by polling in :meth:`AppUI.frame` (press, drag and release edges of each
button over each view), so it is the same code path for a user, for xdotool in the GUI test,
and for :meth:`AppUI.inject_stroke` (:mod:`photohair.app.canvas`).
"""

from __future__ import annotations

import json
import os
import time

import numpy as np

from photohair.app.canvas import CANVAS_PX, SketchCanvas, rgba_float, silhouette_image
from photohair.app.controller import Controller
from photohair.app.dialogs import SHORTCUTS, add_file_dialogs, add_prompts
from photohair.app.panels import Panels, _mode_label, add_selected_panel
from photohair.app.result_view import RESULT_PX, ResultView
from photohair.app.state import Mode

__all__ = ["AppUI", "build_ui", "run", "SHORTCUTS", "silhouette_image"]

PHOTO_TEXTURE_MAX_PX = 1024
FRAME_CAP_S = 1.0 / 60.0


class AppUI(Panels):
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
        self.canvases = {view: SketchCanvas(self, view) for view in ("side", "top")}
        self.result = ResultView(self)
        self.last_left_down = False
        self.worker = None
        self.photo_key = None
        self.panel_key = None
        self.frame_times: list = []
        self.help_shown = False
        self.quit_requested = False
        self.terminate_requested = False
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

    def _collect_renders(self) -> None:
        for canvas in self.canvases.values():
            canvas.collect()
        self.result.collect()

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
        self.ids["photo_tex"] = dpg.add_static_texture(w, h, rgba_float(rgba),
                                                       parent=self.ids["textures"])
        self.canvases["side"].drawn_key = None

    # --- input --------------------------------------------------------------------------------
    def mouse_in(self, item) -> np.ndarray | None:
        """The mouse position relative to an item's top-left corner, or None outside it."""
        import dearpygui.dearpygui as dpg
        pos = np.asarray(dpg.get_mouse_pos(local=False), float)
        lo = np.asarray(dpg.get_item_rect_min(item), float)
        size = np.asarray(dpg.get_item_rect_size(item), float)
        p = pos - lo
        if np.all(p >= 0) and np.all(p < size):
            return p
        return None

    def modal(self) -> bool:
        """Whether a prompt is up (the canvases ignore the mouse meanwhile)."""
        st = self.c.state
        return st.close_requested or st.recovery_path is not None or \
            st.save_conflict is not None

    def active_view(self) -> str:
        """The sketch view whose tab is shown."""
        import dearpygui.dearpygui as dpg
        tab = dpg.get_value(self.ids["views"]) if "views" in self.ids else None
        for view, canvas in self.canvases.items():
            if tab == canvas.ids.get("tab"):
                return view
        return "side"

    def show_view(self, view: str) -> None:
        """Bring a sketch view's tab to the front."""
        import dearpygui.dearpygui as dpg
        dpg.set_value(self.ids["views"], self.canvases[view].ids["tab"])

    @property
    def transform(self):
        """The side view's pan and zoom (the probe and the GUI test read it)."""
        return self.canvases["side"].transform

    def inject_stroke(self, points_uv, *, view: str = "side",
                      unsnapped: bool = False) -> str | None:
        """Draw a stroke given in a view's metres through the same path as the mouse."""
        return self.canvases[view].inject_stroke(points_uv, unsnapped=unsnapped)

    def on_wheel(self, delta: float) -> None:
        """Mouse wheel: zoom a sketch view / scale the photo (mode P) / zoom the result view."""
        factor = 1.1 ** float(delta)
        canvas = self.canvases[self.active_view()]
        if canvas.wheel(factor):
            return
        self.result.wheel(factor)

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
        self.canvases[self.active_view()].remember_click()

    def on_double_click(self) -> None:
        self.canvases[self.active_view()].double_click()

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
        view = self.canvases[self.active_view()]
        if self.last_left_down and not left and view.drag is None:
            self.c.end_gesture()   # end of a slider drag: the next change is a new undo step
        self.last_left_down = left
        view.poll()
        self.result.poll()
        self._collect_renders()
        self._sync_photo_texture()
        view.draw()
        self._update_panels()
        self.result.request_render()
        if self.probe_path and now - self.last_probe_s > 0.25:
            self.last_probe_s = now
            self.write_probe(self.probe_path)

    def write_probe(self, path: str) -> None:
        """Write where things are and what is shown (for the GUI test and the benchmark)."""
        import dearpygui.dearpygui as dpg
        st = self.c.state
        ft = np.asarray(self.frame_times[-120:] or [0.0])
        data = {
            "canvas_rect": [*dpg.get_item_rect_min(self.canvases["side"].item),
                            *dpg.get_item_rect_size(self.canvases["side"].item)],
            "view": self.active_view(),
            "top_canvas_rect": [*dpg.get_item_rect_min(self.canvases["top"].item),
                                *dpg.get_item_rect_size(self.canvases["top"].item)],
            "top_centre_uv_m": list(self.canvases["top"].transform.centre_uv_m),
            "top_px_per_m": self.canvases["top"].transform.px_per_m,
            "tab_rects": {v: [*dpg.get_item_rect_min(c.ids["tab"]),
                              *dpg.get_item_rect_size(c.ids["tab"])]
                          for v, c in self.canvases.items()},
            "stroke_kinds": [[s.kind, s.view] for s in st.project.strokes],
            "result_rect": [*dpg.get_item_rect_min(self.ids["result"]),
                            *dpg.get_item_rect_size(self.ids["result"])],
            "panel_rect": [*dpg.get_item_pos(self.ids["panel"]),  # (the main window's at 0, 0)
                           *dpg.get_item_rect_size(self.ids["panel"])],
            "slider_rects": {dpg.get_item_label(i): [*dpg.get_item_rect_min(i),
                                                     *dpg.get_item_rect_size(i)]
                             for i in [*self.ids["sliders"].values(),
                                       *self.ids["stroke_sliders"].values()]
                             if dpg.is_item_visible(i)},
            "centre_uv_m": list(self.transform.centre_uv_m), "px_per_m": self.transform.px_per_m,
            "strokes": len(st.project.strokes), "examples": len(st.examples),
            "selected": st.selected_id, "mode": st.mode.value, "status": st.status,
            "hairstyle_current": st.hairstyle_current, "busy": self.c.busy,
            "rendering": self.result.future is not None,
            "hair_pixels": self.result.hair_pixels,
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
        for canvas in ui.canvases.values():
            canvas.add_texture(ids["textures"])
        ui.result.add_texture(ids["textures"])

    add_file_dialogs(ui)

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
            ids["progress"] = dpg.add_progress_bar(default_value=0.0, width=190, overlay="")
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
                ids["yaw"] = dpg.add_slider_float(label="head yaw (deg)", min_value=-75.0, max_value=75.0,
                                                  default_value=0.0, width=120,
                                                  callback=lambda s, a, u: c.photo_yaw(a))
                dpg.add_button(label="Next landmark (N)", callback=lambda *_: c.next_landmark())
                dpg.add_button(label="Propose from photo", callback=lambda *_: ui.tools.propose())
                ids["fit"] = dpg.add_button(label="Fit to photo", callback=lambda *_: ui.toggle_fit())
            dpg.add_button(label="Face sphere on/off",
                           callback=lambda *_: c.toggle_face_sphere())
        with dpg.group(horizontal=True):
            with dpg.child_window(width=CANVAS_PX + 16, height=CANVAS_PX + 64, no_scrollbar=True):
                with dpg.tab_bar() as ids["views"]:
                    with dpg.tab(label="Side view") as ui.canvases["side"].ids["tab"]:
                        dpg.add_text("Draw here (fixed view; wheel zooms, right-drag pans)")
                        ui.canvases["side"].add_drawlist()
                    with dpg.tab(label="Top view") as ui.canvases["top"].ids["tab"]:
                        dpg.add_text("Seen from above, face at the bottom: partings (R), "
                                     "directions (D), ties (T)")
                        ui.canvases["top"].add_drawlist()
            ids["canvas"] = ui.canvases["side"].item
            with dpg.child_window(width=RESULT_PX + 16, height=CANVAS_PX + 64, no_scrollbar=True):
                dpg.add_text("Result: drag to orbit, wheel to zoom, right-drag to pan")
                ui.result.add_image()
            with dpg.child_window(width=-1, height=CANVAS_PX + 64) as ids["panel"]:
                add_selected_panel(c, ids)
        with dpg.group(horizontal=True):
            ids["status"] = dpg.add_text("")
        with dpg.group(horizontal=True) as ids["errors_group"]:
            ids["errors"] = dpg.add_text("", color=(255, 110, 110), wrap=1100)
            dpg.add_button(label="Dismiss", callback=lambda *_: c.clear_errors())

    add_prompts(ui)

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
    for canvas in ui.canvases.values():
        canvas.head_texture()
    return ui


def run(ui: AppUI, *, max_frames: int | None = None, on_frame=None, stop=None) -> int:
    """The frame loop (capped at 60 fps); returns 0 when the window closes.

    Parameters
    ----------
    ui : AppUI
    max_frames : int, optional
        Stop after this many frames (benchmarks, tests).
    on_frame : callable, optional
        ``on_frame(ui, frame_index)`` after each frame's work (benchmarks, screenshots).
    stop : threading.Event, optional
        Once set (the process that started the app is gone), the loop autosaves and leaves,
        as on SIGTERM.
    """
    import signal
    import dearpygui.dearpygui as dpg

    def on_term(signum, frame):
        # session ending / kill / terminal closed: keep the work in the autosave, then leave
        # without asking
        ui.terminate_requested = True

    try:
        signal.signal(signal.SIGTERM, on_term)
        signal.signal(signal.SIGHUP, on_term)
    except (ValueError, AttributeError):
        pass  # not the main thread; no SIGHUP (Windows)
    n = 0
    try:
        while dpg.is_dearpygui_running() and not ui.quit_requested:
            if ui.terminate_requested or (stop is not None and stop.is_set()):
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
