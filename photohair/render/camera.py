"""Cameras for the offscreen renderer (issue 5, item 4): side view, orbit, registered photo.

Each camera is a small frozen dataclass that knows its pose and projection and projects 3D points
to pixels with its own numpy code (OpenCV convention: x right, y down, pixel centres at integer
coordinates, so the image spans -0.5 .. W-0.5), and builds the matching pyrender camera with
the *same* projection matrix, so what :meth:`project` says is what the render shows.

* :class:`SideViewCamera`: the sketch canvas of the paper (Section 2, the user draws over a side
  view of the head): orthographic, at -X looking toward +X, image right = +Z, image up = +Y,
  showing the side-view window ``(u, v) = (z, y)`` in metres.
* :class:`OrbitCamera`: a perspective camera on a sphere around a target (azimuth about +Y from
  +Z, elevation above the horizontal), for free views of the result.
* :class:`RegisteredCamera`: the orthographic camera of a photo registration
  ``p = t + s R(theta) [m z cos(psi) + x sin(psi), -y]`` (docs/conventions.md; a profile at yaw
  psi = 0), so that a render overlays the photograph pixel for pixel.

Coordinates: metres, +Y up, face toward +Z, camera frames as in OpenGL (the camera looks along
its -z axis).  ``depth`` always means the distance from the camera plane along the view axis.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from photohair.errors import ParameterError

__all__ = ["SideViewCamera", "OrbitCamera", "RegisteredCamera"]

MAX_IMAGE_SIDE_PX = 4096


def _check_size(name: str, width_px: int, height_px: int) -> None:
    for field, value in (("width_px", width_px), ("height_px", height_px)):
        if not isinstance(value, (int, np.integer)) or not 1 <= value <= MAX_IMAGE_SIDE_PX:
            raise ParameterError(
                f"{name}.{field} must be an integer in 1..{MAX_IMAGE_SIDE_PX}, got {value!r}"
            )


def _check_finite(name: str, **values: float) -> None:
    for field, value in values.items():
        if not np.all(np.isfinite(np.asarray(value, dtype=float))):
            raise ParameterError(f"{name}.{field} must be finite, got {value!r}")


def _as_points(points3d: Any) -> np.ndarray:
    p = np.asarray(points3d, dtype=np.float64)
    if p.shape[-1:] != (3,):
        raise ParameterError(f"points must have shape (..., 3), got {p.shape}")
    return p


class _CameraBase:
    """Shared projection code; subclasses give ``_frame()`` and ``_projection()``."""

    orthographic: bool = True
    width_px: int
    height_px: int
    znear_m: float
    zfar_m: float

    # --- to be provided by subclasses -------------------------------------------------------
    def _frame(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        """Return (eye (3,), R (3, 3)) with columns camera right, up, back in world axes."""
        raise NotImplementedError

    def _scale_ndc(self, p_cam: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    # --- public API ---------------------------------------------------------------------------
    @property
    def pose(self) -> np.ndarray:
        """(4, 4) float64 camera-to-world transform (OpenGL camera frame)."""
        eye, rot = self._frame()
        m = np.eye(4)
        m[:3, :3] = rot
        m[:3, 3] = eye
        return m

    @property
    def position_m(self) -> np.ndarray:
        """(3,) camera centre (for an orthographic camera: the centre of its image plane)."""
        return self._frame()[0]

    @property
    def forward(self) -> np.ndarray:
        """(3,) unit view axis (the direction the camera looks)."""
        return -self._frame()[1][:, 2]

    def to_camera(self, points3d: Any) -> np.ndarray:
        """Points in the camera frame: (..., 3) with x right, y up, z back (toward the viewer)."""
        p = _as_points(points3d)
        eye, rot = self._frame()
        return (p - eye) @ rot

    def depth_m(self, points3d: Any) -> np.ndarray:
        """Distance of points from the camera plane along the view axis, metres, shape (...)."""
        return -self.to_camera(points3d)[..., 2]

    def project(self, points3d: Any) -> np.ndarray:
        """Project 3D points (metres) to pixels.

        Parameters
        ----------
        points3d : (n, 3) array_like (any leading shape)
            World points.

        Returns
        -------
        (n, 2) float64
            OpenCV pixel coordinates (x right, y down, centres at integers).
        """
        ndc = self._scale_ndc(self.to_camera(points3d))
        x = (ndc[..., 0] + 1.0) * 0.5 * self.width_px - 0.5
        y = (1.0 - ndc[..., 1]) * 0.5 * self.height_px - 0.5
        return np.stack([x, y], axis=-1)

    def view_dirs(self, points3d: Any) -> np.ndarray:
        """(..., 3) unit vectors from the points toward the camera."""
        p = _as_points(points3d)
        eye, rot = self._frame()
        if self.orthographic:
            return np.broadcast_to(rot[:, 2], p.shape).copy()
        d = eye - p
        return d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-12)

    def pixel_size_m(self, points3d: Any) -> np.ndarray:
        """Size in metres of one pixel (vertically) at the given points, shape (...)."""
        p = _as_points(points3d)
        half = self._half_height_at(self.depth_m(p))
        return 2.0 * half / self.height_px

    def projection_matrix(self) -> np.ndarray:
        """(4, 4) OpenGL projection matrix used both by :meth:`project` and by the render."""
        n, f = self.znear_m, self.zfar_m
        P = np.zeros((4, 4))
        sx, sy = self._ndc_scales()
        if self.orthographic:
            P[0, 0], P[1, 1] = sx, sy
            P[2, 2] = 2.0 / (n - f)
            P[2, 3] = (f + n) / (n - f)
            P[3, 3] = 1.0
        else:
            P[0, 0], P[1, 1] = sx, sy
            P[2, 2] = (f + n) / (n - f)
            P[2, 3] = 2.0 * f * n / (n - f)
            P[3, 2] = -1.0
        return P

    def to_pyrender(self):
        """The pyrender camera with this camera's projection matrix (pose: :attr:`pose`)."""
        from .context import import_pyrender

        pyrender = import_pyrender()
        return _matrix_camera_class(pyrender)(self.projection_matrix(), self.znear_m, self.zfar_m)

    # --- helpers ----------------------------------------------------------------------------
    def _ndc_scales(self) -> tuple[float, float]:
        raise NotImplementedError  # pragma: no cover

    def _half_height_at(self, depth: np.ndarray) -> np.ndarray:
        sx, sy = self._ndc_scales()
        if self.orthographic:
            return np.full(np.shape(depth), 1.0 / sy)
        return np.asarray(depth) / sy


