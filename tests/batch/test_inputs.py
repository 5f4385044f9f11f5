"""Batch inputs, names, progress and the index page (no builds)."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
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


# ---------------------------------------------------------------- the index's error column
ERROR_ROWS = [
    {"name": "alice", "kind": "build", "status": "ok", "wall_s": 2.5, "guides": 12},
    {"name": "bob", "kind": "build", "status": "failed", "error_type": "ProjectFileError",
     "error": "3 problems:\n  $.settings.guides: must be an integer >= 3, got 0\n"
              "  $.head.mesh: \"<my head>.obj\" & co not found", "wall_s": 0.1},
    {"name": "carol", "kind": "build", "status": "failed", "error_type": "NotConverged",
     "error": "9 of 12 guides did not converge (the build failed); outputs kept in "
              "/very/long/path/" + "x" * 120, "wall_s": 4.0},
    {"name": "dave", "kind": "build", "status": "not run"},
]


class _IndexTable(HTMLParser):
    """The index's header keys and, per row, (class, [(data-v, text) per cell])."""

    def __init__(self):
        super().__init__()
        self.keys, self.rows, self.body = [], [], {}
        self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "th":
            self.keys.append(a.get("data-key"))
        elif tag == "tr" and "class" in a:
            self.rows.append((a["class"], []))
        elif tag == "td" and self.rows:
            self._cell = [a.get("data-v"), "", a.get("class")]
            self.rows[-1][1].append(self._cell)
        elif tag == "body":
            self.body = a

    def handle_endtag(self, tag):
        if tag == "td":
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell[1] += data


def _index(tmp_path, rows=ERROR_ROWS) -> tuple[Path, _IndexTable]:
    meta = {"kind": "build", "counts": {"ok": 1, "failed": 2, "not run": 1}}
    page = write_index(tmp_path, rows, meta)
    table = _IndexTable()
    table.feed(page.read_text())
    return page, table


def test_index_error_column_next_to_status_escaped_lines_kept(tmp_path):
    page, table = _index(tmp_path)
    # the message stands beside the status, before the numbers that run off to the right
    assert table.keys[:5] == ["name", None, "status", "error", "wall_s"]
    col = table.keys.index("error")
    by = {cells[0][0]: (cls, cells) for cls, cells in table.rows}
    assert list(by) == ["alice", "bob", "carol", "dave"]
    for row in ERROR_ROWS:
        cls, cells = by[row["name"]]
        value, text, css = cells[col]
        if row.get("error"):
            assert cls == "failed" and css == "err"
            assert value == row["error"]  # what the column sorts by: the whole message
            assert text == f"{row['error_type']}: {row['error']}"  # every line, unescaped back
        else:
            assert value == "" and text == ""  # no message: sorted last
    source = page.read_text()
    assert "&lt;my head&gt;.obj" in source and "<my head>" not in source
    assert "&quot;&lt;my head&gt;.obj&quot; &amp; co" in source
    # no error anywhere: no error column
    _, ok_only = _index(tmp_path, ERROR_ROWS[:1])
    assert "error" not in ok_only.keys


@pytest.mark.browser
def test_index_errors_readable_and_sortable_in_chromium(tmp_path):
    """In a real browser at a laptop's width: the failed rows' messages are drawn inside the
    first screen (red text in the failed rows), and sorting by the message keeps empty cells
    last (descending: carol's "9 of ..." before bob's "3 problems")."""
    from tests.browser import page_dom, screenshot

    page, _ = _index(tmp_path)
    url = page.resolve().as_uri()
    dom = page_dom(url + "#sort=error:desc", tmp_path / "profile", _IndexTable())
    assert dom.body.get("data-sorted") == "error:desc"
    assert [cells[0][0] for _, cells in dom.rows] == ["carol", "bob", "alice", "dave"]

    img = screenshot(url, tmp_path / "profile", 1024, 480).astype(int)
    # the error text (#a00 on the failed rows' pale red) is the only saturated red on the page
    red = (img[..., 0] > 120) & (img[..., 1] < 70) & (img[..., 2] < 70)
    rows_y = np.flatnonzero(red.any(axis=1))
    assert red.sum() > 400, "no error text drawn in the first screen"
    # wrapped and kept on their lines, not cut to one: bob's three problem lines and carol's
    # long message take seven lines of 12 px text (about 115 px; one line each would be 30)
    assert rows_y.max() - rows_y.min() > 80, (rows_y.min(), rows_y.max())
    # within the screen's width, beside the status column (not off to the right)
    assert np.flatnonzero(red.any(axis=0)).max() < 1000
