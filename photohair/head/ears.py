"""The ears of a head mesh: where hair never grows (issue 12).

A hairline is traced over the side view, and a real one runs around the ear's root: hair grows
above and behind the ear, never on the pinna nor on the skin the pinna covers.  Tracing the
hairline straight across the ear is normal (the ear hides where it goes), so the scalp
(:mod:`photohair.head.scalp`) needs the ear as a region of its own.  This module finds it from
the geometry alone, on each side of the head:

1. The lateral depth map: rays along the X axis toward the sagittal plane every
   ``EAR_GRID_M``, the depth of each the |x| of its first hit (the side view's relief).
2. The pinna stands out of the side of the skull: the white top-hat of the depth map (the depth
   minus its morphological opening by a ball of radius ``EAR_BALL_RADIUS_M``, cut to a disk of
   radius ``EAR_OPENING_RADIUS_M``, wider than any ear: the rolling ball of a background
   subtraction) keeps what rises above the skull's dome, which the ball follows wherever the
   skull is rounder than a 5 cm sphere, over less than the disk's width.
3. The ear is the top-hat's connected part higher than ``EAR_RELIEF_M`` that holds the deepest
   point of all those parts (the pinna is the head's most lateral relief; the lips, the nose
   and a cut neck rise less far from the sagittal plane), of at least ``EAR_MIN_AREA_M2``.
   Only its rim (helix and lobule) rises that far: with the relief over half that height next
   to it (within ``EAR_GROW_M``: the tragus), its convex hull is the ear's side-view outline,
   with the concha in it.
4. The ear's faces: those on that side whose centre lies, in the side view, inside the outline
   (or within ``EAR_FACE_MARGIN_M`` of it) and at least half as far from the sagittal plane as the head's widest point (the pinna, and
   the skull under it).

:func:`ear_region` returns both ears (one outline per side; the head need not be exactly
symmetric), cached by mesh.  A head without ears (a sphere, a mannequin) has none.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import cv2
import numpy as np
import trimesh
from scipy import ndimage

__all__ = ["EarRegion", "ear_region", "inside_convex", "grow_convex", "EAR_GRID_M", "EAR_RELIEF_M"]

#: Spacing of the lateral depth map, metres.
EAR_GRID_M = 0.002
#: Radius of the disk that opens the depth map (an ear is 3-4 cm wide), metres.
EAR_OPENING_RADIUS_M = 0.025
#: Radius of the ball that opens it (flatter than a skull's side, rounder than an ear), metres.
EAR_BALL_RADIUS_M = 0.05
#: Top-hat height that counts as the pinna's relief, metres.
EAR_RELIEF_M = 0.004
#: How far the ear's lower relief (over half ``EAR_RELIEF_M``) may reach past its rim, metres.
EAR_GROW_M = 0.01
#: Smallest side-view area of an ear's relief, square metres.
EAR_MIN_AREA_M2 = 2e-4
#: A face whose centre is this close outside an ear's outline is the ear's, metres.
EAR_FACE_MARGIN_M = 0.001
#: The ear's faces lie at least this fraction of the head's half-width from the sagittal plane.
EAR_MIN_DEPTH_FRACTION = 0.5


@dataclass(frozen=True, eq=False)
class EarRegion:
    """The ears of a head (see the module docstring).

    Attributes
    ----------
    outlines_uv : tuple of (k, 2) ndarray
        Each ear's side-view outline (u, v) = (z, y), metres: a convex polygon,
        counter-clockwise; one per side of the head that has an ear (side -1 first).
    sides : tuple of int
        The side of each outline: -1 (x < 0, the camera's side) or +1.
    face_mask : (n_faces,) bool ndarray
        The faces of the ears: the pinnae and the skin they cover.
    """

    outlines_uv: tuple
    sides: tuple
    face_mask: np.ndarray

    @property
    def n_faces(self) -> int:
        """Number of ear faces."""
        return int(self.face_mask.sum())

    def outline(self, side: int = -1) -> np.ndarray | None:
        """The outline of the ear on ``side`` (-1 or +1), or None."""
        for s, o in zip(self.sides, self.outlines_uv):
            if s == side:
                return o
        return None


def inside_convex(polygon: np.ndarray, points: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
    """(n,) bool: points (n, 2) inside a counter-clockwise convex polygon grown by ``margin_m``."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    a = polygon
    e = np.roll(a, -1, axis=0) - a
    n = np.linalg.norm(e, axis=1)
    # signed distance inside each edge's line (positive to the left of a CCW edge)
    d = ((p[:, None, 0] - a[None, :, 0]) * e[None, :, 1] - (p[:, None, 1] - a[None, :, 1]) * e[None, :, 0])
    d = -d / np.maximum(n, 1e-15)[None]
    return (d >= -margin_m).all(axis=1)


def grow_convex(polygon: np.ndarray, margin_m: float, spacing_m: float = 0.002) -> np.ndarray:
    """A convex CCW polygon grown by ``margin_m`` (Minkowski sum with a disk: its edges moved out,
    its corners rounded), as a CCW polygon with vertices about ``spacing_m`` apart."""
    a = np.asarray(polygon, dtype=np.float64)
    ang = np.linspace(0.0, 2.0 * np.pi, max(int(np.ceil(2 * np.pi * margin_m / spacing_m)), 16), endpoint=False)
    disk = margin_m * np.column_stack([np.cos(ang), np.sin(ang)])
    return _hull((a[:, None] + disk[None]).reshape(-1, 2))


def _hull(points: np.ndarray) -> np.ndarray:
    hull = cv2.convexHull(np.asarray(points, np.float32).reshape(-1, 1, 2), clockwise=False)
    out = hull.reshape(-1, 2).astype(np.float64)
    # OpenCV's orientation flag is for a y-down image: make it counter-clockwise in (u, v)
    area = 0.5 * np.sum(out[:, 0] * np.roll(out[:, 1], -1) - np.roll(out[:, 0], -1) * out[:, 1])
    return out if area > 0 else out[::-1].copy()


def _side_outline(mesh: trimesh.Trimesh, side: int) -> np.ndarray | None:
    lo, hi = np.asarray(mesh.bounds, dtype=np.float64)
    us = np.arange(lo[2], hi[2] + EAR_GRID_M, EAR_GRID_M)
    vs = np.arange(lo[1], hi[1] + EAR_GRID_M, EAR_GRID_M)
    U, V = np.meshgrid(us, vs)
    n = U.size
    far = float(max(abs(lo[0]), abs(hi[0]))) + 0.1
    origins = np.column_stack([np.full(n, side * far), V.ravel(), U.ravel()])
    dirs = np.tile([-float(side), 0.0, 0.0], (n, 1))
    loc, ray, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=False)
    depth = np.zeros(n)
    keep = loc[:, 0] * side > 0  # first hits on this side of the sagittal plane
    depth[ray[keep]] = np.abs(loc[keep, 0])
    depth = depth.reshape(U.shape)
    r = int(round(EAR_OPENING_RADIUS_M / EAR_GRID_M))
    rho = np.hypot(*np.mgrid[-r : r + 1, -r : r + 1]) * EAR_GRID_M
    disk = rho <= EAR_OPENING_RADIUS_M
    ball = np.sqrt(np.maximum(EAR_BALL_RADIUS_M ** 2 - rho ** 2, 0.0)) - EAR_BALL_RADIUS_M
    tophat = depth - ndimage.grey_opening(depth, footprint=disk, structure=np.where(disk, ball, 0.0))
    labels, n_parts = ndimage.label(tophat > EAR_RELIEF_M)
    if n_parts == 0:
        return None
    idx = np.arange(1, n_parts + 1)
    area = ndimage.sum(np.ones_like(depth), labels, idx) * EAR_GRID_M ** 2
    deepest = ndimage.maximum(depth, labels, idx)
    deepest = np.where(area >= EAR_MIN_AREA_M2, deepest, -np.inf)
    if not np.isfinite(deepest).any():
        return None
    ear = labels == idx[int(np.argmax(deepest))]
    # its lower relief (the tragus, the concha's front edge), within EAR_GROW_M of it
    near = ndimage.binary_dilation(ear, iterations=int(round(EAR_GROW_M / EAR_GRID_M)))
    weak, _ = ndimage.label((tophat > 0.5 * EAR_RELIEF_M) & near)
    ear |= np.isin(weak, np.unique(weak[ear & (weak > 0)]))
    rows, cols = np.nonzero(ear)
    # the relief's grid cells, not only their centres
    return grow_convex(_hull(np.column_stack([us[cols], vs[rows]])), 0.5 * EAR_GRID_M)


