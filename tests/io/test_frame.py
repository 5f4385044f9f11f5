"""Exports land in the head mesh file's own frame (issue 13 item 1), in every format.

``load_head`` centres the mesh internally; ``photohair build`` (default ``--frame head``) takes
the hair back to the file's frame and records the transform in summary.json.  Each format is
read back by an independent reader and the strand and guide roots are checked against the mesh
file itself, loaded raw with trimesh.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.io.conftest import HEAD_FILE, SAMPLE, head_file_mesh, roots_of

ROOT_TOL_M = 1e-3


def _read_usd(path, prim):
    from pxr import Usd, UsdGeom
    stage = Usd.Stage.Open(str(path))
    c = UsdGeom.BasisCurves(stage.GetPrimAtPath(prim))
    return np.array(c.GetPointsAttr().Get()), np.array(c.GetCurveVertexCountsAttr().Get())


def _read_abc(path, name):
    from alembic3d import Abc, AbcGeom
    top = Abc.IArchive(str(path)).getTop()
    obj = top.getChild("hair").getChild(name)
    s = AbcGeom.ICurves(obj, Abc.WrapExistingFlag.kWrapExisting).getSchema().getValue()
    pts = np.array([[p.x, p.y, p.z] for p in s.getPositions()])
    return pts, np.array(list(s.getCurvesNumVertices()))


def _read_hair(path):
    from photohair.io import read_hair_file
    h = read_hair_file(path)
    return h.points.astype(np.float64), h.counts


def _read_ply(path):
    from plyfile import PlyData
    ply = PlyData.read(str(path))
    v, e = ply["vertex"].data, ply["edge"].data
    pts = np.stack([v["x"], v["y"], v["z"]], 1).astype(np.float64)
    # strands = chains of edges: a vertex that is no edge's second end starts a strand
    starts = np.setdiff1d(np.arange(len(pts)), e["vertex2"])
    counts = np.diff(np.append(starts, len(pts)))
    return pts, counts


def _read_obj(path, name):
    pts, lines, cur = [], [], None
    for line in path.read_text().splitlines():
        if line.startswith("o "):
            cur = line.split()[1]
        elif line.startswith("v ") and cur == name:
            pts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("l ") and cur == name:
            lines.append([int(x) for x in line.split()[1:]])
    lines = np.array(lines) - lines[0][0]          # 0-based within the object
    starts = np.setdiff1d(np.arange(len(pts)), lines[:, 1])
    return np.array(pts), np.diff(np.append(starts, len(pts)))


READERS = {
    "hair.usdc strands": lambda d: _read_usd(d / "hair.usdc", "/hair/strands"),
    "hair.usda guides": lambda d: _read_usd(d / "hair.usda", "/hair/guides"),
    "hair.abc strands": lambda d: _read_abc(d / "hair.abc", "strands"),
    "hair.abc guides": lambda d: _read_abc(d / "hair.abc", "guides"),
    "hair.hair strands": lambda d: _read_hair(d / "hair.hair"),
    "hair.guides.hair": lambda d: _read_hair(d / "hair.guides.hair"),
    "hair.ply strands": lambda d: _read_ply(d / "hair.ply"),
    "hair.guides.ply": lambda d: _read_ply(d / "hair.guides.ply"),
    "hair.obj strands": lambda d: _read_obj(d / "hair.obj", "strands"),
    "hair.obj guides": lambda d: _read_obj(d / "hair.obj", "guides"),
}


@pytest.mark.parametrize("what", list(READERS))
def test_exported_roots_lie_on_the_head_mesh_file(built_sample, what):
    import trimesh
    out, summary = built_sample
    if what.startswith("hair.abc"):
        pytest.importorskip("alembic3d", reason="the photohair[alembic] extra is not installed")
    pts, counts = READERS[what](out)
    n_expect = summary["strands"] if "strands" in what else summary["guides"]
    assert len(counts) == n_expect and counts.sum() == len(pts)
    roots = roots_of(pts, counts)
    _, dist, _ = trimesh.proximity.closest_point(head_file_mesh(), roots)
    assert dist.max() < ROOT_TOL_M, f"{what}: a root is {dist.max() * 1e3:.2f} mm off the mesh"
    assert np.median(dist) < 1e-4


def test_summary_records_the_transform(built_sample):
    out, summary = built_sample
    f = summary["frame"]
    assert f["name"] == "head" and f["up_axis"] == "Y" and f["units"] == "m"
    assert f["head_mesh"] == str(HEAD_FILE)
    np.testing.assert_allclose(f["offset_m"], -np.array(f["centring_translation_m"]))
    # the bundled head file spans y 0.589..0.849 m: so does the exported hair's root region
    lo, hi = head_file_mesh().bounds
    pts, _ = _read_usd(out / "hair.usdc", "/hair/strands")
    assert lo[1] - 0.05 < pts[:, 1].min() and pts[:, 1].max() < hi[1] + 0.05


def test_centred_frame_and_z_up_centimetres(tmp_path, built_sample):
    """--frame centred gives photohair's internal frame; --up-axis Z --units cm rotate and scale
    the same points."""
    from pxr import Usd, UsdGeom

    from photohair.cli import main
    out, summary = built_sample
    args = ["build", str(SAMPLE), "--formats", "usdc", "--guides", "12", "--strands", "300",
            "--quiet"]
    assert main(args[:2] + ["-o", str(tmp_path / "c")] + args[2:] + ["--frame", "centred"]) == 0
    assert main(args[:2] + ["-o", str(tmp_path / "z")] + args[2:]
                + ["--up-axis", "Z", "--units", "cm"]) == 0
    head_pts, _ = _read_usd(out / "hair.usdc", "/hair/strands")
    centred, _ = _read_usd(tmp_path / "c" / "hair.usdc", "/hair/strands")
    t = np.array(summary["frame"]["centring_translation_m"])
    np.testing.assert_allclose(centred, head_pts + t, atol=2e-6)
    z, _ = _read_usd(tmp_path / "z" / "hair.usdc", "/hair/strands")
    np.testing.assert_allclose(z, 100 * np.stack([head_pts[:, 0], -head_pts[:, 2],
                                                  head_pts[:, 1]], 1), atol=2e-4)
    stage = Usd.Stage.Open(str(tmp_path / "z" / "hair.usdc"))
    assert UsdGeom.GetStageUpAxis(stage) == "Z"
    assert UsdGeom.GetStageMetersPerUnit(stage) == pytest.approx(0.01)
    w = np.array(UsdGeom.BasisCurves(stage.GetPrimAtPath("/hair/strands")).GetWidthsAttr().Get())
    assert 1e-3 < np.median(w) < 1e-1          # ~60 um fibres, in centimetres
