"""How the head's signed distance field is sampled on its grid (issue 4, part 1).

:func:`sample_grid` is the method behind :func:`photohair.head.distance.distance_field` (which
caches its result and looks it up):

Exact near the surface, nearly exact far from it, a few seconds for a head:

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
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy import ndimage
from scipy.spatial import cKDTree

from photohair.errors import MeshError, ParameterError

__all__ = ["sample_grid"]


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


def sample_grid(mesh: trimesh.Trimesh, spacing_m: float, margin_m: float):
    """The signed distance to ``mesh`` on a regular grid of step ``spacing_m`` (m) reaching
    ``margin_m`` (m) beyond its bounds: (origin (3,) m, spacing_m, values (nx, ny, nz) m,
    negative inside).

    Raises
    ------
    MeshError
        A mesh with holes that cannot be capped (non-manifold edges).
    ParameterError
        A grid of more than 60 M nodes.
    """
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
    return origin, h, values