_CACHE: dict = {}


def ear_region(head) -> EarRegion:
    """The ears of a head (see the module docstring), cached by mesh.

    Parameters
    ----------
    head : Head or trimesh.Trimesh
        Centred head, metres, +Y up, face toward +Z, sagittal plane x = 0.

    Returns
    -------
    EarRegion
    """
    mesh = head if isinstance(head, trimesh.Trimesh) else head.mesh
    key = hashlib.sha1(np.ascontiguousarray(mesh.vertices, np.float64).tobytes()
                       + np.ascontiguousarray(mesh.faces, np.int64).tobytes()).hexdigest()
    if key in _CACHE:
        return _CACHE[key]
    centres = np.asarray(mesh.triangles_center, dtype=np.float64)
    half = float(np.abs(np.asarray(mesh.vertices)[:, 0]).max())
    mask = np.zeros(len(mesh.faces), dtype=bool)
    outlines, sides = [], []
    for side in (-1, 1):
        outline = _side_outline(mesh, side)
        if outline is None:
            continue
        lateral = centres[:, 0] * side >= EAR_MIN_DEPTH_FRACTION * half
        mask |= lateral & inside_convex(outline, centres[:, [2, 1]], EAR_FACE_MARGIN_M)
        outlines.append(outline)
        sides.append(side)
    region = EarRegion(tuple(outlines), tuple(sides), mask)
    if len(_CACHE) > 8:
        _CACHE.clear()
    _CACHE[key] = region
    return region
