"""Hair exports: USD BasisCurves, cyHair ``.hair``, PLY with edges and OBJ polylines (issue 4 part 9).

The end of the pipeline (paper Section 3: the solved guide strands and the interpolated render
strands) leaves photohair through these writers, so that Blender, Houdini, Unreal and offline
renderers can read the hair.  Every writer takes the same input:

* ``strands``: an ``(S, n, 3)`` float array, or a sequence of ``(n_i, 3)`` arrays of different
  lengths (cut strands are shorter), root first, **metres**, in photohair's frame: **+Y up**, the
  face toward **+Z** (docs/conventions.md);
* ``widths_m``: strand diameter in metres, a scalar, one per strand ``(S,)`` or one per vertex
  (``(N,)`` flat, ``(S, n)``, or a sequence of ``(n_i,)``);
* ``colours``: optional linear-ish sRGB in 0..1, one ``(3,)``, per strand ``(S, 3)`` or per vertex
  (``(N, 3)``, ``(S, n, 3)`` or a sequence of ``(n_i, 3)``).

Units and axes, format by format (what carries them, what the user must do):

* **USD** (``.usda``/``.usdc``/``.usd``): the stage says ``metersPerUnit = 1`` and
  ``upAxis = "Y"``; Blender, Houdini, usdview and Unreal's USD importer read both and convert.
  Render strands are ``/hair/strands``, guides ``/hair/guides`` with purpose ``guide`` (hidden in
  renders, shown in viewports with guides on).
* **cyHair** ``.hair``: the format has no units or axes.  Values are metres, +Y up; scale by 100
  for a centimetre scene, rotate +90 degrees about X for a Z-up one (or pass ``up_axis="Z"``).
  Guides go to a sibling file ``NAME.guides.hair``.
* **PLY** (binary little-endian, ``vertex`` + ``edge`` elements): Blender imports the edges as
  loose edges; its PLY importer assumes Z-up, so set *Up Axis: Y* (and *Forward Axis: -Z*) on
  import, or export with ``up_axis="Z"``.  Guides go to ``NAME.guides.ply``.
* **OBJ** (``v`` and ``l`` lines, ``o strands`` / ``o guides``): metres, +Y up, which is what
  Blender's OBJ importer expects by default (Y up, -Z forward); it has no widths.

``up_axis="Z"`` rotates the points +90 degrees about X, ``(x, y, z) -> (x, -z, y)`` (Blender's
convention: Z up, the face toward -Y, i.e. toward Blender's front view); for USD it also sets
``upAxis = "Z"``.  Unreal is Z-up in centimetres: import the USD file (the metadata converts it)
or scale an OBJ/PLY by 100 on import.

All writers write to a temporary file beside the destination and rename it, so a failed export
never leaves a half-written file.
"""

from __future__ import annotations

import os
import struct
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from photohair.errors import ExportError

__all__ = [
    "DEFAULT_WIDTH_M", "HAIR_HEADER_FORMAT", "HAIR_HEADER_SIZE", "HAIR_SEGMENTS_BIT",
    "HAIR_POINTS_BIT", "HAIR_THICKNESS_BIT", "HAIR_TRANSPARENCY_BIT", "HAIR_COLORS_BIT",
    "HairFileData", "export_hair", "write_usd", "write_hair_file", "write_ply", "write_obj",
    "read_hair_file", "EXPORT_EXTENSIONS",
]

#: Default strand diameter, metres (a typical hair fibre, 60 um; the Settings default).
DEFAULT_WIDTH_M = 6e-5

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
_HAIR_INFO = b"photohair hair strands; units: metres; +Y up, face toward +Z"
_HAIR_INFO_Z = b"photohair hair strands; units: metres; +Z up, face toward -Y"

EXPORT_EXTENSIONS = (".usda", ".usdc", ".usd", ".hair", ".ply", ".obj")


# --------------------------------------------------------------------------------------------
# Input normalisation
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Curves:
    """Strands flattened: points (N, 3) float64, counts (S,) int64, offsets (S + 1,)."""

    points: np.ndarray
    counts: np.ndarray
    offsets: np.ndarray

    @property
    def n_strands(self) -> int:
        return len(self.counts)

    @property
    def n_points(self) -> int:
        return len(self.points)


