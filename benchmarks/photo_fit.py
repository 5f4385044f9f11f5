"""Acceptance benchmark of issue 12: trace, ``propose``, ``fit``, and measure against the photo.

Evaluation set: the four synthetic side views with exact hair masks (tests/data/synthetic_side_views:
bob01, long01, short01, ponytail01; CC0) and the bundled photo sample photo_long_wavy (flickr_acani_08,
CC BY 2.0; no exact mask: scored against the independent reference annotation
tests/data/photo_hair_annotations/flickr_acani_08_hair_reference.png, drawn by eye, its boundary
uncertain by about 5-10 px where dark hair meets her black sweater, so read its boundary F with that;
its own stroke-seeded mask, what the report and the fit see, is a secondary column ``vs_seeded_mask``:
it moves with every change of the segmentation and is what the fit optimises).  Each synthetic
view is traced by eye with a hairline and 3-4 strand strokes (ponytail01: a hairline, one strand over
the scalp, the tie where the hair gathers and three strokes along its tail, as a user would draw a
ponytail; at most 8 strokes plus the tie; the volume stroke, the cuts and the face sphere come from
``propose``), registered with its rasteriser's exact camera.

For each project: the traced project is measured ("before"), then ``propose`` and ``fit`` (default
budget 60 s; the traced project given as the fit's second start, ``traced``: the fit starts from the
better of the two by its objective and the row says which, ``start``) run, and the fitted file is
measured ("after"), each at the project's own settings
(100 guides, 3000 strands) with a coverage-true, colour-calibrated render: IoU, boundary F at 2 px on
the closed silhouettes, orientation (structure tensor), CIEDE2000, and the time of propose + fit.
``propose`` and ``fit`` see only the stroke-seeded mask (what a user has); the scores use the exact mask
(or the annotation).

A project with a body (photohair.head.body) also says what the body hides in the render (``body_hides_px``:
the pixels of the same render without the body as an occluder that it takes away, split into those the
reference shows as hair and the others).

Each row also says where the photo's outline is missed after the fit (``outline``:
:func:`photohair.validate.metrics.outline_offsets`: the share within 2 px, the shares where the
render reaches beyond it or falls short by 2-6 px and by more, and the median offset of the parts
within 6 px: a systematic offset).

Run: ``python benchmarks/photo_fit.py [--budget 60] [--only bob01,...]``; writes
benchmarks/results/photo_fit.json, docs/img/photo_fit_<name>.png (before | after overlays) and
docs/img/photo_fit_outline_<name>.png (before | after outlines: photo's green where the render's
is within 2 px, red where not; render's cyan / blue).
"""

from __future__ import annotations

import argparse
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

from photohair.head import default_head  # noqa: E402
from photohair.io import PhotoBlock, Project, load_project, save_project  # noqa: E402
from photohair.photo import load_photo  # noqa: E402
from photohair.samples.photo_projects import make_photo_projects as mpp  # noqa: E402

VIEWS = ROOT / "tests" / "data" / "synthetic_side_views"
HEAD_MESH = ROOT / "samples" / "heads" / "makehuman" / "makehuman_head_m.obj"
SETTINGS = {"guides": 100, "strands": 3000}

# traced by eye over each 512x512 view (pixels; face on the left), roots first; bob01 is the bundled
# photo_bob_synthetic's trace (the same view) without its volume stroke
TRACES = {
    "bob01": {k: mpp.TRACES["photo_bob_synthetic"][k] for k in ("hairline", "strand")},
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
}
#: ponytail01 is traced as the bundled photo_ponytail_synthetic (the same view): a hairline, one
#: strand combed back over the scalp, the tie (issue 16) where the hair gathers, and three strokes
#: along its tail: 5 strokes and the tie.
TIED = {"ponytail01": "photo_ponytail_synthetic.project.json"}
#: The bundled photo projects: (project, the reference hair mask it is scored against, relative
#: to the repository, and what that reference is).
BUNDLED = {
    "photo_bob_synthetic": ("photo_bob_synthetic.project.json", "samples/photos/synthetic_bob01_side_hairmask.png",
                            "exact"),
    "photo_ponytail_synthetic": ("photo_ponytail_synthetic.project.json",
                                 "samples/photos/synthetic_ponytail01_side_hairmask.png", "exact"),
    "photo_long_wavy": ("photo_long_wavy.project.json",
                        "tests/data/photo_hair_annotations/flickr_acani_08_hair_reference.png",
                        "annotation (by eye, independent of the segmentation; boundary uncertain by 5-10 px)"),
}


