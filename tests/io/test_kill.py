"""SIGKILL during build, save and autosave, in a loop: every file is old-complete or new-complete.

Issue 14 item 1 and its kill tests: at least 20 kills each.  After every kill the output folder
(or project file, or autosave) is checked against what a complete write holds.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from photohair.io import Project, Stroke, load_project
from photohair.io.atomic import MARKER_NAME, is_complete, read_marker
from photohair.io.project_file import STALE_TEMP_AGE_S

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "samples" / "short_straight.project.json"
KILLS = 20
ENV = dict(os.environ, PYTHONPATH=str(ROOT))


def _build_cmd(out: Path, seed: int) -> list:
    return [sys.executable, "-m", "photohair.cli", "build", str(SAMPLE), "-o", str(out),
            "--guides", "6", "--strands", "10", "--formats", "hair,usdc", "--seed", str(seed),
            "--quiet"]


def _check_whole(out: Path) -> dict:
    """The folder is one complete build: marker, every listed file intact, nothing else."""
    m = read_marker(out)
    assert m is not None, f"no completion marker in {sorted(os.listdir(out))}"
    assert is_complete(out, kind="build", verify="sha256")
    names = set(os.listdir(out))
    assert names == set(m["files"]) | {MARKER_NAME}, names
    summary = json.loads((out / "summary.json").read_text())
    assert summary["files"] == [str(out.resolve() / n) for n in
                                ("hair.hair", "hair.guides.hair", "hair.usdc")]
    return m


#: A process that imports photohair once, loads the sample's head (its distance field) and scalp,
#: and forks one build per line of stdin (each build then costs its own work, not the
#: interpreter's start, the imports nor the head's); it prints the pid of each build.  (No
#: compiled kernel runs before a fork: numba's OpenMP threads do not survive one.)
ZYGOTE = r"""
import os, sys
import photohair.cli, photohair.style, photohair.io.exports  # noqa: F401  (imported once)
import cv2, jsonschema, pxr.Usd, pxr.UsdGeom  # noqa: F401  (what a build imports on its way)
from photohair.io import load_project
from photohair.style.project_head import load_project_head, project_scalp
project = load_project(sys.argv[1])
head = load_project_head(project)
head.distance_field
project_scalp(head, project.hairline.points)
print("ready", flush=True)
for line in sys.stdin:
    argv = line.split()
    pid = os.fork()
    if pid == 0:
        os._exit(photohair.cli.main(argv))
    print(pid, flush=True)
    _, status = os.waitpid(pid, 0)
    print(os.waitstatus_to_exitcode(status), flush=True)
"""


@pytest.mark.slow
def test_sigkill_during_build(tmp_path):
    out = tmp_path / "o"
    z = subprocess.Popen([sys.executable, "-c", ZYGOTE, str(SAMPLE)], env=ENV,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert z.stdout.readline().strip() == "ready"

        def start(seed):
            z.stdin.write(" ".join(_build_cmd(out, seed)[3:]) + "\n")
            z.stdin.flush()
            return int(z.stdout.readline())

        def finish():
            return int(z.stdout.readline())

        start(1)
        assert finish() == 0
        first = _check_whole(out)
        t0 = time.perf_counter()
        start(1)
        assert finish() == 0
        full_s = time.perf_counter() - t0
        rng = np.random.default_rng(14)
        seen = {first["project_sha256"]}
        kills = finished = 0
        for i in range(3 * KILLS):
            pid = start(2 + i)
            time.sleep(float(rng.uniform(0.0, 1.1 * full_s)))
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            code = finish()
            if code == -signal.SIGKILL:
                kills += 1
            else:
                assert code == 0
                finished += 1
            m = _check_whole(out)  # the old build or the new one, whole
            seen.add(m["project_sha256"])
            if kills >= KILLS:
                break
        assert kills >= KILLS, (kills, finished)
        # a later run removes the staging folders killed ones left
        start(99)
        assert finish() == 0
        _check_whole(out)
        assert [n for n in os.listdir(tmp_path) if n.startswith(".o.photohair-")] == []
    finally:
        z.kill()
        z.wait()


#: A process that imports photohair once and forks one saver per line of stdin (a kill then
#: costs the save, not the interpreter's start): the saver writes the two projects in turn,
#: for ever, until it is killed; the parent prints its pid, then its exit status.
SAVER = r"""
import os, sys
from photohair.io import Project, Stroke, save_project, write_autosave
path, which = sys.argv[1], sys.argv[2]
pts = [[0.0, 0.001 * i] for i in range(2000)]          # a big file: a save takes a while
a = Project("a.obj", (Stroke("hairline", pts, id="aaaaaaaa"),))
b = Project("b.obj", (Stroke("hairline", pts[::-1], id="bbbbbbbb"),))
write = save_project if which == "save" else write_autosave
print("ready", flush=True)
for line in sys.stdin:
    pid = os.fork()
    if pid == 0:
        i = 0
        while True:
            write(a if i % 2 else b, path)
            i += 1
    print(pid, flush=True)
    _, status = os.waitpid(pid, 0)
    print(os.waitstatus_to_exitcode(status), flush=True)
"""


@pytest.mark.slow
@pytest.mark.parametrize("which", ["save", "autosave"])
def test_sigkill_during_save_and_autosave(tmp_path, which):
    from photohair.io import autosave_path, save_project, write_autosave
    path = tmp_path / "p.project.json"
    target = path if which == "save" else autosave_path(path)
    pts = [[0.0, 0.001 * i] for i in range(2000)]
    (save_project if which == "save" else write_autosave)(
        Project("a.obj", (Stroke("hairline", pts, id="aaaaaaaa"),)), path)
    rng = np.random.default_rng(7)
    z = subprocess.Popen([sys.executable, "-c", SAVER, str(path), which], env=ENV,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert z.stdout.readline().strip() == "ready"
        for k in range(KILLS):
            z.stdin.write("save\n")
            z.stdin.flush()
            pid = int(z.stdout.readline())
            time.sleep(float(rng.uniform(0.0, 0.25)))
            os.kill(pid, signal.SIGKILL)
            assert int(z.stdout.readline()) == -signal.SIGKILL  # killed while it wrote
            project = load_project(target)  # complete JSON, valid project
            assert project.head_mesh.endswith(("a.obj", "b.obj"))
            sid = project.strokes[0].id
            assert sid == ("aaaaaaaa" if project.head_mesh.endswith("a.obj") else "bbbbbbbb")
            assert len(project.strokes[0].points) == 2000
    finally:
        z.kill()
        z.wait()
    temps = [n for n in os.listdir(tmp_path) if n.endswith(".tmp")]
    old = time.time() - 2 * STALE_TEMP_AGE_S
    for n in temps:  # what the kills left: removed by the next save once stale
        os.utime(tmp_path / n, (old, old))
    (save_project if which == "save" else write_autosave)(Project("c.obj"), path)
    assert [n for n in os.listdir(tmp_path) if n.endswith(".tmp")] == []
