"""The body under the head: neck, shoulders and upper trunk, for long hair to rest on.

A head mesh ends at the neck, so long strands would fall through where the shoulders and the
back are, and a comparison render would draw hair that the body hides in the photo.  The
:class:`Body` is a simple parametric torso placed from the head mesh: a capsule continuing the
neck below the mesh, one capsule per shoulder (from the base of the neck, along the trapezius,
to the shoulder's tip) and a rounded box for the chest and upper back.  Its sizes are adult
proportions (ANSUR II means: cervicale about 2 cm below the chin, the shoulders' tips 8.5 cm
below it and 40 cm apart, chest depth 24 cm) scaled by the head's height (vertex to chin, 0.229 m
on the bundled head), centred on the neck the mesh ends with.

The user may turn, move and scale it (:class:`BodyPose`, the project file's optional
``"body"`` block): a three-quarter photo often shows the head turned over the shoulder, the body
nearer the profile than the face.  The yaw turns the body about the vertical line through the
neck, right-handed about +Y (a positive yaw turns the chest from +Z toward +X).

It is exact where it is used: :meth:`Body.signed_distance` is the distance to the union of the
primitives outside it (negative inside), :func:`collision_field` the head's distance grid with
the body in it (the minimum of both, exact outside both), which the strand statics collide
with as they do with the head (the hull layers are offsets of head and body alike), and
:meth:`Body.mesh` its surface for the renderer, where it hides the hair behind it.

Limits: one rigid pose (no arms; the trunk ends 0.7 head heights below the chin, and the
statics see it only inside the head's distance grid, 0.25 m beyond the mesh).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from photohair.errors import ParameterError

__all__ = ["BodyPose", "Body", "body_for_head", "collision_field", "REFERENCE_HEAD_HEIGHT_M",
           "YAW_LIMIT_DEG", "OFFSET_LIMIT_M", "SCALE_LIMITS"]

#: Vertex-to-chin height of the head the proportions below are written for (the bundled head).
REFERENCE_HEAD_HEIGHT_M = 0.229
#: |yaw| of the body relative to the head, degrees (a neck turns about 80 deg each way).
YAW_LIMIT_DEG = 90.0
#: Largest move of the body from where the head puts it, metres.
OFFSET_LIMIT_M = 0.3
#: Scale range of the body relative to the head's proportions.
SCALE_LIMITS = (0.5, 2.0)
#: How far from the body's bounding box :func:`collision_field` puts the body's distance into
#: the head's grid (m): beyond it the grid keeps the head's (larger) distance, farther than any
#: hull offset the statics collide with.
FIELD_REACH_M = 0.1

# Proportions, metres for the reference head (scaled by head height and pose scale); y is
# below the chin, z behind (-) / in front of (+) the neck's axis, x from the midline.
_NECK_TOP = 0.25                  # the neck capsule's top sphere centred this many radii below the
                                  # mesh's end: its back flush with the mesh's there, clear of the nape
_NECK_BOTTOM = 0.10               # the neck capsule ends inside the trunk
_SHOULDER_INNER = (0.045, 0.07)   # trapezius capsule's inner end (x, below chin)
_SHOULDER_OUTER = (0.17, 0.125)   # its outer end (the shoulder's tip, 0.22 m wide with its radius)
_SHOULDER_RADIUS = 0.05
_TRUNK_TOP, _TRUNK_BOTTOM = 0.10, 0.70
_TRUNK_HALF_WIDTH = 0.17
_TRUNK_BACK, _TRUNK_FRONT = -0.07, 0.15   # the upper back 3 cm behind the neck, the chest 24 cm deep
_TRUNK_ROUNDING = 0.07


@dataclass(frozen=True)
class BodyPose:
    """The user's adjustment of the body (the project file's ``"body"`` block).

    Parameters
    ----------
    enabled : bool
        Whether the build and the comparison render use a body.
    yaw_deg : float
        The body turned about the vertical line through the neck, degrees, relative to the
        head, right-handed about +Y; within +-90.
    offset_m : tuple of 3 floats
        The body moved from where the head puts it, metres (each within 0.3).
    scale : float
        Its size relative to the head's proportions, 0.5..2.
    """

    enabled: bool = True
    yaw_deg: float = 0.0
    offset_m: tuple = (0.0, 0.0, 0.0)
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, (bool, np.bool_)):
            raise ParameterError(f"BodyPose.enabled must be true or false, got {self.enabled!r}")
        yaw = _number(self.yaw_deg, "yaw_deg")
        if abs(yaw) > YAW_LIMIT_DEG:
            raise ParameterError(f"BodyPose.yaw_deg must be within +-{YAW_LIMIT_DEG:g} deg, got {yaw:g}")
        off = np.asarray(self.offset_m, dtype=np.float64).reshape(-1) if _is_vector(self.offset_m) else None
        if off is None or off.shape != (3,) or not np.all(np.isfinite(off)) or np.any(np.abs(off) > OFFSET_LIMIT_M):
            raise ParameterError(f"BodyPose.offset_m must be [x, y, z] metres each within {OFFSET_LIMIT_M:g}, "
                                 f"got {self.offset_m!r}")
        scale = _number(self.scale, "scale")
        if not SCALE_LIMITS[0] <= scale <= SCALE_LIMITS[1]:
            raise ParameterError(f"BodyPose.scale must be in {SCALE_LIMITS[0]:g}..{SCALE_LIMITS[1]:g}, got {scale:g}")
        object.__setattr__(self, "enabled", bool(self.enabled))
        object.__setattr__(self, "yaw_deg", yaw)
        object.__setattr__(self, "offset_m", tuple(float(v) for v in off))
        object.__setattr__(self, "scale", scale)

    def to_dict(self) -> dict:
        """The project file's ``"body"`` block."""
        return {"enabled": self.enabled, "yaw_deg": self.yaw_deg, "offset_m": list(self.offset_m),
                "scale": self.scale}


