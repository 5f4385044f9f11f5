"""Benchmark of ``photohair batch`` (issue 15): 24 projects, serial CLI loop vs warm workers vs Dask.

The projects are the bundled samples with their seeds varied (full settings: 100-200 guides,
3000-10000 render strands): for ``build`` the five samples x 5 seeds (the first 24), for
``report`` the two photo samples x 12 seeds.  Each mode writes into a fresh folder:

* ``cli``    -- a serial loop of ``photohair build|report P -o OUT/NAME`` processes (a cold start
               each: Python, numpy/scipy/OpenCV, numba kernels from cache, EGL, the head);
* ``w1``     -- ``photohair.batch.run(..., workers=1)`` (one warm worker process);
* ``w2``     -- ``workers=2``;
* ``dask2``  -- a ``distributed.LocalCluster`` of 2 worker processes x 1 thread started here and
               passed by address, as a remote scheduler would be (its start-up is timed apart).

Per-project overhead: for the CLI, the process's wall time minus the work it reports (build +
export seconds of summary.json, the report's total); for the warm workers, a task's wall time
minus the same work (thumbnail, marker, fsync, table).  The machine is shared: the load average
is recorded before and after each mode.

Run: ``PYTHONPATH=. python benchmarks/batch.py [--runs N] [--kinds build,report]
[--modes cli,w1,w2,dask2]``; prints a table, writes benchmarks/results/batch.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from photohair.io import load_project, save_project  # noqa: E402

SAMPLES = next(p for p in (ROOT / "photohair" / "samples", ROOT / "samples") if p.is_dir())
BUILD_SAMPLES = ["curly", "long_wavy", "short_straight", "photo_bob_synthetic", "photo_long_wavy"]
REPORT_SAMPLES = ["photo_bob_synthetic", "photo_long_wavy"]
N_PROJECTS = 24
FORMATS = "usdc,hair,ply,obj"


def make_projects(kind: str, folder: Path, n: int = N_PROJECTS, small: bool = False) -> list[Path]:
    """``n`` projects: the samples with their seeds varied (``small``: 12 guides, 200 strands,
    to check this script quickly)."""
    names = BUILD_SAMPLES if kind == "build" else REPORT_SAMPLES
    folder.mkdir(parents=True, exist_ok=True)
    paths, k = [], 0
    while len(paths) < n:
        for name in names:
            if len(paths) == n:
                break
            p = load_project(SAMPLES / f"{name}.project.json")
            seed = p.settings.seed + 100 + k
            p = p.with_settings(seed=seed, **({"guides": 12, "strands": 200} if small else {}))
            paths.append(save_project(p, folder / f"{name}_s{seed}.project.json"))
        k += 1
    return paths


def load() -> float:
    return os.getloadavg()[0]


def work_s(kind: str, folder: Path) -> float:
    """The seconds of real work a project's outputs report (build + export, or the report)."""
    if kind == "build":
        t = json.loads((folder / "summary.json").read_text())["timings_s"]
        return float(t["total_s"] + t.get("export_s", 0.0))
    return float(json.loads((folder / "report.json").read_text())["timings_s"]["total"])


def run_cli(kind: str, paths, out: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYOPENGL_PLATFORM="egl")
    per, over = [], []
    t0 = time.perf_counter()
    for p in paths:
        name = p.name.removesuffix(".project.json")
        args = [sys.executable, "-m", "photohair.cli", kind, str(p), "-o", str(out / name), "--quiet"]
        if kind == "build":
            args += ["--formats", FORMATS]
        t = time.perf_counter()
        r = subprocess.run(args, env=env, capture_output=True, text=True)
        dt = time.perf_counter() - t
        if r.returncode != 0:
            raise RuntimeError(f"{' '.join(args)} failed: {r.stderr[-800:]}")
        per.append(dt)
        over.append(dt - work_s(kind, out / name))
    return {"wall_s": time.perf_counter() - t0, "per_project_s": float(np.median(per)),
            "overhead_s": float(np.median(over))}


