"""Run by Blender's Python (the ``bpy`` wheel in .venv-bpy), not by pytest: import hair files the
way a user would and print what Blender made of them as one JSON line.

    .venv-bpy/bin/python tests/io/bpy_import.py [--head MESH.obj] FILE [FILE ...]

For each file: the objects Blender created, and per object its type, the number of curves /
points (curve objects) or vertices / edges (meshes), the radii (curves), the colour attributes
(name, domain, type, the first values and their mean), and the world-space bounding box (after
the importer's axis conversion, in Blender's Z-up metres).  With ``--head``, the head mesh file is
imported into the same scene (Blender's OBJ defaults) and each object's strand roots are measured
against it with a BVH tree: ``root_dist_max`` / ``root_dist_median``, metres.  Only the standard library, numpy and
bpy are used here; the assertions live in tests/io/test_clients.py.
"""

import json
import sys
from pathlib import Path

import bpy
import numpy as np


def _import(path: Path) -> None:
    ext = path.suffix.lower()
    if ext in (".usd", ".usda", ".usdc"):
        bpy.ops.wm.usd_import(filepath=str(path), import_guide=True)
    elif ext == ".abc":
        bpy.ops.wm.alembic_import(filepath=str(path), as_background_job=False)
    elif ext == ".ply":
        bpy.ops.wm.ply_import(filepath=str(path), forward_axis="NEGATIVE_Z", up_axis="Y")
    elif ext == ".obj":
        bpy.ops.wm.obj_import(filepath=str(path), forward_axis="NEGATIVE_Z", up_axis="Y")
    else:
        raise SystemExit(f"unknown extension {ext}")


def _colours(attrs, n_max=3):
    out = {}
    for a in attrs:
        if a.data_type not in ("FLOAT_COLOR", "BYTE_COLOR", "FLOAT_VECTOR"):
            continue
        if a.name in ("position",) or a.name.startswith("."):
            continue
        key = "color" if a.data_type in ("FLOAT_COLOR", "BYTE_COLOR") else "vector"
        n = len(a.data)
        width = 4 if key == "color" else 3
        vals = np.zeros(n * width, dtype=np.float64)
        a.data.foreach_get(key, vals)
        vals = vals.reshape(n, width)[:, :3]
        out[a.name] = {"domain": a.domain, "type": a.data_type, "count": n,
                       "first": vals[:n_max].tolist(), "mean": vals.mean(0).tolist()}
    return out


def _world_bbox(obj, local):
    m = np.array(obj.matrix_world)
    w = local @ m[:3, :3].T + m[:3, 3]
    return [w.min(0).tolist(), w.max(0).tolist()] if len(w) else None


def _describe(obj):
    d = {"name": obj.name, "type": obj.type}
    data = obj.data
    if obj.type == "CURVES":
        n = len(data.points)
        pos = np.zeros(n * 3)
        data.attributes["position"].data.foreach_get("vector", pos)
        pos = pos.reshape(n, 3)
        rad = np.zeros(n)
        if "radius" in data.attributes:
            data.attributes["radius"].data.foreach_get("value", rad)
        sizes = np.zeros(len(data.curves), dtype=np.int64)
        data.curves.foreach_get("points_length", sizes)
        d.update(curves=len(data.curves), points=n, radius_min=float(rad.min()),
                 radius_max=float(rad.max()), radius_median=float(np.median(rad)),
                 radius_finite=bool(np.isfinite(rad).all()),
                 points_per_curve_min=int(sizes.min()), points_per_curve_max=int(sizes.max()),
                 colours=_colours(data.attributes), bbox=_world_bbox(obj, pos))
    elif obj.type == "MESH":
        n = len(data.vertices)
        pos = np.zeros(n * 3)
        data.vertices.foreach_get("co", pos)
        pos = pos.reshape(n, 3)
        d.update(vertices=n, edges=len(data.edges), faces=len(data.polygons),
                 colours=_colours(data.attributes), bbox=_world_bbox(obj, pos))
    elif obj.type == "CURVE":  # legacy curve objects (some importers)
        d.update(splines=len(data.splines))
    return d


def _world(obj, pos):
    m = np.array(obj.matrix_world)
    return pos @ m[:3, :3].T + m[:3, 3]


def _roots(obj):
    """World positions of the strand roots of a curves object, or of a mesh of strand edges
    (a root is a vertex that starts an edge and ends none)."""
    data = obj.data
    if obj.type == "CURVES":
        n = len(data.points)
        pos = np.zeros(n * 3)
        data.attributes["position"].data.foreach_get("vector", pos)
        sizes = np.zeros(len(data.curves), dtype=np.int64)
        data.curves.foreach_get("points_length", sizes)
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)
        return _world(obj, pos.reshape(n, 3)[starts])
    if obj.type == "MESH" and len(data.edges):
        n = len(data.vertices)
        pos = np.zeros(n * 3)
        data.vertices.foreach_get("co", pos)
        ev = np.zeros(len(data.edges) * 2, dtype=np.int64)
        data.edges.foreach_get("vertices", ev)
        ev = ev.reshape(-1, 2)
        roots = np.setdiff1d(ev.ravel(), ev[:, 1])
        return _world(obj, pos.reshape(n, 3)[roots])
    return None


def _head_bvh(head_path):
    from mathutils.bvhtree import BVHTree

    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=str(head_path))  # Blender's defaults: forward -Z, up Y
    (head,) = [o for o in bpy.data.objects if o not in before]
    dg = bpy.context.evaluated_depsgraph_get()
    bvh = BVHTree.FromObject(head, dg)
    m = np.array(head.matrix_world)
    return head, bvh, m


def _root_distances(obj, head):
    from mathutils import Vector

    roots = _roots(obj)
    if roots is None or head is None:
        return {}
    _, bvh, m = head
    inv = np.linalg.inv(m)
    local = roots @ inv[:3, :3].T + inv[:3, 3]
    d = []
    for p in local:
        hit = bvh.find_nearest(Vector(p.tolist()))
        d.append((Vector(hit[0]) - Vector(p.tolist())).length if hit[0] is not None else np.inf)
    scale = float(np.abs(np.linalg.det(m[:3, :3])) ** (1 / 3))
    d = np.asarray(d) * scale
    return {"root_dist_max": float(d.max()), "root_dist_median": float(np.median(d)),
            "roots": len(d)}


def main(argv):
    head_path = None
    if argv[:1] == ["--head"]:
        head_path, argv = argv[1], argv[2:]
    result = {"blender": bpy.app.version_string, "files": {}}
    for p in map(Path, argv):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        try:
            _import(p)
        except Exception as e:  # noqa: BLE001  (reported, asserted by the test)
            result["files"][p.name] = {"error": f"{type(e).__name__}: {e}"}
            continue
        objs = list(bpy.data.objects)
        head = _head_bvh(head_path) if head_path else None
        described = []
        for o in objs:
            d = _describe(o)
            d.update(_root_distances(o, head))
            described.append(d)
        result["files"][p.name] = {"objects": described}
    print("PHOTOHAIR-BPY-RESULT " + json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[1:])
