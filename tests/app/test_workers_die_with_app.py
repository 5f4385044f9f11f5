"""Worker processes end when the app is killed with SIGKILL (issue 14 item 4)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

APP = r"""
import sys, time
from photohair.app.controller import Controller
c = Controller(processes=True)
c._qp.submit(int, 0).result(timeout=300)   # both pools started and answering
c._fp.submit(int, 0).result(timeout=300)
print("ready", flush=True)
time.sleep(600)
"""


def _children(pid: int) -> set:
    out = set()
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                stat = Path(f"/proc/{d}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.add(int(d))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.parametrize("round_", range(2))
def test_kill_9_of_the_app_ends_its_workers_and_resource_tracker(round_):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    app = subprocess.Popen([sys.executable, "-c", APP], env=env, stdout=subprocess.PIPE,
                           text=True)
    kids: set = set()
    try:
        assert app.stdout.readline().strip() == "ready"
        kids = _children(app.pid)
        assert len(kids) >= 3, kids  # two workers and the resource tracker
        os.kill(app.pid, signal.SIGKILL)
        app.wait(10)
        t0 = time.monotonic()
        while any(_alive(k) for k in kids) and time.monotonic() - t0 < 15:
            time.sleep(0.1)
        left = [k for k in kids if _alive(k)]
        assert left == [], f"still running {time.monotonic() - t0:.1f} s after kill -9: {left}"
        assert time.monotonic() - t0 < 5.0
    finally:  # leave nothing behind, even when the test fails
        for k in kids | (_children(app.pid) if app.poll() is None else set()):
            if _alive(k):
                os.kill(k, signal.SIGKILL)
        if app.poll() is None:
            app.kill()
