"""A virtual X display for the app's GUI test, benchmark and screenshots (issue 7).

Starts ``Xvfb`` on a free display number, drives the app with ``xdotool`` and grabs the screen
with ImageMagick's ``import``.  Used by ``tests/app/test_gui.py`` and ``benchmarks/app_*.py``;
nothing in the app itself depends on it.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["missing_tools", "VirtualDisplay", "AppProcess"]


def missing_tools(*tools: str) -> list:
    """The command-line tools of ``tools`` that are not on PATH."""
    return [t for t in tools if shutil.which(t) is None]


def _die_with_us() -> list:
    """The command prefix that makes a child get SIGTERM when this thread's process dies
    (Linux: util-linux ``setpriv --pdeathsig``), or none where it is missing: a killed test run
    would otherwise leave its Xvfb (and the app on it) running."""
    return ["setpriv", "--pdeathsig", "TERM"] if shutil.which("setpriv") else []


class VirtualDisplay:
    """``Xvfb`` on the first free display number from 90 (a context manager); it ends with
    the thread that entered it (:func:`_die_with_us`)."""

    def __init__(self, width: int = 1600, height: int = 1000):
        self.width, self.height = width, height
        self.proc: subprocess.Popen | None = None
        self.display = ""

    def __enter__(self) -> "VirtualDisplay":
        for n in range(90, 200):
            if os.path.exists(f"/tmp/.X{n}-lock") or os.path.exists(f"/tmp/.X11-unix/X{n}"):
                continue
            proc = subprocess.Popen([*_die_with_us(), "Xvfb", f":{n}", "-screen", "0",
                                     f"{self.width}x{self.height}x24", "-nolisten", "tcp"],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for _ in range(50):
                if os.path.exists(f"/tmp/.X11-unix/X{n}") or proc.poll() is not None:
                    break
                time.sleep(0.1)
            if proc.poll() is None:
                self.proc, self.display = proc, f":{n}"
                return self
        raise RuntimeError("no free X display number for Xvfb in :90..:199")

    def __exit__(self, *exc) -> None:
        if self.proc is not None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()

    def env(self) -> dict:
        return {**os.environ, "DISPLAY": self.display}

    def xdotool(self, *args: str) -> None:
        subprocess.run(["xdotool", *args], env=self.env(), check=True, timeout=30)

    def screenshot(self, path: str | os.PathLike) -> np.ndarray:
        """Grab the whole screen to a PNG and return it as (H, W, 3) uint8 RGB."""
        import cv2
        subprocess.run(["import", "-window", "root", os.fspath(path)], env=self.env(),
                       check=True, timeout=60)
        return cv2.cvtColor(cv2.imread(os.fspath(path)), cv2.COLOR_BGR2RGB)


class AppProcess:
    """The app (``photohair.app.main``) in a subprocess on a display, with its probe file."""

    def __init__(self, display: VirtualDisplay, project: str | os.PathLike, workdir: Path,
                 prelude: str = ""):
        """``prelude``: Python run in the app's process before ``main`` (a test's settings,
        e.g. ``"import photohair.app.files as f; f.AUTOSAVE_DELAY_S = 1e6"``)."""
        self.display = display
        self.probe = Path(workdir) / "probe.json"
        env = display.env()
        env["PHOTOHAIR_APP_PROBE"] = str(self.probe)
        env["PHOTOHAIR_APP_PARENT_PID"] = str(os.getpid())  # the app leaves with this process
        env["PHOTOHAIR_CONFIG_DIR"] = str(Path(workdir) / "config")
        env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2]) + os.pathsep + \
            env.get("PYTHONPATH", "")
        self.log = open(Path(workdir) / "app.log", "w")
        self.proc = subprocess.Popen(
            [sys.executable, "-c", f"import sys\n{prelude}\nfrom photohair.app import main\n"
                                   "sys.exit(main(sys.argv[1]))", os.fspath(project)],
            env=env, stdout=self.log, stderr=subprocess.STDOUT)

    def read_probe(self) -> dict | None:
        try:
            return json.loads(self.probe.read_text())
        except (OSError, ValueError):
            return None

    def wait_for(self, predicate, timeout_s: float, what: str) -> dict:
        """Poll the probe until ``predicate(probe)``; raises TimeoutError naming ``what``."""
        end = time.monotonic() + timeout_s
        last = None
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError(f"the app exited (code {self.proc.returncode}) while waiting "
                                   f"for {what}")
            p = self.read_probe()
            if p is not None:
                last = p
                if predicate(p):
                    return p
            time.sleep(0.2)
        raise TimeoutError(f"timed out after {timeout_s:.0f} s waiting for {what}; last probe "
                           f"{last}")

    def canvas_to_screen(self, probe: dict, uv, view: str = "side") -> np.ndarray:
        """A sketch view's metres -> screen pixels, from that canvas's rectangle and transform
        in the probe (``view``: "side" or "top")."""
        pre = "" if view == "side" else f"{view}_"
        x, y, w, h = probe[f"{pre}canvas_rect"]
        uc, vc = probe[f"{pre}centre_uv_m"]
        k = probe[f"{pre}px_per_m"]
        uv = np.asarray(uv, float)
        return np.stack([x + 0.5 * w + k * (uv[..., 0] - uc),
                         y + 0.5 * h - k * (uv[..., 1] - vc)], axis=-1)

    def draw(self, points_screen, step_s: float = 0.2) -> None:
        """Press, move through the points (slowly: the app samples once a frame), release."""
        pts = np.round(np.asarray(points_screen)).astype(int)
        d = self.display
        d.xdotool("mousemove", str(pts[0, 0]), str(pts[0, 1]))
        time.sleep(step_s)
        d.xdotool("mousedown", "1")
        time.sleep(step_s)
        for p in pts[1:]:
            d.xdotool("mousemove", str(p[0]), str(p[1]))
            time.sleep(step_s)
        d.xdotool("mouseup", "1")

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self.log.close()
