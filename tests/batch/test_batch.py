"""photohair batch: samples + a broken project, resume after a kill, the table and the index."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from photohair.batch import exit_code, run
from photohair.batch.tasks import THUMBNAIL_NAME
from photohair.errors import BatchError, OutputLockedError
from photohair.io.atomic import MARKER_NAME, output_lock, read_marker

from tests.browser import page_dom
from tests.processes import assert_gone, children

from .conftest import BROKEN_MESSAGE, BUILD_SAMPLES, ROOT, cli, small_copy

FORMATS = "hair,ply"


@pytest.fixture(scope="module")
def built(projects, tmp_path_factory):
    """``photohair batch build`` of the small samples and the broken project, 2 workers."""
    out = tmp_path_factory.mktemp("batch_out") / "out"
    t = time.perf_counter()
    res = cli("batch", "build", projects, "-o", out, "--workers", "2", "--formats", FORMATS)
    return out, res, time.perf_counter() - t


def _rows(out: Path) -> dict:
    data = json.loads((out / "batch.json").read_text())
    return {r["name"]: r for r in data["projects"]}


def test_samples_built_broken_reported_exit_1(built):
    out, res, _ = built
    assert res.returncode == 1, res.stderr
    rows = _rows(out)
    assert set(rows) == {*BUILD_SAMPLES, "broken"}
    for name in BUILD_SAMPLES:
        r = rows[name]
        assert r["status"] == "ok", r
        summary = json.loads((out / name / "summary.json").read_text())
        assert r["guides"] == summary["guides"] == 12
        assert r["guides_converged"] == summary["guides_converged"]
        assert r["strands"] == summary["strands"] == 200
        assert (out / name / "hair.hair").stat().st_size > 0
        assert (out / name / "hair.ply").stat().st_size > 0
        assert not (out / name / "hair.obj").exists()  # --formats honoured
        marker = read_marker(out / name)
        assert marker["kind"] == "build" and marker["batch_record"]["status"] == "ok"
    bad = rows["broken"]
    assert bad["status"] == "failed" and BROKEN_MESSAGE in bad["error"]
    assert bad["error_type"] == "ProjectFileError"
    assert not (out / "broken").exists()
    # the CLI lists the failure with its message
    assert "FAILED broken" in res.stdout and BROKEN_MESSAGE in res.stdout
    # progress: one line per project, the last one with nothing remaining
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("[")]
    assert len(lines) == 4 and "remaining 0" in lines[-1] and "failed 1" in lines[-1]
    assert "ETA" in lines[0]


def test_batch_builds_what_the_library_builds(built):
    """A batch worker's build is the library's build: the exported strands are the same."""
    from photohair.io import load_project, read_hair_file
    from photohair.style import build_hairstyle

    out, _, _ = built
    rows = _rows(out)
    hs = build_hairstyle(load_project(rows["curly"]["project"]))
    data = read_hair_file(out / "curly" / "hair.hair")
    pts = np.asarray(data.points).reshape(hs.strands_m.shape)
    # exports are in the head mesh file's own frame (issue 13): the centring undone
    np.testing.assert_allclose(pts, hs.strands_m - hs.head.translation_m, rtol=0, atol=1e-6)


def test_csv_json_and_index(built):
    out, _, _ = built
    rows = _rows(out)
    with open(out / "batch.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert [r["name"] for r in table] == sorted(rows)  # the inputs' order (sorted paths)
    by = {r["name"]: r for r in table}
    assert by["broken"]["status"] == "failed" and BROKEN_MESSAGE in by["broken"]["error"]
    assert float(by["curly"]["wall_s"]) == pytest.approx(rows["curly"]["wall_s"])
    meta = json.loads((out / "batch.json").read_text())
    assert meta["counts"] == {"ok": 3, "failed": 1, "skipped": 0, "not run": 0}
    assert meta["finished"] is True
    page = (out / "index.html").read_text()
    for name in BUILD_SAMPLES:
        assert f'href="{name}/summary.json"' in page
        assert f'src="{name}/{THUMBNAIL_NAME}"' in page
        thumb = out / name / THUMBNAIL_NAME
        import cv2

        img = cv2.imread(str(thumb))
        assert img.shape[0] == 160
        # the hair and head are drawn on the light background: a good part is not background
        assert (np.abs(img.astype(int) - 236).max(axis=2) > 30).mean() > 0.1
    assert "onclick=\"sortBy(this)\"" in page and BROKEN_MESSAGE in page


def test_library_returns_a_data_frame_or_records(built, projects, tmp_path, monkeypatch):
    """``run()`` without ``as_frame``: a pandas DataFrame when pandas is installed (the columns
    of batch.csv, a row per project in the inputs' order, counts as integers, seconds as
    floats, the numbers of batch.json), the list of dicts when it is not."""
    import shutil

    pd = pytest.importorskip("pandas", reason="pandas is in the test extra (pip install "
                                              "'photohair[test]')")
    out = tmp_path / "out"
    shutil.copytree(built[0], out)  # the good projects are up to date there: skipped, fast
    formats = FORMATS.split(",")
    frame = run([projects], out, kind="build", workers=1, formats=formats)
    assert isinstance(frame, pd.DataFrame)
    data = json.loads((out / "batch.json").read_text())
    assert list(frame.columns) == data["columns"]
    assert list(frame["name"]) == sorted([*BUILD_SAMPLES, "broken"]) and frame.index.is_unique
    assert list(frame["status"]) == ["failed", "skipped", "skipped", "skipped"]
    for col in ("guides", "guides_converged", "guides_stable", "strands"):
        assert frame[col].dtype == pd.Int64Dtype(), (col, frame[col].dtype)
    for col in ("wall_s", "build_s", "solve_s"):
        assert frame[col].dtype == np.float64, (col, frame[col].dtype)
    for col in ("name", "status", "error", "project"):
        assert pd.api.types.is_string_dtype(frame[col]), (col, frame[col].dtype)
    # the broken project has no guides (<NA>, not 0 or NaN-as-float) and says why
    by = frame.set_index("name")
    assert by.at["broken", "guides"] is pd.NA and BROKEN_MESSAGE in by.at["broken", "error"]
    assert by.at["curly", "guides"] == 12 and np.isnan(by.at["broken", "build_s"])
    # every cell is the number or text of batch.json
    for row, ref in zip(frame.to_dict("records"), data["projects"]):
        for k in data["columns"]:
            v, r = row[k], ref.get(k)
            if r is None:
                assert pd.isna(v), (ref["name"], k, v)
            elif isinstance(r, float):
                assert v == pytest.approx(r, rel=1e-12), (ref["name"], k)
            else:
                assert v == r and type(v) is not float, (ref["name"], k, v, r)
    assert exit_code(frame) == 1

    # without pandas: the records (here all up to date, so nothing runs)
    import sys

    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError
    good = [projects / f"{n}.project.json" for n in BUILD_SAMPLES]
    rows = run(good, out, kind="build", workers=1, formats=formats)
    assert isinstance(rows, list) and all(isinstance(r, dict) for r in rows)
    assert [r["name"] for r in rows] == sorted(BUILD_SAMPLES)  # the inputs, sorted
    assert [r["guides"] for r in rows] == [12, 12, 12] and exit_code(rows) == 0
    with pytest.raises(BatchError, match="needs pandas"):
        run(good, out, kind="build", workers=1, formats=formats, as_frame=True)


def test_rerun_skips_then_redoes_a_changed_project(built, projects):
    """Up to date = same project digest, options and version: a re-run skips all, an edited
    project is redone alone, --force redoes it anyway."""
    from photohair.io import load_project, save_project

    out, _, _ = built
    before = {n: (out / n / MARKER_NAME).stat().st_mtime_ns for n in BUILD_SAMPLES}
    rows = run([projects], out, kind="build", workers=1, formats=FORMATS.split(","),
               as_frame=False)
    by = {r["name"]: r for r in rows}
    assert [by[n]["status"] for n in BUILD_SAMPLES] == ["skipped"] * 3
    assert by["broken"]["status"] == "failed"  # failures are retried, never skipped
    assert exit_code(rows) == 1
    # the stored numbers come back with the skipped row
    assert by["curly"]["guides"] == 12 and by["curly"]["previous_status"] == "ok"
    assert {n: (out / n / MARKER_NAME).stat().st_mtime_ns for n in BUILD_SAMPLES} == before
    # an edited project is redone, the other one stays; --force redoes it
    p = load_project(projects / "curly.project.json")
    save_project(p.with_settings(seed=p.settings.seed + 1), projects / "curly.project.json")
    rows = run([projects / "curly.project.json", projects / "long_wavy.project.json"], out,
               kind="build", workers=2, formats=FORMATS.split(","), as_frame=False)
    assert [r["status"] for r in rows] == ["ok", "skipped"]
    rows = run([projects / "long_wavy.project.json"], out, kind="build", workers=1,
               formats=FORMATS.split(","), force=True, as_frame=False)
    assert rows[0]["status"] == "ok"
    assert (out / "long_wavy" / MARKER_NAME).stat().st_mtime_ns > before["long_wavy"]


def test_up_to_date_needs_same_options_files_and_version(built, monkeypatch):
    """Another format list, another override, an edited mesh or another photohair version make
    complete outputs stale."""
    import dataclasses

    import photohair
    from photohair.batch.tasks import up_to_date

    out, _, _ = built
    row = read_marker(out / "short_straight")["batch_record"]
    from photohair.batch.tasks import BatchTask

    task = BatchTask(kind="build", project=row["project"], name="short_straight",
                     out_dir=str(out / "short_straight"), formats=tuple(FORMATS.split(",")))
    assert up_to_date(task)["guides"] == 12
    assert up_to_date(dataclasses.replace(task, formats=("hair",))) is None
    assert up_to_date(dataclasses.replace(task, settings=(("seed", 99),))) is None
    assert up_to_date(dataclasses.replace(task, kind="report")) is None
    monkeypatch.setattr(photohair, "__version__", "999.0")
    assert up_to_date(task) is None
    monkeypatch.undo()
    # a listed file that lost its bytes: incomplete
    f = out / "short_straight" / "hair.ply"
    data = f.read_bytes()
    try:
        f.write_bytes(data[:-10])
        assert up_to_date(task) is None
    finally:
        f.write_bytes(data)
    assert up_to_date(task) is not None


@pytest.mark.slow
def test_killed_batch_loses_nothing_finished(tmp_path):
    """SIGKILL the batch half way: the finished projects are complete and the re-run redoes only
    the others; the killed batch's workers exit by themselves."""
    folder = tmp_path / "projects"
    names = [f"p{i}" for i in range(6)]
    for i, n in enumerate(names):
        small_copy(BUILD_SAMPLES[i % 2], folder, seed=10 + i, out_name=n)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYOPENGL_PLATFORM="egl")
    proc = subprocess.Popen([sys.executable, "-m", "photohair.cli", "batch", "build", str(folder),
                             "-o", str(out), "--workers", "1", "--formats", "hair", "--quiet"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    workers: set[int] = set()
    try:
        while time.time() < deadline:
            workers.update(c for c in children(proc.pid) if c not in workers)
            done = [n for n in names if (out / n / MARKER_NAME).is_file()]
            if len(done) >= 2:
                break
            assert proc.poll() is None, "the batch ended before it could be killed"
            time.sleep(0.05)
        else:
            pytest.fail("no project finished in time")
        workers.update(children(proc.pid))
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    # the workers notice their parent is gone and exit (one may still complete the project it
    # was writing: its output is swapped in whole, so it counts as finished)
    assert workers
    assert_gone(workers)
    finished = [n for n in names if (out / n / MARKER_NAME).is_file()]
    assert 2 <= len(finished) < len(names)
    # nothing half-written is taken for finished: every folder present is complete
    for d in out.iterdir():
        if d.is_dir() and not d.name.startswith("."):
            assert (d / MARKER_NAME).is_file(), d
    stamps = {n: (out / n / MARKER_NAME).stat().st_mtime_ns for n in finished}
    rows = run([folder], out, kind="build", workers=2, formats=["hair"], as_frame=False)
    by = {r["name"]: r for r in rows}
    assert {n for n in names if by[n]["status"] == "skipped"} == set(finished)
    assert {n for n in names if by[n]["status"] == "ok"} == set(names) - set(finished)
    assert {n: (out / n / MARKER_NAME).stat().st_mtime_ns for n in finished} == stamps
    assert not [p for p in out.iterdir() if "photohair-stage" in p.name]


def test_fit_batch_writes_fitted_projects(photo_projects, tmp_path):
    """``batch fit``: each photo project fitted into OUT/<name>/<name>.project.json (paths still
    valid after the folder moved into place), its numbers in the table; a sketch project fails
    with its message."""
    from photohair.batch import fit_available
    from photohair.io import load_project

    if not fit_available():
        pytest.skip("this photohair has no `photohair fit`")
    out = tmp_path / "fit"
    # bounded by evaluations, not seconds: a generous budget, two evaluations at most
    rows = {r["name"]: r for r in run([photo_projects], out, kind="fit", workers=2,
                                      budget_s=600.0, max_evaluations=2, as_frame=False)}
    bob = rows["photo_bob_synthetic"]
    assert bob["status"] == "ok", bob
    fitted = out / "photo_bob_synthetic" / "photo_bob_synthetic.project.json"
    project = load_project(fitted, require_files=True)  # mesh and photo found from the new place
    assert project.photo is not None
    data = json.loads((out / "photo_bob_synthetic" / "photo_bob_synthetic.fit.json").read_text())
    assert bob["silhouette_iou"] == pytest.approx(data["after"]["silhouette_iou"])
    assert bob["silhouette_iou_before"] == pytest.approx(data["before"]["silhouette_iou"])
    assert 1 <= bob["fit_evaluations"] == data["evaluations"] <= 2
    assert bob["fit_stopped"] in ("converged", "evaluations")
    assert (out / "photo_bob_synthetic" / THUMBNAIL_NAME).is_file()
    assert rows["short_straight"]["status"] == "failed"
    assert "photo" in rows["short_straight"]["error"]
    with pytest.raises(BatchError, match="--budget"):
        run([photo_projects], tmp_path / "o", kind="fit", budget_s=0)
    with pytest.raises(BatchError, match="--max-evaluations"):
        run([photo_projects], tmp_path / "o", kind="fit", max_evaluations=0)
    # the evaluation limit is one of the options a fit's outputs are up to date for
    marker = read_marker(out / "photo_bob_synthetic")
    assert marker["params"]["max_evaluations"] == 2


@pytest.mark.parametrize("kw, match", [
    ({"kind": "render"}, "unknown batch kind"),
    ({"workers": 0}, "--workers"),
    ({"formats": ["fbx"]}, "unknown export format 'fbx'"),
    ({"settings": {"strands": -3}}, "--strands"),
    ({"settings": {"colour": 1}}, "cannot override colour"),
])
def test_bad_options_refused_before_work(tmp_path, projects, kw, match):
    with pytest.raises(BatchError, match=match):
        run([projects], tmp_path / "o", **kw)
    assert not (tmp_path / "o" / "batch.json").exists()


def test_bad_output_and_lock(tmp_path, projects):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(BatchError, match="not a folder"):
        run([projects], f)
    with output_lock(tmp_path / "busy"):
        with pytest.raises(OutputLockedError, match="another photohair process"):
            run([projects], tmp_path / "busy")


@pytest.fixture(scope="module")
def photo_projects(tmp_path_factory) -> Path:
    """The small photo sample and a sketch project (which has no photo)."""
    folder = tmp_path_factory.mktemp("photo_projects")
    small_copy("photo_bob_synthetic", folder)
    small_copy("short_straight", folder)
    return folder


@pytest.fixture(scope="module")
def reported(photo_projects, tmp_path_factory):
    """``batch report`` of :func:`photo_projects`."""
    out = tmp_path_factory.mktemp("report_out") / "out"
    rows = run([photo_projects], out, kind="report", workers=2, as_frame=False)
    return out, {r["name"]: r for r in rows}


def test_report_batch_metrics_and_links(reported):
    out, rows = reported
    bob = rows["photo_bob_synthetic"]
    assert bob["status"] == "ok", bob
    data = json.loads((out / "photo_bob_synthetic" / "report.json").read_text())
    for k in ("silhouette_iou", "boundary_f_score", "orientation_deg", "colour_ciede2000",
              "chamfer_px", "ssim"):
        assert bob[k] == pytest.approx(data["metrics"][k])
    assert bob["guides"] == data["hairstyle"]["guides"] == 12
    assert 0 <= bob["guides_converged"] <= 12
    sketch = rows["short_straight"]
    assert sketch["status"] == "failed" and "no photo block" in sketch["error"]
    page = (out / "index.html").read_text()
    assert 'href="photo_bob_synthetic/report.html"' in page
    assert 'data-key="silhouette_iou"' in page
    import cv2

    thumb = cv2.imread(str(out / "photo_bob_synthetic" / THUMBNAIL_NAME))
    photo_h, photo_w = data["photo"]["height_px"], data["photo"]["width_px"]
    assert thumb.shape[0] == 160 and abs(thumb.shape[1] - 160 * photo_w / photo_h) <= 1


@pytest.mark.browser
def test_index_sorts_in_chromium(reported, tmp_path):
    """The index in a real browser: thumbnails decode, and the address sorts the table (the same
    function as a click on a header) numerically, descending, empty cells last."""
    from html.parser import HTMLParser

    out, _ = reported
    rows = _rows(out)

    class Dom(HTMLParser):
        def __init__(self):
            super().__init__()
            self.order, self.imgs, self.body = [], [], {}

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            if tag == "tr" and "class" in a:
                self.order.append(None)
            if tag == "td" and self.order and self.order[-1] is None:
                self.order[-1] = a.get("data-v")
            if tag == "img":
                self.imgs.append(a)
            if tag == "body":
                self.body = a

    for key, expect in (("wall_s", sorted(rows, key=lambda n: -rows[n]["wall_s"])),
                        ("name", sorted(rows, reverse=True)),
                        ("silhouette_iou", ["photo_bob_synthetic", "short_straight"])):  # empty last
        url = (out / "index.html").resolve().as_uri() + f"#sort={key}:desc"
        dom = page_dom(url, tmp_path / "profile", Dom())
        assert dom.body.get("data-sorted") == f"{key}:desc"
        assert dom.order == expect
        assert len(dom.imgs) == 1 and all(i.get("data-decoded") == "1" for i in dom.imgs)


def test_unconverged_build_fails_keeps_outputs_and_is_redone(tmp_path, monkeypatch):
    """photohair build's policy in a batch: too few converged guides = a failed project whose
    outputs are kept for inspection (marker ok = false) and which a re-run does again."""
    from photohair.batch.tasks import BatchTask, execute, up_to_date
    from photohair.io import build as build_mod

    project = small_copy("short_straight", tmp_path / "p")
    task = BatchTask(kind="build", project=str(project), name="short_straight",
                     out_dir=str(tmp_path / "out" / "short_straight"), formats=("hair",),
                     thumbnail=False)
    monkeypatch.setattr(build_mod, "convergence_verdict",
                        lambda summary, f: (False, "9 of 12 guides did not converge (the build failed)"))
    row = execute(task)
    assert row["status"] == "failed" and row["error_type"] == "NotConverged"
    assert "did not converge" in row["error"]
    marker = read_marker(task.out_dir)
    assert marker["ok"] is False and (Path(task.out_dir) / "hair.hair").is_file()
    assert up_to_date(task) is None
    monkeypatch.undo()
    row = execute(task)
    assert row["status"] == "ok" and not row["error"]
    assert up_to_date(task)["status"] == "ok"