def run_batch(kind: str, paths, out: Path, **kw) -> dict:
    from photohair.batch import run

    t0 = time.perf_counter()
    rows = run(paths, out, kind=kind, formats=FORMATS.split(","), as_frame=False, **kw)
    wall = time.perf_counter() - t0
    bad = [r for r in rows if r["status"] != "ok"]
    if bad:
        raise RuntimeError(f"{len(bad)} projects failed: {bad[0].get('error')}")
    over = [r["wall_s"] - work_s(kind, Path(r["output"])) for r in rows]
    # the workers' start-up: from the batch's start to the first finished project, minus its task
    return {"wall_s": wall, "per_project_s": float(np.median([r["wall_s"] for r in rows])),
            "overhead_s": float(np.median(over))}


def main() -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--kinds", default="build,report")
    ap.add_argument("--modes", default="cli,w1,w2,dask2")
    ap.add_argument("--projects", type=int, default=N_PROJECTS)
    ap.add_argument("--small", action="store_true", help="tiny projects: check the script only")
    args = ap.parse_args()
    kinds, modes = args.kinds.split(","), args.modes.split(",")
    res = {"machine": platform.platform(), "python": platform.python_version(),
           "cores": os.cpu_count(), "runs": args.runs, "projects": args.projects,
           "small": args.small,
           "formats": FORMATS, "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
           "kinds": {}}
    tmp = Path(tempfile.mkdtemp(prefix="photohair-batch-bench-"))
    cluster = None
    try:
        if "dask2" in modes:
            import distributed

            t = time.perf_counter()
            cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                               dashboard_address=None, silence_logs=40)
            res["dask_cluster_start_s"] = time.perf_counter() - t
        for kind in kinds:
            paths = make_projects(kind, tmp / f"projects_{kind}", args.projects, args.small)
            entry = {}
            for mode in modes:
                runs = []
                for i in range(args.runs):
                    out = tmp / f"out_{kind}_{mode}_{i}"
                    before = load()
                    if mode == "cli":
                        r = run_cli(kind, paths, out)
                    elif mode == "w1":
                        r = run_batch(kind, paths, out, workers=1)
                    elif mode == "w2":
                        r = run_batch(kind, paths, out, workers=2)
                    else:
                        r = run_batch(kind, paths, out, scheduler=cluster.scheduler_address)
                    r.update(load_before=before, load_after=load())
                    runs.append(r)
                    shutil.rmtree(out, ignore_errors=True)
                    print(f"{kind} {mode} run {i}: {r['wall_s']:.1f} s (load {before:.2f} -> "
                          f"{r['load_after']:.2f})", flush=True)
                entry[mode] = {"wall_s": float(np.median([r["wall_s"] for r in runs])),
                               "per_project_s": float(np.median([r["per_project_s"] for r in runs])),
                               "overhead_s": float(np.median([r["overhead_s"] for r in runs])),
                               "runs": runs}
            if "cli" in entry:
                for mode, e in entry.items():
                    e["speedup_vs_cli"] = entry["cli"]["wall_s"] / e["wall_s"]
            res["kinds"][kind] = entry
    finally:
        if cluster is not None:
            cluster.close()
        shutil.rmtree(tmp, ignore_errors=True)
    res["finished_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())

    print(f"\nphotohair batch, {args.projects} projects, median of {args.runs} run(s), "
          f"{os.cpu_count()} cores")
    print(f"{'kind':<8}{'mode':<8}{'wall s':>9}{'s/project':>11}{'overhead s':>12}"
          f"{'x CLI loop':>12}{'load':>14}")
    for kind, entry in res["kinds"].items():
        for mode, e in entry.items():
            lb = np.median([r["load_before"] for r in e["runs"]])
            la = np.median([r["load_after"] for r in e["runs"]])
            print(f"{kind:<8}{mode:<8}{e['wall_s']:>9.1f}{e['per_project_s']:>11.2f}"
                  f"{e['overhead_s']:>12.2f}{e.get('speedup_vs_cli', float('nan')):>12.2f}"
                  f"{lb:>7.2f}->{la:<5.2f}")
    if "dask_cluster_start_s" in res:
        print(f"Dask LocalCluster start: {res['dask_cluster_start_s']:.1f} s (not in its wall time)")
    out = ROOT / "benchmarks" / "results" / ("batch_small.json" if args.small else "batch.json")
    out.write_text(json.dumps(res, indent=1))
    print(f"wrote {out}")
    return res


if __name__ == "__main__":
    main()