def _as_curves(strands, what: str = "strands") -> _Curves:
    if isinstance(strands, np.ndarray):
        if strands.ndim != 3 or strands.shape[2] != 3:
            raise ExportError(f"{what} must be an (S, n, 3) array or a list of (n_i, 3) arrays, "
                              f"got an array of shape {strands.shape}")
        S, n, _ = strands.shape
        if S == 0:
            raise ExportError(f"{what} is empty: there are no strands to export")
        pts = np.asarray(strands, dtype=np.float64).reshape(-1, 3)
        counts = np.full(S, n, dtype=np.int64)
    else:
        try:
            arrays = [np.asarray(s, dtype=np.float64) for s in strands]
        except (TypeError, ValueError) as e:
            raise ExportError(f"{what} must be an (S, n, 3) array or a list of (n_i, 3) arrays "
                              f"of numbers: {e}") from None
        if not arrays:
            raise ExportError(f"{what} is empty: there are no strands to export")
        for i, a in enumerate(arrays):
            if a.ndim != 2 or a.shape[1] != 3:
                raise ExportError(f"{what}[{i}] must be an (n, 3) array of points, got shape "
                                  f"{a.shape}")
        counts = np.array([len(a) for a in arrays], dtype=np.int64)
        pts = np.concatenate(arrays, axis=0)
    short = np.flatnonzero(counts < 2)
    if len(short):
        raise ExportError(f"{what}[{short[0]}] has {counts[short[0]]} point(s); every strand "
                          f"needs at least 2 ({len(short)} strand(s) too short)")
    bad = np.flatnonzero(~np.isfinite(pts).all(axis=1))
    if len(bad):
        strand = int(np.searchsorted(np.cumsum(counts), bad[0], side="right"))
        raise ExportError(f"{what}: {len(bad)} point(s) are NaN or infinite (first in strand "
                          f"{strand})")
    offsets = np.concatenate([[0], np.cumsum(counts)])
    return _Curves(pts, counts, offsets)


def _per_item(value, curves: _Curves, what: str, item_shape: tuple, low: float,
              high: float | None, low_open: bool):
    """Normalise a per-curve attribute -> (interpolation, array).

    interpolation is "constant" (array (1, *item)), "uniform" ((S, *item)) or
    "vertex" ((N, *item)).
    """
    S, N = curves.n_strands, curves.n_points
    try:
        arr = np.asarray(value, dtype=np.float64)
        ragged = False
    except ValueError:  # a ragged sequence: one array per strand
        ragged = isinstance(value, (list, tuple))
        if not ragged:
            raise ExportError(f"{what} must be numbers") from None
    except TypeError as e:
        raise ExportError(f"{what} must be numbers: {e}") from None
    if ragged:
        if len(value) != S:
            raise ExportError(f"{what}: {len(value)} per-strand arrays for {S} strands")
        try:
            parts = [np.asarray(v, dtype=np.float64) for v in value]
        except (TypeError, ValueError) as e:
            raise ExportError(f"{what}: {e}") from None
        for i, p in enumerate(parts):
            if p.shape != (int(curves.counts[i]),) + item_shape:
                raise ExportError(f"{what}[{i}] must have shape "
                                  f"{(int(curves.counts[i]),) + item_shape} (one per vertex of "
                                  f"strand {i}), got {p.shape}")
        arr, interp = np.concatenate(parts, axis=0), "vertex"
    elif arr.shape == item_shape:
        arr, interp = arr.reshape((1,) + item_shape), "constant"
    elif arr.shape == (S,) + item_shape:
        interp = "uniform"
    elif arr.shape == (N,) + item_shape:
        interp = "vertex"
    elif np.all(curves.counts == curves.counts[0]) and \
            arr.shape == (S, int(curves.counts[0])) + item_shape:
        arr, interp = arr.reshape((N,) + item_shape), "vertex"
    else:
        raise ExportError(
            f"{what} has shape {arr.shape}; expected {item_shape or 'a scalar'} (one for "
            f"all), {(S,) + item_shape} (per strand) or {(N,) + item_shape} (per vertex)")
    ok = np.isfinite(arr) & ((arr > low) if low_open else (arr >= low))
    if high is not None:
        ok &= arr <= high
    if not ok.all():
        rng = f"{'>' if low_open else '>='} {low:g}" + ("" if high is None else f" and <= {high:g}")
        raise ExportError(f"{what}: {int((~ok).sum())} value(s) are not finite numbers {rng}")
    return interp, arr


