"""Benchmark: write 10,000 strands x 32 vertices (+ 200 guides) in each export format (Alembic
when the photohair[alembic] extra is installed).

Also times project save/load of a project with many stroke points.  Prints a table (median of
several runs) and writes benchmarks/results/io_exports.json.

Run: ``cd /work/main && . .venv/bin/activate && PYTHONPATH=. python benchmarks/io_exports.py``
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from photohair.io import (
    Project, Settings, Stroke, export_hair, load_project, read_hair_file, save_project,
)


def _strands(S: int, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0, 2 * np.pi, S)
    roots = np.stack([0.09 * np.cos(theta), 1.65 + 0.05 * rng.random(S),
                      0.09 * np.sin(theta)], axis=1)
    t = np.linspace(0, 1, n)
    curl = np.stack([0.01 * np.cos(20 * t), -0.3 * t, 0.01 * np.sin(20 * t)], axis=1)
    return roots[:, None, :] + curl[None]


def _median_time(fn, runs: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def main(runs: int = 5) -> dict:
    S, n = 10_000, 32
    strands = _strands(S, n)
    guides = _strands(200, n, seed=1)
    widths = np.broadcast_to(np.linspace(8e-5, 2e-5, n), (S, n))   # tapered, per vertex
    colours = np.random.default_rng(3).uniform(0.1, 0.4, (S, 3))   # one colour per strand
    rows = []
    from photohair.io.alembic import alembic_available
    exts = (".usdc", ".usda", ".hair", ".ply", ".obj") + ((".abc",) if alembic_available() else ())
    with tempfile.TemporaryDirectory() as d:
        for ext in exts:
            path = Path(d) / f"hair{ext}"

            def write():
                export_hair(path, strands, guides=guides, widths_m=widths, colours=colours)
            write()  # warm-up (imports pxr/plyfile once)
            med, times = _median_time(write, runs)
            size = sum(p.stat().st_size for p in Path(d).glob(f"hair*{ext}"))
            rows.append({"case": f"export {ext}", "median_s": med, "runs_s": times,
                         "bytes": size})
        hair = Path(d) / "hair.hair"
        med, times = _median_time(lambda: read_hair_file(hair), runs)
        rows.append({"case": "read .hair", "median_s": med, "runs_s": times,
                     "bytes": hair.stat().st_size})

        # a project with 20 strokes of 500 points each (a heavily snapped photo project)
        rng = np.random.default_rng(2)
        strokes = tuple(Stroke("strand", rng.normal(size=(500, 2)),
                               raw_points=rng.normal(size=(500, 2))) for _ in range(20))
        project = Project("head.obj", strokes, settings=Settings(guides=300))
        ppath = Path(d) / "p.project.json"
        med, times = _median_time(lambda: save_project(project, ppath), runs)
        rows.append({"case": "save_project (20 x 2 x 500 pts)", "median_s": med,
                     "runs_s": times, "bytes": ppath.stat().st_size})
        med, times = _median_time(lambda: load_project(ppath), runs)
        rows.append({"case": "load_project (20 x 2 x 500 pts)", "median_s": med,
                     "runs_s": times, "bytes": ppath.stat().st_size})

    load = os.getloadavg()[0]
    print(f"io exports: {S} strands x {n} vertices + 200 guides, median of {runs} runs, "
          f"load average {load:.1f}")
    print(f"{'case':36s} {'median (s)':>11s} {'size (MB)':>10s}")
    for r in rows:
        print(f"{r['case']:36s} {r['median_s']:11.3f} {r['bytes'] / 1e6:10.2f}")
    result = {"benchmark": "io_exports", "strands": S, "vertices_per_strand": n, "guides": 200,
              "runs": runs, "python": sys.version.split()[0], "machine": platform.machine(),
              "cpus": os.cpu_count(), "load_average": load, "rows": rows}
    out = Path(__file__).parent / "results" / "io_exports.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return result


if __name__ == "__main__":
    main()
