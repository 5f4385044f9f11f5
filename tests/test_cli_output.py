"""The command line's output (issue 13 item 8): progress that suits a terminal and a log file,
--version, -q / -v through logging, and ``photohair render`` writing the hair mask and depth
beside each image from the camera asked for."""

from __future__ import annotations

import io
import logging
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import photohair
import photohair.style
from photohair.cli import Progress, build_parser, main
from photohair.render.views import parse_camera

SAMPLE = Path(photohair.__file__).parent / "samples" / "short_straight.project.json"


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"photohair {photohair.__version__}"


def test_progress_in_a_log_file_is_a_line_per_stage(caplog):
    stream = io.StringIO()                       # not a terminal
    p = Progress(stream=stream)
    with caplog.at_level(logging.INFO, logger="photohair"):
        for stage, f in [("head", 0.0), ("scalp", 0.05), ("solve guides", 0.3),
                         ("solve guides", 0.5), ("solve guides", 0.6), ("done", 1.0)]:
            p(stage, f)
    assert stream.getvalue() == ""               # no \r frames anywhere
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 4 and "\r" not in "".join(lines)
    assert lines[0].startswith("[  0%] head") and lines[2].startswith("[ 30%] solve guides")
    assert lines[-1].startswith("[100%] done")


def test_progress_on_a_terminal_is_a_live_bar_that_never_goes_back():
    stream = io.StringIO()
    p = Progress(stream=stream, live=True)
    p("build: head", 0.0)
    p("build: solve guides", 0.5)
    p("render", 0.2)                              # a late, lower fraction: the bar stays
    assert p.bar.n == 500 and p.fraction == 0.5
    p("done", 1.0)
    out = stream.getvalue()
    assert "\r" in out and "100%" in out and "done" in out
    assert p.bar is None                          # closed at 100 %


def test_quiet_progress_says_nothing(caplog):
    stream = io.StringIO()
    p = Progress(quiet=True, stream=stream, live=True)
    with caplog.at_level(logging.DEBUG, logger="photohair"):
        p("head", 0.0)
        p("done", 1.0)
    assert stream.getvalue() == "" and not caplog.records


@pytest.mark.parametrize("argv, quiet, verbose", [
    (["build", "p.json", "-o", "o"], False, 0),
    (["-q", "build", "p.json", "-o", "o"], True, 0),
    (["build", "p.json", "-o", "o", "-q"], True, 0),
    (["build", "p.json", "-o", "o", "--quiet"], True, 0),
    (["-v", "render", "p.json", "-o", "o"], False, 1),
    (["render", "p.json", "-o", "o", "-vv"], False, 2),
    (["report", "p.json", "-o", "o", "-q"], True, 0),
])
def test_verbosity_options_on_the_main_parser_and_each_command(argv, quiet, verbose):
    from photohair.cli import setup_logging
    args = build_parser().parse_args(argv)
    assert getattr(args, "quiet", False) == quiet and (getattr(args, "verbose", 0) or 0) == verbose
    setup_logging(args)
    level = logging.getLogger("photohair").level
    assert level == (logging.WARNING if quiet else logging.DEBUG if verbose else logging.INFO)


@pytest.mark.parametrize("text, names", [
    (None, ["front", "side", "back", "three_quarter"]),
    ("side", ["side"]),
    ("orbit:-45,10", ["orbit_-45_10"]),
    ("side;orbit:30,-5;photo", ["side", "orbit_30_-5", "photo"]),
])
def test_camera_option(text, names):
    assert [n for n, _ in parse_camera(text)] == names


