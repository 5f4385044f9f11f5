"""Benchmark of the guides on the head (issue 11, quality): do they hold the drawn shapes?

On the long_wavy sample (60 guides), both strand models:
* each example's side view against its stroke (chamfer / drawn length), and in the shape model
  against its target (the stroke lifted to 3-D and laid on its hull);
* each guide against the shape it was given (shape model: the examples' shapes blended at its
  root, laid on its hull; the chain of those curvatures from the guide's clamp): mean distance
  at the same arc length / L, uncut guides;
* total turning per metre of the guides against that of their targets (frizz shows as more);
* curliness (1 - chord / arc, side view) per quarter of the length: drawn strokes, guides;
and on the photo_bob_synthetic sample cut by a slanted line (80 guides): how far short of the
cut line the cut guides end (median, mm); and on long_wavy and curly at their own 200 guides
(shape model), the waves and the protruding guides (issue 11, quality): 3-D curliness per
quarter of the uncut guides against the examples on the head blended with the guides'
weights, and how many guides' smoothed paths (above the hairline's lowest point) stand more
than N mm farther off the head than any example does, or more than N mm off their hulls.

Run: ``PYTHONPATH=. python benchmarks/guides_on_head.py``; prints a table and writes
benchmarks/results/guides_on_head.json.
"""

from __future__ import annotations

import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import photohair.style.shape_model as shape_model  # noqa: E402
from photohair.io import Stroke, load_project  # noqa: E402
from photohair.sketch.lift import chamfer_over_length, curliness_by_quarter  # noqa: E402
from photohair.strand.shape import chain  # noqa: E402
from photohair.style import build_hairstyle  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "guides_on_head.json"
CUT_LINE = ((0.16, -0.075), (-0.25, -0.115))  # tests/style/test_cuts_hold.py