def _is_scalar(value) -> bool:
    return isinstance(value, (int, float, np.number)) or (
        isinstance(value, np.ndarray) and value.ndim == 0)


def _widths(widths_m, curves, what="widths_m"):
    return _per_item(widths_m, curves, what, (), 0.0, None, True)


def _colours(colours, curves, what="colours"):
    if colours is None:
        return None
    return _per_item(colours, curves, what, (3,), 0.0, 1.0, False)


def _expand(interp: str, arr: np.ndarray, curves: _Curves) -> np.ndarray:
    """Attribute -> one value per vertex."""
    if interp == "vertex":
        return arr
    if interp == "uniform":
        return np.repeat(arr, curves.counts, axis=0)
    return np.broadcast_to(arr, (curves.n_points,) + arr.shape[1:])


def _axis_points(points: np.ndarray, up_axis: str) -> np.ndarray:
    if up_axis == "Y":
        return points
    if up_axis == "Z":  # +90 degrees about X: (x, y, z) -> (x, -z, y)
        return np.stack([points[:, 0], -points[:, 2], points[:, 1]], axis=1)
    raise ExportError(f"up_axis must be \"Y\" or \"Z\", got {up_axis!r}")


def _temp_beside(path: Path) -> str:
    fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".",
                               prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    return tmp


def _commit(tmp: str, path: Path) -> None:
    os.chmod(tmp, 0o644)
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)  # the bytes are on disk before the name points at them
    finally:
        os.close(fd)
    os.replace(tmp, path)


#: Temporary export files older than this (seconds) were left by a killed export: removed.
STALE_TEMP_AGE_S = 30.0


def _clean_stale_temps(path: Path) -> None:
    """Remove ``.STEM.*SUFFIX`` temps beside ``path`` that a killed export left behind."""
    import time
    folder = path.parent if str(path.parent) else Path(".")
    now = time.time()
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for e in entries:
        if e.name.startswith(f".{path.stem}.") and e.name.endswith(path.suffix):
            try:
                if e.is_file(follow_symlinks=False) and now - e.stat().st_mtime > STALE_TEMP_AGE_S:
                    os.unlink(e.path)
            except OSError:
                pass


class _AtomicTarget:
    """Context manager yielding a temp path beside ``path``; renamed over it on success."""

    def __init__(self, path: Path):
        self.path = Path(path)

    def __enter__(self) -> str:
        if not self.path.parent.is_dir() and str(self.path.parent):
            raise ExportError(f"cannot write {self.path}: folder {self.path.parent} does not "
                              f"exist")
        _clean_stale_temps(self.path)
        self.tmp = _temp_beside(self.path)
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                _commit(self.tmp, self.path)
        finally:
            try:
                os.unlink(self.tmp)
            except FileNotFoundError:  # renamed: nothing left behind
                pass
        return False


# --------------------------------------------------------------------------------------------
# USD
# --------------------------------------------------------------------------------------------

def _usd_curves(stage, prim_path, curves, widths, colours, up_axis, purpose=None):
    from pxr import UsdGeom, Vt, Gf  # noqa: F401  (pxr is heavy; import on use)

    pts = _axis_points(curves.points, up_axis).astype(np.float32)
    c = UsdGeom.BasisCurves.Define(stage, prim_path)
    c.CreateTypeAttr(UsdGeom.Tokens.linear)
    c.CreateWrapAttr(UsdGeom.Tokens.nonperiodic)
    c.CreateCurveVertexCountsAttr(Vt.IntArray.FromNumpy(curves.counts.astype(np.int32)))
    c.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pts)))
    interp, w = widths
    c.CreateWidthsAttr(Vt.FloatArray.FromNumpy(np.ascontiguousarray(w, dtype=np.float32)))
    c.SetWidthsInterpolation({"constant": UsdGeom.Tokens.constant,
                              "uniform": UsdGeom.Tokens.uniform,
                              "vertex": UsdGeom.Tokens.vertex}[interp])
    half = float(w.max()) / 2.0
    lo, hi = pts.min(axis=0) - half, pts.max(axis=0) + half
    c.CreateExtentAttr(Vt.Vec3fArray.FromNumpy(np.stack([lo, hi]).astype(np.float32)))
    if colours is not None:
        cinterp, col = colours
        pv = c.CreateDisplayColorPrimvar({"constant": UsdGeom.Tokens.constant,
                                          "uniform": UsdGeom.Tokens.uniform,
                                          "vertex": UsdGeom.Tokens.vertex}[cinterp])
        pv.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(col, dtype=np.float32)))
    if purpose is not None:
        c.CreatePurposeAttr(purpose)
    return c


