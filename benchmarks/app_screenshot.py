"""The app's screenshots for docs/app.md: docs/img/app.png, app_help.png and app_top_view.png.

Opens (a copy of) the demo project (tests/app/data/demo.project.json: a hairline and three
example strands on the bundled head) in the real app under Xvfb, selects an example by clicking
its root (xdotool), presses U, waits for the whole head, and grabs the screen (the side view's
tab); then opens the help overlay (F1) for the second picture; then closes it, clicks the top view's
tab, draws a side parting there in parting mode (R), presses U and grabs the third picture
(issue 16's top view).  Run: ``PYTHONPATH=. python benchmarks/app_screenshot.py``.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from photohair.app.xvfb import AppProcess, VirtualDisplay
from photohair.io import load_project, save_project

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "tests" / "app" / "data" / "demo.project.json"
VIEWPORT = (1480, 900)
#: A side parting on the top view ((u, v) = (x, -z), metres): 2 cm to the head's +x side,
#: from behind the front hairline toward the crown.
PARTING_UV = np.array([[0.02, -0.06], [0.021, -0.04], [0.021, -0.02], [0.02, 0.0],
                       [0.019, 0.02], [0.018, 0.035]])


def _click_until(app, d, x, y, done, what: str, tries: int = 4) -> dict:
    """Click at screen (x, y) until ``done(probe)`` (a loaded machine may drop a click)."""
    for _ in range(tries):
        d.xdotool("mousemove", str(int(x)), str(int(y)))
        time.sleep(0.5)
        d.xdotool("click", "1")
        try:
            return app.wait_for(done, 5, what)
        except TimeoutError:
            continue
    return app.wait_for(done, 5, what)


def _update_and_grab(app, d, work, name, out, what: str) -> None:
    """Press U away from the canvases, wait for the whole head and its render, grab the screen."""
    d.xdotool("mousemove", "900", "300")
    d.xdotool("key", "u")
    app.wait_for(lambda p: p["hairstyle_current"] and not p["rendering"], 400, what)
    time.sleep(1.5)                                      # a few frames to show the texture
    _grab(d, work, name, out)


def _grab(d, work, name, out) -> None:
    img = d.screenshot(work / name)[:VIEWPORT[1], :VIEWPORT[0]]
    cv2.imwrite(str(out / name), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))


def main() -> None:
    out = ROOT / "docs" / "img"
    work = Path(tempfile.mkdtemp())
    project = load_project(DEMO)
    root = project.strand_strokes[0].points[0]
    demo = save_project(project, work / "demo.project.json")  # its autosave stays in work/
    with VirtualDisplay() as d:
        app = AppProcess(d, demo, work)
        try:
            probe = app.wait_for(lambda p: p["examples"] == 3 and not p["rendering"], 300,
                                 "the examples")
            x, y = np.round(app.canvas_to_screen(probe, root)).astype(int)
            d.xdotool("mousemove", str(x), str(y))
            d.xdotool("key", "s")
            _click_until(app, d, x, y, lambda p: p["selected"] is not None,
                         "the first example selected")
            _update_and_grab(app, d, work, "app.png", out, "the full update")
            d.xdotool("key", "F1")
            time.sleep(1.0)
            _grab(d, work, "app_help.png", out)
            d.xdotool("key", "F1")                       # hide the help again
            time.sleep(0.5)
            probe = app.wait_for(lambda p: True, 10, "the probe")
            x, y, w, h = probe["tab_rects"]["top"]
            probe = _click_until(app, d, x + w / 2, y + h / 2, lambda p: p["view"] == "top",
                                 "the top view's tab")
            screen = app.canvas_to_screen(probe, PARTING_UV, view="top")
            d.xdotool("mousemove", str(int(screen[0, 0])), str(int(screen[0, 1])))
            d.xdotool("key", "r")                        # parting mode
            app.wait_for(lambda p: p["mode"] == "parting", 30, "parting mode")
            app.draw(screen)
            app.wait_for(lambda p: ["parting", "top"] in p["stroke_kinds"], 60, "the parting")
            _update_and_grab(app, d, work, "app_top_view.png", out,
                             "the full update with the parting")
        finally:
            app.close()
    print(f"wrote {out / 'app.png'}, {out / 'app_help.png'} and {out / 'app_top_view.png'}")


if __name__ == "__main__":
    main()
