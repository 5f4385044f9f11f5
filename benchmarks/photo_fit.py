"""Acceptance benchmark of issue 12: trace, ``propose``, ``fit``, and measure against the photo.

Evaluation set: the four synthetic side views with exact hair masks (tests/data/synthetic_side_views:
bob01, long01, short01, ponytail01; CC0) and the bundled photo sample photo_long_wavy (flickr_acani_08,
CC BY 2.0; no exact mask: measured against the stroke-seeded mask, as the report does).  Each synthetic
view is traced here by eye with a hairline and 3-4 strand strokes (at most 8 strokes; the volume stroke,
the cuts and the face sphere come from ``propose``), registered with its rasteriser's exact camera.

For each project: the traced project is measured ("before"), then ``propose`` and ``fit`` (default
budget 60 s) run, and the fitted file is measured ("after"), each at the project's own settings
(100 guides, 3000 strands) with a coverage-true, colour-calibrated render: IoU, boundary F at 2 px on
the closed silhouettes, orientation (structure tensor), CIEDE2000, and the time of propose + fit.
``propose`` and ``fit`` see only the stroke-seeded mask (what a user has); the scores use the exact mask.

Run: ``python benchmarks/photo_fit.py [--budget 60] [--only bob01,...]``; writes
benchmarks/results/photo_fit.json and docs/img/photo_fit_<name>.png (before | after overlays).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from photohair.head import default_head, scalp_from_hairline  # noqa: E402
from photohair.io import PhotoBlock, Project, Stroke, load_project, save_project  # noqa: E402
from photohair.photo import Registration, load_photo, snap_stroke  # noqa: E402

VIEWS = ROOT / "tests" / "data" / "synthetic_side_views"
HEAD_MESH = ROOT / "samples" / "heads" / "makehuman" / "makehuman_head_m.obj"
SETTINGS = {"guides": 100, "strands": 3000}

# traced by eye over each 512x512 view (pixels; face on the left), roots first
TRACES = {
    "bob01": {
        "hairline": [(92, 152), (130, 172), (170, 215), (200, 270), (225, 330), (270, 370), (330, 392)],
        "strand": [
            [(215, 52), (150, 80), (100, 130), (70, 200), (55, 270), (50, 320)],
            [(265, 70), (250, 150), (235, 240), (225, 320), (215, 385)],
            [(315, 70), (340, 160), (352, 260), (350, 350), (345, 405)],
            [(360, 80), (425, 130), (455, 210), (462, 290), (430, 370), (390, 418)],
        ],
    },
    "long01": {
        "hairline": [(198, 35), (205, 80), (212, 120), (225, 155), (248, 168), (268, 170)],
        "strand": [
            [(235, 18), (285, 30), (312, 90), (324, 200), (326, 340), (322, 480)],
            [(215, 25), (262, 45), (298, 120), (316, 250), (318, 420)],
            [(270, 60), (300, 100), (318, 170), (322, 300), (320, 460)],
        ],
    },
    "short01": {
        "hairline": [(118, 100), (160, 140), (200, 170), (210, 230), (215, 270), (260, 240), (300, 240),
                     (310, 300), (320, 350), (380, 365)],
        "strand": [
            [(200, 60), (160, 70), (120, 95)],
            [(260, 45), (330, 60), (400, 100), (430, 140)],
            [(380, 150), (420, 220), (432, 300), (425, 355)],
            [(250, 120), (275, 190), (295, 232)],
        ],
    },
    "ponytail01": {
        "hairline": [(128, 92), (160, 120), (190, 160), (215, 170), (250, 175), (270, 220), (290, 255),
                     (320, 262)],
        "strand": [
            [(170, 40), (250, 30), (320, 70), (345, 100)],
            [(230, 20), (300, 50), (340, 95), (360, 200), (370, 350), (380, 460)],
            [(270, 150), (310, 120), (340, 100)],
        ],
    },
}


def _registration(meta: dict) -> Registration:
    """The rasteriser's camera (tests/data/synthetic_side_views/SOURCES.md), mirrored."""
    a, b = meta["world_min"]
    p, res = meta["pixels_per_metre"], meta["res"]
    ty, tz = -0.719265, -0.064455  # the bundled head's centring translation (landmarks.json)
    return Registration(p, 0.0, (-p * (a - tz) - 0.5, res - 0.5 - (-ty - b) * p), True)


