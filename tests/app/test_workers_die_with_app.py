"""Worker processes end when the app is killed with SIGKILL (issue 14 item 4)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tests.processes import alive, assert_gone, children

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


@pytest.mark.slow
@pytest.mark.parametrize("round_", range(2))
def test_kill_9_of_the_app_ends_its_workers_and_resource_tracker(round_):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    app = subprocess.Popen([sys.executable, "-c", APP], env=env, stdout=subprocess.PIPE,
                           text=True)
    kids: set = set()
    try:
        assert app.stdout.readline().strip() == "ready"
        kids = children(app.pid)
        assert len(kids) >= 3, kids  # two workers and the resource tracker
        os.kill(app.pid, signal.SIGKILL)
        app.wait(10)
        assert_gone(kids)  # each watches its parent: they end by themselves
    finally:  # leave nothing behind, even when the test fails
        for k in kids | (children(app.pid) if app.poll() is None else set()):
            if alive(k):
                os.kill(k, signal.SIGKILL)
        if app.poll() is None:
            app.kill()
