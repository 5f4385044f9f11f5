"""Hair exports: one call for every format, chosen by the file extension (issues 4 and 13).

The end of the pipeline (paper Section 3: the solved guide strands and the interpolated render
strands) leaves photohair through these writers, so that Blender, Houdini, Unreal and offline
renderers can read the hair.  Each format has its own module:

* ``photohair.io.usd``: USD ``BasisCurves`` (``.usda`` / ``.usdc`` / ``.usd``);
* ``photohair.io.alembic``: an Alembic groom for Unreal (``.abc``; the ``alembic`` extra);
* ``photohair.io.cyhair``: cyHair ``.hair`` (writer and reader);
* ``photohair.io.polylines``: PLY with edges and OBJ with ``l i j`` segments.

Every writer takes the same input (``photohair.io.curves``): strands as an ``(S, n, 3)`` array or
a list of ``(n_i, 3)`` arrays, root first, **metres, in photohair's frame** (+Y up, the face toward
+Z; docs/conventions.md); widths (diameters, metres) and colours (sRGB 0..1) constant, per strand
or per vertex; and a :class:`~photohair.io.curves.FileFrame` saying where the points go in the
file: an offset (``photohair build`` passes ``-Head.translation_m``, which puts the hair in the
head mesh file's own frame), the up axis and the units (metres or centimetres).  Each file is
written to a temporary file beside the destination and renamed: a failed export never leaves a
half-written file.
"""

from __future__ import annotations

from pathlib import Path

from photohair.errors import ExportError
from photohair.io.alembic import write_alembic
from photohair.io.curves import DEFAULT_WIDTH_M, FileFrame, as_curves, is_scalar
from photohair.io.cyhair import (HAIR_COLORS_BIT, HAIR_HEADER_FORMAT, HAIR_HEADER_SIZE,
                                 HAIR_POINTS_BIT, HAIR_SEGMENTS_BIT, HAIR_THICKNESS_BIT,
                                 HAIR_TRANSPARENCY_BIT, HairFileData, read_hair_file,
                                 write_hair_file)
from photohair.io.polylines import write_obj, write_ply
from photohair.io.usd import USD_EXTENSIONS, write_usd

__all__ = [
    "DEFAULT_WIDTH_M", "HAIR_HEADER_FORMAT", "HAIR_HEADER_SIZE", "HAIR_SEGMENTS_BIT",
    "HAIR_POINTS_BIT", "HAIR_THICKNESS_BIT", "HAIR_TRANSPARENCY_BIT", "HAIR_COLORS_BIT",
    "HairFileData", "FileFrame", "export_hair", "write_usd", "write_hair_file", "write_ply",
    "write_obj", "write_alembic", "read_hair_file", "EXPORT_EXTENSIONS", "guides_path",
]

EXPORT_EXTENSIONS = USD_EXTENSIONS + (".abc", ".hair", ".ply", ".obj")


def guides_path(path) -> Path:
    """``NAME.guides.EXT`` beside ``NAME.EXT``: where .hair and .ply exports put the guides."""
    path = Path(path)
    return path.with_name(f"{path.stem}.guides{path.suffix}")


def export_hair(path, strands, *, guides=None, widths_m=DEFAULT_WIDTH_M, colours=None,
                guide_widths_m=None, guide_colours=None, up_axis: str = "Y", units: str = "m",
                offset_m=(0.0, 0.0, 0.0)) -> tuple:
    """Export hair strands to a file chosen by its extension.

    Parameters
    ----------
    path : path
        ``.usda``, ``.usdc``, ``.usd`` (USD BasisCurves), ``.abc`` (Alembic groom, needs the
        ``alembic`` extra), ``.hair`` (cyHair), ``.ply`` (vertices and edges) or ``.obj``.
    strands : (S, n, 3) array or sequence of (n_i, 3) arrays
        Render strands, metres, photohair's frame, root first; strands may differ in length.
    guides : same, optional
        Guide strands: their own prim or object (USD ``/hair/guides`` with purpose guide,
        Alembic ``/hair/guides`` with ``groom_guide = 1``, OBJ ``o guides``), or a sibling file
        ``NAME.guides.hair`` / ``NAME.guides.ply``.
    widths_m : float or array
        Strand diameters, metres: scalar, per strand (S,) or per vertex. Not stored in OBJ.
    colours : array or None
        sRGB 0..1: (3,), per strand (S, 3) or per vertex.  USD, Alembic and cyHair store them
        linear, PLY (uchar) and OBJ as sRGB.
    guide_widths_m, guide_colours : optional
        The guides' own; default ``widths_m`` when it is a scalar (else DEFAULT_WIDTH_M), and
        ``colours`` when it is one colour for all (else none).
    up_axis : {"Y", "Z"}
        "Y" (default) keeps photohair's axes; "Z" rotates to Z up, the face toward -Y.
    units : {"m", "cm"}
        Metres (default) or centimetres (USD ``metersPerUnit = 0.01``; Unreal's unit).
    offset_m : 3 floats
        Added to every point (metres, photohair axes) before the axis and unit conversion.

    Returns
    -------
    tuple of pathlib.Path
        The files written (the strands file first).

    Raises
    ------
    ExportError
        Unknown extension, empty or malformed strands, bad widths, colours or frame, or the
        Alembic extra missing for ``.abc``.
    """
    import numpy as np

    path = Path(path)
    ext = path.suffix.lower()
    if ext not in EXPORT_EXTENSIONS:
        raise ExportError(f"{path}: unknown export extension {ext or '(none)'!s}; use one of "
                          + ", ".join(EXPORT_EXTENSIONS))
    frame = FileFrame(offset_m, up_axis, units)
    gw = guide_widths_m if guide_widths_m is not None else (
        widths_m if is_scalar(widths_m) else DEFAULT_WIDTH_M)
    gc = guide_colours
    if gc is None and colours is not None and np.shape(colours) == (3,):
        gc = colours
    if ext in USD_EXTENSIONS:
        return (write_usd(path, strands, guides=guides, widths_m=widths_m, colours=colours,
                          guide_widths_m=gw, guide_colours=gc, frame=frame),)
    if ext == ".abc":
        return (write_alembic(path, strands, guides=guides, widths_m=widths_m, colours=colours,
                              guide_widths_m=gw, guide_colours=gc, frame=frame),)
    if ext == ".obj":
        return (write_obj(path, strands, guides=guides, colours=colours, frame=frame),)
    writer = write_hair_file if ext == ".hair" else write_ply
    if guides is not None:  # validate both before writing either
        as_curves(guides, "guides")
    out = [writer(path, strands, widths_m=widths_m, colours=colours, frame=frame)]
    if guides is not None:
        out.append(writer(guides_path(path), guides, widths_m=gw, colours=gc, frame=frame))
    return tuple(out)