def traced_project(name: str, folder: Path) -> tuple[Path, np.ndarray]:
    """A synthetic view traced (hairline and strand strokes, snapped), registered with its
    rasteriser's exact camera; and its exact hair mask."""
    meta = json.loads((VIEWS / f"{name}_side_meta.json").read_text())
    reg = mpp.side_view_registration(meta["world_min"], meta["pixels_per_metre"], meta["res"])
    photo_path = VIEWS / f"{name}_side_rgb.png"
    if name in TIED:  # the bundled project's strokes, traced and snapped over the same view
        strokes = tuple(s for s in load_project(ROOT / "samples" / TIED[name]).strokes if s.kind != "volume")
    else:
        strokes = mpp.traced_strokes(TRACES[name], load_photo(photo_path), reg, default_head(), name)
    project = Project(str(HEAD_MESH), strokes,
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
                           [s.points for s in ctx.project.strand_strokes], [], photo_mask=mask, head=ctx.head,
                           body=hs.body)
    m = cmp.metrics()
    numbers = {k: m[k] for k in ("silhouette_iou", "boundary_f_score", "orientation_deg", "colour_ciede2000")}
    if hs.body is not None:  # what the body hides: the same hair rendered without it as an occluder
        import dataclasses

        bare = render_for_photo(dataclasses.replace(hs, body=None), ctx.head, ctx.registration, w, h,
                                colour=ctx.colour).hair_mask
        hidden = bare & ~cmp.render_mask
        numbers["body_hides_px"] = {"reference_hair": int((hidden & mask).sum()),
                                    "not_hair": int((hidden & ~mask).sum())}
    return numbers, cmp.render_mask


