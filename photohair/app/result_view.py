"""The result view: the solved strands and the whole head, from a camera the user orbits (issue 7).

Paper Section 3.1: "The other is a result view where the camera position can be freely altered
by the user."  A :class:`ResultView` holds its :class:`~photohair.render.OrbitCamera`'s place,
turns a left drag into orbiting, a right or middle drag into panning and the wheel into zoom,
asks the window's :class:`~photohair.render.RenderWorker` (its own thread and GL context) for a
render when the view or the hair changed, one at a time, and shows the newest one as a texture.
It never waits for the worker, so the window keeps drawing while a render runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from photohair.app.canvas import Drag
from photohair.errors import PhotohairError

__all__ = ["ResultView", "Orbit", "RESULT_PX"]

RESULT_PX = 480
_BACKGROUND = (0.16, 0.17, 0.19)


@dataclass
class Orbit:
    """Where the result view's camera is: around ``target_m``, ``distance_m`` away."""

    azimuth_rad: float = -math.pi / 2 + 0.6
    elevation_rad: float = 0.15
    distance_m: float = 0.95
    target_m: tuple = (0.0, -0.06, 0.0)


class ResultView:
    """The result view of an :class:`~photohair.app.ui.AppUI` (its items in ``ui.ids``:
    ``result_tex``, ``result``)."""

    def __init__(self, ui):
        self.ui = ui
        self.orbit = Orbit()
        self.drag: Drag | None = None
        self.future = None      # the render in flight
        self.key = None         # what the texture shows (view, revision, hair, colour)
        self.hair_pixels = 0    # hair pixels of the last render

    def add_texture(self, registry) -> None:
        import dearpygui.dearpygui as dpg
        bg = np.tile(np.array([*_BACKGROUND, 1.0], np.float32), RESULT_PX * RESULT_PX)
        self.ui.ids["result_tex"] = dpg.add_dynamic_texture(RESULT_PX, RESULT_PX, bg,
                                                            parent=registry)

    def add_image(self) -> None:
        import dearpygui.dearpygui as dpg
        self.ui.ids["result"] = dpg.add_image(self.ui.ids["result_tex"], width=RESULT_PX,
                                              height=RESULT_PX)

    def request_render(self) -> None:
        """Ask for a render of the current view and hair, unless one runs or it is shown."""
        ui, c = self.ui, self.ui.c
        if ui.worker is None:
            return
        if self.future is not None and not self.future.done():
            return  # one at a time; the newest view is rendered when this one is done
        from photohair.render import HairColour, OrbitCamera
        o = self.orbit
        key = (o.azimuth_rad, o.elevation_rad, o.distance_m, o.target_m, c.state.revision,
               len(c.state.examples), id(c.state.hairstyle), c.hair_colour())
        if key == self.key:
            return
        try:
            head = c.head()
        except PhotohairError:
            return
        cam = OrbitCamera(o.azimuth_rad, o.elevation_rad, o.distance_m, RESULT_PX, RESULT_PX,
                          target_m=o.target_m)
        strands = c.result_strands()
        hs = c.state.hairstyle
        width = 1.2e-4 if (hs is None or not c.state.hairstyle_current) else 8e-5
        if hs is None or not (c.state.hairstyle_current or not c.state.examples):
            width = 1.5e-3  # a few example strands: draw them thick enough to see
        self.future = ui.worker.submit(
            strands, cam, head=head.mesh, widths_m=width,
            colour=HairColour.from_base(c.hair_colour()),
            supersample=1 if self.drag is not None else 2)
        self.key = key

    def collect(self) -> None:
        """Show a finished render (over the view's background) and ask for the next one."""
        if self.future is None or not self.future.done():
            return
        import dearpygui.dearpygui as dpg
        ui = self.ui
        try:
            res = self.future.result()
            img = res.rgba.astype(np.float32) / 255.0
            a = img[..., 3:4]
            img[..., :3] = img[..., :3] * a + np.array(_BACKGROUND, np.float32) * (1 - a)
            img[..., 3] = 1.0
            dpg.set_value(ui.ids["result_tex"], img.reshape(-1))
            self.hair_pixels = int(res.hair_mask.sum())
        except Exception as exc:  # noqa: BLE001
            ui.c.report_error("renderer", f"result view: {exc}")
            ui.worker = None if isinstance(exc, PhotohairError) else ui.worker
        self.future = None
        self.request_render()

    def poll(self) -> None:
        """The mouse over the view this frame: a drag orbits (left) or pans (right, middle)."""
        import dearpygui.dearpygui as dpg
        ui = self.ui
        down = [dpg.is_mouse_button_down(b) for b in (0, 1, 2)]
        if self.drag is None:
            p = ui.mouse_in(ui.ids["result"])
            if p is not None and dpg.is_item_hovered(ui.ids["result"]):
                for b in (0, 1, 2):
                    if down[b]:
                        self.drag = Drag(b, p.copy(), p.copy())
                        break
            return
        d = self.drag
        cur = np.asarray(dpg.get_mouse_pos(local=False), float) - \
            np.asarray(dpg.get_item_rect_min(ui.ids["result"]), float)
        if not down[d.button]:
            self.drag = None
            self.key = None  # full-quality render of the final view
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

    def wheel(self, factor: float) -> bool:
        """Zoom by ``factor`` when the mouse is over the view; True if it was."""
        if self.ui.mouse_in(self.ui.ids["result"]) is None:
            return False
        self.orbit.distance_m = float(np.clip(self.orbit.distance_m / factor, 0.2, 5.0))
        return True