_MATRIX_CAMERA = None


def _matrix_camera_class(pyrender):
    global _MATRIX_CAMERA
    if _MATRIX_CAMERA is None:

        class _MatrixCamera(pyrender.camera.Camera):
            """A pyrender camera with a fixed projection matrix."""

            def __init__(self, matrix, znear, zfar):
                super().__init__(znear=znear, zfar=zfar)
                self._matrix = np.asarray(matrix, dtype=np.float64)

            def get_projection_matrix(self, width=None, height=None):
                return self._matrix

        _MATRIX_CAMERA = _MatrixCamera
    return _MATRIX_CAMERA


class _OrthoMixin(_CameraBase):
    orthographic = True

    def _scale_ndc(self, p_cam):
        sx, sy = self._ndc_scales()
        return np.stack([p_cam[..., 0] * sx, p_cam[..., 1] * sy], axis=-1)


@dataclasses.dataclass(frozen=True)
class SideViewCamera(_OrthoMixin):
    """The side-view orthographic camera of the sketch canvas.

    At -X looking toward +X; image right = +Z (the face), image up = +Y.  The image shows the
    side-view window ``u_min_m .. u_max_m`` (z) by ``v_min_m .. v_max_m`` (y); the window's
    edges are the outer edges of the border pixels.

    Parameters
    ----------
    u_min_m, u_max_m, v_min_m, v_max_m : float
        Side-view window in metres.
    width_px, height_px : int
        Image size (1..4096).
    distance_m : float
        The camera plane is at x = -distance_m, so ``depth = x + distance_m``.
    znear_m, zfar_m : float
        Clip range along the view axis (depth), metres.
    """

    u_min_m: float
    u_max_m: float
    v_min_m: float
    v_max_m: float
    width_px: int
    height_px: int
    distance_m: float = 1.0
    znear_m: float = 0.01
    zfar_m: float = 2.0

    def __post_init__(self):
        name = type(self).__name__
        _check_size(name, self.width_px, self.height_px)
        _check_finite(name, u_min_m=self.u_min_m, u_max_m=self.u_max_m, v_min_m=self.v_min_m,
                      v_max_m=self.v_max_m, distance_m=self.distance_m)
        if not (self.u_max_m > self.u_min_m and self.v_max_m > self.v_min_m):
            raise ParameterError(
                f"{name} window must have u_max_m > u_min_m and v_max_m > v_min_m, got "
                f"u {self.u_min_m}..{self.u_max_m}, v {self.v_min_m}..{self.v_max_m}"
            )
        if not 0 < self.znear_m < self.zfar_m:
            raise ParameterError(f"{name} needs 0 < znear_m < zfar_m, got {self.znear_m}, {self.zfar_m}")

    @classmethod
    def framing(cls, points3d: Any, width_px: int, height_px: int, *, margin: float = 0.05,
                distance_m: float = 1.0) -> "SideViewCamera":
        """The side-view camera that shows all points with a relative margin, square pixels.

        Parameters
        ----------
        points3d : (n, 3) array_like
            Points to frame (e.g. hair and head vertices), metres.
        width_px, height_px : int
            Image size.
        margin : float
            Extra border as a fraction of the larger extent.
        distance_m : float
            See the class.
        """
        p = _as_points(points3d).reshape(-1, 3)
        if p.size == 0 or not np.all(np.isfinite(p)):
            raise ParameterError("SideViewCamera.framing needs finite points, got none or NaN")
        lo, hi = p.min(0), p.max(0)
        uc, vc = 0.5 * (lo[2] + hi[2]), 0.5 * (lo[1] + hi[1])
        ppm = min(width_px / max(hi[2] - lo[2], 1e-6), height_px / max(hi[1] - lo[1], 1e-6))
        ppm /= 1.0 + 2.0 * margin
        hu, hv = 0.5 * width_px / ppm, 0.5 * height_px / ppm
        zmax = max(distance_m + float(np.abs(p[:, 0]).max()) + 0.1, 2.0 * distance_m)
        return cls(uc - hu, uc + hu, vc - hv, vc + hv, width_px, height_px,
                   distance_m=distance_m, zfar_m=zmax)

    def _frame(self):
        eye = np.array([-self.distance_m, 0.5 * (self.v_min_m + self.v_max_m),
                        0.5 * (self.u_min_m + self.u_max_m)])
        rot = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # right, up, back
        return eye, rot

    def _ndc_scales(self):
        return 2.0 / (self.u_max_m - self.u_min_m), 2.0 / (self.v_max_m - self.v_min_m)