def _is_vector(v) -> bool:
    try:
        return len(v) == 3 and all(isinstance(x, (int, float, np.integer, np.floating))
                                   and not isinstance(x, bool) for x in v)
    except TypeError:
        return False


def _number(v, name: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
        raise ParameterError(f"BodyPose.{name} must be a finite number, got {v!r}")
    return float(v)


@njit(cache=True)
def _distance(px, py, pz, caps, box, xf):
    """Signed distance of one point to the body: ``xf`` (pivot x, z, cos, sin, offset x, y, z)
    maps it into the body's unturned frame, where ``caps`` (k, 7: a, b, radius) and ``box``
    (centre, half extents, rounding) are."""
    qx = px - xf[4] - xf[0]
    qy = py - xf[5]
    qz = pz - xf[6] - xf[1]
    c, s = xf[2], xf[3]
    x = c * qx - s * qz + xf[0]   # turned back by -yaw about +Y
    z = s * qx + c * qz + xf[1]
    y = qy
    d = np.inf
    for k in range(caps.shape[0]):
        bx = caps[k, 3] - caps[k, 0]
        by = caps[k, 4] - caps[k, 1]
        bz = caps[k, 5] - caps[k, 2]
        ax = x - caps[k, 0]
        ay = y - caps[k, 1]
        az = z - caps[k, 2]
        t = (ax * bx + ay * by + az * bz) / (bx * bx + by * by + bz * bz)
        t = min(1.0, max(0.0, t))
        ex = ax - t * bx
        ey = ay - t * by
        ez = az - t * bz
        d = min(d, math.sqrt(ex * ex + ey * ey + ez * ez) - caps[k, 6])
    r = box[6]
    ux = abs(x - box[0]) - (box[3] - r)
    uy = abs(y - box[1]) - (box[4] - r)
    uz = abs(z - box[2]) - (box[5] - r)
    out = math.sqrt(max(ux, 0.0) ** 2 + max(uy, 0.0) ** 2 + max(uz, 0.0) ** 2)
    inside = min(max(ux, max(uy, uz)), 0.0)
    return min(d, out + inside - r)


@njit(cache=True, parallel=True)
def _points_distance(points, caps, box, xf, out):
    for i in prange(points.shape[0]):
        out[i] = _distance(points[i, 0], points[i, 1], points[i, 2], caps, box, xf)


@njit(cache=True, parallel=True)
def _grid_union(values, origin, h, caps, box, xf, out):
    nx, ny, nz = values.shape
    for i in prange(nx):
        x = origin[0] + h * i
        for j in range(ny):
            y = origin[1] + h * j
            for k in range(nz):
                d = _distance(x, y, origin[2] + h * k, caps, box, xf)
                v = values[i, j, k]
                out[i, j, k] = d if d < v else v


@dataclass(frozen=True, eq=False)
class Body:
    """Neck, shoulders and upper trunk as capsules and a rounded box (see the module).

    Attributes
    ----------
    capsules : (k, 7) ndarray
        End points a, b (metres) and radius of each capsule, in the body's unturned frame.
    box : (7,) ndarray
        The trunk: centre (3), half extents (3) and edge rounding, metres, unturned.
    pivot_m : (3,) ndarray
        A point of the vertical line the body turns about (the neck's axis).
    pose : BodyPose
        The user's turn, move and scale (already in ``capsules`` and ``box`` for the scale).
    """

    capsules: np.ndarray
    box: np.ndarray
    pivot_m: np.ndarray
    pose: BodyPose

    def __post_init__(self) -> None:
        for name in ("capsules", "box", "pivot_m"):
            a = np.array(getattr(self, name), dtype=np.float64)
            if not np.all(np.isfinite(a)):
                raise ParameterError(f"Body.{name} must be finite")
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    @property
    def _transform(self) -> np.ndarray:
        yaw = math.radians(self.pose.yaw_deg)
        return np.array([self.pivot_m[0], self.pivot_m[2], math.cos(yaw), math.sin(yaw), *self.pose.offset_m])

    @property
    def key(self) -> bytes:
        """Bytes that identify the body's geometry (a cache key)."""
        return self.capsules.tobytes() + self.box.tobytes() + self._transform.tobytes()

    def signed_distance(self, points) -> np.ndarray:
        """Signed distance (m) of points (..., 3) to the body, negative inside."""
        p = np.ascontiguousarray(points, dtype=np.float64)
        if p.shape[-1:] != (3,):
            raise ParameterError(f"points must have shape (..., 3), got {p.shape}")
        flat = p.reshape(-1, 3)
        out = np.empty(len(flat))
        _points_distance(flat, self.capsules, self.box, self._transform, out)
        return out.reshape(p.shape[:-1])

    def mesh(self, spacing_m: float = 0.006):
        """The body's surface (trimesh.Trimesh, outward normals): marching cubes of
        :meth:`signed_distance` at ``spacing_m``; cached per body and spacing."""
        key = (self.key, float(spacing_m))
        if key not in _MESHES:
            _remember(_MESHES, key, _marching_cubes(self, float(spacing_m)))
        return _MESHES[key]

    def bounds(self) -> np.ndarray:
        """(2, 3) an axis-aligned box holding the body (turned and moved), metres."""
        lo = np.minimum(self.capsules[:, :3] - self.capsules[:, 6:], self.capsules[:, 3:6] - self.capsules[:, 6:])
        hi = np.maximum(self.capsules[:, :3] + self.capsules[:, 6:], self.capsules[:, 3:6] + self.capsules[:, 6:])
        lo = np.minimum(lo.min(axis=0), self.box[:3] - self.box[3:6])
        hi = np.maximum(hi.max(axis=0), self.box[:3] + self.box[3:6])
        reach = math.hypot(max(abs(lo[0] - self.pivot_m[0]), abs(hi[0] - self.pivot_m[0])),
                           max(abs(lo[2] - self.pivot_m[2]), abs(hi[2] - self.pivot_m[2])))
        off = np.asarray(self.pose.offset_m)
        return np.array([[self.pivot_m[0] - reach, lo[1], self.pivot_m[2] - reach],
                         [self.pivot_m[0] + reach, hi[1], self.pivot_m[2] + reach]]) + off


_MESHES: "OrderedDict" = OrderedDict()
_FIELDS: "OrderedDict" = OrderedDict()


def _remember(cache: OrderedDict, key, value, size: int = 2):
    cache[key] = value
    cache.move_to_end(key)
    while len(cache) > size:
        cache.popitem(last=False)
    return value


def _marching_cubes(body: Body, h: float):
    import trimesh
    from skimage.measure import marching_cubes

    lo, hi = body.bounds()
    lo, hi = lo - 2 * h, hi + 2 * h
    axes = [np.arange(lo[a], hi[a] + h, h) for a in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    d = body.signed_distance(grid)
    verts, faces, _, _ = marching_cubes(d, 0.0, spacing=(h, h, h))
    mesh = trimesh.Trimesh(verts + lo, faces[:, ::-1], process=True)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def body_for_head(head, pose: BodyPose | None = None) -> Body | None:
    """The body under a head (see the module), turned, moved and scaled by ``pose``; None when
    there is no pose (a project without a ``"body"`` block: the body is opt-in, so a sketch over a
    bare head keeps the drawn shapes the paper promises) or the pose disables it.

    Parameters
    ----------
    head : Head
        The centred head (its mesh ends at the neck; its ``chin`` and ``top`` landmarks give
        its height, else the mesh's bounds do).
    pose : BodyPose or None
        The user's adjustment; ``BodyPose()`` is the body as the head puts it, None no body.
    """
    if pose is None or not pose.enabled:
        return None
    mesh = getattr(head, "mesh", head)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    y_cut = float(v[:, 1].min())
    neck = v[v[:, 1] < y_cut + 0.015 * (np.ptp(v[:, 1]) / 0.26)]
    x0 = 0.5 * float(neck[:, 0].min() + neck[:, 0].max())
    z0 = 0.5 * float(neck[:, 2].min() + neck[:, 2].max())
    r_neck = 0.5 * float(np.ptp(neck[:, 2]))  # the neck's half depth: hair down its back goes on
    marks = getattr(head, "landmarks", None) or {}
    if "chin" in marks and "top" in marks:
        chin_y = float(marks["chin"][1])
        height = float(marks["top"][1]) - chin_y
    else:
        height = 0.88 * float(np.ptp(v[:, 1]))
        chin_y = y_cut + 0.12 * height
    if not (np.isfinite(height) and height > 0 and r_neck > 0):
        raise ParameterError("the head mesh gives no neck or height to place a body under")
    s = pose.scale * height / REFERENCE_HEAD_HEIGHT_M
    r = r_neck * pose.scale
    caps = [[x0, y_cut - _NECK_TOP * r, z0, x0, chin_y - _NECK_BOTTOM * s, z0, r]]
    for side in (-1.0, 1.0):
        caps.append([x0 + side * _SHOULDER_INNER[0] * s, chin_y - _SHOULDER_INNER[1] * s, z0,
                     x0 + side * _SHOULDER_OUTER[0] * s, chin_y - _SHOULDER_OUTER[1] * s, z0,
                     _SHOULDER_RADIUS * s])
    top, bottom = chin_y - _TRUNK_TOP * s, chin_y - _TRUNK_BOTTOM * s
    back, front = z0 + _TRUNK_BACK * s, z0 + _TRUNK_FRONT * s
    box = [x0, 0.5 * (top + bottom), 0.5 * (back + front), _TRUNK_HALF_WIDTH * s, 0.5 * (top - bottom),
           0.5 * (front - back), _TRUNK_ROUNDING * s]
    return Body(np.array(caps), np.array(box), np.array([x0, chin_y, z0]), pose)


def collision_field(head, body: Body | None):
    """The head's distance grid with the body in it (:class:`~photohair.head.DistanceField`):
    the minimum of the head's and the body's signed distance at each node (exact outside both);
    the head's own grid when ``body`` is None.  Cached per head mesh and body."""
    from photohair.head.distance import DistanceField

    dist = head.distance_field
    if body is None:
        return dist
    key = (head.mesh_hash, body.key)
    if key not in _FIELDS:
        h = float(dist.spacing_m)
        lo, hi = body.bounds() + np.array([[-1.0], [1.0]]) * FIELD_REACH_M
        i0 = np.clip(np.floor((lo - dist.origin) / h).astype(int), 0, np.array(dist.shape))
        i1 = np.clip(np.ceil((hi - dist.origin) / h).astype(int) + 1, 0, np.array(dist.shape))
        out = np.array(dist.values)
        sub = tuple(slice(a, b) for a, b in zip(i0, i1))
        if all(b > a for a, b in zip(i0, i1)):
            block = np.ascontiguousarray(out[sub])
            _grid_union(block, dist.origin + h * i0, h, body.capsules, body.box, body._transform, block)
            out[sub] = block
        _remember(_FIELDS, key, DistanceField(dist.origin, dist.spacing_m, out))
    return _FIELDS[key]
