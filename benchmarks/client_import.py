"""Real clients, full size: build a sample at its own settings, import every export into Blender
(the bpy wheel in .venv-bpy) next to the head mesh file, read USD with pxr and Alembic with
alembic3d, and print one row per client and format: counts, frame check (strand roots to the
head mesh), colour, pass/fail; the Blender import time is the median of several runs.

Writes benchmarks/results/client_import.json.

Run: ``PYTHONPATH=. .venv/bin/python benchmarks/client_import.py [PROJECT] [--runs 3]``
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from photohair.cli import main as cli  # noqa: E402
from photohair.samples import sample_path  # noqa: E402

TOL_M = 1e-3


def _bpy(files, head, runs):
    py = Path(os.environ.get("PHOTOHAIR_BPY_PYTHON", ROOT / ".venv-bpy" / "bin" / "python"))
    results, times = None, {f.name: [] for f in files}
    for _ in range(runs):
        for f in files:
            t = time.perf_counter()
            r = subprocess.run([str(py), str(ROOT / "tests" / "io" / "bpy_import.py"), "--head",
                                str(head), str(f)], capture_output=True, text=True, timeout=900)
            times[f.name].append(time.perf_counter() - t)
            line = [l for l in r.stdout.splitlines() if l.startswith("PHOTOHAIR-BPY-RESULT ")]
            if not line:
                raise SystemExit(f"Blender failed on {f}:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
            data = json.loads(line[0].split(" ", 1)[1])
            results = results or {"blender": data["blender"], "files": {}}
            results["files"].update(data["files"])
    return results, {k: statistics.median(v) for k, v in times.items()}


def _usd_ref(path, prim):
    from pxr import Usd, UsdGeom
    stage = Usd.Stage.Open(str(path))
    c = UsdGeom.BasisCurves(stage.GetPrimAtPath(prim))
    pv = UsdGeom.PrimvarsAPI(c.GetPrim()).GetPrimvar("displayColor")
    return dict(curves=len(c.GetCurveVertexCountsAttr().Get()),
                points=len(c.GetPointsAttr().Get()),
                widths=np.array(c.GetWidthsAttr().Get()), winterp=c.GetWidthsInterpolation(),
                colour=np.array(pv.Get()), cinterp=pv.GetInterpolation())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("project", nargs="?", default=str(sample_path("long_wavy.project.json")))
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="photohair-clients-"))
    out = tmp / "out"
    t = time.perf_counter()
    assert cli(["build", a.project, "-o", str(out), "--formats", "usdc,abc,ply,obj", "-q"]) == 0
    build_s = time.perf_counter() - t
    summary = json.loads((out / "summary.json").read_text())
    head = Path(summary["frame"]["head_mesh"])
    files = [out / n for n in ("hair.usdc", "hair.abc", "hair.ply", "hair.obj")]
    bl, times = _bpy(files, head, a.runs)
    ref = _usd_ref(out / "hair.usdc", "/hair/strands")
    rows = []

    def row(client, fmt, obj, colour, ok_extra=True):
        counts = (f"{obj['curves']} curves / {obj['points']} points" if obj["type"] == "CURVES"
                  else f"{obj['vertices']} vertices / {obj['edges']} edges")
        frame = f"roots max {obj['root_dist_max'] * 1e3:.2f} mm, median " \
                f"{obj['root_dist_median'] * 1e3:.3f} mm"
        ok = obj["root_dist_max"] < TOL_M and ok_extra
        if obj["type"] == "CURVES":
            ok &= obj["curves"] == ref["curves"] and obj["points"] == ref["points"] and \
                obj["radius_finite"] and abs(obj["radius_max"] - ref["widths"].max() / 2) < 1e-9
        else:
            ok &= obj["vertices"] == ref["points"] and \
                obj["edges"] == ref["points"] - ref["curves"]
        rows.append(dict(client=client, format=fmt, counts=counts, frame=frame, colour=colour,
                         ok=bool(ok), import_s=times.get(fmt)))

    usd = {o["name"]: o for o in bl["files"]["hair.usdc"]["objects"]}["strands"]
    dc = usd["colours"].get("displayColor")
    row(f"Blender {bl['blender']}", "hair.usdc", usd,
        f"displayColor {dc['domain'].lower()} x{dc['count']}, mean matches" if dc else "none",
        bool(dc) and np.allclose(dc["mean"], ref["colour"].mean(0), rtol=1e-4))
    abc = max(bl["files"]["hair.abc"]["objects"], key=lambda o: o.get("curves", 0))
    row(f"Blender {bl['blender']}", "hair.abc", abc,
        "not read by Blender's Alembic importer (groom_color read back with alembic3d)")
    for fmt in ("hair.ply", "hair.obj"):
        objs = bl["files"][fmt]["objects"]
        o = next(o for o in objs if o["name"] in ("strands", "hair"))
        (name, c), = o["colours"].items()
        row(f"Blender {bl['blender']}", fmt, o, f"{name} point x{c['count']}")
    # pxr and alembic3d read-backs
    from pxr import Usd, UsdValidation
    stage = Usd.Stage.Open(str(out / "hair.usdc"))
    errs = UsdValidation.ValidationContext(
        UsdValidation.ValidationRegistry().GetOrLoadAllValidators()).Validate(stage)
    rows.append(dict(client="pxr (usd-core)", format="hair.usdc",
                     counts=f"{ref['curves']} curves / {ref['points']} points",
                     frame="see tests/io/test_frame.py",
                     colour=f"displayColor {ref['cinterp']} x{len(ref['colour'])}",
                     ok=not errs and ref["winterp"] in ("vertex", "constant"),
                     import_s=None, note=f"widths {ref['winterp']}, {len(errs)} validator errors"))
    from alembic3d import Abc, AbcGeom
    top = Abc.IArchive(str(out / "hair.abc")).getTop()
    cv = AbcGeom.ICurves(top.getChild("hair").getChild("strands"),
                         Abc.WrapExistingFlag.kWrapExisting)
    arb = cv.getSchema().getArbGeomParams()
    names = sorted(arb.getPropertyHeader(i).getName() for i in range(arb.getNumProperties()))
    col = AbcGeom.IC3fGeomParam(arb, "groom_color").getExpandedValue().getVals()
    rows.append(dict(client="alembic3d (Alembic 1.8.12)", format="hair.abc",
                     counts=f"{len(cv.getSchema().getValue().getCurvesNumVertices())} curves / "
                            f"{len(cv.getSchema().getValue().getPositions())} points",
                     frame="see tests/io/test_frame.py", colour=f"groom_color uniform x{len(col)}",
                     ok=len(col) == ref["curves"], import_s=None, note=", ".join(names)))
    load = os.getloadavg()
    print(f"\n{Path(a.project).name}: {summary['guides']} guides, {summary['strands']} strands, "
          f"build {build_s:.1f} s; load average {load[0]:.1f}")
    print("| client | format | counts | frame check | colour | Blender import (median) | "
          "result |\n|---|---|---|---|---|---|---|")
    for r in rows:
        t_s = f"{r['import_s']:.2f} s" if r.get("import_s") else ""
        print(f"| {r['client']} | {r['format']} | {r['counts']} | {r['frame']} | {r['colour']} "
              f"| {t_s} | {'pass' if r['ok'] else 'FAIL'} |")
    res = {"machine": platform.platform(), "python": platform.python_version(),
           "load_average": load, "project": Path(a.project).name, "build_s": build_s,
           "runs": a.runs, "rows": rows}
    (ROOT / "benchmarks" / "results" / "client_import.json").write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