def write_usd(path, strands, *, guides=None, widths_m=DEFAULT_WIDTH_M, colours=None,
              guide_widths_m=None, up_axis: str = "Y") -> Path:
    """Write strands (and guides) as USD BasisCurves (``type = linear``).

    Parameters
    ----------
    path : path
        ``.usda`` (text), ``.usdc`` or ``.usd`` (binary crate).
    strands : (S, n, 3) array or sequence of (n_i, 3) arrays
        Render strands, metres, +Y up, root first.
    guides : same, optional
        Guide strands, written as ``/hair/guides`` with purpose ``guide``.
    widths_m : float or array
        Diameters, metres (USD ``widths`` are diameters); constant, per strand (uniform) or per
        vertex.
    colours : array or None
        ``primvars:displayColor`` (constant, uniform or vertex).
    guide_widths_m : float or array or None
        Guide diameters; default: ``widths_m`` if it is a scalar, else DEFAULT_WIDTH_M.
    up_axis : {"Y", "Z"}
        Stage up axis; "Z" also rotates the points (see the module docstring).

    Returns
    -------
    pathlib.Path

    Notes
    -----
    Stage metadata: ``metersPerUnit = 1.0``, ``upAxis`` as chosen, default prim ``/hair``.
    """
    from pxr import Usd, UsdGeom

    path = Path(path)
    if path.suffix.lower() not in (".usda", ".usdc", ".usd"):
        raise ExportError(f"{path}: a USD file must end in .usda, .usdc or .usd")
    curves = _as_curves(strands)
    widths = _widths(widths_m, curves)
    cols = _colours(colours, curves)
    gcurves = gwidths = None
    if guides is not None:
        gcurves = _as_curves(guides, "guides")
        gw = guide_widths_m if guide_widths_m is not None else (
            widths_m if _is_scalar(widths_m) else DEFAULT_WIDTH_M)
        gwidths = _widths(gw, gcurves, "guide_widths_m")
    _axis_points(curves.points[:1], up_axis)  # validates up_axis

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y if up_axis == "Y" else UsdGeom.Tokens.z)
    root = UsdGeom.Xform.Define(stage, "/hair")
    stage.SetDefaultPrim(root.GetPrim())
    stage.GetRootLayer().documentation = (
        "photohair hair: render strands /hair/strands, guides /hair/guides (purpose guide); "
        "metres, " + ("+Y up, face toward +Z" if up_axis == "Y" else "+Z up, face toward -Y"))
    _usd_curves(stage, "/hair/strands", curves, widths, cols, up_axis)
    if gcurves is not None:
        _usd_curves(stage, "/hair/guides", gcurves, gwidths, None, up_axis,
                    purpose=UsdGeom.Tokens.guide)
    with _AtomicTarget(path) as tmp:
        fmt = {".usda": "usda", ".usdc": "usdc", ".usd": "usdc"}[path.suffix.lower()]
        if not stage.GetRootLayer().Export(tmp, args={"format": fmt}):
            raise ExportError(f"USD could not write {path}")
    return path


# --------------------------------------------------------------------------------------------
# cyHair
# --------------------------------------------------------------------------------------------

def _hair_bytes(curves, widths, colours, up_axis) -> bytes:
    segments = curves.counts - 1
    if segments.max() > 0xFFFF:
        raise ExportError(f"a .hair strand has at most 65535 segments; one has "
                          f"{int(segments.max())}")
    if curves.n_strands > 0xFFFFFFFF or curves.n_points > 0xFFFFFFFF:
        raise ExportError("too many strands or points for a .hair file (32-bit counts)")
    flags = HAIR_SEGMENTS_BIT | HAIR_POINTS_BIT
    winterp, w = widths
    d_thickness = float(w[0]) if winterp == "constant" else DEFAULT_WIDTH_M
    if winterp != "constant":
        flags |= HAIR_THICKNESS_BIT
    d_colour = (1.0, 1.0, 1.0)
    if colours is not None:
        cinterp, c = colours
        if cinterp == "constant":
            d_colour = tuple(float(x) for x in c[0])
        else:
            flags |= HAIR_COLORS_BIT
    info = _HAIR_INFO if up_axis == "Y" else _HAIR_INFO_Z
    header = struct.pack(HAIR_HEADER_FORMAT, b"HAIR", curves.n_strands, curves.n_points, flags,
                         int(segments[0]), d_thickness, 0.0, *d_colour, info)
    parts = [header, segments.astype("<u2").tobytes(),
             _axis_points(curves.points, up_axis).astype("<f4").tobytes()]
    if flags & HAIR_THICKNESS_BIT:
        parts.append(_expand(winterp, w, curves).astype("<f4").tobytes())
    if flags & HAIR_COLORS_BIT:
        parts.append(np.ascontiguousarray(_expand(cinterp, c, curves)).astype("<f4").tobytes())
    return b"".join(parts)


