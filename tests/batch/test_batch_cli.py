"""``photohair batch``'s options are the command line's shared blocks (photohair.cli_options):
the same --guides / --strands / --seed and -q / -v as ``photohair build``, the same default
formats; what the batch command hands to :func:`photohair.batch.run` (a stand-in: no build)."""

from __future__ import annotations

import pytest

import photohair.batch.progress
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
