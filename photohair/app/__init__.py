"""photohair.app: the desktop app (Dear PyGui), paper Section 3.1 and issue 7.

Two viewports: the fixed sketch views (the side view, where the user draws the hairline,
example strands, the volume and cut strokes over the head or a registered photo, and the top
view of issue 16 for partings and root directions, in tabs), and a result view that shows the
solved strands and, after an update, the whole head of hair, from a camera the user orbits.
The layers, thinnest on top:

* :mod:`~photohair.app.ui`         the window, built in one function; thin callbacks
  (:mod:`~photohair.app.canvas` one sketch view, :mod:`~photohair.app.result_view` the result
  view, :mod:`~photohair.app.panels`, :mod:`~photohair.app.dialogs`);
* :mod:`~photohair.app.controller` the actions (plain data in, state out), with
  :mod:`~photohair.app.stroke_actions` (the sketch edits), :mod:`~photohair.app.derived`
  (worker jobs), :mod:`~photohair.app.photo_actions` and :mod:`~photohair.app.files`;
* :mod:`~photohair.app.transform`  screen pixels <-> view metres <-> photo pixels;
* :mod:`~photohair.app.state`      all state in one object.

``main(project_path)`` is what ``photohair gui [PROJECT]`` calls.  See docs/app.md.
"""

from __future__ import annotations

from photohair.app.controller import Controller
from photohair.app.state import AppState, Mode
from photohair.app.transform import CanvasTransform

__all__ = ["main", "display_problem", "Controller", "AppState", "Mode", "CanvasTransform"]


def display_problem(env=None) -> str | None:
    """Why no window can open here (no X/Wayland display, or one that does not answer), or None.

    Checked before any worker process starts, so ``photohair gui`` without a display exits with
    a clear message instead of dying on a GLFW assertion with its workers left behind.
    """
    import os
    import socket
    import sys

    env = os.environ if env is None else env
    if sys.platform in ("darwin", "win32"):
        return None
    if env.get("WAYLAND_DISPLAY"):
        return None
    disp = env.get("DISPLAY", "")
    if not disp:
        return ("no display: DISPLAY is not set (run it in a desktop session, or under a "
                "virtual display: xvfb-run photohair gui)")
    host, _, rest = disp.rpartition(":")
    num = rest.split(".", 1)[0]
    if not num.isdigit():
        return f"the display DISPLAY={disp!r} is not of the form [host]:N"
    try:
        if host in ("", "unix"):
            path, err = f"/tmp/.X11-unix/X{num}", None
            for addr in (path, "\0" + path):  # the file, then Linux's abstract socket
                with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
                    s.settimeout(2.0)
                    try:
                        s.connect(addr)
                        err = None
                        break
                    except OSError as exc:
                        err = exc
            if err is not None:
                raise err
        else:
            with socket.create_connection((host, 6000 + int(num)), timeout=2.0):
                pass
    except OSError as exc:
        return f"cannot connect to the display DISPLAY={disp!r} ({exc.strerror or exc})"
    return None


#: The environment variable naming the pid of a process the app must not outlive (set by
#: a harness that starts it: photohair.app.xvfb.AppProcess for the tests and benchmarks).
PARENT_PID_ENV = "PHOTOHAIR_APP_PARENT_PID"
#: Seconds the app has to autosave and leave once that process is gone, before it is ended.
ORPHAN_GRACE_S = 10.0


def main(project_path: str | None = None) -> int:
    """Open the desktop app, on ``project_path`` if given; returns the exit status.

    A newer autosave of the project (or of the untitled project) is offered for recovery in the
    window.  Returns 0 when the window is closed, 1 if the window cannot open (no display or
    OpenGL), with the reason printed.  The app autosaves and leaves when its display goes away
    (:mod:`photohair.app.display_loss`: Xlib would end the process when the X connection
    breaks, before the autosave was due), on SIGTERM, on SIGHUP (its
    terminal closed) and when the process named by ``PHOTOHAIR_APP_PARENT_PID`` is no longer
    its parent (a test run killed with its virtual display still up).
    """
    import os
    import sys
    import threading

    problem = display_problem()
    if problem is not None:
        print(f"photohair gui: cannot open the window: {problem}", file=sys.stderr)
        return 1
    orphaned = threading.Event()
    if os.environ.get(PARENT_PID_ENV, "").strip().isdigit():
        from photohair.parent_watch import die_with_parent
        die_with_parent(int(os.environ[PARENT_PID_ENV]), on_orphan=orphaned.set,
                        grace_s=ORPHAN_GRACE_S)
    controller = Controller(processes=True)
    if project_path:
        controller.open(project_path)
    else:
        controller.check_recovery()
    try:
        from photohair.app.ui import build_ui, run
        ui = build_ui(controller)
    except Exception as exc:  # noqa: BLE001 - no display, no GL: say so and fail cleanly
        controller.shutdown()
        print(f"photohair gui: cannot open the window: {exc}", file=sys.stderr)
        return 1
    from photohair.app.display_loss import on_display_loss
    on_display_loss(lambda: controller.state.dirty and controller.autosave_now())
    return run(ui, stop=orphaned)