def write_hair_file(path, strands, *, widths_m=DEFAULT_WIDTH_M, colours=None,
                    up_axis: str = "Y") -> Path:
    """Write strands to a cyHair ``.hair`` file (Cem Yuksel's format, little-endian).

    The segments and points arrays are always written; thickness (= ``widths_m``, metres) and
    colours are per-point arrays when they vary, else the header defaults.  No transparency
    array (default 0).  The format has no units or axes: values are metres, +Y up (the 88-byte
    info string says so), or Z-up with ``up_axis="Z"``.
    """
    path = Path(path)
    curves = _as_curves(strands)
    data = _hair_bytes(curves, _widths(widths_m, curves), _colours(colours, curves), up_axis)
    with _AtomicTarget(path) as tmp:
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


# --------------------------------------------------------------------------------------------
# PLY and OBJ
# --------------------------------------------------------------------------------------------

def _edges(curves: _Curves) -> np.ndarray:
    """(E, 2) vertex index pairs of consecutive points within each strand."""
    starts = np.arange(curves.n_points - 1)
    last = curves.offsets[1:] - 1  # last vertex of each strand: no edge to the next strand
    keep = np.ones(curves.n_points - 1, dtype=bool)
    keep[last[:-1]] = False
    starts = starts[keep]
    return np.stack([starts, starts + 1], axis=1)


