"""Signed distance field of the head on a regular grid (issue 4, part 1; used by Section 3.5).

Strands collide with the head, and the volume stroke's multiple-layer hulls (Lee & Ko 2001) are
offsets of it, so the strand solver needs the signed distance to the head anywhere near it,
fast.  :func:`distance_field` samples it once per mesh on a regular grid (default 4 mm spacing,
0.25 m margin around the mesh, so long hair hanging down still gets distances), negative inside,
and :class:`DistanceField` looks it up with trilinear interpolation (value and gradient).

The grid is sampled by :func:`photohair.head.distance_build.sample_grid` (exact near the
surface, nearly exact far from it, a few seconds for a head; the method is described there).

Results are cached in memory per mesh hash and, when possible, on disk as ``.npz`` files in
``$PHOTOHAIR_CACHE_DIR`` or ``~/.cache/photohair`` (never required: an unwritable cache is
skipped silently).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import math

import numpy as np
from numba import njit, prange
import trimesh

from photohair.errors import ParameterError
from photohair.head.distance_build import sample_grid

__all__ = ["DistanceField", "distance_field", "mesh_hash", "default_cache_dir", "clear_memory_cache"]

_CACHE_VERSION = 1
_MEMORY_CACHE: "OrderedDict[tuple, DistanceField]" = OrderedDict()
_MEMORY_CACHE_SIZE = 4


def mesh_hash(mesh: trimesh.Trimesh) -> str:
    """Return a SHA-1 hex digest of a mesh's vertices (float64) and faces (int64)."""
    h = hashlib.sha1()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    return h.hexdigest()


@dataclass(frozen=True, eq=False)
class DistanceField:
    """Signed distance to the head sampled on a regular grid (negative inside).

    The value at grid index (i, j, k) is the signed distance at
    ``origin + spacing_m * (i, j, k)``; axes are x, y, z.  The strand solver reads these three
    fields directly into a compiled kernel: ``values`` is C-contiguous float64 and read-only.

    Attributes
    ----------
    origin : (3,) ndarray
        Position of node (0, 0, 0), metres.
    spacing_m : float
        Grid step, metres (same along x, y, z).
    values : (nx, ny, nz) ndarray
        Signed distances, metres, C-contiguous float64.
    """

    origin: np.ndarray
    spacing_m: float
    values: np.ndarray

    def __post_init__(self):
        origin = np.ascontiguousarray(self.origin, dtype=np.float64).reshape(-1)
        values = np.ascontiguousarray(self.values, dtype=np.float64)
        spacing = float(self.spacing_m)
        if origin.shape != (3,) or not np.isfinite(origin).all():
            raise ParameterError(f"DistanceField.origin must be 3 finite numbers, got {self.origin!r}")
        if not (np.isfinite(spacing) and spacing > 0):
            raise ParameterError(f"DistanceField.spacing_m must be > 0, got {self.spacing_m!r}")
        if values.ndim != 3 or min(values.shape) < 2:
            raise ParameterError(
                f"DistanceField.values must be a 3D grid of at least 2 nodes per axis, got {values.shape}"
            )
        if values.base is not None:  # a view (np.load's): own the memory, so that no array
            values = values.copy()     # can write into it and its digest holds (sketch.memo)
        origin.flags.writeable = False
        values.flags.writeable = False
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "spacing_m", spacing)

    @property
    def shape(self) -> tuple:
        """(nx, ny, nz) number of nodes per axis."""
        return self.values.shape

    @property
    def upper(self) -> np.ndarray:
        """(3,) position of the last node, metres."""
        return self.origin + self.spacing_m * (np.array(self.values.shape) - 1)

    def node_positions(self) -> tuple:
        """Return the (x, y, z) coordinates of the nodes along each axis, metres."""
        return tuple(self.origin[a] + self.spacing_m * np.arange(n) for a, n in enumerate(self.shape))

    def _flat(self, points):
        p = np.asarray(points, dtype=np.float64)
        if p.shape[-1] != 3:
            raise ParameterError(f"points must have shape (..., 3), got {p.shape}")
        return p.shape[:-1], np.ascontiguousarray(p.reshape(-1, 3))

    @staticmethod
    def _copy(points) -> np.ndarray:
        """A C-contiguous float64 copy of points (..., 3) (one copy, whatever their layout)."""
        p = np.array(points, dtype=np.float64, order="C")
        if p.shape[-1:] != (3,):
            raise ParameterError(f"points must have shape (..., 3), got {p.shape}")
        return p

    def sample(self, points: np.ndarray) -> np.ndarray:
        """Signed distance at points by trilinear interpolation.

        Outside the grid the value at the nearest grid point plus the distance to it is
        returned (a good approximation that far from the head).

        Parameters
        ----------
        points : (..., 3) array_like
            Query points, metres.

        Returns
        -------
        (...) ndarray
            Signed distances, metres (negative inside the head).
        """
        shape, flat = self._flat(points)
        d = np.empty(len(flat))
        g = np.empty((0, 3))
        _trilinear(self.values, self.origin, self.spacing_m, flat, False, d, g)
        return d.reshape(shape)

    def gradient(self, points: np.ndarray) -> np.ndarray:
        """Gradient of the trilinear interpolant at points (1/m * m = unitless).

        Outside the grid, the unit vector from the nearest grid point toward the point.

        Parameters
        ----------
        points : (..., 3) array_like
            Query points, metres.

        Returns
        -------
        (..., 3) ndarray
        """
        shape, flat = self._flat(points)
        d = np.empty(len(flat))
        g = np.empty((len(flat), 3))
        _trilinear(self.values, self.origin, self.spacing_m, flat, True, d, g)
        return g.reshape(shape + (3,))

    def push_out(self, points: np.ndarray, clearance_m: float, iterations: int = 5) -> np.ndarray:
        """Points closer than ``clearance_m`` to the head (or inside it) moved out along the
        distance gradient to the clearance, ``iterations`` steps at most; the others as they
        are.  points (..., 3) -> a new array of the same shape."""
        p = self._copy(points)
        _move_along_gradient(self.values, self.origin, self.spacing_m, p.reshape(-1, 3),
                             float(clearance_m), int(iterations), True)
        return p

    def snap(self, points: np.ndarray, iterations: int = 3) -> np.ndarray:
        """Points moved onto the surface (signed distance 0) along the distance gradient,
        from inside or outside, ``iterations`` steps.  points (..., 3) -> a new array."""
        p = self._copy(points)
        _move_along_gradient(self.values, self.origin, self.spacing_m, p.reshape(-1, 3), 0.0,
                             int(iterations), False)
        return p


