"""Exports read back by independent readers: pxr (USD), the .hair header layout, plyfile and
trimesh (PLY), a plain text parse (OBJ)."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from photohair.errors import ExportError
from photohair.io import export_hair, read_hair_file
from photohair.io.exports import (
    HAIR_COLORS_BIT, HAIR_POINTS_BIT, HAIR_SEGMENTS_BIT, HAIR_THICKNESS_BIT, write_hair_file,
)
from photohair.render.shading import srgb_to_linear

F32 = dict(rtol=0, atol=2e-7)   # metres on a ~2 m head: float32 spacing is ~1.2e-7


def _helix_strands(S=7, n=9, seed=0):
    """(S, n, 3) strands hanging from a head-sized sphere, metres, +Y up."""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0, 2 * np.pi, S)
    roots = np.stack([0.09 * np.cos(theta), 1.65 + 0.05 * rng.random(S),
                      0.09 * np.sin(theta)], axis=1)
    t = np.linspace(0, 1, n)
    curl = np.stack([0.01 * np.cos(20 * t), -0.3 * t, 0.01 * np.sin(20 * t)], axis=1)
    return roots[:, None, :] + curl[None] * rng.uniform(0.5, 1.5, (S, 1, 1))


def _ragged(seed=1):
    full = _helix_strands(5, 12, seed)
    return [full[0], full[1, :7], full[2, :2], full[3, :12], full[4, :4]]


def _flat(strands):
    return np.concatenate([np.asarray(s) for s in strands]), np.array([len(s) for s in strands])


# ---------------------------------------------------------------- USD

def _usd_read(path, prim):
    from pxr import Usd, UsdGeom
    stage = Usd.Stage.Open(str(path))
    c = UsdGeom.BasisCurves(stage.GetPrimAtPath(prim))
    assert c, f"no BasisCurves at {prim}"
    pv = UsdGeom.PrimvarsAPI(c.GetPrim()).GetPrimvar("displayColor")
    return dict(stage=stage, curves=c,
                counts=np.array(c.GetCurveVertexCountsAttr().Get()),
                points=np.array(c.GetPointsAttr().Get()),
                widths=np.array(c.GetWidthsAttr().Get()),
                winterp=c.GetWidthsInterpolation(),
                type=c.GetTypeAttr().Get(),
                purpose=c.GetPurposeAttr().Get(),
                colour=None if not pv or not pv.HasValue() else np.array(pv.Get()),
                cinterp=pv.GetInterpolation() if pv else None)


@pytest.mark.parametrize("ext", [".usda", ".usdc", ".usd"])
def test_usd_round_trip_with_guides(tmp_path, ext):
    from pxr import UsdGeom
    strands = _ragged()
    guides = _helix_strands(3, 6, seed=5)
    widths = [np.linspace(8e-5, 2e-5, len(s)) for s in strands]   # per vertex, tapered
    out = export_hair(tmp_path / f"hair{ext}", strands, guides=guides, widths_m=widths,
                      colours=[0.2, 0.1, 0.05])
    assert out == (tmp_path / f"hair{ext}",)
    r = _usd_read(out[0], "/hair/strands")
    pts, counts = _flat(strands)
    assert UsdGeom.GetStageMetersPerUnit(r["stage"]) == 1.0
    assert UsdGeom.GetStageUpAxis(r["stage"]) == "Y"
    assert r["stage"].GetDefaultPrim().GetPath() == "/hair"
    assert r["type"] == "linear"
    np.testing.assert_array_equal(r["counts"], counts)
    np.testing.assert_allclose(r["points"], pts, **F32)
    assert r["winterp"] == "vertex"
    np.testing.assert_allclose(r["widths"], np.concatenate(widths), rtol=1e-6)
    assert r["cinterp"] == "constant"       # displayColor is linear RGB (USD's convention)
    np.testing.assert_allclose(r["colour"], srgb_to_linear([[0.2, 0.1, 0.05]]), rtol=1e-6)
    assert r["purpose"] == "default"
    g = _usd_read(out[0], "/hair/guides")
    assert g["purpose"] == "guide"
    np.testing.assert_array_equal(g["counts"], [6, 6, 6])
    np.testing.assert_allclose(g["points"], guides.reshape(-1, 3), **F32)
    # extent bounds every point
    ext_ = np.array(r["curves"].GetExtentAttr().Get())
    assert np.all(ext_[0] <= r["points"].min(0)) and np.all(ext_[1] >= r["points"].max(0))
    head = out[0].read_bytes()[:8]
    assert (head == b"#usda 1.") == (ext == ".usda")
    assert (head[:8] == b"PXR-USDC") == (ext != ".usda")


def test_usd_per_strand_widths_go_per_vertex_and_colours_per_curve(tmp_path):
    # Blender's USD curve reader handles only constant and per-vertex widths: per-strand widths
    # are written once per vertex; colours stay one per curve ("uniform").
    strands = _helix_strands(4, 5)
    w = np.array([1e-5, 2e-5, 3e-5, 4e-5])
    col = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], float)
    export_hair(tmp_path / "h.usda", strands, widths_m=w, colours=col)
    r = _usd_read(tmp_path / "h.usda", "/hair/strands")
    assert r["winterp"] == "vertex" and r["cinterp"] == "uniform"
    np.testing.assert_allclose(r["widths"], np.repeat(w, 5), rtol=1e-6)
    np.testing.assert_allclose(r["colour"], col)    # 0 and 1 are the same in sRGB and linear
    assert not r["stage"].GetPrimAtPath("/hair/guides")


def test_usd_z_up_rotates_points_and_sets_metadata(tmp_path):
    from pxr import UsdGeom
    strands = _helix_strands(2, 4)
    export_hair(tmp_path / "z.usdc", strands, up_axis="Z")
    r = _usd_read(tmp_path / "z.usdc", "/hair/strands")
    assert UsdGeom.GetStageUpAxis(r["stage"]) == "Z"
    p = strands.reshape(-1, 3)
    np.testing.assert_allclose(r["points"], np.stack([p[:, 0], -p[:, 2], p[:, 1]], 1), **F32)
    # the head top (y ~ 1.65) is now at z ~ 1.65, the roots still above the tips
    assert np.all(r["points"].reshape(2, 4, 3)[:, 0, 2] > r["points"].reshape(2, 4, 3)[:, -1, 2])


# ---------------------------------------------------------------- cyHair

def test_hair_header_bytes_match_the_spec_field_by_field(tmp_path):
    strands = _ragged()
    pts, counts = _flat(strands)
    widths = np.array([5e-5, 6e-5, 7e-5, 8e-5, 9e-5])
    cols = np.linspace(0, 1, len(pts) * 3).reshape(-1, 3)
    (path,) = export_hair(tmp_path / "a.hair", strands, widths_m=widths, colours=cols)
    raw = path.read_bytes()
    # Header layout (Cem Yuksel, cyHairFile.h): 128 bytes, little-endian.
    assert raw[0:4] == b"HAIR"
    assert int.from_bytes(raw[4:8], "little") == 5                 # hair_count
    assert int.from_bytes(raw[8:12], "little") == len(pts)         # point_count
    flags = int.from_bytes(raw[12:16], "little")                   # arrays bit field
    assert flags == HAIR_SEGMENTS_BIT | HAIR_POINTS_BIT | HAIR_THICKNESS_BIT | HAIR_COLORS_BIT
    assert (HAIR_SEGMENTS_BIT, HAIR_POINTS_BIT, HAIR_THICKNESS_BIT, HAIR_COLORS_BIT) == \
        (1, 2, 4, 16)
    assert int.from_bytes(raw[16:20], "little") == counts[0] - 1   # d_segments
    d_thick, d_transp = struct.unpack("<ff", raw[20:28])
    assert d_transp == 0.0
    assert struct.unpack("<3f", raw[28:40]) == (1.0, 1.0, 1.0)     # d_color
    info = raw[40:128]
    assert len(info) == 88 and b"metres" in info and info.rstrip(b"\0").find(b"\0") == -1
    # arrays, in order: segments u16, points f32x3, thickness f32, colours f32x3
    S, N = 5, len(pts)
    off = 128
    seg = np.frombuffer(raw, "<u2", S, off)
    np.testing.assert_array_equal(seg, counts - 1)
    off += 2 * S
    np.testing.assert_allclose(np.frombuffer(raw, "<f4", 3 * N, off).reshape(-1, 3), pts, **F32)
    off += 12 * N
    np.testing.assert_allclose(np.frombuffer(raw, "<f4", N, off), np.repeat(widths, counts),
                               rtol=1e-6)
    off += 4 * N
    np.testing.assert_allclose(np.frombuffer(raw, "<f4", 3 * N, off).reshape(-1, 3),
                               srgb_to_linear(cols), rtol=1e-6, atol=1e-7)   # stored linear
    off += 12 * N
    assert off == len(raw)


def test_hair_reader_round_trip_and_defaults(tmp_path):
    strands = _helix_strands(6, 10)
    (path,) = export_hair(tmp_path / "b.hair", strands, widths_m=7e-5, colours=(0.4, 0.3, 0.2))
    h = read_hair_file(path)
    assert (h.hair_count, h.point_count) == (6, 60)
    assert h.flags == HAIR_SEGMENTS_BIT | HAIR_POINTS_BIT     # constant width/colour -> defaults
    assert h.thickness is None and h.colours is None
    assert h.default_thickness == pytest.approx(7e-5, rel=1e-6)
    assert h.default_colour == pytest.approx(tuple(srgb_to_linear([0.4, 0.3, 0.2])), rel=1e-6)
    assert "metres" in h.info
    got = h.strands()
    assert len(got) == 6
    for a, b in zip(got, strands):
        np.testing.assert_allclose(a, b, **F32)


def test_hair_guides_go_to_a_sibling_file(tmp_path):
    strands, guides = _ragged(), _helix_strands(3, 4)
    out = export_hair(tmp_path / "c.hair", strands, guides=guides, widths_m=5e-5)
    assert out == (tmp_path / "c.hair", tmp_path / "c.guides.hair")
    g = read_hair_file(out[1])
    assert g.hair_count == 3 and g.point_count == 12
    np.testing.assert_allclose(g.points, guides.reshape(-1, 3), **F32)
    assert read_hair_file(out[0]).hair_count == 5


def test_hair_reader_rejects_bad_files(tmp_path):
    (good,) = export_hair(tmp_path / "g.hair", _helix_strands(2, 3))
    raw = good.read_bytes()
    cases = {
        "sig.hair": (b"HAIX" + raw[4:], "signature"),
        "short.hair": (raw[:100], "shorter than the 128-byte"),
        "trunc.hair": (raw[:-4], "truncated points"),
        "tail.hair": (raw + b"\0\0", "unexpected bytes"),
        "count.hair": (raw[:8] + struct.pack("<I", 5) + raw[12:], "segments give 6 points"),
        "flags.hair": (raw[:12] + struct.pack("<I", 0x43) + raw[16:], "unknown array flag"),
    }
    for name, (data, words) in cases.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(ExportError, match=words):
            read_hair_file(tmp_path / name)


def test_hair_segment_limit(tmp_path):
    with pytest.raises(ExportError, match="65535"):
        write_hair_file(tmp_path / "x.hair", [np.zeros((70000, 3))])
    assert not (tmp_path / "x.hair").exists()


# ---------------------------------------------------------------- PLY

def test_ply_round_trip_with_plyfile_and_trimesh(tmp_path):
    import trimesh
    from plyfile import PlyData
    strands = _ragged()
    pts, counts = _flat(strands)
    cols = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0.5, 0.5], [0, 0, 0]], float)
    (path,) = export_hair(tmp_path / "h.ply", strands, widths_m=4e-5, colours=cols)
    assert path.read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")
    ply = PlyData.read(str(path))
    v, e = ply["vertex"].data, ply["edge"].data
    assert len(v) == len(pts) and len(e) == len(pts) - len(strands)
    np.testing.assert_allclose(np.stack([v["x"], v["y"], v["z"]], 1), pts, **F32)
    np.testing.assert_allclose(v["width"], 4e-5, rtol=1e-6)
    np.testing.assert_array_equal(v["red"], np.repeat(np.round(cols[:, 0] * 255), counts))
    # edges join consecutive points of the same strand only
    strand_of = np.repeat(np.arange(len(strands)), counts)
    assert np.all(e["vertex2"] == e["vertex1"] + 1)
    assert np.all(strand_of[e["vertex1"]] == strand_of[e["vertex2"]])
    # trimesh reads the edges as a Path3D of one polyline per strand
    m = trimesh.load(str(path), process=False)
    assert isinstance(m, trimesh.path.Path3D)
    np.testing.assert_allclose(m.vertices, pts, **F32)
    assert sorted(len(ent.points) for ent in m.entities) == sorted(counts)


def test_ply_guides_and_z_up(tmp_path):
    from plyfile import PlyData
    strands, guides = _helix_strands(3, 5), _helix_strands(2, 3)
    out = export_hair(tmp_path / "h.ply", strands, guides=guides, up_axis="Z")
    assert out[1] == tmp_path / "h.guides.ply"
    v = PlyData.read(str(out[1]))["vertex"].data
    g = guides.reshape(-1, 3)
    np.testing.assert_allclose(np.stack([v["x"], v["y"], v["z"]], 1),
                               np.stack([g[:, 0], -g[:, 2], g[:, 1]], 1), **F32)


# ---------------------------------------------------------------- OBJ

def _parse_obj(path: Path):
    objects, cur = {}, None
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts or parts[0] == "#":
            continue
        if parts[0] == "o":
            cur = objects.setdefault(parts[1], {"v": [], "l": []})
        elif parts[0] == "v":
            cur["v"].append([float(x) for x in parts[1:]])
        elif parts[0] == "l":
            cur["l"].append([int(x) for x in parts[1:]])
        else:
            raise AssertionError(f"unexpected OBJ line {line!r}")
    return objects


def test_obj_round_trip_text_parse(tmp_path):
    strands, guides = _ragged(), _helix_strands(2, 4)
    pts, counts = _flat(strands)
    (path,) = export_hair(tmp_path / "h.obj", strands, guides=guides)
    obj = _parse_obj(path)
    assert list(obj) == ["strands", "guides"]
    v = np.array(obj["strands"]["v"])
    np.testing.assert_allclose(v, pts, rtol=0, atol=1e-8)
    # one 2-index "l i j" line per segment (every importer keeps every segment), 1-based,
    # consecutive within a strand, never joining two strands, global across objects
    lines = np.array(obj["strands"]["l"])
    assert lines.shape == (len(pts) - len(counts), 2)
    assert np.all(lines[:, 1] == lines[:, 0] + 1)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]) + 1
    expect = np.concatenate([np.arange(s, s + c - 1) for s, c in zip(starts, counts)])
    np.testing.assert_array_equal(lines[:, 0], expect)
    assert obj["guides"]["l"][0] == [len(pts) + 1, len(pts) + 2]
    assert len(obj["guides"]["l"]) == 2 * 3
    np.testing.assert_allclose(np.array(obj["guides"]["v"]), guides.reshape(-1, 3), atol=1e-8)


def test_obj_vertex_colours_and_trimesh(tmp_path):
    import trimesh
    strands = _helix_strands(3, 4)
    cols = np.random.default_rng(3).random((3, 4, 3))
    (path,) = export_hair(tmp_path / "c.obj", strands, colours=cols)
    v = np.array(_parse_obj(path)["strands"]["v"])
    assert v.shape == (12, 6)
    np.testing.assert_allclose(v[:, 3:], cols.reshape(-1, 3), atol=1e-4)
    m = trimesh.load(str(path), process=False)
    np.testing.assert_allclose(np.asarray(m.vertices), strands.reshape(-1, 3), atol=1e-8)


# ---------------------------------------------------------------- bad input and atomicity

@pytest.mark.parametrize("ext", [".usda", ".hair", ".ply", ".obj"])
@pytest.mark.parametrize("strands, words", [
    ([], "empty"),
    (np.zeros((0, 5, 3)), "empty"),
    (np.zeros((4, 3)), r"\(S, n, 3\)"),
    ([np.zeros((3, 3)), np.zeros((1, 3))], r"strands\[1\] has 1 point"),
    ([np.zeros((3, 2))], r"strands\[0\] must be an \(n, 3\)"),
    ([np.full((3, 3), np.nan)], "NaN"),
])
def test_bad_strands_are_clear_errors_and_write_nothing(tmp_path, ext, strands, words):
    with pytest.raises(ExportError, match=words):
        export_hair(tmp_path / f"x{ext}", strands)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kw, words", [
    (dict(widths_m=-1e-5), "not finite numbers > 0"),
    (dict(widths_m=np.ones(4)), "has shape"),
    (dict(widths_m=[np.ones(3), np.ones(2)]), r"widths_m\[1\] must have shape \(4,\)"),
    (dict(colours=(2, 0, 0)), "<= 1"),
    (dict(colours=np.ones((5, 3))), "has shape"),
    (dict(up_axis="X"), "up_axis"),
    (dict(guides=[]), "guides is empty"),
])
def test_bad_attributes_are_clear_errors(tmp_path, kw, words):
    strands = [np.zeros((3, 3)), np.ones((4, 3))]
    for ext in (".usda", ".hair", ".ply"):
        with pytest.raises(ExportError, match=words):
            export_hair(tmp_path / f"x{ext}", strands, **kw)
    assert list(tmp_path.iterdir()) == []


def test_unknown_extension(tmp_path):
    with pytest.raises(ExportError, match=r"\.fbx.*\.usda"):
        export_hair(tmp_path / "x.fbx", _helix_strands(1, 3))


def test_failed_export_keeps_the_old_file(tmp_path, monkeypatch):
    import photohair.io.curves as ex
    (path,) = export_hair(tmp_path / "h.obj", _helix_strands(2, 3))
    before = path.read_bytes()
    monkeypatch.setattr(ex.os, "replace", lambda *a: (_ for _ in ()).throw(OSError("full")))
    with pytest.raises(OSError, match="full"):
        export_hair(tmp_path / "h.obj", _helix_strands(5, 3))
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["h.obj"]


# ---------------------------------------------------------------- property: any ragged input

from hypothesis import given, settings as hsettings, strategies as st  # noqa: E402


@hsettings(max_examples=15, deadline=None)
@given(lengths=st.lists(st.integers(2, 12), min_size=1, max_size=8),
       seed=st.integers(0, 2**32 - 1))
def test_every_format_round_trips_random_ragged_strands(tmp_path_factory, lengths, seed):
    from plyfile import PlyData
    from pxr import Usd, UsdGeom
    rng = np.random.default_rng(seed)
    strands = [rng.uniform(-1, 2, (n, 3)) for n in lengths]
    pts, counts = _flat(strands)
    d = tmp_path_factory.mktemp("rt")
    export_hair(d / "h.usdc", strands)
    export_hair(d / "h.hair", strands)
    export_hair(d / "h.ply", strands)
    export_hair(d / "h.obj", strands)
    stage = Usd.Stage.Open(str(d / "h.usdc"))   # keep the stage alive while reading its prims
    c = UsdGeom.BasisCurves(stage.GetPrimAtPath("/hair/strands"))
    np.testing.assert_array_equal(np.array(c.GetCurveVertexCountsAttr().Get()), counts)
    np.testing.assert_allclose(np.array(c.GetPointsAttr().Get()), pts, **F32)
    h = read_hair_file(d / "h.hair")
    np.testing.assert_array_equal(h.counts, counts)
    np.testing.assert_allclose(h.points, pts, **F32)
    v = PlyData.read(str(d / "h.ply"))["vertex"].data
    np.testing.assert_allclose(np.stack([v["x"], v["y"], v["z"]], 1), pts, **F32)
    obj = _parse_obj(d / "h.obj")["strands"]
    np.testing.assert_allclose(np.array(obj["v"]), pts, atol=1e-8)
    assert len(obj["l"]) == len(pts) - len(counts) and all(len(l) == 2 for l in obj["l"])
