"""Signed distance field of the head on a regular grid (issue 4, part 1; used by Section 3.5).

Strands collide with the head, and the volume stroke's multiple-layer hulls (Lee & Ko 2001) are
offsets of it, so the strand solver needs the signed distance to the head anywhere near it,
fast.  :func:`distance_field` samples it once per mesh on a regular grid (default 4 mm spacing,
0.25 m margin around the mesh, so long hair hanging down still gets distances), negative inside,
and :class:`DistanceField` looks it up with trilinear interpolation (value and gradient).

Method (exact near the surface, nearly exact far from it, a few seconds for a head):

1. Surface samples (area-uniform, spacing about a third of the grid step) mark the grid nodes at
   the corners of every cell they fall in, dilated by one node: the *band* of nodes within one
   to two cells of the surface.
2. Band nodes get the exact unsigned distance: the closest point on the candidate triangles of
   their nearest surface samples (``scipy.spatial.cKDTree`` + ``trimesh.triangles.closest_point``).
3. Every other node takes the closest surface point of its nearest *feature* node (a band node
   within 0.87 grid steps of the surface; ``scipy.ndimage.distance_transform_edt`` with indices)
   and its distance to it; this over-estimates the distance slightly (a few tenths of a
   millimetre typically, up to about 1-2 mm some centimetres away; see ``docs/head.md``).
4. Sign: band nodes by the angle-weighted pseudo-normal at their closest point (Baerentzen &
   Aanaes 2005: face, edge or vertex normal); the other nodes by connected components
   (``scipy.ndimage.label``) of the non-band nodes, with five ray-parity votes (``contains``,
   embree) per component.  A mesh that is not watertight is first closed on a copy by capping
   each boundary loop with a fan of triangles around its centroid (e.g. an open neck gets a
   flat-ish cap); if it still is not watertight (non-manifold edges), :class:`MeshError`.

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
from scipy import ndimage
from scipy.spatial import cKDTree

from photohair.errors import MeshError, ParameterError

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


def _close_holes(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Cap every boundary loop of a mesh with a fan around the loop's centroid (a copy)."""
    edges = mesh.edges  # directed, one per face corner
    key = np.sort(edges, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    border = edges[counts[inverse.reshape(-1)] == 1]
    if len(border) == 0:
        return mesh
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    nv = len(mesh.vertices)
    graph = coo_matrix((np.ones(len(border)), (border[:, 0], border[:, 1])), shape=(nv, nv))
    _, labels = connected_components(graph, directed=False)
    loop = labels[border[:, 0]]
    loops, loop_idx = np.unique(loop, return_inverse=True)
    centres = np.zeros((len(loops), 3))
    np.add.at(centres, loop_idx, mesh.vertices[border[:, 0]])
    centres /= np.bincount(loop_idx)[:, None]
    centre_ids = nv + loop_idx
    cap = np.stack([border[:, 1], border[:, 0], centre_ids], axis=1)
    return trimesh.Trimesh(
        np.vstack([mesh.vertices, centres]), np.vstack([mesh.faces, cap]), process=False
    )


def _closed_copy(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    if mesh.is_watertight:
        return mesh
    closed = _close_holes(mesh)
    if not closed.is_watertight:
        raise MeshError(
            "the head mesh is not watertight and its holes could not be closed automatically "
            "(it has non-manifold edges); the distance field needs an inside: close the mesh "
            "in a modeller"
        )
    return closed


def _pseudo_normals(mesh, faces, closest):
    """Angle-weighted pseudo-normal at closest points (face, edge or vertex; Baerentzen 2005)."""
    from photohair.head.scalp import _face_neighbours

    tri = mesh.triangles[faces]
    bary = trimesh.triangles.points_to_barycentric(tri, closest)
    eps = 1e-7
    small = bary < eps
    n_small = small.sum(axis=1)
    normals = mesh.face_normals[faces].copy()
    edge = n_small == 1  # on the edge opposite the vertex with ~0 weight
    if edge.any():
        j = np.argmax(small[edge], axis=1)  # vertex j has weight 0: edge (j+1, j+2)
        local_edge = (j + 1) % 3
        other = _face_neighbours(mesh)[faces[edge], local_edge]
        other = np.where(other < 0, faces[edge], other)
        normals[edge] = normals[edge] + mesh.face_normals[other]
    vert = n_small >= 2
    if vert.any():
        j = np.argmax(bary[vert], axis=1)
        vn = trimesh.geometry.weighted_vertex_normals(
            len(mesh.vertices), mesh.faces, mesh.face_normals, mesh.face_angles
        )
        normals[vert] = vn[mesh.faces[faces[vert], j]]
    return normals


def _exact_unsigned(mesh, points, samples, sample_faces, k=8):
    """Closest surface points of ``points`` among the triangles of their k nearest samples."""
    tree = cKDTree(samples)
    _, idx = tree.query(points, k=k, workers=-1)
    cand = sample_faces[idx]  # (n, k)
    best = np.empty_like(points)
    best_f = np.zeros(len(points), dtype=np.int64)
    best_d = np.full(len(points), np.inf)
    tris = mesh.triangles
    for col in range(k):  # k passes, each vectorised over all points
        cp = trimesh.triangles.closest_point(tris[cand[:, col]], points)
        d = np.linalg.norm(cp - points, axis=1)
        better = d < best_d
        best[better] = cp[better]
        best_f[better] = cand[better, col]
        best_d[better] = d[better]
    return best, best_d, best_f


def _build(mesh: trimesh.Trimesh, spacing_m: float, margin_m: float) -> DistanceField:
    mesh = _closed_copy(mesh)
    h = spacing_m
    lo = mesh.bounds[0] - margin_m
    hi = mesh.bounds[1] + margin_m
    shape = tuple(int(n) for n in np.ceil((hi - lo) / h).astype(int) + 1)
    if np.prod(shape) > 60_000_000:
        raise ParameterError(
            f"distance field grid {shape} is too large; increase spacing_m (got {h}) or reduce margin_m"
        )
    origin = lo
    # 1. band of nodes around the surface
    n_samples = int(np.clip(mesh.area / (h / 3.0) ** 2, 2000, 2_000_000))
    samples, sample_faces = trimesh.sample.sample_surface(mesh, n_samples, seed=0)
    samples = np.vstack([samples, mesh.vertices])
    sample_faces = np.concatenate([sample_faces, mesh.vertex_faces[:, 0]])
    cells = np.floor((samples - origin) / h).astype(np.int64)
    cells = np.clip(cells, 0, np.array(shape) - 2)
    band = np.zeros(shape, dtype=bool)
    for a in (0, 1):
        for b in (0, 1):
            for e in (0, 1):
                band[cells[:, 0] + a, cells[:, 1] + b, cells[:, 2] + e] = True
    # one more node around: a cell the surface only clips at a corner may hold no sample
    band = ndimage.binary_dilation(band)
    band_idx = np.flatnonzero(band)
    band_ijk = np.stack(np.unravel_index(band_idx, shape), axis=1)
    band_pts = origin + h * band_ijk
    # 2. exact distance at band nodes
    closest, dist, closest_f = _exact_unsigned(mesh, band_pts, samples, sample_faces)
    normals = _pseudo_normals(mesh, closest_f, closest)
    inside_band = np.einsum("ij,ij->i", band_pts - closest, normals) < 0
    # 3. nearest band node of every node
    row = np.full(shape, -1, dtype=np.int32)
    row.flat[band_idx] = np.arange(len(band_idx), dtype=np.int32)
    indices = np.zeros((3,) + shape, dtype=np.int32)
    # features: band nodes within 0.87 h of the surface (every surface point has one), which
    # keeps the far-field error (radial quantisation of the features) small
    feature = np.zeros(shape, dtype=bool)
    feature.flat[band_idx[dist < 0.87 * h]] = True
    ndimage.distance_transform_edt(~feature, return_distances=False, return_indices=True, indices=indices)
    values = np.empty(shape, dtype=np.float64)
    xs = origin[0] + h * np.arange(shape[0])
    ys = origin[1] + h * np.arange(shape[1])
    zs = origin[2] + h * np.arange(shape[2])
    yy, zz = np.meshgrid(ys, zs, indexing="ij")
    for i in range(shape[0]):  # one x slab at a time (memory)
        nearest = row[indices[0, i], indices[1, i], indices[2, i]]
        q = closest[nearest]
        dx = xs[i] - q[..., 0]
        values[i] = np.sqrt(dx * dx + (yy - q[..., 1]) ** 2 + (zz - q[..., 2]) ** 2)
    del indices
    values.flat[band_idx] = dist
    # 4. sign
    labels, n_labels = ndimage.label(~band)
    sign = np.ones(n_labels + 1)
    if n_labels:
        flat_labels = labels.reshape(-1)
        order = np.argsort(flat_labels, kind="stable")
        starts = np.searchsorted(flat_labels[order], np.arange(1, n_labels + 1))
        ends = np.searchsorted(flat_labels[order], np.arange(1, n_labels + 1), side="right")
        reps, owners = [], []
        for lab, (s, e) in enumerate(zip(starts, ends), start=1):
            pick = order[s:e][np.linspace(0, e - s - 1, num=min(5, e - s)).astype(np.int64)]
            reps.append(pick)
            owners.append(np.full(len(pick), lab))
        reps = np.concatenate(reps)
        owners = np.concatenate(owners)
        rep_pts = origin + h * np.stack(np.unravel_index(reps, shape), axis=1)
        votes = mesh.contains(rep_pts).astype(np.float64)
        inside_frac = np.bincount(owners, weights=votes, minlength=n_labels + 1) / np.maximum(
            np.bincount(owners, minlength=n_labels + 1), 1
        )
        sign = np.where(inside_frac > 0.5, -1.0, 1.0)
        sign[0] = 1.0
    values *= sign[labels]
    values.flat[band_idx] = np.where(inside_band, -dist, dist)
    return DistanceField(origin=origin, spacing_m=h, values=values)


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
        field = _build(mesh, spacing_m, margin_m)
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