@dataclasses.dataclass(frozen=True)
class OrbitCamera(_CameraBase):
    """A perspective camera on a sphere around a target point.

    The eye is at ``target + distance * (sin(az) cos(el), sin(el), cos(az) cos(el))``: azimuth 0
    looks at the face from the front (+Z), azimuth -pi/2 is the side view (camera at -X),
    elevation > 0 looks down from above.  World +Y stays up on screen.

    Parameters
    ----------
    azimuth_rad, elevation_rad : float
        Angles of the eye about +Y (from +Z toward +X) and above the XZ plane; |elevation| must
        stay below 89.9 degrees.
    distance_m : float
        Eye to target distance.
    width_px, height_px : int
        Image size.
    target_m : tuple of 3 float
        Point looked at.
    yfov_rad : float
        Vertical field of view.
    znear_m, zfar_m : float
        Clip distances.
    """

    azimuth_rad: float
    elevation_rad: float
    distance_m: float
    width_px: int
    height_px: int
    target_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yfov_rad: float = math.radians(30.0)
    znear_m: float = 0.02
    zfar_m: float = 20.0

    orthographic = False

    def __post_init__(self):
        name = type(self).__name__
        _check_size(name, self.width_px, self.height_px)
        object.__setattr__(self, "target_m", tuple(float(x) for x in np.ravel(self.target_m)))
        if len(self.target_m) != 3:
            raise ParameterError(f"{name}.target_m must have 3 coordinates, got {self.target_m}")
        _check_finite(name, azimuth_rad=self.azimuth_rad, elevation_rad=self.elevation_rad,
                      distance_m=self.distance_m, target_m=self.target_m, yfov_rad=self.yfov_rad)
        if abs(self.elevation_rad) >= math.radians(89.9):
            raise ParameterError(f"{name}.elevation_rad must be within +-89.9 deg, got {self.elevation_rad}")
        if not 0 < self.yfov_rad < math.pi:
            raise ParameterError(f"{name}.yfov_rad must be in (0, pi), got {self.yfov_rad}")
        if not 0 < self.znear_m < self.distance_m < self.zfar_m:
            raise ParameterError(
                f"{name} needs 0 < znear_m < distance_m < zfar_m, got "
                f"{self.znear_m}, {self.distance_m}, {self.zfar_m}"
            )

    def _frame(self):
        az, el = self.azimuth_rad, self.elevation_rad
        back = np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])
        eye = np.asarray(self.target_m) + self.distance_m * back
        right = np.cross([0.0, 1.0, 0.0], back)
        right /= np.linalg.norm(right)
        up = np.cross(back, right)
        return eye, np.stack([right, up, back], axis=1)

    def _ndc_scales(self):
        t = math.tan(0.5 * self.yfov_rad)
        return 1.0 / (t * self.width_px / self.height_px), 1.0 / t

    def _scale_ndc(self, p_cam):
        sx, sy = self._ndc_scales()
        w = np.maximum(-p_cam[..., 2], 1e-12)
        return np.stack([p_cam[..., 0] * sx / w, p_cam[..., 1] * sy / w], axis=-1)


