"""Benchmark: a full update of each sketch sample (issues 4, 11): 200 guides solved with
collisions, 10,000 render strands, in both strand models, median of repeated runs, split by
stage.

A full update is ``build_hairstyle(project)`` with the sample's own settings: the examples'
inference included (nothing is memoised between runs but the loaded head and the scalp, as in
the app).  Prints a table and writes benchmarks/results/full_head.json.
Run: python benchmarks/full_head.py [repeats]
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from photohair.io import load_project
from photohair.style import build_hairstyle

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
NAMES = ("short_straight", "long_wavy", "curly")
MODELS = ("shape", "paper")


def main(repeats: int = 3) -> dict:
    rows = []
    load_before = os.getloadavg()
    for name in NAMES:
        for model in MODELS:
            project = load_project(SAMPLES / f"{name}.project.json").with_settings(
                strand_model=model)
            build_hairstyle(project.with_settings(guides=20, strands=10))  # warm-up: caches, JIT
            runs = []
            for _ in range(repeats):
                t = time.perf_counter()
                hs = build_hairstyle(project)
                runs.append((time.perf_counter() - t, hs.timings))
            total = float(np.median([r[0] for r in runs]))
            stages = {k: float(np.median([r[1][k] for r in runs])) for k in runs[0][1]}
            rows.append({"sample": name, "model": model, "guides": len(hs.guide_params),
                         "strands": len(hs.strands_m),
                         "converged": int(hs.guide_converged.sum()),
                         "stable": int(hs.guide_stable.sum()), "cut": int(hs.cut.sum()),
                         "median_total_s": total, "stages_s": stages})
    print(f"load average before {load_before[0]:.1f}, after {os.getloadavg()[0]:.1f}")
    print(f"{'sample':16s} {'model':6s} {'total':>7s} {'solve':>7s} {'cut':>6s} "
          f"{'scalp+roots':>11s} {'examples':>8s} {'params':>7s} {'strands':>7s} {'conv':>8s} "
          f"{'stable':>8s}")
    for r in rows:
        st = r["stages_s"]
        print(f"{r['sample']:16s} {r['model']:6s} {r['median_total_s']:6.2f}s "
              f"{st['solve_s']:6.2f}s {st['cut_s']:5.2f}s {st['scalp_roots_s']:10.2f}s "
              f"{st['examples_s']:7.2f}s {st['parameters_s']:6.2f}s {st['strands_s']:6.2f}s "
              f"{r['converged']:4d}/{r['guides']} {r['stable']:4d}/{r['guides']}")
    out = {"benchmark": "full_head", "machine": platform.machine(), "cpus": os.cpu_count(),
           "load_average_before": load_before, "load_average": os.getloadavg(),
           "repeats": repeats, "rows": rows}
    path = Path(__file__).resolve().parent / "results" / "full_head.json"
    path.write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
