"""``photohair batch``'s options are the command line's shared blocks (photohair.cli_options):
the same --guides / --strands / --seed and -q / -v as ``photohair build``, the same default
formats; what the batch command hands to :func:`photohair.batch.run` (a stand-in: no build)."""

from __future__ import annotations

import pytest

import photohair.batch.progress
import photohair.style
import photohair.batch.runner
from photohair.batch.progress import BatchProgress
from photohair.cli import build_parser, main


@pytest.fixture
def calls(monkeypatch):
    """The keyword arguments of each batch.run call; progress printed to a list."""
    got = []
    printed = []

    def run(inputs, out, **kw):
        kw["progress"](BatchProgress(total=1))
        got.append(kw)
        return [{"name": "a", "status": "ok"}]

    def printer(quiet=False):
        return lambda p: None if quiet else printed.append(p.line())

    monkeypatch.setattr(photohair.batch.runner, "run", run)
    monkeypatch.setattr(photohair.batch.progress, "stderr_printer", printer)
    return got, printed


def test_overrides_reach_the_batch_as_settings(calls, tmp_path):
    got, _ = calls
    assert main(["batch", "build", str(tmp_path), "-o", str(tmp_path / "o"), "--guides", "7",
                 "--strands", "30", "--seed", "5"]) == 0
    assert main(["batch", "build", str(tmp_path), "-o", str(tmp_path / "o"), "--seed", "0"]) == 0
    assert main(["batch", "build", str(tmp_path), "-o", str(tmp_path / "o")]) == 0
    assert [kw["settings"] for kw in got] == [{"guides": 7, "strands": 30, "seed": 5},
                                              {"seed": 0}, {}]
    # the default formats are photohair build's
    assert got[-1]["formats"] == ["usdc", "hair", "ply", "obj"]
    assert build_parser().parse_args(["build", "p", "-o", "o"]).formats == "usdc,hair,ply,obj"


@pytest.mark.parametrize("argv", [["-q", "batch"], ["batch", "-q"], ["batch", "--quiet"],
                                  ["--quiet", "batch"]])
def test_quiet_before_or_after_the_command(calls, tmp_path, argv):
    got, printed = calls
    assert main([*argv, "build", str(tmp_path), "-o", str(tmp_path / "o")]) == 0
    assert printed == []
    assert main(["batch", "build", str(tmp_path), "-o", str(tmp_path / "o")]) == 0
    assert len(printed) == 1 and printed[0].startswith("[")


@pytest.mark.parametrize("command", [["build", "p", "-o", "o"], ["batch", "build", "p", "-o", "o"]])
def test_bad_override_refused_by_both_commands(command, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args([*command, "--guides", "many"])
    assert exc.value.code == 2
    assert "--guides: invalid int value: 'many'" in capsys.readouterr().err


def _formats_refusal(argv, capsys) -> str:
    """The error ``photohair ARGV`` stops with (exit status 2, before any work)."""
    assert main([*argv, "--quiet"]) == 2
    return capsys.readouterr().err


def test_build_and_batch_take_the_same_formats(tmp_path, capsys, monkeypatch):
    from photohair.batch.runner import run
    from photohair.cli import parse_formats
    from photohair.cli_options import EXPORT_FORMATS
    from photohair.errors import BatchError
    from photohair.io.alembic import alembic_available
    from photohair.io.exports import EXPORT_EXTENSIONS

    # one list: every format the exporter writes, and only those
    assert sorted(EXPORT_FORMATS) == sorted(e.lstrip(".") for e in EXPORT_EXTENSIONS)
    monkeypatch.setattr(photohair.style, "build_hairstyle", _no_build)
    for fmt in EXPORT_FORMATS:
        if fmt == "abc" and not alembic_available():
            continue
        assert parse_formats(f" {fmt.upper()} ") == [fmt]
        # batch gets past its formats check to the next option's (no work started)
        with pytest.raises(BatchError, match="--workers"):
            run([tmp_path], tmp_path / "o", kind="build", formats=[fmt], workers=0)
    # refused alike, with the same message, before any work
    sample = "samples/short_straight.project.json"
    for given, msg in [("usdc,fbx", "unknown export format 'fbx'"), ("", "--formats is empty"),
                       (" , ", "--formats is empty")]:
        build = _formats_refusal(["build", sample, "-o", str(tmp_path / "b"), "--formats", given],
                                 capsys)
        batch = _formats_refusal(["batch", "build", str(tmp_path), "-o", str(tmp_path / "c"),
                                  "--formats", given], capsys)
        assert msg in build and msg in batch, (given, build, batch)
        assert build.split(msg, 1)[1] == batch.split(msg, 1)[1]  # the same list of choices
    assert not (tmp_path / "b").exists() and not (tmp_path / "c" / "batch.json").exists()


def _no_build(*a, **k):
    raise AssertionError("the build started although its formats were bad")
