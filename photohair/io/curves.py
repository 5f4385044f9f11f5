"""Strand arrays as the writers need them: validated, flattened, with their file frame.

Every export (``photohair.io.exports`` and the per-format writers) takes strands as an
``(S, n, 3)`` array or a list of ``(n_i, 3)`` arrays, root first, metres, in photohair's frame
(+Y up, the face toward +Z, docs/conventions.md); widths and colours constant, per strand or per
vertex.  This module checks and flattens them (:func:`as_curves`, :func:`widths_attr`,
:func:`colours_attr`; :func:`curve_set` and :func:`groom_sets` do all three for a writer),
says where the points go in the file (:class:`FileFrame`: the head mesh file's own frame, up
axis, metres or centimetres) and writes each file atomically (:class:`AtomicTarget`).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from photohair.errors import ExportError

__all__ = ["Curves", "CurveSet", "FileFrame", "AtomicTarget", "as_curves", "widths_attr",
           "colours_attr", "curve_set", "groom_sets", "expand", "is_scalar", "DEFAULT_WIDTH_M",
           "srgb_to_linear", "frame_of", "UNITS"]

#: Default strand diameter, metres (a typical hair fibre, 60 um; the Settings default).
DEFAULT_WIDTH_M = 6e-5
#: Length units an export can be written in -> file units per metre.
UNITS = {"m": 1.0, "cm": 100.0}


@dataclass(frozen=True)
class Curves:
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


def as_curves(strands, what: str = "strands") -> Curves:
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
    return Curves(pts, counts, offsets)


def per_item(value, curves: Curves, what: str, item_shape: tuple, low: float,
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


def is_scalar(value) -> bool:
    return isinstance(value, (int, float, np.number)) or (
        isinstance(value, np.ndarray) and value.ndim == 0)


def widths_attr(widths_m, curves, what="widths_m"):
    return per_item(widths_m, curves, what, (), 0.0, None, True)


def colours_attr(colours, curves, what="colours"):
    if colours is None:
        return None
    return per_item(colours, curves, what, (3,), 0.0, 1.0, False)


@dataclass(frozen=True)
class CurveSet:
    """Strands (or guides) checked for a writer, with their widths and colours.

    ``widths`` and ``colours`` are ``(interpolation, array)`` as :func:`per_item` returns them
    ("constant", "uniform" = per strand, "vertex"); ``colours`` is None when none were given.
    """

    curves: Curves
    widths: tuple
    colours: tuple | None


def curve_set(strands, widths_m=DEFAULT_WIDTH_M, colours=None, *,
              guides: bool = False) -> CurveSet:
    """Check and flatten strands with their widths and colours (messages name ``guide_*``
    arguments when ``guides``)."""
    what, prefix = ("guides", "guide_") if guides else ("strands", "")
    curves = as_curves(strands, what)
    return CurveSet(curves, widths_attr(widths_m, curves, f"{prefix}widths_m"),
                    colours_attr(colours, curves, f"{prefix}colours"))


def groom_sets(strands, guides=None, *, widths_m=DEFAULT_WIDTH_M, colours=None,
               guide_widths_m=DEFAULT_WIDTH_M,
               guide_colours=None) -> tuple[CurveSet, CurveSet | None]:
    """The render strands and the guides (None without guides) of a groom export, checked."""
    strand_set = curve_set(strands, widths_m, colours)
    guide_set = None if guides is None else curve_set(guides, guide_widths_m, guide_colours,
                                                      guides=True)
    return strand_set, guide_set


def expand(interp: str, arr: np.ndarray, curves: Curves) -> np.ndarray:
    """Attribute -> one value per vertex."""
    if interp == "vertex":
        return arr
    if interp == "uniform":
        return np.repeat(arr, curves.counts, axis=0)
    return np.broadcast_to(arr, (curves.n_points,) + arr.shape[1:])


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


class AtomicTarget:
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


def srgb_to_linear(c) -> np.ndarray:
    """sRGB 0..1 -> linear RGB (what USD ``displayColor``, Alembic and cyHair colours hold)."""
    from photohair.render.shading import srgb_to_linear as conv  # light: pyrender loads lazily

    return conv(c)


@dataclass(frozen=True)
class FileFrame:
    """Where photohair's points go in a file: ``p_file = scale * R_up (p + offset_m)``.

    Attributes
    ----------
    offset_m : (3,) tuple of float
        Added to every point first, metres, photohair axes.  ``-Head.translation_m`` takes the
        centred head frame back to the head mesh file's own frame (what ``photohair build``
        does by default, ``--frame head``); zero keeps the centred frame.
    up_axis : {"Y", "Z"}
        "Y": photohair's axes (+Y up, face toward +Z).  "Z": rotated +90 degrees about X,
        ``(x, y, z) -> (x, -z, y)``: +Z up, the face toward -Y (Blender's and Unreal's front).
    units : {"m", "cm"}
        Metres, or centimetres (x 100: Unreal, Maya); widths scale with the points.
    """

    offset_m: tuple = (0.0, 0.0, 0.0)
    up_axis: str = "Y"
    units: str = "m"

    def __post_init__(self):
        if self.up_axis not in ("Y", "Z"):
            raise ExportError(f"up_axis must be \"Y\" or \"Z\", got {self.up_axis!r}")
        if self.units not in UNITS:
            raise ExportError(f"units must be one of {', '.join(UNITS)}, got {self.units!r}")
        off = np.asarray(self.offset_m, dtype=np.float64)
        if off.shape != (3,) or not np.isfinite(off).all():
            raise ExportError(f"offset_m must be 3 finite numbers (metres), got {self.offset_m!r}")
        object.__setattr__(self, "offset_m", tuple(float(v) for v in off))

    @property
    def scale(self) -> float:
        """File units per metre (1 or 100)."""
        return UNITS[self.units]

    @property
    def meters_per_unit(self) -> float:
        return 1.0 / self.scale

    def points(self, points_m: np.ndarray) -> np.ndarray:
        """(N, 3) photohair metres -> (N, 3) file coordinates (float64)."""
        p = np.asarray(points_m, dtype=np.float64) + np.asarray(self.offset_m)
        if self.up_axis == "Z":
            p = np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1)
        return p * self.scale

    def lengths(self, values_m: np.ndarray) -> np.ndarray:
        """Widths (or any length), metres -> file units."""
        return np.asarray(values_m, dtype=np.float64) * self.scale

    def describe(self) -> str:
        """One line for the file's comment/info: units and axes."""
        unit = {"m": "metres", "cm": "centimetres"}[self.units]
        axes = "+Y up, face toward +Z" if self.up_axis == "Y" else "+Z up, face toward -Y"
        return f"{unit}; {axes}"


def frame_of(frame) -> FileFrame:
    """A FileFrame from a FileFrame or None (photohair's own frame, metres, +Y up)."""
    if frame is None:
        return FileFrame()
    if not isinstance(frame, FileFrame):
        raise ExportError(f"frame must be a photohair.io.FileFrame, got {type(frame).__name__}")
    return frame
