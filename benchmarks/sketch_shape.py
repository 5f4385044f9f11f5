"""Benchmark of the shape model (issue 11): does the solved strand look like the drawing?

For each stroke: the side view of the strand ``infer_strand`` solved (forward, from its natural
shape) against the stroke: chamfer / L (symmetric mean closest distance over the drawn length)
and the largest difference of curliness (1 - chord / arc) over the four quarters; for jittered
strokes against the clean line they were made from.  Also the stroke-to-strand time (median of
5 runs), the stiffness factor the shape needed and the parametric fit's residual, and the full
update of the long_wavy and curly samples in both strand models (median of 3).

Run: ``PYTHONPATH=. python benchmarks/sketch_shape.py``; prints a table and writes
benchmarks/results/sketch_shape.json.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from photohair.io import load_project  # noqa: E402
from photohair.sketch import infer_strand  # noqa: E402
from photohair.sketch.lift import chamfer_over_length, curliness_by_quarter, side_view  # noqa: E402
from photohair.style import build_hairstyle  # noqa: E402
from photohair.style.hairstyle import load_project_head, project_scalp  # noqa: E402
from tests.sketch.conftest import hand_jitter, projected_helix  # noqa: E402

S = np.linspace(0.0, 1.0, 700)
OUT = ROOT / "benchmarks" / "results" / "sketch_shape.json"


def free_strokes():
    """(name, drawn stroke, reference it should look like)."""
    out = []
    for amp, waves, length in ((0.008, 3, 0.25), (0.012, 4, 0.3), (0.006, 6, 0.2)):
        w = np.column_stack([amp * np.sin(2 * waves * np.pi * S), -length * S])
        out.append((f"wave {waves} x {2 * amp * 100:.1f} cm, {length * 100:.0f} cm", w, w))
    for r, c, h in ((0.01, 0.005, 10), (0.006, 0.003, 14), (0.015, 0.008, 8)):
        p = projected_helix(r, c, h)
        out.append((f"helix R {r * 1000:.0f} mm, {h} half turns", p, p))
    line = np.column_stack([0.04 * S ** 2, -0.25 * S])
    out.append(("straight, 1 mm wobble", hand_jitter(line, 1e-3, seed=3), line))
    white = line + np.random.default_rng(4).normal(0, 1e-3, line.shape)
    white[0] = line[0]
    out.append(("straight, 1 mm white jitter", white, line))
    out.append(("straight, 0.6 mm wobble", hand_jitter(line, 6e-4, seed=5), line))
    top = np.column_stack([0 * S[:350], -0.12 * S[:350] / S[349]])
    for r, c, h in ((0.008, 0.004, 8), (0.012, 0.006, 6)):
        p = np.vstack([top, projected_helix(r, c, h)[1:] + [0.0, -0.12]])
        out.append((f"curls in the lower half, R {r * 1000:.0f} mm", p, p))
    a = np.linspace(0, 2.5, 120)
    hook = np.vstack([np.column_stack([0 * S, -0.18 * S]),
                      np.column_stack([0.02 * (1 - np.cos(a)), -0.18 - 0.02 * np.sin(a)])[1:]])
    out.append(("tip hook", hook, hook))
    bow = np.column_stack([0.15 * S, 0.03 * np.sin(np.pi * S) - 0.05 * S ** 2])
    out.append(("swept sideways (free)", bow, bow))
    return out


def head_strokes(head):
    """Strokes on the bundled head: combed back over the top, the long_wavy sample's fringe."""
    v = head.mesh.vertices
    us = np.linspace(0.07, -0.095, 200)
    top = np.array([v[np.abs(v[:, 2] - u) < 0.008, 1].max() for u in us])  # the silhouette
    back = np.column_stack([us, top + 0.008])
    back[:8, 1] = top[:8] - np.linspace(0.012, 0.0, 8)  # the root on the scalp
    fringe = load_project(ROOT / "samples" / "long_wavy.project.json").strand_strokes[1].points
    return [("combed back over the head", back), ("fringe swept forward (head)", fringe)]