@pytest.mark.parametrize("text", ["top", "orbit:10", "orbit:a,b", "orbit:0,95", ""])
def test_bad_camera_is_refused_before_any_work(text, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(photohair.style, "build_hairstyle",
                        lambda *a, **k: pytest.fail("built despite a bad --camera"))
    rc = main(["render", str(SAMPLE), "-o", str(tmp_path / "r"), "--camera", text])
    assert rc == 2 and "--camera" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_photo_camera_needs_a_registered_photo(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(photohair.style, "build_hairstyle",
                        lambda *a, **k: pytest.fail("built although there is no photo"))
    rc = main(["render", str(SAMPLE), "-o", str(tmp_path / "r"), "--camera", "photo"])
    assert rc == 2 and "registered photo" in capsys.readouterr().err


def test_render_writes_mask_and_depth_beside_each_image(tmp_path):
    from photohair.io import load_project
    from photohair.render import SideViewCamera  # noqa: F401  (the camera the side view uses)
    out = tmp_path / "r"
    rc = main(["render", str(SAMPLE), "-o", str(out), "--camera", "side;orbit:-45,10", "--size",
               "160", "--guides", "12", "--strands", "200", "-q"])
    assert rc == 0
    names = sorted(p.name for p in out.iterdir() if p.suffix == ".png")
    assert names == ["render_orbit_-45_10.png", "render_orbit_-45_10_depth.png",
                     "render_orbit_-45_10_mask.png", "render_side.png", "render_side_depth.png",
                     "render_side_mask.png"]
    for view in ("side", "orbit_-45_10"):
        rgba = np.asarray(Image.open(out / f"render_{view}.png"))
        mask = np.asarray(Image.open(out / f"render_{view}_mask.png"))
        depth = np.asarray(Image.open(out / f"render_{view}_depth.png"))
        assert mask.dtype == np.uint8 and set(np.unique(mask)) <= {0, 255}
        assert depth.dtype == np.uint16 or depth.dtype == np.int32   # 16-bit PNG
        hair, drawn = mask == 255, depth > 0
        assert 0.01 < hair.mean() < 0.6
        assert np.all(drawn[hair])                    # visible hair has a depth
        alpha = rgba[..., 3] > 0                      # depth where anything was drawn (the
        iou = (drawn & alpha).sum() / (drawn | alpha).sum()   # colour pass antialiases edges)
        assert iou > 0.9 and np.all(alpha[hair])
        d_m = depth[drawn] / 1e4
        assert 0.1 < d_m.min() < d_m.max() < 5.0
    # the side view is the sketch canvas's: the face (+Z) on the right, hair above the chin
    side = np.asarray(Image.open(out / "render_side_mask.png")) == 255
    cols = np.flatnonzero(side.any(0))
    assert cols.mean() < side.shape[1] / 2 + 20       # hair mostly behind the face
    assert load_project(SAMPLE).photo is None


def test_no_mask_writes_only_the_images(tmp_path):
    out = tmp_path / "r"
    assert main(["render", str(SAMPLE), "-o", str(out), "--camera", "side", "--size", "64",
                 "--guides", "12", "--strands", "50", "--no-mask", "-q"]) == 0
    assert sorted(p.name for p in out.iterdir() if p.suffix == ".png") == ["render_side.png"]


def test_build_verbose_and_quiet(tmp_path, capsys, caplog):
    """-v: a progress line per stage and debug timings; -q: nothing at all."""
    small = ["--formats", "obj", "--guides", "12", "--strands", "20"]
    with caplog.at_level(logging.DEBUG, logger="photohair"):
        assert main(["-v", "build", str(SAMPLE), "-o", str(tmp_path / "v"), *small]) == 0
    msgs = [r.getMessage() for r in caplog.records]
    assert any(m.startswith("[  0%] head") for m in msgs)
    assert any(m.startswith("[100%] done") for m in msgs)
    assert any(m.startswith("timings (s): ") for m in msgs)
    out = capsys.readouterr()
    assert "wrote" in out.out and "\r" not in out.err
    caplog.clear()
    assert main(["build", str(SAMPLE), "-o", str(tmp_path / "q"), *small, "-q"]) == 0
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
    assert not [r for r in caplog.records if r.levelno < logging.WARNING]
