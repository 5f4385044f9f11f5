"""PLY and OBJ export: strands as vertices joined by edges, for tools without a curve format.

* **PLY** (binary little-endian): ``vertex`` (``x y z width`` float32, ``red green blue`` uchar
  sRGB) and ``edge`` (``vertex1 vertex2`` int32) elements; Blender imports the edges as loose
  edges and the colours as a colour attribute, trimesh as a ``Path3D``.
* **OBJ**: ``v x y z [r g b]`` (sRGB 0..1, the common vertex-colour extension) and one
  **2-index** ``l i j`` line per segment (1-based), objects ``strands`` and ``guides``.  Every
  importer keeps every segment this way: Blender 3.4's OBJ importer keeps only the first segment
  of a multi-index ``l`` line, and trimesh drops such lines.  OBJ has no widths.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from photohair.io.curves import (DEFAULT_WIDTH_M, AtomicTarget, Curves, FileFrame, as_curves, colours_attr,
                                 curve_set, expand, frame_of)

__all__ = ["write_ply", "write_obj", "strand_edges"]


def strand_edges(curves: Curves) -> np.ndarray:
    """(E, 2) 0-based vertex index pairs of consecutive points within each strand."""
    starts = np.arange(curves.n_points - 1)
    last = curves.offsets[1:] - 1  # last vertex of each strand: no edge to the next strand
    keep = np.ones(curves.n_points - 1, dtype=bool)
    keep[last[:-1]] = False
    starts = starts[keep]
    return np.stack([starts, starts + 1], axis=1)


def write_ply(path, strands, *, widths_m=DEFAULT_WIDTH_M, colours=None,
              frame: FileFrame | None = None) -> Path:
    """Write strands as a binary little-endian PLY with ``vertex`` and ``edge`` elements.

    Vertex properties: ``x, y, z`` float32 and ``width`` float32 (file units), and
    ``red, green, blue`` uchar (sRGB) when colours are given; edges ``vertex1, vertex2`` int32.
    """
    from plyfile import PlyData, PlyElement

    path = Path(path)
    frame = frame_of(frame)
    cs = curve_set(strands, widths_m, colours)
    curves, (winterp, w), cols = cs.curves, cs.widths, cs.colours
    pts = frame.points(curves.points)
    dtype = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("width", "<f4")]
    if cols is not None:
        dtype += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    vert = np.empty(curves.n_points, dtype=dtype)
    vert["x"], vert["y"], vert["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    vert["width"] = frame.lengths(expand(winterp, w, curves))
    if cols is not None:
        rgb = np.round(expand(cols[0], cols[1], curves) * 255.0).astype(np.uint8)
        vert["red"], vert["green"], vert["blue"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    e = strand_edges(curves)
    edges = np.empty(len(e), dtype=[("vertex1", "<i4"), ("vertex2", "<i4")])
    edges["vertex1"], edges["vertex2"] = e[:, 0], e[:, 1]
    ply = PlyData([PlyElement.describe(vert, "vertex"), PlyElement.describe(edges, "edge")],
                  text=False, byte_order="<",
                  comments=["photohair hair strands: " + frame.describe()
                            + ("; colours sRGB" if cols is not None else "")])
    with AtomicTarget(path) as tmp:
        ply.write(tmp)
    return path


def _obj_block(curves: Curves, colours, frame: FileFrame, first_index: int, name: str) -> str:
    pts = frame.points(curves.points)
    if colours is not None:
        rgb = expand(colours[0], colours[1], curves)
        data, row = np.concatenate([pts, rgb], axis=1), "v %.9g %.9g %.9g %.4g %.4g %.4g\n"
    else:
        data, row = pts, "v %.9g %.9g %.9g\n"
    # one %-format over all rows: ~2x faster than formatting row by row
    vtext = (row * len(data)) % tuple(data.ravel().tolist())
    e = strand_edges(curves) + first_index
    ltext = ("l %d %d\n" * len(e)) % tuple(e.ravel().tolist())
    return f"o {name}\n" + vtext + ltext


def write_obj(path, strands, *, guides=None, colours=None,
              frame: FileFrame | None = None) -> Path:
    """Write strands as OBJ: ``v x y z [r g b]`` and one ``l i j`` line per segment.

    Object ``strands`` and, with guides, object ``guides``; indices are 1-based and global.
    Vertex colours (sRGB 0..1) use the common ``v x y z r g b`` extension.
    """
    path = Path(path)
    frame = frame_of(frame)
    curves = as_curves(strands)
    cols = colours_attr(colours, curves)
    gcurves = as_curves(guides, "guides") if guides is not None else None
    text = [f"# photohair hair strands: one 'l i j' line per segment; {frame.describe()}\n"
            f"# {curves.n_strands} strands, {curves.n_points} vertices\n",
            _obj_block(curves, cols, frame, 1, "strands")]
    if gcurves is not None:
        text.append(_obj_block(gcurves, None, frame, curves.n_points + 1, "guides"))
    with AtomicTarget(path) as tmp:
        with open(tmp, "w", encoding="ascii", newline="\n") as f:
            f.writelines(text)
    return path