def _turning_per_m(p):
    t = np.diff(p, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    arc = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    return float(np.arccos(np.clip(np.sum(t[1:] * t[:-1], axis=1), -1, 1)).sum()) / arc


def _target(params, root, direction, q, curl):
    n = len(q)
    d3 = direction / np.linalg.norm(direction)
    d1 = curl - (curl @ d3) * d3
    d1 /= np.linalg.norm(d1)
    return chain(q, params.length_m / n, np.stack([d1, np.cross(d3, d1), d3], axis=1), root)[0]


def long_wavy(model: str) -> dict:
    calls = []
    real = shape_model.inverse_rest_curvatures

    def spy(params, roots, dirs, q, curls, **kw):  # the shapes the guides are given (the
        # first batch; later ones are the cut guides')
        if not calls:
            calls.extend(zip(params, np.array(roots), np.array(dirs), np.array(q),
                             np.array(curls)))
        return real(params, roots, dirs, q, curls, **kw)

    shape_model.inverse_rest_curvatures = spy
    try:
        project = load_project(ROOT / "samples" / "long_wavy.project.json").with_settings(
            guides=60, strands=100, strand_model=model)
        hs = build_hairstyle(project)
    finally:
        shape_model.inverse_rest_curvatures = real
    out = {"model": model, "examples": []}
    for st, ex in zip(project.strand_strokes, hs.examples):
        L = ex.report.drawn_length_m
        out["examples"].append({
            "stroke": st.id,
            "vs_stroke": chamfer_over_length(ex.points_m[:, [2, 1]], st.points, L),
            "vs_target": getattr(ex.report, "shape_error", None),
            "stiffness_factor": getattr(ex.report, "stiffness_factor", None)})
    G = len(hs.guides_m)
    if model == "shape":
        err, turn_t = [], []
        for g in range(G):
            if hs.cut[g]:
                continue
            X = _target(*calls[g])
            sol = hs.guides_m[g]
            s = np.r_[0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
            s2 = np.r_[0, np.cumsum(np.linalg.norm(np.diff(sol, axis=0), axis=1))]
            Xs = np.stack([np.interp(s2, s, X[:, a]) for a in range(3)], axis=1)
            err.append(np.mean(np.linalg.norm(Xs - sol, axis=1)) / calls[g][0].length_m)
            turn_t.append(_turning_per_m(X))
        out["guide_vs_target"] = {"median": float(np.median(err)), "p90": float(
            np.percentile(err, 90)), "max": float(np.max(err)), "uncut_guides": len(err)}
        out["target_turning_per_m"] = float(np.median(turn_t))
    out["guide_turning_per_m"] = float(np.median([_turning_per_m(g) for g in hs.guides_m]))
    out["curliness_drawn"] = np.median([curliness_by_quarter(st.points)
                                        for st in project.strand_strokes], axis=0).tolist()
    out["curliness_guides"] = np.median([curliness_by_quarter(g[:, [2, 1]])
                                         for g in hs.guides_m], axis=0).tolist()
    out["guides_converged"] = float(hs.guide_converged.mean())
    out["guides_stable"] = float(hs.guide_stable.mean())
    return out


def bob_cut(model: str) -> dict:
    project = load_project(ROOT / "samples" / "photo_bob_synthetic.project.json").with_settings(
        guides=80, strands=200, strand_model=model)
    project = project.with_stroke(Stroke("cut", np.linspace(*CUT_LINE, 12), id="cut-jaw"))
    hs = build_hairstyle(project)
    a, b = (np.asarray(c, float) for c in CUT_LINE)
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([-t[1], t[0]])
    n = -n if n[1] > 0 else n
    past = ((hs.guides_m[hs.cut][..., [2, 1]] - a) @ n).max(axis=1)
    return {"model": model, "cut_guides": int(hs.cut.sum()),
            "median_short_of_line_mm": float(-1e3 * np.median(past))}


def waves_and_protrusion(name: str) -> dict:
    from scipy.ndimage import gaussian_filter1d

    from photohair.style.interpolate import interpolation_weights
    from photohair.style.strands import resample_polylines

    project = load_project(ROOT / "samples" / f"{name}.project.json").with_settings(
        strands=200)
    hs = build_hairstyle(project)
    ex = resample_polylines([e.points_m for e in hs.examples],
                            np.full(len(hs.examples), 1e9), 64)
    W = interpolation_weights(np.array([e.root_m for e in hs.examples])[:, [2, 1]],
                              hs.roots.positions_m[:, [2, 1]])
    uncut = ~hs.cut
    want = np.median(W[uncut] @ np.array([curliness_by_quarter(e) for e in ex]), axis=0)
    got = np.median([curliness_by_quarter(g) for g in hs.guides_m[uncut]], axis=0)
    field = hs.head.distance_field
    path = gaussian_filter1d(hs.guides_m, sigma=3, axis=1, mode="nearest")
    d = field.sample(path.reshape(-1, 3)).reshape(path.shape[:2])
    d = np.where(path[..., 1] > hs.scalp.contour_m[:, 1].min(), d, -1.0)
    highest = max(float(field.sample(e.points_m).max()) for e in hs.examples)
    off_hull = (d - hs.hull_offsets_m[:, None]).max(axis=1)
    return {"sample": name, "guides": int(len(hs.guides_m)), "uncut": int(uncut.sum()),
            "curliness_3d_examples": want.tolist(), "curliness_3d_guides": got.tolist(),
            "highest_example_mm": 1e3 * highest,
            "beyond_examples": {f"{n}mm": int((d.max(axis=1) > highest + n / 1e3).sum())
                                for n in (0, 10, 20)},
            "off_hull": {f"{n}mm": int((off_hull > n / 1e3).sum()) for n in (20, 30, 50)}}


def main() -> None:
    load = os.getloadavg()[0]
    rows = [long_wavy(m) for m in ("shape", "paper")]
    cuts = [bob_cut(m) for m in ("shape", "paper")]
    waves = [waves_and_protrusion(n) for n in ("long_wavy", "curly")]
    print(f"load average {load:.1f}")
    for r in rows:
        ex = ", ".join(f"{e['vs_stroke']:.4f}" for e in r["examples"])
        med = np.median([e["vs_stroke"] for e in r["examples"]])
        print(f"{r['model']:6s} examples vs stroke: {ex} (median {med:.4f})")
        if "guide_vs_target" in r:
            gv = r["guide_vs_target"]
            tgt = ", ".join(f"{e['vs_target']:.4f}" for e in r["examples"])
            print(f"       examples vs target: {tgt}")
            print(f"       guides vs their shapes: median {gv['median']:.4f} p90 {gv['p90']:.4f} "
                  f"max {gv['max']:.4f} ({gv['uncut_guides']} uncut); turning "
                  f"{r['guide_turning_per_m']:.1f} rad/m (targets {r['target_turning_per_m']:.1f})")
        else:
            print(f"       guide turning {r['guide_turning_per_m']:.1f} rad/m")
        print(f"       curliness per quarter: drawn "
              f"{np.round(r['curliness_drawn'], 3).tolist()} guides "
              f"{np.round(r['curliness_guides'], 3).tolist()}; converged "
              f"{r['guides_converged']:.2f} stable {r['guides_stable']:.2f}")
    for c in cuts:
        print(f"{c['model']:6s} bob cut: {c['cut_guides']} guides cut, median "
              f"{c['median_short_of_line_mm']:.1f} mm short of the line")
    for w in waves:
        print(f"{w['sample']:9s} ({w['guides']} guides, {w['uncut']} uncut) 3-D curliness per "
              f"quarter: examples blended {np.round(w['curliness_3d_examples'], 3).tolist()} "
              f"guides {np.round(w['curliness_3d_guides'], 3).tolist()}; guides farther off "
              f"the head than any example ({w['highest_example_mm']:.0f} mm) by 0/10/20 mm: "
              f"{'/'.join(str(v) for v in w['beyond_examples'].values())}; off their hulls by "
              f"20/30/50 mm: {'/'.join(str(v) for v in w['off_hull'].values())}")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"machine": platform.platform(), "load_average": load,
                               "long_wavy": rows, "bob_cut": cuts, "waves": waves}, indent=1))
    print(OUT)


if __name__ == "__main__":
    main()
