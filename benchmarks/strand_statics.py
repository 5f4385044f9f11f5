"""Benchmark: static solve of one curly strand and of 200 strands batched (issue 2).

Prints a table (median of repeated runs, after a warm-up that compiles/loads the kernel)
and writes benchmarks/results/strand_statics.json.  Run: python benchmarks/strand_statics.py
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from photohair.strand import StrandParams, solve_statics


def _time(fn, repeats):
    fn()  # warm-up (numba cache load, thread pool start)
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), float(np.min(ts)), out


def main() -> dict:
    rng = np.random.default_rng(0)
    curly = StrandParams(0.30, 50.0, 0.1)
    one = dict(params=curly, roots=[[0, 0, 0]], directions=[[0, 0.3, 0.95]])
    # 200 strands as on a head: 30 cm curly hair with +-20 % variation, roots spread over a
    # hemisphere with the clamp along the outward normal
    S = 200
    ps = [StrandParams(0.30 * rng.uniform(0.8, 1.2), 50.0 * rng.uniform(0.8, 1.2),
                       0.1 * rng.uniform(0.5, 1.5)) for _ in range(S)]
    dirs = rng.normal(size=(S, 3))
    dirs[:, 1] = np.abs(dirs[:, 1])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    roots = 0.09 * dirs
    rows = []
    load_before = os.getloadavg()[0]
    for label, kwargs, reps in [
        ("1 strand, 30 cm curly", one, 30),
        ("1 strand, no stability check", dict(one, check_stability=False), 30),
        ("200 strands batched", dict(params=ps, roots=roots, directions=dirs), 7),
        ("200 strands, no stability check",
         dict(params=ps, roots=roots, directions=dirs, check_stability=False), 7),
    ]:
        med, best, res = _time(lambda kw=kwargs: solve_statics(**kw), reps)
        rows.append({"case": label, "median_s": med, "min_s": best,
                     "elements": int(res.points.shape[1] - 1),
                     "converged": int(res.converged.sum()), "strands": int(res.converged.size),
                     "median_iterations": float(np.median(res.iterations))})
    load = (load_before, os.getloadavg()[0])
    print(f"load average (1 min) {load[0]:.1f} before, {load[1]:.1f} after; "
          f"nice {os.nice(0)}")
    print(f"{'case':36s} {'median':>10s} {'min':>10s} {'elem':>5s} {'conv':>8s} {'iters':>6s}")
    for r in rows:
        print(f"{r['case']:36s} {r['median_s'] * 1e3:8.2f}ms {r['min_s'] * 1e3:8.2f}ms "
              f"{r['elements']:5d} {r['converged']:4d}/{r['strands']:<3d} "
              f"{r['median_iterations']:6.0f}")
    out = {"benchmark": "strand_statics", "machine": platform.machine(),
           "python": platform.python_version(), "load_average_1min": list(load),
           "nice": os.nice(0), "rows": rows}
    path = Path(__file__).resolve().parent / "results" / "strand_statics.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