def run_one(name: str, folder: Path, budget_s: float) -> dict:
    from photohair.validate.fit import fit_project, write_fit
    from photohair.validate.photo_project import propose_project
    from photohair.validate.metrics import outline_offsets
    from photohair.validate.photo_project import load_photo_context
    from photohair.validate.report import mask_difference_image
    from photohair.validate.report_images import outline_agreement_image

    if name in BUNDLED:
        proj, mask, reference = BUNDLED[name]
        path = ROOT / "samples" / proj
        truth = cv2.imread(str(ROOT / mask), cv2.IMREAD_GRAYSCALE) > 127
    else:
        path, truth = traced_project(name, folder)
        reference = "exact"
    n_traced = len(load_project(path).strokes)
    before, before_mask = measure(path, truth)
    t0 = time.perf_counter()
    proposed, proposal = propose_project(path)
    t_prop = time.perf_counter() - t0
    ppath = folder / f"{name}.proposed.project.json"
    save_project(proposed, ppath)
    # propose + fit within the budget; the traced project is the fit's second start
    res = fit_project(ppath, budget_s=budget_s - t_prop, traced=path)
    fpath = folder / f"{name}.fitted.project.json"
    write_fit(res, ppath, fpath, source_path=ppath)
    t_total = time.perf_counter() - t0
    after, after_mask = measure(fpath, truth)
    photo = load_photo(load_project(path).photo.image)
    ref = truth
    a = mask_difference_image(photo.rgb, ref, before_mask)
    b = mask_difference_image(photo.rgb, ref, after_mask)
    img = np.hstack([a, np.full((a.shape[0], 8, 3), 255, np.uint8), b])
    cv2.imwrite(str(ROOT / "docs" / "img" / f"photo_fit_{name}.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    # where the 2 px outline matches hold and fail (before | after), and by how much
    a, b = (outline_agreement_image(photo.rgb, ref, m, scale=1) for m in (before_mask, after_mask))
    ys, xs = np.nonzero(ref | before_mask | after_mask)  # the hair's box (a large photo's outlines stay 1 px)
    y0, y1, x0, x1 = max(ys.min() - 10, 0), ys.max() + 11, max(xs.min() - 10, 0), xs.max() + 11
    a, b = a[y0:y1, x0:x1], b[y0:y1, x0:x1]
    img = np.hstack([a, np.full((a.shape[0], 8, 3), 255, np.uint8), b])
    cv2.imwrite(str(ROOT / "docs" / "img" / f"photo_fit_outline_{name}.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    outline = {k: outline_offsets(m, ref).to_dict() for k, m in (("before", before_mask), ("after", after_mask))}
    seeded = {}
    if reference != "exact":  # the secondary column: the stroke-seeded mask the fit optimised
        from photohair.validate.metrics import boundary_f_score, silhouette_iou

        mask = load_photo_context(path).mask
        seeded = {k: {"silhouette_iou": silhouette_iou(mask, m),
                      "boundary_f_score": boundary_f_score(m, mask, tolerance_px=2.0).f_score}
                  for k, m in (("before", before_mask), ("after", after_mask), ("reference", ref))}
    return {"name": name, "reference": reference, "strokes_traced": n_traced, "before": before, "after": after,
            "propose_s": t_prop, "fit_s": res.elapsed_s, "total_s": t_total, "evaluations": res.evaluations,
            "stopped": res.stopped, "start": res.start,
            "start_candidates": res.before["candidates"], "fit_parameters": res.parameters,
            "proposal": proposal.to_dict(), "outline": outline, "vs_seeded_mask": seeded}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=60.0)
    ap.add_argument("--only", default="bob01,long01,short01,ponytail01,photo_bob_synthetic,photo_ponytail_synthetic,"
                                      "photo_long_wavy")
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
                  f"propose+fit {r['total_s']:.0f} s ({r['evaluations']} evals, from the {r['start']} start)",
                  flush=True)
            if r["vs_seeded_mask"]:
                v = r["vs_seeded_mask"]
                print(f"{'':16s} scored vs the {r['reference']}; vs its own seeded mask (what the fit sees): IoU "
                      f"{v['before']['silhouette_iou']:.3f} -> {v['after']['silhouette_iou']:.3f} | F@2px "
                      f"{v['before']['boundary_f_score']:.3f} -> {v['after']['boundary_f_score']:.3f} | the reference "
                      f"vs the seeded mask: IoU {v['reference']['silhouette_iou']:.3f}, F "
                      f"{v['reference']['boundary_f_score']:.3f}", flush=True)
            if "body_hides_px" in a:
                bh = a["body_hides_px"]
                print(f"{'':16s} the body hides (after): {bh['reference_hair']} px the reference shows as hair, "
                      f"{bh['not_hair']} px it does not", flush=True)
            o = r["outline"]["after"]
            print(f"{'':16s} photo outline after: within 2 px {o['within']:.2f}, render beyond by 2-6 px "
                  f"{o['beyond_near']:.2f} / > 6 px {o['beyond_far']:.2f}, short by 2-6 px {o['short_near']:.2f} / "
                  f"> 6 px {o['short_far']:.2f}; median offset of the near parts {o['median_near_px']:+.1f} px",
                  flush=True)
    out = {"benchmark": "photo_fit", "budget_s": args.budget, "load_avg_1min_start": load,
           "load_avg_1min_end": os.getloadavg()[0], "settings": SETTINGS, "rows": rows}
    (ROOT / "benchmarks" / "results").mkdir(exist_ok=True)
    (ROOT / "benchmarks" / "results" / "photo_fit.json").write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
