"""The side-view camera and projection of side-view points onto the head (issue 4, part 1).

The user draws on a side view of the head (paper Section 3.2: "the stroke is first projected on
the 3D head mesh, following the view direction").  The camera is orthographic, placed at -X and
looking toward +X; image right is +Z (the face), image up is +Y, so a side-view point is
``(u, v) = (z, y)`` in metres.  Projection casts rays along +X (from the -X side, hitting the
left side of the head first) or along -X (``side=+1``) with trimesh's ray module (embree when
installed).
"""

from __future__ import annotations

import numpy as np
import trimesh

from photohair.errors import StrokeError

__all__ = ["to_side_view", "from_side_view", "project_to_mesh", "VIEW_DIRECTION", "SIDE_VIEW_PLANE",
           "outline_stretch", "outline_plane"]

#: Direction the side-view camera looks along (from -X toward +X).
VIEW_DIRECTION = np.array([1.0, 0.0, 0.0])
#: The side view as a linear map: (u, v) = SIDE_VIEW_PLANE @ (x, y, z).
SIDE_VIEW_PLANE = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
SIDE_VIEW_PLANE.flags.writeable = False


def outline_stretch(yaw_rad: float, mesh) -> float:
    """How much an outline traced on a photo of the head turned by ``yaw_rad`` is stretched in u
    to become a side-view stroke: ``B / sqrt(A^2 sin^2 psi + B^2 cos^2 psi)``, the head's
    horizontal section taken as an ellipse of half-width A (x) and half-depth B (z), its
    bounding box's (photohair.photo.turned explains it); 1 in profile."""
    lo, hi = np.asarray(mesh.bounds, dtype=np.float64)
    a, b = 0.5 * (hi[0] - lo[0]), 0.5 * (hi[2] - lo[2])
    return float(b / np.sqrt((a * np.sin(yaw_rad)) ** 2 + (b * np.cos(yaw_rad)) ** 2))


def outline_plane(yaw_rad: float, mirror: bool, mesh) -> np.ndarray:
    """(2, 3) the linear map from a head point (x, y, z) to where a camera turned by ``yaw_rad``
    (orthographic, mirrored or not, photohair.photo.registration) sees it, in the side-view
    coordinates of the outline strokes traced on its photo (their u stretched by
    :func:`outline_stretch`): ``u = k (cos psi z + m sin psi x)``, ``v = y``.

    A cut or volume stroke traced on such a photo is a line in this plane; hair crosses it where
    its points so mapped do (the stroke extruded along the camera's view direction: what "the
    hair ends here in the photo" means).  In profile (psi = 0) it is :data:`SIDE_VIEW_PLANE`, the
    paper's extrusion along X.
    """
    if yaw_rad == 0.0:
        return np.array(SIDE_VIEW_PLANE)
    k = max(outline_stretch(yaw_rad, mesh), 1.0)  # (a head wider than deep: no stretch, as the strokes)
    m = -1.0 if mirror else 1.0
    return np.array([[k * m * np.sin(yaw_rad), 0.0, k * np.cos(yaw_rad)], [0.0, 1.0, 0.0]])


def to_side_view(points3d: np.ndarray) -> np.ndarray:
    """Return the side-view coordinates (u, v) = (z, y) of 3D points.

    Parameters
    ----------
    points3d : (..., 3) array_like
        Points in metres.

    Returns
    -------
    (..., 2) ndarray
        ``(z, y)`` of each point, metres.
    """
    p = np.asarray(points3d, dtype=np.float64)
    if p.shape[-1] != 3:
        raise StrokeError(f"to_side_view expects points of shape (..., 3), got {p.shape}")
    return p[..., [2, 1]].copy()


def from_side_view(uv: np.ndarray, x_m: float | np.ndarray = 0.0) -> np.ndarray:
    """Return 3D points ``(x, v, u)`` for side-view points (u, v) at depth ``x_m``.

    Parameters
    ----------
    uv : (..., 2) array_like
        Side-view points, metres.
    x_m : float or array
        The x coordinate to give them.

    Returns
    -------
    (..., 3) ndarray
    """
    uv = _as_uv(uv)
    out = np.empty(uv.shape[:-1] + (3,))
    out[..., 0] = x_m
    out[..., 1] = uv[..., 1]
    out[..., 2] = uv[..., 0]
    return out


def _as_uv(uv) -> np.ndarray:
    uv = np.asarray(uv, dtype=np.float64)
    if uv.ndim < 1 or uv.shape[-1] != 2:
        raise StrokeError(f"side-view points must have shape (n, 2), got {uv.shape}")
    if not np.isfinite(uv).all():
        raise StrokeError("side-view points contain NaN or infinite values")
    return uv


def project_to_mesh(head, uv: np.ndarray, side: int = -1):
    """Project side-view points onto the head mesh along the view direction.

    Parameters
    ----------
    head : Head or trimesh.Trimesh
        The head (its ``mesh`` is used) or a mesh.
    uv : (n, 2) array_like
        Side-view points (u, v) = (z, y), metres.
    side : {-1, +1}
        -1: rays start on the -X side and travel along +X (the camera's side: first hit is on
        the left of the head, x < 0); +1: rays start on the +X side and travel along -X.

    Returns
    -------
    points : (n, 3) ndarray
        First hit of each ray (NaN where the ray misses), metres.
    face_ids : (n,) int64 ndarray
        Triangle hit by each ray (-1 where it misses).
    hit : (n,) bool ndarray
        Which rays hit the mesh.
    """
    if side not in (-1, 1):
        raise StrokeError(f"side must be -1 or +1, got {side!r}")
    mesh = head if isinstance(head, trimesh.Trimesh) else head.mesh
    uv = _as_uv(uv).reshape(-1, 2)
    n = len(uv)
    points = np.full((n, 3), np.nan)
    face_ids = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return points, face_ids, np.zeros(0, dtype=bool)
    lo, hi = mesh.bounds
    start_x = (lo[0] - 1.0) if side == -1 else (hi[0] + 1.0)
    origins = from_side_view(uv, x_m=start_x)
    directions = np.tile(-side * VIEW_DIRECTION, (n, 1))
    locations, index_ray, index_tri = mesh.ray.intersects_location(
        origins, directions, multiple_hits=False
    )
    # embree works in float32: recompute each hit exactly on its triangle's plane
    normals = mesh.face_normals[index_tri]
    a = mesh.vertices[mesh.faces[index_tri, 0]]
    o, d = origins[index_ray], directions[index_ray]
    denom = np.einsum("ij,ij->i", d, normals)
    ok = np.abs(denom) > 1e-12
    t = np.einsum("ij,ij->i", a - o, normals) / np.where(ok, denom, 1.0)
    exact = o + t[:, None] * d
    points[index_ray] = np.where(ok[:, None], exact, locations)
    face_ids[index_ray] = index_tri
    return points, face_ids, face_ids >= 0
