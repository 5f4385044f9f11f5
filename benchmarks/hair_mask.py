"""Benchmark of the stroke-seeded hair mask (issue 12): colour only, colour and texture without
the face's skin, and both steps with it (the default).

Cases: the four synthetic side views (exact masks; 6 straight strokes inside the hair, the
tests' stroke maker), the synthetic lock of dark strands over a near-black sweater (exact mask;
ribbed and flat, 3 seeds), and the four annotated photos (tests/data/photo_hair_annotations:
references made by eye, NOT exact; the strokes in each annotation), each photo also with each of
its strokes left out in turn (a mask must not hang on one stroke: the photo rows' "mean" is over
all these stroke sets).  Scores: IoU and boundary F at 2 px (closed silhouettes) against the
reference, and the time of one mask (median of ``--runs``, all strokes).

Run: ``PYTHONPATH=. python benchmarks/hair_mask.py [--runs 3]``; prints a table and writes
benchmarks/results/hair_mask.json and docs/img/hair_mask_photos.png (the default masks on the
photos: magenta taken but not in the annotation, cyan missed, yellow outline, red strokes).  Say the load (``uptime``) with the times.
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

PHOTOS = ("flickr_acani_08", "flickr_acani_20", "skimage_astronaut", "wikimedia_usnavy_sailor_exam_head")
MODES = (("colour", dict(texture=False)), ("no_skin", dict(skin=False)), ("default", {}))


def cases():
    for s in STYLES:
        rgb = cv2.cvtColor(cv2.imread(str(DATA / f"{s}_side_rgb.png")), cv2.COLOR_BGR2RGB)
        truth = cv2.imread(str(DATA / f"{s}_side_hairmask.png"), cv2.IMREAD_GRAYSCALE) > 127
        yield s, "exact", rgb, truth, [strokes_inside(truth, 6, seed=0)]
    for ribbed in (True, False):
        for seed in range(3):
            img, truth, st = hair_over_cloth_image(ribbed=ribbed, seed=seed)
            yield f"lock over {'ribbed' if ribbed else 'flat'} sweater s{seed}", "exact", img, truth, [st]
    for name in PHOTOS:
        rgb, ref, st = _photo_case(name)
        yield name, "annotation", rgb, ref, [st] + [st[:i] + st[i + 1:] for i in range(len(st))]


def overlay(rgb, m, ref, strokes, height=480):
    o = rgb.astype(np.float64)
    o[m & ~ref] = 0.5 * o[m & ~ref] + [127, 0, 127]
    o[ref & ~m] = 0.5 * o[ref & ~m] + [0, 127, 127]
    o = np.ascontiguousarray(o.astype(np.uint8))
    cs, _ = cv2.findContours(m.astype(np.uint8), cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(o, cs, -1, (255, 255, 0), 1)
    for s in strokes:
        cv2.polylines(o, [np.round(s).astype(np.int32)], False, (255, 0, 0), 2)
    f = height / o.shape[0]
    return cv2.resize(o, (int(round(o.shape[1] * f)), height), interpolation=cv2.INTER_AREA)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args(argv)
    rows, pictures = [], []
    load0 = os.getloadavg()[0]
    print(f"load average {load0:.1f}")
    head = " | ".join(f"{k + ' IoU':>14s} {'F':>5s} {'s':>5s}" for k, _ in MODES)
    print(f"{'case':34s} {'ref':10s} {head}   (photos: all strokes; mean over leave-one-out sets)")
    for name, kind, rgb, ref, stroke_sets in cases():
        row = {"case": name, "reference": kind, "stroke_sets": len(stroke_sets)}
        for key, kw in MODES:
            ts, scores = [], []
            for k, st in enumerate(stroke_sets):
                for _ in range(max(args.runs, 1) if k == 0 else 1):
                    t = time.perf_counter()
                    m = hair_mask(rgb, st, **kw)
                    if k == 0:
                        ts.append(time.perf_counter() - t)
                scores.append((silhouette_iou(m, ref), boundary_f_score(m, ref, tolerance_px=2.0).f_score))
                if k == 0 and key == "default" and kind == "annotation":
                    pictures.append(overlay(rgb, m, ref, st))
            sc = np.array(scores)
            row[key] = {"iou": float(sc[0, 0]), "boundary_f": float(sc[0, 1]), "time_s": float(np.median(ts)),
                        "iou_mean_over_stroke_sets": float(sc[:, 0].mean()),
                        "boundary_f_mean_over_stroke_sets": float(sc[:, 1].mean()),
                        "iou_min_over_stroke_sets": float(sc[:, 0].min())}
        rows.append(row)
        cells = []
        for key, _ in MODES:
            r = row[key]
            iou = f"{r['iou']:.3f}" + (f" ({r['iou_mean_over_stroke_sets']:.3f})" if len(stroke_sets) > 1 else "")
            cells.append(f"{iou:>14s} {r['boundary_f']:5.2f} {r['time_s']:5.2f}")
        print(f"{name:34s} {kind:10s} " + " | ".join(cells), flush=True)
    load1 = os.getloadavg()[0]
    print(f"load average {load1:.1f}")
    out = {"rows": rows, "runs": args.runs, "load_average": [load0, load1], "machine": platform.platform(),
           "python": platform.python_version()}
    (ROOT / "benchmarks" / "results" / "hair_mask.json").write_text(json.dumps(out, indent=1))
    cv2.imwrite(str(ROOT / "docs" / "img" / "hair_mask_photos.png"), cv2.cvtColor(np.hstack(pictures), cv2.COLOR_RGB2BGR))
    return 0


if __name__ == "__main__":
    sys.exit(main())
