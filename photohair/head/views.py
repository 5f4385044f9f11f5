"""The fixed sketch views: the side view and the top view, and projecting their points onto the head.

The paper draws on one side view (Section 3.2) and names as future work "an extra sketch over a
front view of the head" for partings and clamping directions.  photohair's second view is the
**top** view: a parting runs from the forehead to the crown, which the top view shows at full
length (a front view sees it end-on, as a short line at the top of the head), and the top view
shows the whole scalp at once, with left/right and front/back, so that a direction drawn over
it says how the hair leaves the scalp on both sides; the side view already covers the profile.

Views (orthographic, metres, docs/conventions.md):

- ``"side"``: camera at -X looking toward +X, ``(u, v) = (z, y)`` (:mod:`photohair.head.sideview`).
- ``"top"``: camera above the head (+Y) looking down, x to the right and the face toward the
  bottom of the view, as the top views of Maya and Blender: ``(u, v) = (x, -z)``.

:func:`project_to_head` casts rays along a view's direction onto the mesh (trimesh's ray module).
"""

from __future__ import annotations

import numpy as np
import trimesh

from photohair.errors import StrokeError
from photohair.head.sideview import from_side_view, project_to_mesh, to_side_view

__all__ = ["VIEWS", "VIEW_DIRECTIONS", "to_view", "from_view", "project_to_head"]

#: The sketch views.
VIEWS = ("side", "top")
#: Direction each view's camera looks along (world).
VIEW_DIRECTIONS = {"side": np.array([1.0, 0.0, 0.0]), "top": np.array([0.0, -1.0, 0.0])}


def _check_view(view: str) -> None:
    if view not in VIEWS:
        raise StrokeError(f"unknown sketch view {view!r}; expected one of "
                          + ", ".join(repr(v) for v in VIEWS))


def to_view(points3d, view: str) -> np.ndarray:
    """``(u, v)`` of 3D points in a view's plane: side ``(z, y)``, top ``(x, -z)``.

    Parameters
    ----------
    points3d : (..., 3) array_like, metres
    view : {"side", "top"}

    Returns
    -------
    (..., 2) ndarray, metres
    """
    _check_view(view)
    if view == "side":
        return to_side_view(points3d)
    p = np.asarray(points3d, dtype=np.float64)
    if p.shape[-1] != 3:
        raise StrokeError(f"to_view expects points of shape (..., 3), got {p.shape}")
    return np.stack([p[..., 0], -p[..., 2]], axis=-1)


def from_view(uv, view: str, depth_m=0.0) -> np.ndarray:
    """3D points of view-plane points at ``depth_m`` along the view axis (side: x, top: y).

    Parameters
    ----------
    uv : (..., 2) array_like, metres
    view : {"side", "top"}
    depth_m : float or array
        The coordinate the view does not show: x for the side view, y for the top view.

    Returns
    -------
    (..., 3) ndarray, metres
    """
    _check_view(view)
    if view == "side":
        return from_side_view(uv, x_m=depth_m)
    uv = np.asarray(uv, dtype=np.float64)
    if uv.ndim < 1 or uv.shape[-1] != 2:
        raise StrokeError(f"top-view points must have shape (n, 2), got {uv.shape}")
    out = np.empty(uv.shape[:-1] + (3,))
    out[..., 0] = uv[..., 0]
    out[..., 1] = depth_m
    out[..., 2] = -uv[..., 1]
    return out


def project_to_head(head, uv, view: str):
    """Project view-plane points onto the head along the view direction (first hit).

    Parameters
    ----------
    head : Head or trimesh.Trimesh
    uv : (n, 2) array_like
        Points in the view's plane, metres.
    view : {"side", "top"}
        Side: rays from the camera's side (-X) along +X; top: rays from above along -Y.

    Returns
    -------
    points : (n, 3) ndarray
        First hit of each ray (NaN where it misses), metres.
    face_ids : (n,) int64 ndarray
        Triangle hit (-1 where the ray misses).
    hit : (n,) bool ndarray
    """
    _check_view(view)
    if view == "side":
        return project_to_mesh(head, uv, side=-1)
    mesh = head if isinstance(head, trimesh.Trimesh) else head.mesh
    uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    if not np.isfinite(uv).all():
        raise StrokeError("top-view points contain NaN or infinite values")
    n = len(uv)
    points = np.full((n, 3), np.nan)
    face_ids = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return points, face_ids, np.zeros(0, dtype=bool)
    origins = from_view(uv, "top", depth_m=float(mesh.bounds[1][1]) + 1.0)
    direction = VIEW_DIRECTIONS["top"]
    directions = np.tile(direction, (n, 1))
    _, index_ray, index_tri = mesh.ray.intersects_location(origins, directions,
                                                           multiple_hits=False)
    # exact hit on the triangle's plane (embree works in float32)
    normals = mesh.face_normals[index_tri]
    a = mesh.vertices[mesh.faces[index_tri, 0]]
    o = origins[index_ray]
    denom = normals @ direction
    ok = np.abs(denom) > 1e-12
    t = np.einsum("ij,ij->i", a - o, normals) / np.where(ok, denom, 1.0)
    hits = o + t[:, None] * direction
    points[index_ray[ok]] = hits[ok]
    face_ids[index_ray[ok]] = index_tri[ok]
    return points, face_ids, face_ids >= 0