@dataclasses.dataclass(frozen=True)
class RegisteredCamera(_OrthoMixin):
    """The orthographic camera of a photo registration (profile or yawed).

    A head point ``(x, y, z)`` lands on pixel ``p = t + s R(theta) [m z cos(psi) + x sin(psi), -y]``
    with ``R(theta) = [[cos, -sin], [sin, cos]]``, ``m = -1`` if ``mirror`` else ``+1`` and the yaw
    psi (docs/conventions.md); a side-view point ``(u, v) = (z, y)`` is the sagittal point
    ``(0, v, u)``.  In profile (psi = 0) the camera looks along +X (along -X when mirrored, i.e.
    from the other side of the head), rolled by theta; a yaw turns it about the vertical axis,
    toward the face for psi > 0.

    Parameters
    ----------
    scale_px_per_m : float
        s, pixels per metre (> 0).
    rotation_rad : float
        theta (positive turns clockwise on screen).
    translation_px : tuple of 2 float
        t, pixels.
    mirror : bool
        True when the face looks to the left of the photo.
    width_px, height_px : int
        The photo's size.
    distance_m : float
        The camera plane is at x = -m * distance_m, so ``depth = m * x + distance_m``.
    znear_m, zfar_m : float
        Clip range along the view axis.
    yaw_rad : float
        psi, the turn from the profile about the vertical axis (positive toward the face).
    """

    scale_px_per_m: float
    rotation_rad: float
    translation_px: tuple[float, float]
    mirror: bool
    width_px: int
    height_px: int
    distance_m: float = 1.0
    znear_m: float = 0.01
    zfar_m: float = 2.0
    yaw_rad: float = 0.0

    def __post_init__(self):
        name = type(self).__name__
        _check_size(name, self.width_px, self.height_px)
        object.__setattr__(self, "translation_px", tuple(float(x) for x in np.ravel(self.translation_px)))
        object.__setattr__(self, "mirror", bool(self.mirror))
        if len(self.translation_px) != 2:
            raise ParameterError(f"{name}.translation_px must have 2 values, got {self.translation_px}")
        _check_finite(name, scale_px_per_m=self.scale_px_per_m, rotation_rad=self.rotation_rad,
                      translation_px=self.translation_px, distance_m=self.distance_m, yaw_rad=self.yaw_rad)
        object.__setattr__(self, "yaw_rad", float(self.yaw_rad))
        if abs(self.yaw_rad) >= 0.5 * math.pi:
            raise ParameterError(f"{name}.yaw_rad must be within +-90 deg, got {math.degrees(self.yaw_rad)} deg")
        if not self.scale_px_per_m > 0:
            raise ParameterError(f"{name}.scale_px_per_m must be > 0, got {self.scale_px_per_m}")
        if not 0 < self.znear_m < self.zfar_m:
            raise ParameterError(f"{name} needs 0 < znear_m < zfar_m, got {self.znear_m}, {self.zfar_m}")

    @classmethod
    def from_registration(cls, registration: Any, width_px: int, height_px: int,
                          **kwargs: Any) -> "RegisteredCamera":
        """Build from any object with ``scale_px_per_m, rotation_rad, translation_px, mirror``
        (and ``yaw_rad``; 0, a profile, when it has none).

        Parameters
        ----------
        registration : object
            E.g. ``photohair.photo.registration.Registration``.
        width_px, height_px : int
            The photo's size in pixels.
        **kwargs
            ``distance_m``, ``znear_m``, ``zfar_m``.
        """
        missing = [f for f in ("scale_px_per_m", "rotation_rad", "translation_px", "mirror")
                   if not hasattr(registration, f)]
        if missing:
            raise ParameterError(
                f"RegisteredCamera.from_registration: the registration lacks {', '.join(missing)}"
            )
        kwargs.setdefault("yaw_rad", float(getattr(registration, "yaw_rad", 0.0)))
        return cls(float(registration.scale_px_per_m), float(registration.rotation_rad),
                   tuple(np.ravel(registration.translation_px)), bool(registration.mirror),
                   int(width_px), int(height_px), **kwargs)

    @property
    def _m(self) -> float:
        return -1.0 if self.mirror else 1.0

    def side_view_to_pixels(self, uv_m: Any) -> np.ndarray:
        """The registration formula itself: (n, 2) side-view (u, v) metres (sagittal points) to (n, 2) pixels."""
        uv = np.asarray(uv_m, dtype=np.float64)
        c, s = math.cos(self.rotation_rad), math.sin(self.rotation_rad)
        rot = np.array([[c, -s], [s, c]])
        q = np.stack([self._m * math.cos(self.yaw_rad) * uv[..., 0], -uv[..., 1]], axis=-1)
        return np.asarray(self.translation_px) + self.scale_px_per_m * q @ rot.T

    def _frame(self):
        m, th, s = self._m, self.rotation_rad, self.scale_px_per_m
        c, sn = math.cos(th), math.sin(th)
        cy, sy = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        r0 = np.array([sy, 0.0, m * cy])  # image right before the roll
        u0 = np.array([0.0, 1.0, 0.0])
        right = c * r0 + sn * u0
        up = c * u0 - sn * r0
        back = np.array([-m * cy, 0.0, sy])  # r0 x u0
        centre_px = np.array([(self.width_px - 1) / 2.0, (self.height_px - 1) / 2.0])
        rot2 = np.array([[c, -sn], [sn, c]])
        a, b = rot2.T @ (centre_px - np.asarray(self.translation_px)) / s
        eye = a * r0 - b * u0 + self.distance_m * back
        return eye, np.stack([right, up, back], axis=1)

    def _ndc_scales(self):
        s = self.scale_px_per_m
        return 2.0 * s / self.width_px, 2.0 * s / self.height_px
