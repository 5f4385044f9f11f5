"""Real clients read the exports right (issue 13 item 6).

* **Blender** (the ``bpy`` wheel, Blender 5 as a Python module, in its own venv ``.venv-bpy``
  because it needs numpy < 2; ``scripts/setup-bpy.sh`` creates it and ``scripts/test.sh`` runs
  that) imports the USD, Alembic, PLY and OBJ files of a built sample next to the head mesh file
  it was built on; ``tests/io/bpy_import.py`` reports counts, radii, colours and how far the
  strand roots are from the head Blender imported.  Skipped, with the reason, when no bpy venv.
* **pxr**: attribute interpolations against the element counts, and USD's validators.
* **Alembic** (``alembic3d``, the ``photohair[alembic]`` extra): the groom schema read back.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.io.conftest import HEAD_FILE, SAMPLE

ROOT = Path(__file__).resolve().parents[2]
BPY_SCRIPT = Path(__file__).with_name("bpy_import.py")
ROOT_TOL_M = 1e-3


def _vertex_widths(ref):
    """The reference widths once per vertex (a constant width repeated)."""
    w = ref["widths"]
    return np.broadcast_to(w, (int(ref["counts"].sum()),)) if len(w) == 1 else w


def _usd(path, prim):
    from pxr import Usd, UsdGeom
    stage = Usd.Stage.Open(str(path))
    c = UsdGeom.BasisCurves(stage.GetPrimAtPath(prim))
    pv = UsdGeom.PrimvarsAPI(c.GetPrim()).GetPrimvar("displayColor")
    return dict(stage=stage, c=c, points=np.array(c.GetPointsAttr().Get()),
                counts=np.array(c.GetCurveVertexCountsAttr().Get()),
                widths=np.array(c.GetWidthsAttr().Get()), winterp=c.GetWidthsInterpolation(),
                colour=np.array(pv.Get()), cinterp=pv.GetInterpolation())


# ------------------------------------------------------------------------------------ Blender

def _bpy_python() -> Path | None:
    env = os.environ.get("PHOTOHAIR_BPY_PYTHON")
    if env:
        return Path(env)
    py = ROOT / ".venv-bpy" / "bin" / "python"
    return py if py.exists() else None


BLENDER_FILES = ["hair.usdc", "hair.usda", "hair.abc", "hair.ply", "hair.guides.ply", "hair.obj"]


@pytest.fixture(scope="module")
def blender(built_sample):
    py = _bpy_python()
    if py is None or not py.exists():
        pytest.skip("Blender's bpy is not installed: run `bash scripts/setup-bpy.sh` (creates "
                    ".venv-bpy with bpy 5.0.1, which needs Python 3.11 and numpy < 2)")
    probe = subprocess.run([str(py), "-c", "import bpy"], capture_output=True, text=True,
                           timeout=300)
    if probe.returncode != 0:
        pytest.skip(f"bpy does not import in {py}: {probe.stderr.strip()[-300:]}")
    out, _ = built_sample
    files = [str(out / f) for f in BLENDER_FILES if (out / f).exists()]
    r = subprocess.run([str(py), str(BPY_SCRIPT), "--head", str(HEAD_FILE), *files],
                       capture_output=True, text=True, timeout=600)
    line = [l for l in r.stdout.splitlines() if l.startswith("PHOTOHAIR-BPY-RESULT ")]
    assert r.returncode == 0 and line, f"Blender import script failed:\n{r.stdout}\n{r.stderr}"
    return json.loads(line[0].split(" ", 1)[1])


def _objects(blender, name):
    f = blender["files"].get(name)
    if f is None:
        pytest.skip(f"{name} was not written (alembic extra missing?)")
    assert "error" not in f, f"Blender could not import {name}: {f['error']}"
    return {o["name"]: o for o in f["objects"]}


def _check_curves(o, ref, what):
    assert o["type"] == "CURVES", what
    assert o["curves"] == len(ref["counts"]) and o["points"] == ref["counts"].sum(), what
    assert o["radius_finite"], what
    # Blender's radius is half the file's width (diameter), per point
    np.testing.assert_allclose([o["radius_min"], o["radius_max"]],
                               [ref["widths"].min() / 2, ref["widths"].max() / 2], rtol=1e-5)
    assert o["root_dist_max"] < ROOT_TOL_M, f"{what}: roots {o['root_dist_max']*1e3:.2f} mm off"


@pytest.mark.parametrize("name", ["hair.usdc", "hair.usda"])
def test_blender_reads_usd_curves_radii_colour_on_the_head(blender, built_sample, name):
    out, summary = built_sample
    objs = _objects(blender, name)
    for prim in ("strands", "guides"):
        ref = _usd(out / name, f"/hair/{prim}")
        o = objs[prim]
        _check_curves(o, ref, f"{name} {prim}")
        col = o["colours"]["displayColor"]
        assert col["domain"] == "CURVE" and col["count"] == len(ref["counts"])
        np.testing.assert_allclose(col["mean"], ref["colour"].mean(0), rtol=1e-4)
        np.testing.assert_allclose(col["first"][0], ref["colour"][0], rtol=1e-4)
    assert objs["strands"]["curves"] == summary["strands"]


def test_blender_reads_the_alembic_groom(blender, built_sample):
    pytest.importorskip("alembic3d", reason="the photohair[alembic] extra is not installed")
    out, summary = built_sample
    objs = sorted(_objects(blender, "hair.abc").values(), key=lambda o: o.get("curves", 0))
    guides, strands = objs
    _check_curves(strands, _usd(out / "hair.usdc", "/hair/strands"), "abc strands")
    _check_curves(guides, _usd(out / "hair.usdc", "/hair/guides"), "abc guides")
    # Blender 5's Alembic importer reads no colour attribute on curves (groom_color is read
    # back by the Alembic test below); every point is kept as a polyline point: as many per
    # curve as the USD export of the same build has (32 in the paper model, 64 in the shape model)
    counts = np.unique(_usd(out / "hair.usdc", "/hair/strands")["counts"])
    assert len(counts) == 1, counts
    assert strands["points_per_curve_min"] == strands["points_per_curve_max"] == int(counts[0])


@pytest.mark.parametrize("name, prim", [("hair.ply", "strands"), ("hair.guides.ply", "guides"),
                                        ("hair.obj", "strands"), ("hair.obj", "guides")])
def test_blender_keeps_every_segment_and_colour_of_ply_and_obj(blender, built_sample, name,
                                                               prim):
    out, _ = built_sample
    from photohair.render.shading import srgb_to_linear
    ref = _usd(out / "hair.usdc", f"/hair/{prim}")
    objs = _objects(blender, name)
    o = objs[prim] if name.endswith(".obj") else next(iter(objs.values()))
    n, S = int(ref["counts"].sum()), len(ref["counts"])
    assert o["type"] == "MESH" and o["vertices"] == n
    assert o["edges"] == n - S, f"{name}: {o['edges']} of {n - S} segments kept"
    assert o["root_dist_max"] < ROOT_TOL_M
    if name.endswith(".obj") and prim == "guides":
        return                                    # OBJ guides carry no colour
    (col,) = o["colours"].values()
    assert col["domain"] == "POINT" and col["count"] == n
    # PLY bytes and OBJ floats are sRGB; Blender stores linear: compare in linear
    srgb = np.asarray(_srgb_of(ref["colour"]))
    tol = 3e-3 if name.endswith(".ply") else 1e-3   # 8-bit PLY colours
    np.testing.assert_allclose(col["mean"], srgb_to_linear(srgb).mean(0) if srgb.ndim == 2
                               else srgb_to_linear(srgb), atol=tol)


def _srgb_of(linear):
    from photohair.render.shading import linear_to_srgb
    return linear_to_srgb(np.asarray(linear, dtype=np.float64))


# ------------------------------------------------------------------------------------ pxr

@pytest.mark.parametrize("name", ["hair.usdc", "hair.usda"])
def test_usd_interpolations_match_the_element_counts_and_validators_pass(built_sample, name):
    from pxr import Usd, UsdGeom, UsdValidation
    out, summary = built_sample
    stage = Usd.Stage.Open(str(out / name))
    for prim, n_curves in (("strands", summary["strands"]), ("guides", summary["guides"])):
        r = _usd(out / name, f"/hair/{prim}")
        c = r["c"]
        assert len(r["counts"]) == n_curves and r["counts"].sum() == len(r["points"])
        # widths: per vertex or constant only (what Blender reads)
        assert r["winterp"] in ("vertex", "constant")
        tc = Usd.TimeCode.Default()
        size = {"vertex": c.ComputeVertexDataSize(tc), "constant": 1}[r["winterp"]]
        assert len(r["widths"]) == size
        assert c.ComputeUniformDataSize(tc) == len(r["colour"])   # displayColor: one per curve
        assert r["cinterp"] == "uniform" and len(r["colour"]) == n_curves
        assert np.all((r["colour"] >= 0) & (r["colour"] <= 1))
        assert np.all(np.isfinite(r["widths"])) and np.all(r["widths"] > 0)
        ext = np.array(c.GetExtentAttr().Get())
        assert np.all(ext[0] <= r["points"].min(0)) and np.all(ext[1] >= r["points"].max(0))
        assert c.GetPurposeAttr().Get() == ("guide" if prim == "guides" else "default")
    assert Usd.ModelAPI(stage.GetDefaultPrim()).GetKind() == "component"
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    assert not errors, [e.GetMessage() for e in errors]


# ------------------------------------------------------------------------------------ Alembic

def test_alembic_groom_schema_read_back(built_sample):
    pytest.importorskip("alembic3d", reason="the photohair[alembic] extra is not installed")
    from alembic3d import Abc, AbcGeom
    out, summary = built_sample
    top = Abc.IArchive(str(out / "hair.abc")).getTop()
    xf = AbcGeom.IXform(top.getChild("hair"), Abc.WrapExistingFlag.kWrapExisting)
    props = xf.getSchema().getUserProperties()
    heads = {props.getPropertyHeader(i).getName(): props.getPropertyHeader(i)
             for i in range(props.getNumProperties())}
    assert str(heads["groom_version_major"].getDataType()).startswith("int16")
    assert Abc.IInt16Property(props, "groom_version_major").getValue() == 1
    assert Abc.IInt16Property(props, "groom_version_minor").getValue() == 5
    assert Abc.IStringProperty(props, "groom_tool").getValue().startswith("photohair")
    for name, guide in (("strands", 0), ("guides", 1)):
        ref = _usd(out / "hair.usdc", f"/hair/{name}")
        cv = AbcGeom.ICurves(top.getChild("hair").getChild(name),
                             Abc.WrapExistingFlag.kWrapExisting)
        schema = cv.getSchema()
        s = schema.getValue()
        assert s.getType() == AbcGeom.CurveType.kLinear
        assert s.getBasis() == AbcGeom.BasisType.kNoBasis
        np.testing.assert_array_equal(list(s.getCurvesNumVertices()), ref["counts"])
        pts = np.array([[p.x, p.y, p.z] for p in s.getPositions()])
        np.testing.assert_allclose(pts, ref["points"], atol=1e-6)
        wp = schema.getWidthsParam()
        assert wp.getScope() == AbcGeom.GeometryScope.kVertexScope
        np.testing.assert_allclose(list(wp.getExpandedValue().getVals()), _vertex_widths(ref),
                                   rtol=1e-6)
        arb = schema.getArbGeomParams()
        S, N = len(ref["counts"]), len(pts)

        def param(cls, pname):
            p = cls(arb, pname)
            return p.getScope(), np.array(list(p.getExpandedValue().getVals()))

        scope, gw = param(AbcGeom.IFloatGeomParam, "groom_width")
        assert scope == AbcGeom.GeometryScope.kVertexScope and len(gw) == N
        np.testing.assert_allclose(gw, _vertex_widths(ref), rtol=1e-6)
        for pname, expect in (("groom_guide", np.full(S, guide)), ("groom_group_id",
                                                                   np.zeros(S)),
                              ("groom_id", np.arange(S))):
            scope, v = param(AbcGeom.IInt32GeomParam, pname)
            assert scope == AbcGeom.GeometryScope.kUniformScope
            np.testing.assert_array_equal(v, expect)
        cp = AbcGeom.IC3fGeomParam(arb, "groom_color")
        assert cp.getScope() == AbcGeom.GeometryScope.kUniformScope
        col = np.array([[c.r, c.g, c.b] for c in cp.getExpandedValue().getVals()])
        np.testing.assert_allclose(col, ref["colour"], rtol=1e-5)   # linear, like USD's


def test_alembic_centimetres_scale_points_and_widths(tmp_path):
    pytest.importorskip("alembic3d", reason="the photohair[alembic] extra is not installed")
    from alembic3d import Abc, AbcGeom

    from photohair.io import export_hair
    s = np.stack([np.zeros(5), np.linspace(1.7, 1.4, 5), np.zeros(5)], 1)[None]
    export_hair(tmp_path / "cm.abc", s, widths_m=6e-5, units="cm", up_axis="Z")
    top = Abc.IArchive(str(tmp_path / "cm.abc")).getTop()
    sch = AbcGeom.ICurves(top.getChild("hair").getChild("strands"),
                          Abc.WrapExistingFlag.kWrapExisting).getSchema()
    pts = np.array([[p.x, p.y, p.z] for p in sch.getValue().getPositions()])
    np.testing.assert_allclose(pts[:, 2], 100 * s[0, :, 1], rtol=1e-6)      # Z up, cm
    np.testing.assert_allclose(list(sch.getWidthsParam().getExpandedValue().getVals()),
                               6e-3, rtol=1e-6)
    props = AbcGeom.IXform(top.getChild("hair"),
                           Abc.WrapExistingFlag.kWrapExisting).getSchema().getUserProperties()
    assert "centimetres" in Abc.IStringProperty(props, "groom_properties").getValue()


def test_alembic_without_the_extra_names_it(tmp_path, monkeypatch):
    import builtins

    from photohair.cli import main
    from photohair.errors import ExportError
    from photohair.io import export_hair
    real_import = builtins.__import__

    def no_alembic(name, *a, **k):
        if name.startswith("alembic3d") or name == "imath":
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_alembic)
    with pytest.raises(ExportError, match=r"pip install 'photohair\[alembic\]'"):
        export_hair(tmp_path / "x.abc", np.zeros((1, 3, 3)) + np.arange(3)[None, :, None])
    assert not list(tmp_path.iterdir())
    # the command line refuses before any work, with the same message
    rc = main(["build", str(SAMPLE), "-o", str(tmp_path / "out"), "--formats", "usdc,abc",
               "--quiet"])
    assert rc == 2 and not (tmp_path / "out").exists()


def test_build_carries_colour_into_cyhair_and_ply(built_sample):
    """cyHair gets the colours array (linear, like USD's displayColor) and PLY uchar sRGB."""
    from plyfile import PlyData

    from photohair.io import read_hair_file
    from photohair.io.exports import HAIR_COLORS_BIT
    out, summary = built_sample
    ref = _usd(out / "hair.usdc", "/hair/strands")
    per_vertex = np.repeat(ref["colour"], ref["counts"], axis=0)
    h = read_hair_file(out / "hair.hair")
    assert h.flags & HAIR_COLORS_BIT and "linear" in h.info
    np.testing.assert_allclose(h.colours, per_vertex, rtol=1e-5, atol=1e-7)
    v = PlyData.read(str(out / "hair.ply"))["vertex"].data
    rgb = np.stack([v["red"], v["green"], v["blue"]], 1)
    np.testing.assert_array_equal(rgb, np.round(_srgb_of(per_vertex) * 255).astype(np.uint8))
    assert len(np.unique(rgb, axis=0)) > summary["strands"] // 2   # one colour per strand
