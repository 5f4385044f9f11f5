"""The app under Xvfb: open a sample project, draw a stroke with real mouse events (xdotool),
press the update key, and check a screenshot by its pixels (issue 7)."""

import time

import numpy as np
import pytest

from photohair.app.xvfb import AppProcess, VirtualDisplay, missing_tools
from photohair.io import load_project, save_project

from .conftest import strand_stroke

pytestmark = [pytest.mark.gui, pytest.mark.slow]

MISSING = missing_tools("Xvfb", "xdotool", "import")
HAIR_GREEN = (0.1, 0.75, 0.2)     # a hair colour no skin or background pixel has


def _green(img):
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (g > r + 40) & (g > b + 40)


def _drawn_fraction(shot, screen, rgb=(90, 255, 140)) -> float:
    """Of the inner points of a stroke drawn at ``screen`` (pixels), the fraction with a pixel
    of colour ``rgb`` (the selected stroke's) within 2 px."""
    hits = 0
    for x, y in np.round(screen).astype(int)[1:-1]:
        patch = shot[y - 2:y + 3, x - 2:x + 3].astype(int)
        hits += bool(np.any(np.abs(patch - list(rgb)).sum(axis=-1) < 60))
    return hits / max(len(screen) - 2, 1)


def _rect(img, rect):
    x, y, w, h = (int(round(v)) for v in rect)
    return img[y:y + h, x:x + w]


@pytest.mark.skipif(bool(MISSING), reason=f"needs {', '.join(MISSING)} (apt-get install xvfb "
                                          f"xdotool imagemagick; scripts/apt-deps.sh)")
def test_draw_update_and_screenshot(tmp_path):
    demo = load_project("tests/app/data/demo.project.json")
    # one example strand only (the test draws the second), a small build, green hair
    keep = [s for s in demo.strokes if s.kind == "hairline"] + [demo.strand_strokes[0]]
    project = type(demo)(demo.head_mesh, tuple(keep), settings=demo.settings).with_settings(
        guides=30, strands=400, hair_colour=HAIR_GREEN)
    path = tmp_path / "gui.project.json"
    save_project(project, path)
    with VirtualDisplay() as display:
        app = AppProcess(display, path, tmp_path)
        try:
            probe = app.wait_for(lambda p: p["examples"] == 1 and not p["rendering"], 240,
                                 "the first example strand to be solved")
            stroke_uv = strand_stroke((0.045, 0.10), 0.18, 12)
            screen = app.canvas_to_screen(probe, stroke_uv)
            display.xdotool("mousemove", str(int(screen[0, 0])), str(int(screen[0, 1])))
            display.xdotool("key", "s")                      # strand mode
            app.draw(screen)
            probe = app.wait_for(lambda p: p["strokes"] == 3 and p["examples"] == 2, 120,
                                 "the drawn stroke's strand")
            assert probe["latencies_s"], "the app measured no stroke -> strand latency"
            time.sleep(0.5)
            before = display.screenshot(tmp_path / "before.png")
            display.xdotool("key", "u")                      # update the whole head
            probe = app.wait_for(lambda p: p["hairstyle_current"] and not p["rendering"]
                                 and p["hair_pixels"] > 0, 300, "the full update")
            time.sleep(1.5)                                  # a few frames to show the texture
            after = display.screenshot(tmp_path / "after.png")
        finally:
            app.close()
    assert not probe["errors"], probe["errors"]
    # the stroke is drawn: pixels of the selected-stroke colour along the path on the canvas
    drawn = _drawn_fraction(after, screen)
    assert drawn >= 0.7, f"stroke drawn at only {100 * drawn:.0f} % of its points"
    # the result view is not empty: green hair, much more of it after the full update
    res_before = _green(_rect(before, probe["result_rect"])).sum()
    res_after = _green(_rect(after, probe["result_rect"])).sum()
    area = np.prod(_rect(after, probe["result_rect"]).shape[:2])
    assert res_before > 50, "the two example strands are not shown in the result view"
    assert res_after > 0.03 * area and res_after > 3 * res_before, (res_before, res_after, area)
    # and no green hair outside the result view's rectangle but the strokes' colours: the
    # canvas shows strokes, not hair
    assert _green(_rect(after, probe["canvas_rect"])).sum() < 0.02 * area


@pytest.mark.skipif(bool(MISSING), reason=f"needs {', '.join(MISSING)} (apt-get install xvfb "
                                          f"xdotool imagemagick; scripts/apt-deps.sh)")