def write_ply(path, strands, *, widths_m=DEFAULT_WIDTH_M, colours=None,
              up_axis: str = "Y") -> Path:
    """Write strands as a binary little-endian PLY with ``vertex`` and ``edge`` elements.

    Vertex properties: ``x, y, z`` float32 (metres), ``width`` float32 (metres), and
    ``red, green, blue`` uchar when colours are given; edges ``vertex1, vertex2`` int32.
    Blender imports the edges as loose edges (choose *Up Axis: Y* on import, or write with
    ``up_axis="Z"``).
    """
    from plyfile import PlyData, PlyElement

    path = Path(path)
    curves = _as_curves(strands)
    winterp, w = _widths(widths_m, curves)
    cols = _colours(colours, curves)
    pts = _axis_points(curves.points, up_axis)
    dtype = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("width", "<f4")]
    if cols is not None:
        dtype += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    vert = np.empty(curves.n_points, dtype=dtype)
    vert["x"], vert["y"], vert["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    vert["width"] = _expand(winterp, w, curves)
    if cols is not None:
        rgb = np.round(_expand(cols[0], cols[1], curves) * 255.0).astype(np.uint8)
        vert["red"], vert["green"], vert["blue"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    e = _edges(curves)
    edges = np.empty(len(e), dtype=[("vertex1", "<i4"), ("vertex2", "<i4")])
    edges["vertex1"], edges["vertex2"] = e[:, 0], e[:, 1]
    ply = PlyData([PlyElement.describe(vert, "vertex"), PlyElement.describe(edges, "edge")],
                  text=False, byte_order="<",
                  comments=["photohair hair strands: metres, "
                            + ("+Y up, face toward +Z" if up_axis == "Y"
                               else "+Z up, face toward -Y")])
    with _AtomicTarget(path) as tmp:
        ply.write(tmp)
    return path


def _obj_block(curves: _Curves, colours, up_axis: str, first_index: int, name: str) -> str:
    pts = _axis_points(curves.points, up_axis)
    if colours is not None:
        rgb = _expand(colours[0], colours[1], curves)
        data, row = np.concatenate([pts, rgb], axis=1), "v %.9g %.9g %.9g %.4g %.4g %.4g\n"
    else:
        data, row = pts, "v %.9g %.9g %.9g\n"
    # one %-format over all rows: ~2x faster than formatting row by row
    vtext = (row * len(data)) % tuple(data.ravel().tolist())
    lfmt = "".join(["l" + " %d" * int(c) + "\n" for c in curves.counts])
    ltext = lfmt % tuple(range(first_index, first_index + curves.n_points))
    return f"o {name}\n" + vtext + ltext


def write_obj(path, strands, *, guides=None, colours=None, up_axis: str = "Y") -> Path:
    """Write strands as OBJ polylines: ``v x y z [r g b]`` and ``l i j k ...`` lines.

    Metres, +Y up (Blender's OBJ importer default), object ``strands`` and, with guides, object
    ``guides``.  OBJ has no widths; vertex colours use the common ``v x y z r g b`` extension.
    """
    path = Path(path)
    curves = _as_curves(strands)
    cols = _colours(colours, curves)
    gcurves = _as_curves(guides, "guides") if guides is not None else None
    frame = "+Y up, face toward +Z" if up_axis == "Y" else "+Z up, face toward -Y"
    text = [f"# photohair hair strands: polylines, units metres, {frame}\n"
            f"# {curves.n_strands} strands, {curves.n_points} vertices\n",
            _obj_block(curves, cols, up_axis, 1, "strands")]
    if gcurves is not None:
        text.append(_obj_block(gcurves, None, up_axis, curves.n_points + 1, "guides"))
    with _AtomicTarget(path) as tmp:
        with open(tmp, "w", encoding="ascii", newline="\n") as f:
            f.writelines(text)
    return path


# --------------------------------------------------------------------------------------------
# Dispatch
# --------------------------------------------------------------------------------------------

def _guides_path(path: Path) -> Path:
    return path.with_name(f"{path.stem}.guides{path.suffix}")


def export_hair(path, strands, *, guides=None, widths_m=DEFAULT_WIDTH_M, colours=None,
                guide_widths_m=None, up_axis: str = "Y") -> tuple:
    """Export hair strands to a file chosen by its extension.

    Parameters
    ----------
    path : path
        ``.usda``, ``.usdc``, ``.usd`` (USD BasisCurves), ``.hair`` (cyHair), ``.ply`` (vertices
        and edges) or ``.obj`` (polylines).
    strands : (S, n, 3) array or sequence of (n_i, 3) arrays
        Render strands, metres, +Y up, face toward +Z, root first; strands may differ in length.
    guides : same, optional
        Guide strands: a separate prim (USD, ``/hair/guides``, purpose guide), a separate object
        (OBJ, ``o guides``), or a sibling file ``NAME.guides.hair`` / ``NAME.guides.ply``.
    widths_m : float or array
        Strand diameters, metres: scalar, per strand (S,) or per vertex. Not stored in OBJ.
    colours : array or None
        sRGB 0..1: (3,), per strand (S, 3) or per vertex.
    guide_widths_m : float or array or None
        Guide diameters; default ``widths_m`` when it is a scalar, else DEFAULT_WIDTH_M.
    up_axis : {"Y", "Z"}
        "Y" (default) writes photohair's frame; "Z" rotates to Z-up, face toward -Y (Blender).

    Returns
    -------
    tuple of pathlib.Path
        The files written (the strands file first).

    Raises
    ------
    ExportError
        Unknown extension, empty or malformed strands, bad widths or colours.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in EXPORT_EXTENSIONS:
        raise ExportError(f"{path}: unknown export extension {ext or '(none)'!s}; use one of "
                          + ", ".join(EXPORT_EXTENSIONS))
    gw = guide_widths_m if guide_widths_m is not None else (
        widths_m if _is_scalar(widths_m) else DEFAULT_WIDTH_M)
    if ext in (".usda", ".usdc", ".usd"):
        return (write_usd(path, strands, guides=guides, widths_m=widths_m, colours=colours,
                          guide_widths_m=gw, up_axis=up_axis),)
    if ext == ".obj":
        return (write_obj(path, strands, guides=guides, colours=colours, up_axis=up_axis),)
    writer = write_hair_file if ext == ".hair" else write_ply
    if guides is not None:  # validate both before writing either
        _as_curves(guides, "guides")
    out = [writer(path, strands, widths_m=widths_m, colours=colours, up_axis=up_axis)]
    if guides is not None:
        out.append(writer(_guides_path(path), guides, widths_m=gw, up_axis=up_axis))
    return tuple(out)
