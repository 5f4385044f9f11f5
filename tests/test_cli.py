"""The command line refuses bad options before any work (issue 14 items 1, 4, 9, 12)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import photohair.style
from photohair.cli import main
from photohair.io.atomic import is_complete, output_lock, read_marker
from tests.processes import children

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "samples" / "short_straight.project.json"


@pytest.fixture
def no_build(monkeypatch):
    """Fail the test if the command gets as far as building."""
    def boom(*a, **k):
        raise AssertionError("the build started although an option was bad")
    monkeypatch.setattr(photohair.style, "build_hairstyle", boom)


@pytest.mark.parametrize("formats, msg", [("usdc,fbx", "unknown export format 'fbx'"),
                                          ("", "--formats is empty"), (" , ", "empty")])
def test_formats_are_checked_before_the_build(formats, msg, tmp_path, capsys, no_build):
    out = tmp_path / "o"
    rc = main(["build", str(SAMPLE), "-o", str(out), "--formats", formats, "--quiet"])
    assert rc == 2
    assert msg in capsys.readouterr().err
    assert not out.exists()


def test_output_that_is_a_file_is_refused_before_the_build(tmp_path, capsys, no_build):
    f = tmp_path / "notes.txt"
    f.write_text("keep me")
    rc = main(["build", str(SAMPLE), "-o", str(f), "--quiet"])
    assert rc == 2
    assert "not a folder" in capsys.readouterr().err
    assert f.read_text() == "keep me"


def test_output_in_an_unwritable_place_is_refused_cleanly(capsys, no_build):
    rc = main(["build", str(SAMPLE), "-o", "/sys/photohair-out/o", "--quiet"])
    assert rc == 2
    assert "-o /sys/photohair-out/o" in capsys.readouterr().err


def test_output_holding_the_users_files_is_refused(tmp_path, capsys, no_build):
    (tmp_path / "holiday.jpg").write_bytes(b"\xff\xd8")
    rc = main(["report", str(SAMPLE), "-o", str(tmp_path), "--quiet"])
    assert rc == 2
    assert "holiday.jpg" in capsys.readouterr().err
    assert (tmp_path / "holiday.jpg").exists()


def test_second_writer_to_the_same_output_is_refused(tmp_path, capsys, no_build):
    out = tmp_path / "o"
    with output_lock(out):
        rc = main(["build", str(SAMPLE), "-o", str(out), "--quiet"])
    assert rc == 2
    assert "another photohair process is writing" in capsys.readouterr().err


def test_render_size_checked_up_front(tmp_path, capsys, no_build):
    rc = main(["render", str(SAMPLE), "-o", str(tmp_path / "r"), "--size", "0", "--quiet"])
    assert rc == 2 and "--size" in capsys.readouterr().err


def test_build_writes_usda_and_a_marker(tmp_path):
    out = tmp_path / "o"
    rc = main(["build", str(SAMPLE), "-o", str(out), "--formats", "usda,hair",
               "--guides", "12", "--strands", "30", "--quiet"])
    assert rc == 0
    from pxr import Usd, UsdGeom
    stage = Usd.Stage.Open(str(out / "hair.usda"))
    curves = UsdGeom.BasisCurves(stage.GetPrimAtPath("/hair/strands"))
    assert len(curves.GetCurveVertexCountsAttr().Get()) == 30
    assert "#usda" in (out / "hair.usda").read_text()[:10]
    m = read_marker(out)
    assert m["kind"] == "build" and m["params"]["formats"] == ["usda", "hair"]
    assert set(m["files"]) == {"hair.usda", "hair.hair", "hair.guides.hair", "summary.json"}
    assert is_complete(out, kind="build", verify="sha256")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["files"] == [str(out.resolve() / n) for n in
                                ("hair.usda", "hair.hair", "hair.guides.hair")]


@pytest.mark.parametrize("display", [None, ":917"])
def test_gui_without_a_display_exits_1_with_a_message(display):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    if display:
        env["DISPLAY"] = display
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "photohair.cli", "gui"], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    kids_seen = set()
    while p.poll() is None and time.perf_counter() - t0 < 60:
        kids_seen.update(children(p.pid))
        time.sleep(0.05)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 1, err
    assert "cannot open the window" in err and "display" in err.lower()
    assert "Traceback" not in err
    assert kids_seen == set()  # no worker process was started


@pytest.fixture
def unconverged_build(monkeypatch):
    """The real build with the first ``n`` guides marked unconverged (a solver that gave up)."""
    import dataclasses

    import numpy as np
    real = photohair.style.build_hairstyle

    def make(n):
        def build(project, **kw):
            hs = real(project, **kw)
            conv = np.array(hs.guide_converged)
            conv[:n] = False
            return dataclasses.replace(hs, guide_converged=conv,
                                       guide_stable=np.array(hs.guide_stable) & conv)
        monkeypatch.setattr(photohair.style, "build_hairstyle", build)
    return make


def test_build_with_no_converged_guide_fails_loudly_and_records_it(tmp_path, capsys,
                                                                    unconverged_build):
    unconverged_build(12)
    out = tmp_path / "o"
    rc = main(["build", str(SAMPLE), "-o", str(out), "--formats", "usdc,hair",
               "--guides", "12", "--strands", "20", "--quiet"])
    assert rc == 3
    err = capsys.readouterr().err
    assert "error: 12 of 12 guides did not converge" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ok"] is False and summary["guide_converged"] == [False] * 12
    assert read_marker(out)["ok"] is False
    assert not is_complete(out, kind="build") or read_marker(out)["ok"] is False
    from pxr import Usd
    stage = Usd.Stage.Open(str(out / "hair.usdc"))
    prim = stage.GetPrimAtPath("/hair/guides")
    assert list(prim.GetAttribute("primvars:photohair:converged").Get()) == [False] * 12


def test_build_with_a_few_unconverged_guides_warns(tmp_path, capsys, unconverged_build):
    unconverged_build(2)
    out = tmp_path / "o"
    rc = main(["build", str(SAMPLE), "-o", str(out), "--formats", "usda",
               "--guides", "12", "--strands", "20", "--quiet"])
    assert rc == 0
    assert "warning: 2 of 12 guides did not converge (guides 0, 1)" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ok"] is True and summary["guide_converged"][:3] == [False, False, True]
    from pxr import Usd
    stage = Usd.Stage.Open(str(out / "hair.usda"))
    prim = stage.GetPrimAtPath("/hair/guides")
    assert list(prim.GetAttribute("primvars:photohair:converged").Get())[:3] == [False, False,
                                                                                  True]