def test_draw_a_parting_on_the_top_view(tmp_path):
    """The second sketch view with real mouse events: click its tab, press R, draw a parting
    over the top of the head; it becomes a top-view parting stroke, drawn selected."""
    demo = load_project("tests/app/data/demo.project.json")
    keep = [s for s in demo.strokes if s.kind == "hairline"] + [demo.strand_strokes[0]]
    project = type(demo)(demo.head_mesh, tuple(keep), settings=demo.settings).with_settings(
        guides=30, strands=400)  # the drawing and the panel are checked, not the hair
    path = tmp_path / "top.project.json"
    save_project(project, path)
    parting_uv = np.array([[0.02, -0.06], [0.021, -0.04], [0.021, -0.02], [0.02, 0.0],
                           [0.019, 0.02], [0.018, 0.035]])
    with VirtualDisplay() as display:
        app = AppProcess(display, path, tmp_path)
        try:
            probe = app.wait_for(lambda p: p["examples"] == 1, 240, "the app to be ready")
            x, y, w, h = probe["tab_rects"]["top"]
            # hover, press, release, each held for a few of the app's frames (under load a
            # frame takes up to ~0.4 s: a click within one frame was missed at load 16)
            hold_s = min(3.0, max(0.3, 3 * probe["max_frame_s"]))
            display.xdotool("mousemove", str(int(x + w / 2)), str(int(y + h / 2)))
            time.sleep(hold_s)
            display.xdotool("mousedown", "1")
            time.sleep(hold_s)
            display.xdotool("mouseup", "1")
            probe = app.wait_for(lambda p: p["view"] == "top", 30, "the top view's tab")
            screen = app.canvas_to_screen(probe, parting_uv, view="top")
            display.xdotool("mousemove", str(int(screen[0, 0])), str(int(screen[0, 1])))
            display.xdotool("key", "r")                      # parting mode
            probe = app.wait_for(lambda p: p["mode"] == "parting", 30, "parting mode")
            app.draw(screen)
            probe = app.wait_for(lambda p: ["parting", "top"] in p["stroke_kinds"], 60,
                                 "the parting stroke")
            time.sleep(1.0)
            probe = app.wait_for(lambda p: len(p["slider_rects"]) == 3, 30,
                                 "the parting's sliders")
            shot = display.screenshot(tmp_path / "top.png")
        finally:
            app.close()
    assert not probe["errors"], probe["errors"]
    drawn = _drawn_fraction(shot, screen)
    assert drawn >= 0.7, f"parting drawn at only {100 * drawn:.0f} % of its points"
    # the selected parting's sliders, each with its whole label inside the panel (not clipped)
    from photohair.app.state import STROKE_PARAM_SLIDERS

    rects = probe["slider_rects"]
    parting = STROKE_PARAM_SLIDERS["parting"].values()
    assert sorted(rects) == sorted(label for label, _, _ in parting)
    px, py, pw, ph = probe["panel_rect"]
    for label, (x, y, w, h) in rects.items():
        assert px <= x and x + w <= px + pw - 8, (label, (x, w), (px, pw))  # 8 px: its padding
        assert py <= y and y + h <= py + ph, label


@pytest.mark.skipif(bool(MISSING), reason=f"needs {', '.join(MISSING)} (apt-get install xvfb "
                                          f"xdotool imagemagick; scripts/apt-deps.sh)")
def test_place_a_tie_and_see_the_braid(tmp_path):
    """Issue 16 with real mouse events: the braid sample shows its tie and braid on the side
    canvas; press T and drag from a centre to a rim: a new tie of that radius, drawn selected."""
    braid = load_project("photohair/samples/braid.project.json")
    keep = [s for s in braid.strokes if s.kind != "strand" or s is braid.strand_strokes[0]]
    project = type(braid)(braid.head_mesh, tuple(keep), settings=braid.settings).with_settings(
        guides=30, strands=400)
    path = tmp_path / "tie.project.json"
    save_project(project, path)
    centre, rim = np.array([-0.12, 0.07]), np.array([-0.108, 0.07])  # just behind the head
    with VirtualDisplay() as display:
        app = AppProcess(display, path, tmp_path)
        try:
            probe = app.wait_for(lambda p: p["examples"] == 1, 240, "the app to be ready")
            screen = app.canvas_to_screen(probe, np.array([centre, (centre + rim) / 2, rim]))
            display.xdotool("mousemove", str(int(screen[0, 0])), str(int(screen[0, 1])))
            display.xdotool("key", "t")                      # tie mode
            probe = app.wait_for(lambda p: p["mode"] == "tie", 30, "tie mode")
            app.draw(screen)
            probe = app.wait_for(lambda p: p["stroke_kinds"].count(["tie", "side"]) == 2, 60,
                                 "the new tie")
            time.sleep(1.0)
            shot = display.screenshot(tmp_path / "tie.png")
            band = app.canvas_to_screen(probe, braid.braids[0].points)
        finally:
            app.close()
    assert not probe["errors"], probe["errors"]
    # the new tie is drawn selected: its circle passes through the rim point
    ring = centre + 0.012 * np.stack([np.cos(np.linspace(0, 2 * np.pi, 26)),
                                      np.sin(np.linspace(0, 2 * np.pi, 26))], axis=1)
    drawn = _drawn_fraction(shot, app.canvas_to_screen(probe, ring))
    assert drawn >= 0.7, f"tie drawn at only {100 * drawn:.0f} % of its circle"
    # the braid is drawn (its centre line in the braid colour)
    on_braid = _drawn_fraction(shot, band, rgb=(200, 160, 120))
    assert on_braid >= 0.5, f"braid drawn at only {100 * on_braid:.0f} % of its points"