def _root_helper():
    spec = importlib.util.spec_from_file_location("mpp", ROOT / "samples" / "photo_projects" / "make_photo_projects.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod._root_on_scalp


def traced_project(name: str, folder: Path) -> tuple[Path, np.ndarray]:
    meta = json.loads((VIEWS / f"{name}_side_meta.json").read_text())
    reg = _registration(meta)
    photo_path = VIEWS / f"{name}_side_rgb.png"
    photo = load_photo(photo_path)
    head = default_head()
    root_on_scalp = _root_helper()
    strokes, scalp = [], None
    tr = TRACES[name]
    for kind, items in (("hairline", [tr["hairline"]]), ("strand", tr["strand"])):
        for raw in items:
            raw = np.asarray(raw, np.float64)
            snapped = reg.to_side_view(snap_stroke(photo, raw, kind, mode="quality"))
            if kind == "hairline":
                scalp = scalp_from_hairline(head, snapped)
            else:
                snapped = root_on_scalp(head, scalp, snapped, name)
            strokes.append(Stroke(kind, snapped, raw_points=reg.to_side_view(raw)))
    project = Project(str(HEAD_MESH), tuple(strokes),
                      photo=PhotoBlock(str(photo_path), registration=reg.to_dict())).with_settings(**SETTINGS)
    path = folder / f"{name}.project.json"
    save_project(project, path)
    mask = cv2.imread(str(VIEWS / f"{name}_side_hairmask.png"), cv2.IMREAD_GRAYSCALE) > 127
    return path, mask


def measure(project_path: Path, truth=None) -> tuple[dict, np.ndarray]:
    """The report's numbers for a project: coverage-true, calibrated render vs the photo."""
    from photohair.style import build_hairstyle
    from photohair.validate.calibrate import calibrate_colour
    from photohair.validate.compare import compare_to_photo, render_for_photo
    from photohair.validate.metrics import _median_lab
    from photohair.validate.photo_project import load_photo_context

    ctx = load_photo_context(project_path)
    mask = ctx.mask if truth is None else truth
    hs = build_hairstyle(ctx.project, head=ctx.head)
    w, h = ctx.size
    cal = calibrate_colour(lambda c: render_for_photo(hs, ctx.head, ctx.registration, w, h, colour=c),
                           _median_lab(ctx.photo.rgb, mask), ctx.colour)
    cmp = compare_to_photo(ctx.photo, ctx.registration, cal.render,
                           [s.points for s in ctx.project.strand_strokes], [], photo_mask=mask)
    m = cmp.metrics()
    return ({k: m[k] for k in ("silhouette_iou", "boundary_f_score", "orientation_deg", "colour_ciede2000")},
            cmp.render_mask)


def run_one(name: str, folder: Path, budget_s: float) -> dict:
    from photohair.validate.fit import fit_project, write_fit
    from photohair.validate.photo_project import propose_project
    from photohair.validate.report import mask_difference_image

    if name == "photo_long_wavy":
        path, truth = ROOT / "samples" / "photo_long_wavy.project.json", None
    else:
        path, truth = traced_project(name, folder)
    n_traced = len(load_project(path).strokes)
    before, before_mask = measure(path, truth)
    t0 = time.perf_counter()
    proposed, proposal = propose_project(path)
    t_prop = time.perf_counter() - t0
    ppath = folder / f"{name}.proposed.project.json"
    save_project(proposed, ppath)
    res = fit_project(ppath, budget_s=budget_s)
    fpath = folder / f"{name}.fitted.project.json"
    write_fit(res, ppath, fpath, source_path=ppath)
    t_total = time.perf_counter() - t0
    after, after_mask = measure(fpath, truth)
    photo = load_photo(load_project(path).photo.image)
    ref = truth if truth is not None else measure_mask(path)
    a = mask_difference_image(photo.rgb, ref, before_mask)
    b = mask_difference_image(photo.rgb, ref, after_mask)
    img = np.hstack([a, np.full((a.shape[0], 8, 3), 255, np.uint8), b])
    cv2.imwrite(str(ROOT / "docs" / "img" / f"photo_fit_{name}.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    return {"name": name, "strokes_traced": n_traced, "before": before, "after": after,
            "propose_s": t_prop, "fit_s": res.elapsed_s, "total_s": t_total, "evaluations": res.evaluations,
            "stopped": res.stopped, "fit_parameters": res.parameters, "proposal": proposal.to_dict()}


def measure_mask(path):
    from photohair.validate.photo_project import load_photo_context

    return load_photo_context(path).mask


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=60.0)
    ap.add_argument("--only", default="bob01,long01,short01,ponytail01,photo_long_wavy")
    args = ap.parse_args(argv)
    rows = []
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as d:
        for name in args.only.split(","):
            r = run_one(name, Path(d), args.budget)
            rows.append(r)
            b, a = r["before"], r["after"]
            print(f"{name:16s} IoU {b['silhouette_iou']:.3f} -> {a['silhouette_iou']:.3f} | F@2px "
                  f"{b['boundary_f_score']:.3f} -> {a['boundary_f_score']:.3f} | orient {b['orientation_deg']:.1f} -> "
                  f"{a['orientation_deg']:.1f} | dE {b['colour_ciede2000']:.2f} -> {a['colour_ciede2000']:.2f} | "
                  f"propose+fit {r['total_s']:.0f} s ({r['evaluations']} evals)", flush=True)
    out = {"benchmark": "photo_fit", "budget_s": args.budget, "load_avg_1min_start": load,
           "load_avg_1min_end": os.getloadavg()[0], "settings": SETTINGS, "rows": rows}
    (ROOT / "benchmarks" / "results").mkdir(exist_ok=True)
    (ROOT / "benchmarks" / "results" / "photo_fit.json").write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
