"""The app leaves when its display goes away or when the process that started it dies: a test
run killed under load had left `photohair.app` processes (parent 1) rendering on their still
running Xvfb, at 15-27 % CPU each."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from photohair.app.xvfb import AppProcess, VirtualDisplay, missing_tools
from tests.processes import assert_gone, children

pytestmark = [pytest.mark.gui, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
MISSING = missing_tools("Xvfb")
PROJECT = ROOT / "tests" / "app" / "data" / "demo.project.json"

# a test harness: a display (its own, or the one named), the app on it, the pids once the app
# draws; then it waits to be killed
HARNESS = r"""
import sys, time
from pathlib import Path
from photohair.app.xvfb import AppProcess, VirtualDisplay
display = VirtualDisplay()
if sys.argv[3]:
    display.display = sys.argv[3]
else:
    display.__enter__()
app = AppProcess(display, sys.argv[1], Path(sys.argv[2]))
app.wait_for(lambda p: True, 300, "the app's first frame")
print(display.proc.pid if display.proc else 0, app.proc.pid, flush=True)
time.sleep(600)
"""


def _kill_harness(tmp_path, display: str) -> list:
    """Start the harness (on ``display``, or its own), kill it with SIGKILL once the app draws;
    the pids it left: its Xvfb (if its own), the app and the app's workers."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    harness = subprocess.Popen([sys.executable, "-c", HARNESS, str(PROJECT), str(tmp_path),
                                display], env=env, stdout=subprocess.PIPE, text=True)
    try:
        line = harness.stdout.readline().split()
        assert len(line) == 2, f"the harness did not start the app (exit {harness.poll()})"
        xvfb, app = (int(v) for v in line)
        pids = ([] if display else [xvfb]) + [app, *children(app)]  # the app's workers too
        os.kill(harness.pid, signal.SIGKILL)
        harness.wait(10)
        return pids
    finally:
        if harness.poll() is None:
            harness.kill()


@pytest.mark.skipif(bool(MISSING), reason="needs Xvfb (apt-get install xvfb; scripts/apt-deps.sh)")
def test_the_app_and_its_display_end_with_a_killed_harness(tmp_path):
    # the harness's Xvfb ends with it (SIGTERM on its parent's death), and so does the app
    pids = _kill_harness(tmp_path, "")
    assert len(pids) >= 2, pids
    assert_gone(pids)


@pytest.mark.skipif(bool(MISSING), reason="needs Xvfb (apt-get install xvfb; scripts/apt-deps.sh)")
def test_the_app_ends_with_a_killed_harness_on_a_display_that_stays(tmp_path):
    # a display the harness did not start (this test's): only the app's own watch of the
    # process that started it can end it
    with VirtualDisplay() as display:
        pids = _kill_harness(tmp_path, display.display)
        assert display.proc.poll() is None
        assert_gone(pids)


@pytest.mark.skipif(bool(MISSING), reason="needs Xvfb (apt-get install xvfb; scripts/apt-deps.sh)")
def test_the_app_ends_when_its_display_goes_away(tmp_path):
    with VirtualDisplay() as display:
        app = AppProcess(display, PROJECT, tmp_path)
        try:
            app.wait_for(lambda p: True, 300, "the app's first frame")
            pids = [app.proc.pid, *children(app.proc.pid)]
            display.proc.kill()
            display.proc.wait(10)
            assert_gone(pids)
            assert app.proc.wait(1) != 0  # it did not close its window: the display broke
        finally:
            app.close()


#: Run in the app before main: no regular autosave (due after 10^6 s), and one strand stroke
#: drawn on the side view at the 5th frame (strand mode), through the mouse's path
#: (Canvas.inject_stroke).
_EDIT_THEN_WAIT = """
import photohair.app.files as files
import photohair.app.ui as ui_module
files.AUTOSAVE_DELAY_S = 1e6
_run = ui_module.run
def _edit(ui, n):
    if n == 5:
        ui.c.set_mode("strand")
        ui.canvases["side"].inject_stroke([[0.015, 0.125], [0.005, 0.06], [-0.005, 0.0]])
ui_module.run = lambda ui, **kw: _run(ui, on_frame=_edit, **kw)
"""


@pytest.mark.skipif(bool(MISSING), reason="needs Xvfb (apt-get install xvfb; scripts/apt-deps.sh)")
def test_losing_the_display_keeps_the_last_edits_in_the_autosave(tmp_path):
    """Xlib ends the app when its display goes away; the edits since the last autosave are
    written first.  The regular autosave is held off here, so only the one made on the
    display's loss can hold the stroke drawn just before it."""
    from photohair.io import autosave_path, load_project, save_project

    path = tmp_path / "lost.project.json"
    save_project(load_project(PROJECT), path)
    n = len(load_project(path).strokes)
    with VirtualDisplay() as display:
        app = AppProcess(display, path, tmp_path, prelude=_EDIT_THEN_WAIT)
        try:
            app.wait_for(lambda p: p["strokes"] == n + 1, 300, "the drawn stroke")
            assert not autosave_path(path).exists()  # unsaved work, not autosaved
            display.proc.kill()
            display.proc.wait(10)
            assert app.proc.wait(20) != 0  # it did not close its window: the display broke
        finally:
            app.close()
    log = (tmp_path / "app.log").read_text()
    assert autosave_path(path).exists(), log
    assert len(load_project(autosave_path(path)).strokes) == n + 1
    assert "the last edits are in the autosave" in log
    assert len(load_project(path).strokes) == n  # the user's file is untouched
