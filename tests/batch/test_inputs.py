"""Batch inputs, names, progress and the index page (no builds)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from photohair.batch.inputs import expand_inputs, project_names
from photohair.batch.progress import BatchProgress, format_seconds
from photohair.batch.table import write_index, write_tables
from photohair.errors import BatchError


def _touch(p: Path) -> Path:
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text("{}")
    return p


def test_files_folders_globs_deduplicated_and_sorted(tmp_path):
    a = _touch(tmp_path / "shots" / "alice" / "hair.project.json")
    b = _touch(tmp_path / "shots" / "bob" / "hair.project.json")
    c = _touch(tmp_path / "single.project.json")
    _touch(tmp_path / "shots" / ".hidden" / "x.project.json")
    _touch(tmp_path / "shots" / "notes.json")  # not a project file name: not searched for
    out = tmp_path / "shots" / "out"
    _touch(out / "old" / "copy.project.json")  # the batch's own output folder is never searched
    got = expand_inputs([str(tmp_path / "shots"), str(c), str(tmp_path / "shots/*/hair.project.json"),
                         str(a)], exclude=out)
    assert got == sorted([a.resolve(), b.resolve(), c.resolve()])
    assert expand_inputs(str(tmp_path / "**" / "*.project.json"), exclude=out) == got
    assert expand_inputs(tmp_path / "shots" / "notes.json") == [(tmp_path / "shots" / "notes.json").resolve()]


@pytest.mark.parametrize("bad, match", [
    ("nowhere.project.json", "no such file or folder"),
    ("*.nothing", "matches no project file"),
    ("empty", "holds no project file"),
])
def test_inputs_that_name_nothing(tmp_path, bad, match):
    (tmp_path / "empty").mkdir()
    with pytest.raises(BatchError, match=match) as e:
        expand_inputs([str(tmp_path / bad)])
    assert bad in str(e.value)
    with pytest.raises(BatchError, match="no input"):
        expand_inputs([])


def test_names_unique_and_safe():
    paths = [Path("/s/alice/hair.project.json"), Path("/s/bob/hair.project.json"),
             Path("/x/curly.project.json"), Path("/y/a b!.project.json"), Path("/z/plain.json")]
    names = project_names(paths)
    assert names == ["alice-hair", "bob-hair", "curly", "a_b", "plain"]
    same = project_names([Path("/a/k/p.project.json"), Path("/b/k/p.project.json")])
    assert same == ["a-k-p", "b-k-p"]
    assert len(set(project_names([Path("/p.project.json"), Path("/P.project.json")]))) == 2
    for n in names + same:
        assert re.fullmatch(r"[A-Za-z0-9._+-]+", n)


def test_progress_counts_and_eta():
    p = BatchProgress(total=10)
    assert p.eta_s() is None
    p.add({"status": "skipped"})
    assert p.eta_s() is None  # skipped ones say nothing about the rate
    p.t0 -= 20.0  # 20 s elapsed
    p.add({"status": "ok", "name": "a", "wall_s": 9.0})
    p.add({"status": "failed", "name": "b", "error": "bad"})
    assert (p.done, p.failed, p.skipped, p.remaining) == (1, 1, 1, 7)
    assert p.eta_s() == pytest.approx(7 * p.elapsed_s / 2, rel=1e-3)
    line = p.line()
    assert line.startswith("[ 3/10] done 1  failed 1  skipped 1  remaining 7")
    assert "ETA 0:01:1" in line and "b failed: bad" in line
    assert format_seconds(3725) == "1:02:05" and format_seconds(None) == "?"


def test_tables_keep_every_row_and_number(tmp_path):
    import csv
    import json

    rows = [{"name": "a", "kind": "report", "status": "ok", "wall_s": 1.5, "silhouette_iou": 0.7,
             "guides": 10, "main_file": "report.html", "thumbnail": "thumbnail.png"},
            {"name": "b<x>", "kind": "report", "status": "failed", "error": "it <broke>",
             "wall_s": 0.1, "silhouette_iou": float("nan")}]
    meta = {"kind": "report", "counts": {"ok": 1, "failed": 1}}
    write_tables(tmp_path, rows, meta)
    with open(tmp_path / "batch.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert table[0]["silhouette_iou"] == "0.7" and table[1]["error"] == "it <broke>"
    data = json.loads((tmp_path / "batch.json").read_text())
    assert data["projects"][1]["silhouette_iou"] is None  # NaN -> null, valid JSON
    page = write_index(tmp_path, rows, meta).read_text()
    assert '<a href="a/report.html">a</a>' in page and 'src="a/thumbnail.png"' in page
    assert "it &lt;broke&gt;" in page and "<broke>" not in page  # escaped
    assert 'data-key="silhouette_iou"' in page and 'data-v="0.7"' in page
