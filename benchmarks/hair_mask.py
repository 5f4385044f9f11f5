"""Benchmark of the stroke-seeded hair mask (issue 12): colour only against colour and texture.

Cases: the four synthetic side views (exact masks; 6 straight strokes inside the hair, the
tests' stroke maker), the synthetic lock of dark strands over a near-black sweater (exact mask;
ribbed and flat, 3 seeds), and the two annotated photos (tests/data/photo_hair_annotations:
references made by eye, NOT exact; flickr_acani_08 with photo_long_wavy's strokes,
flickr_acani_20 with the strokes in its annotation).  Scores: IoU and boundary F at 2 px
(closed silhouettes) against the reference, and the time of one mask (median of ``--runs``).

Run: ``PYTHONPATH=. python benchmarks/hair_mask.py [--runs 3]``; prints a table and writes
benchmarks/results/hair_mask.json.  Say the load (``uptime``) with the times.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "photo"))

from conftest import DATA, STYLES, strokes_inside  # noqa: E402
from test_hair_mask import _photo_case  # noqa: E402

from photohair.photo import hair_mask  # noqa: E402
from photohair.photo.synthetic import hair_over_cloth_image  # noqa: E402
from photohair.validate.metrics import boundary_f_score, silhouette_iou  # noqa: E402


def cases():
    for s in STYLES:
        rgb = cv2.cvtColor(cv2.imread(str(DATA / f"{s}_side_rgb.png")), cv2.COLOR_BGR2RGB)
        truth = cv2.imread(str(DATA / f"{s}_side_hairmask.png"), cv2.IMREAD_GRAYSCALE) > 127
        yield s, "exact", rgb, truth, strokes_inside(truth, 6, seed=0)
    for ribbed in (True, False):
        for seed in range(3):
            img, truth, st = hair_over_cloth_image(ribbed=ribbed, seed=seed)
            yield f"lock over {'ribbed' if ribbed else 'flat'} sweater s{seed}", "exact", img, truth, st
    for name in ("flickr_acani_08", "flickr_acani_20"):
        rgb, ref, st = _photo_case(name)
        yield name, "annotation", rgb, ref, st


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args(argv)
    rows = []
    load0 = os.getloadavg()[0]
    print(f"load average {load0:.1f}")
    print(f"{'case':34s} {'ref':10s} {'colour IoU':>10s} {'F':>6s} {'s':>6s} | {'texture IoU':>11s} {'F':>6s} {'s':>6s}")
    for name, kind, rgb, ref, st in cases():
        row = {"case": name, "reference": kind}
        for key, tex in (("colour", False), ("texture", True)):
            ts = []
            for _ in range(max(args.runs, 1)):
                t = time.perf_counter()
                m = hair_mask(rgb, st, texture=tex)
                ts.append(time.perf_counter() - t)
            row[key] = {"iou": silhouette_iou(m, ref), "boundary_f": boundary_f_score(m, ref, tolerance_px=2.0).f_score,
                        "time_s": float(np.median(ts))}
        rows.append(row)
        c, t = row["colour"], row["texture"]
        print(f"{name:34s} {kind:10s} {c['iou']:10.3f} {c['boundary_f']:6.3f} {c['time_s']:6.2f} | "
              f"{t['iou']:11.3f} {t['boundary_f']:6.3f} {t['time_s']:6.2f}", flush=True)
    load1 = os.getloadavg()[0]
    print(f"load average {load1:.1f}")
    out = {"rows": rows, "runs": args.runs, "load_average": [load0, load1], "machine": platform.platform(),
           "python": platform.python_version()}
    (ROOT / "benchmarks" / "results" / "hair_mask.json").write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
