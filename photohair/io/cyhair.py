"""cyHair ``.hair`` export and reader (Cem Yuksel's format, www.cemyuksel.com/research/hairmodels).

A 128-byte little-endian header, then the arrays its bit flags announce.  The format has no units
or axes: the 88-byte info string says which the file uses (metres or centimetres, +Y or +Z up).
Colours are the ``colors`` array (linear RGB, what hair renderers that read cyHair shade with) or
the header's default colour when constant; thickness is the strand diameter in file units.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from photohair.errors import ExportError
from photohair.io.curves import (DEFAULT_WIDTH_M, AtomicTarget, FileFrame, curve_set, expand, frame_of,
                                 srgb_to_linear)

__all__ = ["HAIR_HEADER_FORMAT", "HAIR_HEADER_SIZE", "HAIR_SEGMENTS_BIT", "HAIR_POINTS_BIT",
           "HAIR_THICKNESS_BIT", "HAIR_TRANSPARENCY_BIT", "HAIR_COLORS_BIT", "HairFileData",
           "write_hair_file", "read_hair_file"]

# cyHair (Cem Yuksel, www.cemyuksel.com/research/hairmodels): a 128-byte little-endian header
#   offset 0   char[4]   signature "HAIR"
#   offset 4   uint32    hair_count        (number of strands)
#   offset 8   uint32    point_count       (total number of points)
#   offset 12  uint32    arrays            (bit flags of the arrays that follow)
#   offset 16  uint32    d_segments        (segments per strand when there is no segments array)
#   offset 20  float32   d_thickness       (when there is no thickness array)
#   offset 24  float32   d_transparency    (when there is no transparency array)
#   offset 28  float32[3] d_color          (when there is no colour array)
#   offset 40  char[88]  info
# then, in this order and only when their bit is set: uint16 segments[hair_count],
# float32 points[3 * point_count], float32 thickness[point_count],
# float32 transparency[point_count], float32 colors[3 * point_count].
HAIR_HEADER_FORMAT = "<4sIIIIff3f88s"
HAIR_HEADER_SIZE = struct.calcsize(HAIR_HEADER_FORMAT)
assert HAIR_HEADER_SIZE == 128
HAIR_SEGMENTS_BIT = 1
HAIR_POINTS_BIT = 2
HAIR_THICKNESS_BIT = 4
HAIR_TRANSPARENCY_BIT = 8
HAIR_COLORS_BIT = 16


def _hair_bytes(curves, widths, colours, frame: FileFrame) -> bytes:
    segments = curves.counts - 1
    if segments.max() > 0xFFFF:
        raise ExportError(f"a .hair strand has at most 65535 segments; one has "
                          f"{int(segments.max())}")
    if curves.n_strands > 0xFFFFFFFF or curves.n_points > 0xFFFFFFFF:
        raise ExportError("too many strands or points for a .hair file (32-bit counts)")
    flags = HAIR_SEGMENTS_BIT | HAIR_POINTS_BIT
    winterp, w = widths
    w = frame.lengths(w)
    d_thickness = float(w[0]) if winterp == "constant" else float(np.median(w))
    if winterp != "constant":
        flags |= HAIR_THICKNESS_BIT
    d_colour = (1.0, 1.0, 1.0)
    lin = None
    if colours is not None:
        cinterp, c = colours
        lin = srgb_to_linear(c)
        if cinterp == "constant":
            d_colour = tuple(float(x) for x in lin[0])
        else:
            flags |= HAIR_COLORS_BIT
    info = ("photohair hair strands; " + frame.describe() + "; colours linear RGB").encode("ascii")
    header = struct.pack(HAIR_HEADER_FORMAT, b"HAIR", curves.n_strands, curves.n_points, flags,
                         int(segments[0]), d_thickness, 0.0, *d_colour, info[:88])
    parts = [header, segments.astype("<u2").tobytes(),
             frame.points(curves.points).astype("<f4").tobytes()]
    if flags & HAIR_THICKNESS_BIT:
        parts.append(expand(winterp, w, curves).astype("<f4").tobytes())
    if flags & HAIR_COLORS_BIT:
        parts.append(np.ascontiguousarray(expand(cinterp, lin, curves)).astype("<f4").tobytes())
    return b"".join(parts)


def write_hair_file(path, strands, *, widths_m=DEFAULT_WIDTH_M, colours=None,
                    frame: FileFrame | None = None) -> Path:
    """Write strands to a cyHair ``.hair`` file (little-endian).

    The segments and points arrays are always written; thickness (= ``widths_m`` in file
    units) and colours (given sRGB 0..1, stored linear) are per-point arrays when they vary,
    else the header defaults.  No transparency array (default 0).
    """
    path = Path(path)
    frame = frame_of(frame)
    cs = curve_set(strands, widths_m, colours)
    data = _hair_bytes(cs.curves, cs.widths, cs.colours, frame)
    with AtomicTarget(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
    return path


@dataclass(frozen=True)
class HairFileData:
    """Content of a cyHair ``.hair`` file, as stored (float32 arrays, file's own frame).

    Attributes
    ----------
    hair_count, point_count : int
        Header counts.
    flags : int
        Bit flags of the arrays present (HAIR_*_BIT).
    default_segments : int
    default_thickness, default_transparency : float
    default_colour : tuple of 3 floats
    info : str
        The 88-byte info string, up to its first NUL.
    segments : (hair_count,) uint16 array or None
    points : (point_count, 3) float32 array
    thickness, transparency : (point_count,) float32 array or None
    colours : (point_count, 3) float32 array or None
    """

    hair_count: int
    point_count: int
    flags: int
    default_segments: int
    default_thickness: float
    default_transparency: float
    default_colour: tuple
    info: str
    segments: np.ndarray | None
    points: np.ndarray
    thickness: np.ndarray | None
    transparency: np.ndarray | None
    colours: np.ndarray | None

    @property
    def counts(self) -> np.ndarray:
        """Points per strand, (hair_count,) int64."""
        if self.segments is not None:
            return self.segments.astype(np.int64) + 1
        return np.full(self.hair_count, self.default_segments + 1, dtype=np.int64)

    def strands(self) -> list:
        """The points split per strand: a list of (n_i, 3) float32 arrays."""
        return np.split(self.points, np.cumsum(self.counts)[:-1])


def read_hair_file(path) -> HairFileData:
    """Read a cyHair ``.hair`` file, checking its header and array sizes.

    Raises
    ------
    ExportError
        Not a HAIR file (signature), truncated arrays, unknown flag bits, counts that do not
        match the segments, or trailing bytes.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise ExportError(f"cannot read {path}: {e}") from None
    if len(raw) < HAIR_HEADER_SIZE:
        raise ExportError(f"{path}: {len(raw)} bytes is shorter than the 128-byte HAIR header")
    (sig, hair_count, point_count, flags, d_seg, d_thick, d_transp, r, g, b,
     info) = struct.unpack_from(HAIR_HEADER_FORMAT, raw, 0)
    if sig != b"HAIR":
        raise ExportError(f"{path}: not a cyHair file (signature {sig!r}, expected b'HAIR')")
    known = (HAIR_SEGMENTS_BIT | HAIR_POINTS_BIT | HAIR_THICKNESS_BIT | HAIR_TRANSPARENCY_BIT
             | HAIR_COLORS_BIT)
    if flags & ~known:
        raise ExportError(f"{path}: unknown array flag bits {flags & ~known:#x} in the header")
    if not flags & HAIR_POINTS_BIT:
        raise ExportError(f"{path}: the header says there is no points array")
    pos = HAIR_HEADER_SIZE

    def take(dtype, count, name):
        nonlocal pos
        nbytes = np.dtype(dtype).itemsize * count
        if pos + nbytes > len(raw):
            raise ExportError(f"{path}: truncated {name} array (needs {nbytes} bytes at offset "
                              f"{pos}, file has {len(raw)})")
        arr = np.frombuffer(raw, dtype=dtype, count=count, offset=pos).copy()
        pos += nbytes
        return arr

    segments = take("<u2", hair_count, "segments") if flags & HAIR_SEGMENTS_BIT else None
    expected = (int(segments.astype(np.int64).sum()) + hair_count if segments is not None
                else hair_count * (d_seg + 1))
    if expected != point_count:
        raise ExportError(f"{path}: the segments give {expected} points but the header says "
                          f"{point_count}")
    points = take("<f4", 3 * point_count, "points").reshape(-1, 3)
    thickness = take("<f4", point_count, "thickness") if flags & HAIR_THICKNESS_BIT else None
    transp = take("<f4", point_count, "transparency") if flags & HAIR_TRANSPARENCY_BIT else None
    colours = (take("<f4", 3 * point_count, "colors").reshape(-1, 3)
               if flags & HAIR_COLORS_BIT else None)
    if pos != len(raw):
        raise ExportError(f"{path}: {len(raw) - pos} unexpected bytes after the arrays")
    return HairFileData(hair_count, point_count, flags, d_seg, d_thick, d_transp, (r, g, b),
                        info.split(b"\0", 1)[0].decode("ascii", "replace"), segments, points,
                        thickness, transp, colours)
