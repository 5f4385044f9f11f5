"""App responsiveness (issue 7): stroke release -> its strand ready, and frame rate during an update.

1. Latency: the controller of the app (worker processes, the real library) on the demo project;
   a strand stroke is "released" (``Controller.add_stroke``, which is what the canvas calls on
   mouse-up) and the time until its solved strand is in the state (applied by ``poll``, as the
   frame loop does) is measured for several strokes.  Target < 0.2 s.  The same with worker
   threads for comparison.
2. Frame rate: the real window under Xvfb (software OpenGL) with the demo project; frame times
   while idle and while a full update runs (worker processes vs worker threads).  Target 30+ fps.

Prints a table and writes benchmarks/results/app_latency.json.  Run:
``PYTHONPATH=. python benchmarks/app_latency.py [--strokes 10] [--no-ui]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "tests" / "app" / "data" / "demo.project.json"


def _stroke(root_uv, length_m, n=60, wiggle_m=0.0):
    v = np.linspace(0.0, length_m, n)
    u = root_uv[0] - 0.3 * v + wiggle_m * np.sin(v / length_m * 6 * np.pi)
    return np.stack([u, root_uv[1] - v], axis=1)


def latency(processes: bool, strokes: int) -> dict:
    from photohair.app.controller import Controller
    c = Controller(config_folder=tempfile.mkdtemp(), processes=processes)
    try:
        c.open(DEMO)
        t = time.perf_counter()
        assert c.wait_idle(300), "the demo project's examples did not solve"
        warm = time.perf_counter() - t
        c.set_mode("strand")
        out, solve = [], []
        rng = np.random.default_rng(0)
        for i in range(strokes):
            root = (0.03 + 0.002 * (i % 2), 0.113)     # alternate: each replaces the last
            pts = _stroke(root, float(rng.uniform(0.15, 0.35)), 60, float(rng.uniform(0, 0.012)))
            t0 = time.perf_counter()
            sid = c.add_stroke(pts)
            while sid not in c.state.examples:
                if c.state.errors and c.state.errors[-1].time_s > time.time() - 5:
                    raise RuntimeError(c.state.errors[-1].message)
                c.poll()
                time.sleep(0.001)
            out.append(time.perf_counter() - t0)
            solve.append(c.state.examples[sid].solve_s)
        return {"workers": "processes" if processes else "threads", "strokes": strokes,
                "open_and_first_examples_s": warm,
                "median_s": float(np.median(out)), "p90_s": float(np.percentile(out, 90)),
                "max_s": float(np.max(out)), "median_solve_s": float(np.median(solve)),
                "all_s": out}
    finally:
        c.shutdown()


def _ui_child(processes: bool) -> None:
    """Run in a subprocess on the virtual display: print frame-time statistics as JSON."""
    from photohair.app.controller import Controller
    from photohair.app.ui import build_ui, run
    os.environ["PHOTOHAIR_CONFIG_DIR"] = tempfile.mkdtemp()
    c = Controller(processes=processes)
    c.open(DEMO)
    ui = build_ui(c)
    rec = {"idle": [], "update": []}
    phase = {"name": "warm", "t": time.perf_counter(), "last": None}

    def on_frame(ui, n):
        now = time.perf_counter()
        dt = None if phase["last"] is None else now - phase["last"]
        phase["last"] = now
        name = phase["name"]
        if name == "warm":
            if len(c.state.examples) == 3 and not c.busy and ui.result.future is None:
                phase.update(name="idle", t=now)
        elif name == "idle":
            rec["idle"].append(dt)
            if now - phase["t"] > 4.0:
                c.update_all()
                phase.update(name="update", t=now)
        elif name == "update":
            rec["update"].append(dt)
            if c.state.hairstyle_current or c.state.progress is None:
                rec["update_s"] = now - phase["t"]
                rec["hairstyle"] = c.state.hairstyle_current
                ui.quit_requested = True
        if now - phase["t"] > 400:
            ui.quit_requested = True

    run(ui, on_frame=on_frame)
    out = {}
    for k in ("idle", "update"):
        ft = np.asarray(rec[k], float)
        out[k] = {"frames": int(len(ft)), "median_fps": float(1 / np.median(ft)) if len(ft) else 0,
                  "p95_frame_s": float(np.percentile(ft, 95)) if len(ft) else 0,
                  "max_frame_s": float(ft.max()) if len(ft) else 0}
    out["update_s"] = rec.get("update_s")
    out["hairstyle_current"] = rec.get("hairstyle")
    out["errors"] = [e.message for e in c.state.errors]
    out["status"] = c.state.status
    print("RESULT " + json.dumps(out), flush=True)


def frame_rate(processes: bool) -> dict:
    from photohair.app.xvfb import VirtualDisplay
    with VirtualDisplay() as d:
        env = d.env()
        env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
        r = subprocess.run([sys.executable, __file__, "--ui-child",
                            "processes" if processes else "threads"], env=env,
                           capture_output=True, text=True, timeout=900)
    for line in r.stdout.splitlines():
        if line.startswith("RESULT "):
            res = json.loads(line[7:])
            res["workers"] = "processes" if processes else "threads"
            return res
    raise RuntimeError(f"UI run failed:\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}")


def _median_run(runs: list) -> dict:
    """The run with the median update frame rate."""
    order = sorted(runs, key=lambda r: r["update"]["median_fps"])
    return order[len(order) // 2]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--strokes", type=int, default=10)
    ap.add_argument("--no-ui", action="store_true")
    ap.add_argument("--runs", type=int, default=2, help="UI runs per worker kind (median)")
    ap.add_argument("--ui-child", choices=["processes", "threads"])
    args = ap.parse_args()
    if args.ui_child:
        _ui_child(args.ui_child == "processes")
        return
    res = {"machine": f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at start",
           "latency": [latency(True, args.strokes), latency(False, args.strokes)]}
    print("stroke release -> strand ready (target < 0.2 s)")
    print(f"{'workers':>10} {'median s':>9} {'p90 s':>7} {'max s':>7} {'solve s':>8}")
    for r in res["latency"]:
        print(f"{r['workers']:>10} {r['median_s']:9.3f} {r['p90_s']:7.3f} {r['max_s']:7.3f} "
              f"{r['median_solve_s']:8.3f}")
    if not args.no_ui:
        runs = {True: [], False: []}
        for _ in range(args.runs):
            for procs in (True, False):
                runs[procs].append(frame_rate(procs))
        res["frame_rate_runs"] = runs[True] + runs[False]
        res["frame_rate"] = [_median_run(runs[True]), _median_run(runs[False])]
        print("\nframes under Xvfb (software GL), demo project, 60 guides / 1500 strands")
        print(f"{'workers':>10} {'idle fps':>9} {'update fps':>11} {'p95 frame s':>12} "
              f"{'worst s':>8} {'update s':>9}")
        for r in res["frame_rate"]:
            print(f"{r['workers']:>10} {r['idle']['median_fps']:9.1f} "
                  f"{r['update']['median_fps']:11.1f} {r['update']['p95_frame_s']:12.3f} "
                  f"{r['update']['max_frame_s']:8.2f} {r['update_s'] or float('nan'):9.1f}")
    res["load_average_end"] = os.getloadavg()[0]
    out = ROOT / "benchmarks" / "results" / "app_latency.json"
    out.write_text(json.dumps(res, indent=1))
    print(f"\nwrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