@njit(cache=True, inline="always")
def _axis(x, o, h, n):
    """Clamp a coordinate to the grid; (clamped value, cell index, fraction)."""
    up = o + h * (n - 1)
    cl = min(max(x, o), up)
    gpos = (cl - o) / h
    i = min(max(int(math.floor(gpos)), 0), n - 2)
    return cl, i, min(max(gpos - i, 0.0), 1.0)


@njit(cache=True, inline="always")
def _lookup(values, origin, h, x, y, z, want_grad):
    """Trilinear value at one point (and its gradient when asked, else zeros); outside the
    grid the nearest grid point's value plus the distance to it, and the unit vector toward
    the point as gradient.  Returns (d, gx, gy, gz)."""
    nx, ny, nz = values.shape
    cx, i, fx = _axis(x, origin[0], h, nx)
    cy, j, fy = _axis(y, origin[1], h, ny)
    cz, k, fz = _axis(z, origin[2], h, nz)
    c000 = values[i, j, k]
    c100 = values[i + 1, j, k]
    c010 = values[i, j + 1, k]
    c110 = values[i + 1, j + 1, k]
    c001 = values[i, j, k + 1]
    c101 = values[i + 1, j, k + 1]
    c011 = values[i, j + 1, k + 1]
    c111 = values[i + 1, j + 1, k + 1]
    c00 = c000 + (c100 - c000) * fx
    c10 = c010 + (c110 - c010) * fx
    c01 = c001 + (c101 - c001) * fx
    c11 = c011 + (c111 - c011) * fx
    c0 = c00 + (c10 - c00) * fy
    c1 = c01 + (c11 - c01) * fy
    dist_out = math.sqrt((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2)
    d = c0 + (c1 - c0) * fz + dist_out
    gx = gy = gz = 0.0
    if want_grad:
        if dist_out > 0.0:
            gx = (x - cx) / dist_out
            gy = (y - cy) / dist_out
            gz = (z - cz) / dist_out
        else:
            dx0 = (c100 - c000) + ((c110 - c010) - (c100 - c000)) * fy
            dx1 = (c101 - c001) + ((c111 - c011) - (c101 - c001)) * fy
            gx = (dx0 + (dx1 - dx0) * fz) / h
            gy = ((c10 - c00) + ((c11 - c01) - (c10 - c00)) * fz) / h
            gz = (c1 - c0) / h
    return d, gx, gy, gz


@njit(cache=True)
def _trilinear(values, origin, h, pts, want_grad, out_d, out_g):
    """Compiled trilinear lookup (value, and gradient when asked) of many points
    (:func:`_lookup` each)."""
    for q in range(pts.shape[0]):
        d, gx, gy, gz = _lookup(values, origin, h, pts[q, 0], pts[q, 1], pts[q, 2], want_grad)
        out_d[q] = d
        if want_grad:
            out_g[q, 0] = gx
            out_g[q, 1] = gy
            out_g[q, 2] = gz


@njit(cache=True, parallel=True)
def _move_along_gradient(values, origin, h, pts, level, iterations, only_below):
    """Move each point (in place) toward the level set ``phi = level`` along the unit
    gradient, ``iterations`` Newton steps at most; with ``only_below`` only while
    ``phi < level`` (a point at or above it stays).  A point whose distance is not finite
    stays where it is."""
    for q in prange(pts.shape[0]):
        x, y, z = pts[q, 0], pts[q, 1], pts[q, 2]
        for _ in range(iterations):
            d, gx, gy, gz = _lookup(values, origin, h, x, y, z, True)
            if not math.isfinite(d) or (only_below and not d < level):
                break
            gn = math.sqrt(gx * gx + gy * gy + gz * gz)
            if gn > 0.0:
                gn = max(gn, 1e-12)
                gx, gy, gz = gx / gn, gy / gn, gz / gn
            else:
                gx = gy = gz = 0.0
            step = level - d
            x, y, z = x + step * gx, y + step * gy, z + step * gz
        pts[q, 0], pts[q, 1], pts[q, 2] = x, y, z


def default_cache_dir() -> Path | None:
    """Directory of the on-disk cache: ``$PHOTOHAIR_CACHE_DIR`` (empty: disabled) or ``~/.cache/photohair``."""
    env = os.environ.get("PHOTOHAIR_CACHE_DIR")
    if env is not None:
        return Path(env) if env.strip() else None
    return Path.home() / ".cache" / "photohair"


def clear_memory_cache() -> None:
    """Forget the distance fields cached in memory."""
    _MEMORY_CACHE.clear()


def _cache_file(cache_dir: Path, key: str, spacing_m: float, margin_m: float) -> Path:
    return cache_dir / (
        f"sdf_v{_CACHE_VERSION}_{key[:20]}_{round(spacing_m * 1e6)}um_{round(margin_m * 1e3)}mm.npz"
    )


def distance_field(
    mesh,
    spacing_m: float = 0.004,
    margin_m: float = 0.25,
    cache_dir: str | os.PathLike | None | bool = None,
) -> DistanceField:
    """Signed distance field of a head mesh on a regular grid (negative inside).

    Parameters
    ----------
    mesh : trimesh.Trimesh or Head
        The head (metres).  Open meshes are closed first (see the module docstring).
    spacing_m : float
        Grid step, metres (default 4 mm).
    margin_m : float
        Distance the grid extends beyond the mesh's bounding box on every side, metres.
    cache_dir : path-like, None or False
        On-disk cache directory; None: :func:`default_cache_dir`; False: no disk cache.

    Returns
    -------
    DistanceField

    Raises
    ------
    MeshError
        The mesh is open and cannot be closed.
    ParameterError
        Bad ``spacing_m`` / ``margin_m`` or a grid over 60 million nodes.
    """
    if not isinstance(mesh, trimesh.Trimesh):
        mesh = mesh.mesh
    spacing_m = float(spacing_m)
    margin_m = float(margin_m)
    if not (np.isfinite(spacing_m) and spacing_m > 0):
        raise ParameterError(f"spacing_m must be > 0, got {spacing_m}")
    if not (np.isfinite(margin_m) and margin_m >= 0):
        raise ParameterError(f"margin_m must be >= 0, got {margin_m}")
    key = mesh_hash(mesh)
    mem_key = (key, spacing_m, margin_m)
    if mem_key in _MEMORY_CACHE:
        _MEMORY_CACHE.move_to_end(mem_key)
        return _MEMORY_CACHE[mem_key]
    if cache_dir is None:
        cache_dir = default_cache_dir()
    elif cache_dir is False:
        cache_dir = None
    else:
        cache_dir = Path(cache_dir)
    field = None
    path = _cache_file(cache_dir, key, spacing_m, margin_m) if cache_dir is not None else None
    if path is not None and path.is_file():
        try:
            with np.load(path, allow_pickle=False) as data:
                field = DistanceField(
                    origin=data["origin"], spacing_m=float(data["spacing_m"]), values=data["values"]
                )
        except Exception:  # a corrupt cache file is rebuilt
            field = None
    if field is None:
        origin, h, values = sample_grid(mesh, spacing_m, margin_m)
        field = DistanceField(origin=origin, spacing_m=h, values=values)
        if path is not None:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz.tmp")
                with os.fdopen(fd, "wb") as fh:
                    np.savez(fh, origin=field.origin, spacing_m=field.spacing_m, values=field.values)
                os.replace(tmp, path)
            except OSError:
                pass
    _MEMORY_CACHE[mem_key] = field
    while len(_MEMORY_CACHE) > _MEMORY_CACHE_SIZE:
        _MEMORY_CACHE.popitem(last=False)
    return field