def measure(name, stroke, ref, runs=5, infer=infer_strand):
    times, inf = [], None
    for _ in range(runs):
        t = time.perf_counter()
        inf = infer(stroke)
        times.append(time.perf_counter() - t)
    rep = inf.report
    uv = side_view(inf.dense_points_m)
    uv = uv - uv[0] + ref[0]
    length = float(np.sum(np.linalg.norm(np.diff(ref, axis=0), axis=1)))
    return {"stroke": name, "chamfer_over_L": chamfer_over_length(uv, ref, length),
            "curliness_diff": float(np.abs(curliness_by_quarter(uv)
                                           - curliness_by_quarter(ref)).max()),
            "time_ms": 1e3 * statistics.median(times), "elements": rep.elements,
            "stiffness_factor": rep.stiffness_factor, "stable": rep.stable,
            "converged": rep.solver_converged, "parametric_residual": rep.parametric_residual,
            "kappa0_per_m": inf.params.curvature_per_m, "straight": rep.straight}


def full_updates(runs=3):
    rows = []
    for name in ("long_wavy", "curly"):
        for model in ("shape", "paper"):
            project = load_project(ROOT / "samples" / f"{name}.project.json").with_settings(
                strand_model=model)
            build_hairstyle(project)  # warm caches (head, scalp, compiled kernels)
            ts, hs = [], None
            for _ in range(runs):
                t = time.perf_counter()
                hs = build_hairstyle(project)
                ts.append(time.perf_counter() - t)
            rows.append({"sample": name, "model": model, "total_s": statistics.median(ts),
                         **{k: round(float(v), 3) for k, v in hs.timings.items()}})
    return rows


def main() -> None:
    load = os.getloadavg()[0]
    infer_strand(free_strokes()[0][1])  # warm-up (numba cache load)
    rows = [measure(n, s, r) for n, s, r in free_strokes()]
    project = load_project(ROOT / "samples" / "long_wavy.project.json")
    head = load_project_head(project)
    scalp = project_scalp(head, project.hairline.points)
    for name, stroke in head_strokes(head):
        rows.append(measure(name, stroke, stroke, runs=3,
                            infer=lambda p: _example_inference(head, scalp, p)))
    updates = full_updates()
    print(f"load average {load:.1f}")
    print(f"{'stroke':38s} {'chamfer/L':>9s} {'dcurl':>6s} {'ms':>6s} {'N':>4s} "
          f"{'E x':>6s} {'resid':>6s}")
    for r in rows:
        print(f"{r['stroke']:38s} {r['chamfer_over_L']:9.4f} {r['curliness_diff']:6.3f} "
              f"{r['time_ms']:6.1f} {r['elements']:4d} {r['stiffness_factor']:6.1f} "
              f"{r['parametric_residual']:6.2f}")
    ch = [r["chamfer_over_L"] for r in rows]
    tm = [r["time_ms"] for r in rows[:len(free_strokes())]]
    summary = {"median_chamfer_over_L": statistics.median(ch), "max_chamfer_over_L": max(ch),
               "max_curliness_diff": max(r["curliness_diff"] for r in rows),
               "median_stroke_to_strand_ms": statistics.median(tm)}
    print(summary)
    for u in updates:
        print(f"full update {u['sample']:10s} {u['model']:6s} {u['total_s']:.2f} s  "
              f"(examples {u['examples_s']:.2f}, solve {u['solve_s']:.2f}, "
              f"cut {u['cut_s']:.2f}, strands {u['strands_s']:.2f})")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"machine": platform.platform(), "load_average": load,
                               "strokes": rows, "summary": summary, "full_update": updates},
                              indent=1))
    print(OUT)


def _example_inference(head, scalp, points):
    """infer_strand on the head as solve_example runs it (root on the scalp, hull obstacle)."""
    from photohair.style.examples import head_obstacle, locate_root
    root, normal, _ = locate_root(head, scalp, points)
    return infer_strand(points, root_direction=None, root_m=root,
                        obstacles=(head_obstacle(head, 0.005),))


if __name__ == "__main__":
    main()
