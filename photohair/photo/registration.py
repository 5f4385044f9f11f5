"""Registration of a photograph with the side view (paper Section 4; issue 6, part 2).

The paper lines the photo up with the digital head "simply positioning and scaling the photo
with the mouse".  Here the correspondence is an orthographic camera that may be turned about the
head's vertical axis by a yaw psi (issue 12: three-quarter photos), as in docs/conventions.md.  A
head point (x, y, z) in metres lands on the photo pixel (OpenCV convention, y down, pixel centres
at integer coordinates)

    p = t + s * R(theta) @ [m * z * cos(psi) + x * sin(psi), -y],   R(theta) = [[cos, -sin], [sin, cos]],

with s in pixels per metre, theta in radians (the roll on screen), t in pixels, m = -1 when the
photo is mirrored (the face looks to the left of the photo) and psi the yaw: 0 is the profile,
psi > 0 turns the camera toward the face (three-quarter front; the face shows), psi < 0 toward
the back of the head.  The camera is on the head's right (-X) side, on its left when mirrored.

A side-view point (u, v) = (z, y) is the sagittal-plane point (0, v, u), so the side-view map is

    p = t + s * R(theta) @ [m * cos(psi) * u, -v]

(at psi = 0 the 2D similarity of the profile registration, bit for bit): the sagittal plane seen at
that yaw, its side-view u stretched by 1 / cos(psi) about the head's vertical axis.  That is exact
for the midline (the parting, the landmarks nose tip, chin, forehead, top, back) and is what the
app's canvas shows under the strokes; a point at a distance |x| from the sagittal plane lands
|x| tan(psi) off in u, so strokes traced over a yawed photo take their depth from the head by kind
(:mod:`photohair.photo.turned`: a hairline on the head, a strand in its root's plane, the outline
as the head's section's).  Limits: ``MAX_YAW_RAD`` (75 deg, a stretch of 3.9) is refused, and above
``WARN_YAW_RAD`` (45 deg) the report warns (photohair.photo.profile).  The head's nod in a yawed
photo is taken as the roll theta (exact in profile); there is no pitch.

Manual edits (drag, scale, rotate, mirror, yaw) are pure functions returning a new
:class:`Registration`; :func:`register_landmarks` fits one to clicked landmarks by weighted least
squares (for each yaw the closed-form 2D Umeyama solution on the landmarks seen at that yaw, the
yaw by a bounded 1-D search), with LMedS outlier rejection from 5 landmarks up and the mirror flag
chosen by the smaller residual; :func:`guess_from_profile_face` gives an automatic first guess
from OpenCV's profile-face Haar cascade.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Mapping

import cv2
import numpy as np

from photohair.errors import PhotoError, RegistrationError

__all__ = ["Registration", "LandmarkFit", "register_landmarks", "register_head_landmarks", "guess_from_profile_face",
           "MAX_YAW_RAD",
           "WARN_YAW_RAD", "MIN_YAW_RAD"]

#: Largest head yaw a registration takes (75 deg): beyond it a side-view stroke is stretched more
#: than 1 / cos = 3.9 times, a 1 px click error becomes 4 px of side view, and the far side of
#: the head, which the side view cannot draw, fills most of the photo.
MAX_YAW_RAD = math.radians(75.0)
#: Above this yaw (45 deg) the report and the app warn: hair at the side of the head, 6-8 cm off
#: the sagittal plane, lands as far off in the side view (|x| tan(yaw)).
WARN_YAW_RAD = math.radians(45.0)
#: A fitted yaw under this (10 deg) is taken as a profile (0): the side view's u shrinks by
#: 1 - cos(10 deg) = 1.5 %, less than a clicked landmark's error over the head (2 px in 130 px).
MIN_YAW_RAD = math.radians(10.0)


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _as_points(a, name: str) -> np.ndarray:
    pts = np.asarray(a, dtype=np.float64)
    if pts.shape == (2,):
        pts = pts[None]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise RegistrationError(f"{name} must be (n, 2) or (2,), got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise RegistrationError(f"{name} contains NaN or inf")
    return pts


@dataclass(frozen=True)
class Registration:
    """Orthographic camera (similarity + mirror + yaw) from head metres to photo pixels (x, y down).

    Attributes
    ----------
    scale_px_per_m : float
        s > 0, pixels per metre.
    rotation_rad : float
        theta, acting on pixel coordinates (positive turns clockwise on screen).
    translation_px : tuple of 2 floats
        t, the pixel position of the side-view origin.
    mirror : bool
        True when the face looks to the left of the photo (m = -1).
    yaw_rad : float
        psi, the camera's turn about the head's vertical axis from the profile (0), positive
        toward the face; |psi| <= ``MAX_YAW_RAD``.
    """

    scale_px_per_m: float
    rotation_rad: float
    translation_px: tuple[float, float]
    mirror: bool = False
    yaw_rad: float = 0.0

    def __post_init__(self):
        s = float(self.scale_px_per_m)
        if not (math.isfinite(s) and s > 0):
            raise RegistrationError(f"Registration.scale_px_per_m must be finite and > 0, got {self.scale_px_per_m}")
        th = float(self.rotation_rad)
        if not math.isfinite(th):
            raise RegistrationError(f"Registration.rotation_rad must be finite, got {self.rotation_rad}")
        t = np.asarray(self.translation_px, dtype=np.float64).reshape(-1)
        if t.shape != (2,) or not np.all(np.isfinite(t)):
            raise RegistrationError(f"Registration.translation_px must be 2 finite numbers, got {self.translation_px!r}")
        object.__setattr__(self, "scale_px_per_m", s)
        object.__setattr__(self, "rotation_rad", th)
        object.__setattr__(self, "translation_px", (float(t[0]), float(t[1])))
        object.__setattr__(self, "mirror", bool(self.mirror))
        yaw = float(self.yaw_rad)
        if not (math.isfinite(yaw) and abs(yaw) <= MAX_YAW_RAD + 1e-12):
            raise RegistrationError(
                f"Registration.yaw_rad must be within +-{math.degrees(MAX_YAW_RAD):.0f} deg, got "
                f"{math.degrees(yaw) if math.isfinite(yaw) else yaw} deg: photohair draws strokes over a side "
                f"view and cannot register a photo that shows the head from the front or the back")
        object.__setattr__(self, "yaw_rad", yaw)

    # -- the map -------------------------------------------------------------------------
    @property
    def _m(self) -> float:
        return -1.0 if self.mirror else 1.0

    def to_matrix(self) -> np.ndarray:
        """Return the (2, 3) affine matrix ``[A | t]`` of the side-view map ``p = A @ [u, v] + t``."""
        a = self.scale_px_per_m * _rot(self.rotation_rad) @ np.diag([self._m * math.cos(self.yaw_rad), -1.0])
        return np.hstack([a, np.asarray(self.translation_px)[:, None]])

    @classmethod
    def from_matrix(cls, matrix, *, yaw_rad: float = 0.0, tol: float = 1e-6) -> "Registration":
        """Build a Registration from a (2, 3) affine matrix (inverse of :meth:`to_matrix`).

        The yaw cannot be read off the matrix (it is a shrink of u, as a smaller scale with
        another aspect); give it, and the matrix must be that of a registration with this yaw.

        Raises
        ------
        RegistrationError
            If the matrix is not a (possibly reflected) similarity within ``tol`` (relative).
        """
        mat = np.asarray(matrix, dtype=np.float64)
        if mat.shape != (2, 3) or not np.all(np.isfinite(mat)):
            raise RegistrationError(f"registration matrix must be a finite (2, 3) array, got shape {mat.shape}")
        a = mat[:, :2] if yaw_rad == 0.0 else mat[:, :2] @ np.diag([1.0 / math.cos(float(yaw_rad)), 1.0])
        det = float(np.linalg.det(a))
        if det == 0:
            raise RegistrationError("registration matrix is singular (zero scale)")
        # det(A) = s^2 * det(diag(m, -1)) = -m s^2: negative when not mirrored.
        m = 1.0 if det < 0 else -1.0
        b = a @ np.diag([m, -1.0])  # = s R(theta)
        s = math.sqrt(abs(float(np.linalg.det(b))))
        if abs(b[0, 0] - b[1, 1]) > tol * s or abs(b[0, 1] + b[1, 0]) > tol * s:
            raise RegistrationError("registration matrix is not a similarity (it shears or scales unevenly)")
        theta = math.atan2(b[1, 0], b[0, 0])
        return cls(s, theta, (mat[0, 2], mat[1, 2]), m < 0, float(yaw_rad))

    def to_pixels(self, uv) -> np.ndarray:
        """Map side-view points (n, 2) or (2,) in metres to photo pixels (same shape)."""
        pts = np.asarray(uv, dtype=np.float64)
        mat = self.to_matrix()
        return pts @ mat[:, :2].T + mat[:, 2]

    def project(self, points3d) -> np.ndarray:
        """Map head points (..., 3) in metres, (x, y, z), to photo pixels (..., 2).

        The registration's whole camera, yaw included; for points on the sagittal plane
        (x = 0) it agrees with :meth:`to_pixels` of their ``(z, y)``.
        """
        q = np.asarray(points3d, dtype=np.float64)
        if q.shape[-1:] != (3,):
            raise RegistrationError(f"project expects points of shape (..., 3), got {q.shape}")
        a = self._m * math.cos(self.yaw_rad) * q[..., 2] + math.sin(self.yaw_rad) * q[..., 0]
        plane = np.stack([a, -q[..., 1]], axis=-1)
        return plane @ (self.scale_px_per_m * _rot(self.rotation_rad)).T + np.asarray(self.translation_px)

    @property
    def view_direction(self) -> np.ndarray:
        """(3,) unit vector the camera looks along, in head coordinates (+X in an unmirrored profile)."""
        m, c, sn = self._m, math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array([m * c, 0.0, -sn])

    def to_side_view(self, px) -> np.ndarray:
        """Map photo pixels (n, 2) or (2,) to side-view metres (same shape); inverse of :meth:`to_pixels`.

        With a yaw the pixel is taken on the sagittal plane (the module's rule for strokes)."""
        pts = np.asarray(px, dtype=np.float64)
        mat = self.to_matrix()
        inv = np.linalg.inv(mat[:, :2])
        return (pts - mat[:, 2]) @ inv.T

    # -- manual edits (pure) ---------------------------------------------------------------
    def translated(self, dx: float, dy: float) -> "Registration":
        """Return the registration moved by (dx, dy) pixels on the photo."""
        t = self.translation_px
        return Registration(self.scale_px_per_m, self.rotation_rad, (t[0] + dx, t[1] + dy), self.mirror,
                            self.yaw_rad)

    def scaled_about(self, factor: float, pivot_px) -> "Registration":
        """Return the registration scaled by ``factor`` about a photo pixel (which stays put)."""
        if not (math.isfinite(factor) and factor > 0):
            raise RegistrationError(f"scale factor must be finite and > 0, got {factor}")
        c = np.asarray(pivot_px, dtype=np.float64)
        t = c + factor * (np.asarray(self.translation_px) - c)
        return Registration(self.scale_px_per_m * factor, self.rotation_rad, tuple(t), self.mirror, self.yaw_rad)

    def rotated_about(self, angle_rad: float, pivot_px) -> "Registration":
        """Return the registration rotated by ``angle_rad`` (clockwise on screen) about a photo pixel."""
        if not math.isfinite(angle_rad):
            raise RegistrationError(f"rotation angle must be finite, got {angle_rad}")
        c = np.asarray(pivot_px, dtype=np.float64)
        t = c + _rot(angle_rad) @ (np.asarray(self.translation_px) - c)
        return Registration(self.scale_px_per_m, self.rotation_rad + angle_rad, tuple(t), self.mirror,
                            self.yaw_rad)

    def mirrored(self, centre_uv=(0.0, 0.0)) -> "Registration":
        """Return the registration with the mirror flag flipped, keeping the head in place.

        The side-view point ``centre_uv`` (metres; the face/head centre, the origin by default
        for a centred head) keeps its pixel position, so the head flips about it on the photo.
        The yaw is kept (the mirror image of a head turned by psi is the other side turned by psi).
        """
        c = np.asarray(centre_uv, dtype=np.float64).reshape(2)
        p = self.to_pixels(c)
        m_new = -self._m * math.cos(self.yaw_rad)
        t = p - self.scale_px_per_m * _rot(self.rotation_rad) @ np.array([m_new * c[0], -c[1]])
        return Registration(self.scale_px_per_m, self.rotation_rad, tuple(t), not self.mirror, self.yaw_rad)

    def with_yaw(self, yaw_rad: float, pivot_uv=(0.0, 0.0)) -> "Registration":
        """Return the registration turned to another yaw, the side-view point ``pivot_uv`` kept in place."""
        c = np.asarray(pivot_uv, dtype=np.float64).reshape(2)
        p = self.to_pixels(c)
        new = Registration(self.scale_px_per_m, self.rotation_rad, (0.0, 0.0), self.mirror, yaw_rad)
        return new.translated(*(p - new.to_pixels(c)))

    # -- project file -----------------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-safe dict for the project file's ``photo`` block.

        ``yaw_rad`` is written only when not 0: a profile registration's block is the one of
        the format before the yaw (files read the same by older photohair), and an older
        photohair refuses a yawed block by name rather than drawing it as a profile.
        """
        d = {"scale_px_per_m": self.scale_px_per_m, "rotation_rad": self.rotation_rad,
             "translation_px": [self.translation_px[0], self.translation_px[1]], "mirror": self.mirror}
        if self.yaw_rad != 0.0:
            d["yaw_rad"] = self.yaw_rad
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> "Registration":
        """Inverse of :meth:`to_dict` (no ``yaw_rad``: a profile, 0); raises RegistrationError naming a
        missing or bad key."""
        if not isinstance(d, Mapping):
            raise RegistrationError(f"registration must be a JSON object, got {type(d).__name__}")
        keys = ("scale_px_per_m", "rotation_rad", "translation_px", "mirror")
        missing = [k for k in keys if k not in d]
        if missing:
            raise RegistrationError(f"registration is missing key(s) {missing}")
        if not isinstance(d["mirror"], bool):
            raise RegistrationError(f"registration.mirror must be true/false, got {d['mirror']!r}")
        try:
            return cls(float(d["scale_px_per_m"]), float(d["rotation_rad"]),
                       tuple(float(x) for x in d["translation_px"]), d["mirror"], float(d.get("yaw_rad", 0.0)))
        except (TypeError, ValueError) as exc:
            if isinstance(exc, RegistrationError):
                raise
            raise RegistrationError(f"registration has a non-numeric value: {exc}") from exc


@dataclass(frozen=True)
class LandmarkFit:
    """Result of :func:`register_landmarks`.

    Attributes
    ----------
    registration : Registration
    residuals_px : dict name -> float
        Distance in pixels between each clicked landmark and the mapped model landmark.
    inliers : dict name -> bool
        False for landmarks rejected as outliers (only possible from 5 landmarks).
    rms_px : float
        Root mean square residual over the inliers (weighted).
    """

    registration: Registration
    residuals_px: dict
    inliers: dict
    rms_px: float


def _fit_similarity(q: np.ndarray, p: np.ndarray, w: np.ndarray):
    """Weighted least-squares proper similarity p ~ t + a * q (a complex = s e^{i theta}).

    The closed form of Umeyama (1991) in 2D: with weighted centroids removed,
    a = sum w conj(q) p / sum w |q|^2.  Returns (s, theta, t).
    """
    qc = q[:, 0] + 1j * q[:, 1]
    pc = p[:, 0] + 1j * p[:, 1]
    ws = w / w.sum()
    mq, mp = np.sum(ws * qc), np.sum(ws * pc)
    dq, dp = qc - mq, pc - mp
    den = np.sum(ws * np.abs(dq) ** 2)
    if den <= 1e-30:
        raise RegistrationError("landmarks coincide in the side view; pick landmarks that are apart")
    a = np.sum(ws * np.conj(dq) * dp) / den
    if abs(a) == 0:
        raise RegistrationError("clicked landmarks coincide on the photo; click distinct points")
    t = mp - a * mq
    return abs(a), float(np.angle(a)), np.array([t.real, t.imag])


def _pair_models(q: np.ndarray, p: np.ndarray):
    """Exact similarities from every pair of points, batched: returns complex a (P,), t (P,)."""
    i, j = np.array(list(itertools.combinations(range(len(q)), 2))).T
    qc = q[:, 0] + 1j * q[:, 1]
    pc = p[:, 0] + 1j * p[:, 1]
    dq = qc[j] - qc[i]
    ok = np.abs(dq) > 1e-12
    a = np.where(ok, (pc[j] - pc[i]) / np.where(ok, dq, 1), 0)
    t = pc[i] - a * qc[i]
    return a[ok], t[ok]


def register_landmarks(model_uv: Mapping, photo_px: Mapping, weights: Mapping | None = None,
                       mirror: bool | None = None, *, yaw_rad: float | None = 0.0,
                       depths_m: Mapping | None = None, outlier_threshold_px: float | None = None,
                       min_points_for_outliers: int = 5) -> LandmarkFit:
    """Fit a Registration to landmarks clicked on the photo.

    Parameters
    ----------
    model_uv : dict name -> (u, v)
        The head's side-view landmarks in metres (e.g. ``nose_tip``, ``chin``).
    photo_px : dict name -> (x, y)
        Where the user clicked them on the photo, in pixels.  Only names in both are used.
    weights : dict name -> float, optional
        Per-landmark confidence (> 0); missing names weigh 1.
    mirror : bool or None
        Force the mirror flag, or choose the one with the smaller residual when None.  With only
        2 landmarks both fit exactly, and the unmirrored one is returned.
    yaw_rad : float or None
        The head's yaw: 0 (default) fits a profile, exactly as before the yaw existed; a number
        fixes it; None estimates it (from 3 landmarks up) by a bounded search over
        ``+-MAX_YAW_RAD``, and a yaw under ``MIN_YAW_RAD`` is taken as a profile (0).  With
        midline landmarks only (all ``depths_m`` 0), +psi and -psi fit alike and the yaw
        toward the face (psi >= 0) is taken: the clicked nose, chin and forehead show.
    depths_m : dict name -> float, optional
        Each landmark's distance from the sagittal plane toward the camera, metres
        (``Head.landmark_depths_m``: 0 for the midline ones, the head's half-width at the ear,
        negative for the far eye); missing names are 0.
    outlier_threshold_px : float, optional
        Residual above which a landmark is an outlier.  Default: 2.5 robust standard deviations
        of the least-median-of-squares fit, at least 1 px.
    min_points_for_outliers : int
        Outlier rejection (LMedS over all landmark pairs) runs only from this many landmarks (5).

    Returns
    -------
    LandmarkFit

    Raises
    ------
    RegistrationError
        With fewer than 2 shared landmarks, bad weights or degenerate (coincident) points.
    """
    names = [n for n in model_uv if n in photo_px]
    if len(names) < 2:
        raise RegistrationError(f"need at least 2 landmarks both on the model and on the photo, "
                                f"got {len(names)} ({names}); click more landmarks")
    q0 = _as_points([model_uv[n] for n in names], "model_uv")
    p = _as_points([photo_px[n] for n in names], "photo_px")
    w = np.ones(len(names))
    if weights is not None:
        for k, n in enumerate(names):
            if n in weights:
                w[k] = float(weights[n])
        if not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise RegistrationError(f"landmark weights must be finite and > 0, got {dict(zip(names, w))}")
    d = np.array([float((depths_m or {}).get(n, 0.0)) for n in names])
    if not np.all(np.isfinite(d)):
        raise RegistrationError(f"landmark depths must be finite (metres), got {dict(zip(names, d))}")
    if yaw_rad is not None and not (math.isfinite(float(yaw_rad)) and abs(float(yaw_rad)) <= MAX_YAW_RAD):
        raise RegistrationError(f"yaw_rad must be within +-{math.degrees(MAX_YAW_RAD):.0f} deg, got {yaw_rad}")
    candidates = [False, True] if mirror is None else [bool(mirror)]
    best = None
    for mir in candidates:
        if yaw_rad is not None or len(names) < 3:
            yaw = 0.0 if yaw_rad is None else float(yaw_rad)
            cand = _fit_at_yaw(names, q0, p, w, d, mir, yaw, outlier_threshold_px, min_points_for_outliers)[:2]
        else:
            cand = _fit_yaw(names, q0, p, w, d, mir, outlier_threshold_px, min_points_for_outliers)
        if best is None or cand[0] < best[0] - 1e-9 * max(1.0, cand[1].registration.scale_px_per_m):
            best = cand
    return best[1]


def register_head_landmarks(head, photo_px: Mapping, weights: Mapping | None = None,
                            mirror: bool | None = None) -> LandmarkFit:
    """:func:`register_landmarks` of a head's landmarks, its yaw estimated (a three-quarter photo).

    ``head`` gives ``landmarks`` (side-view (u, v)) and ``landmark_depths_m`` (|x|), as
    :class:`photohair.head.Head` does; what the app and the report use on clicked landmarks.
    """
    depths = getattr(head, "landmark_depths_m", None)
    return register_landmarks(head.landmarks, photo_px, weights, mirror, yaw_rad=None, depths_m=depths)


def _fit_yaw(names, q0, p, w, d, mir, thr, min_out):
    """``(score, LandmarkFit)`` with the yaw that fits best (see :func:`register_landmarks`)."""
    from scipy.optimize import minimize_scalar

    lo = -MAX_YAW_RAD if np.any(d != 0) else 0.0

    def score(yaw):
        return _fit_at_yaw(names, q0, p, w, d, mir, float(yaw), thr, min_out)[2]

    grid = np.linspace(lo, MAX_YAW_RAD, int(round(math.degrees(MAX_YAW_RAD - lo) / 2.0)) + 1)
    scores = [score(y) for y in grid]
    k = int(np.argmin(scores))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    res = minimize_scalar(score, bounds=(a, b), method="bounded", options={"xatol": 1e-5})
    yaw = float(res.x) if res.fun <= scores[k] else float(grid[k])
    if abs(yaw) < MIN_YAW_RAD:
        yaw = 0.0
    fit = _fit_at_yaw(names, q0, p, w, d, mir, yaw, thr, min_out)
    return fit[2], fit[1]


def _fit_at_yaw(names, q0, p, w, d, mir, yaw, outlier_threshold_px, min_points_for_outliers):
    """``(score, LandmarkFit, tls)``: the least-squares similarity of the landmarks seen at ``yaw``.

    Seen at yaw psi a landmark (u, v) at the depth d toward the camera (x = -m d) lies on the
    image plane at ``(u cos psi - d sin psi, v)``; the profile (psi = 0) uses ``(u, v)`` itself.
    """
    m = -1.0 if mir else 1.0
    qu = q0[:, 0] if yaw == 0.0 else q0[:, 0] * math.cos(yaw) - d * math.sin(yaw)
    q = np.column_stack([m * qu, -q0[:, 1]])
    inl = np.ones(len(names), dtype=bool)
    thr = math.inf
    if len(names) >= min_points_for_outliers:
        a, t = _pair_models(q, p)
        if a.size:
            qc = q[:, 0] + 1j * q[:, 1]
            pc = p[:, 0] + 1j * p[:, 1]
            res2 = np.abs(pc[None, :] - (t[:, None] + a[:, None] * qc[None, :])) ** 2  # (P, n)
            med = np.median(res2, axis=1)
            k = int(np.argmin(med))
            if outlier_threshold_px is None:
                sigma = 1.4826 * (1 + 5.0 / (len(names) - 2)) * math.sqrt(med[k])
                thr = max(2.5 * sigma, 1.0)
            else:
                thr = float(outlier_threshold_px)
            inl = np.sqrt(res2[k]) <= thr
            if inl.sum() < 2:
                inl = np.ones(len(names), dtype=bool)
    s, th, t = _fit_similarity(q[inl], p[inl], w[inl])
    reg = Registration(s, th, tuple(t), mir, yaw)
    if yaw == 0.0:
        mapped = reg.to_pixels(q0)
    else:
        mapped = reg.project(np.column_stack([-m * d, q0[:, 1], q0[:, 0]]))
    res = np.linalg.norm(mapped - p, axis=1)
    rms = float(math.sqrt(np.sum(w[inl] * res[inl] ** 2) / np.sum(w[inl])))
    # compare the mirror choices on the same footing: robust score over all landmarks
    score = float(np.median(res)) + rms if len(names) >= min_points_for_outliers else rms
    # and the yaws by truncated least squares over all landmarks: an outlier costs its threshold,
    # so a yaw cannot win by calling the one landmark that tells it (the ear) an outlier
    tls = float(math.sqrt(np.sum(w * np.minimum(res, thr) ** 2) / np.sum(w)))
    return score, LandmarkFit(reg, dict(zip(names, map(float, res))), dict(zip(names, map(bool, inl))), rms), tls


_CASCADE = None


def _profile_cascade() -> cv2.CascadeClassifier:
    global _CASCADE
    if _CASCADE is None:
        import os
        path = os.path.join(cv2.data.haarcascades, "haarcascade_profileface.xml")
        if not os.path.isfile(path):
            raise RegistrationError(f"OpenCV's profile-face cascade is missing ({path}); "
                                    f"install opencv-contrib-python-headless")
        _CASCADE = cv2.CascadeClassifier(path)
        if _CASCADE.empty():
            raise RegistrationError(f"OpenCV could not read the profile-face cascade {path}")
    return _CASCADE


#: Where the nose tip and chin sit in a profile-face box of OpenCV's cascade (face looking
#: left), as fractions of the box size; measured on the synthetic MakeHuman side views.
_BOX_NOSE = (0.17, 0.67)
_BOX_CHIN = (0.30, 1.08)


def guess_from_profile_face(photo, head_landmarks: Mapping, *, min_size_px: int = 40) -> Registration | None:
    """Automatic first guess of the registration from OpenCV's profile-face Haar cascade.

    The cascade (trained on faces looking to the left of the image) runs on the photo and on
    the mirrored photo; the largest detection fixes where the nose tip and the chin are
    (fixed fractions of the box), which are matched to the head's landmarks of the same names
    by an exact 2-point similarity.  The result is only a first guess to be refined by hand or
    by :func:`register_landmarks`.

    Parameters
    ----------
    photo : Photo or (H, W[, 3]) uint8 array
    head_landmarks : dict name -> (u, v)
        Side-view landmarks in metres; must contain ``nose_tip`` and ``chin``.
    min_size_px : int
        Smallest face box searched.

    Returns
    -------
    Registration or None
        None when no profile face is found on either side.
    """
    for key in ("nose_tip", "chin"):
        if key not in head_landmarks:
            raise RegistrationError(f"head_landmarks needs {key!r} for the profile-face guess; has {list(head_landmarks)}")
    img = photo.rgb if hasattr(photo, "rgb") else np.asarray(photo)
    if img.ndim == 3:
        grey = cv2.cvtColor(np.ascontiguousarray(img[:, :, :3]).astype(np.uint8), cv2.COLOR_RGB2GRAY)
    elif img.ndim == 2:
        grey = img.astype(np.uint8)
    else:
        raise PhotoError(f"photo must be (H, W) or (H, W, 3), got shape {img.shape}")
    grey = cv2.equalizeHist(grey)
    w_img = grey.shape[1]
    cascade = _profile_cascade()
    best = None
    for flipped in (False, True):
        im = np.ascontiguousarray(grey[:, ::-1]) if flipped else grey
        boxes = cascade.detectMultiScale(im, scaleFactor=1.1, minNeighbors=3, minSize=(min_size_px, min_size_px))
        for (x, y, w, h) in (boxes if len(boxes) else []):
            if best is None or w * h > best[0]:
                best = (w * h, flipped, (x, y, w, h))
    if best is None:
        return None
    _, flipped, (x, y, w, h) = best
    nose = np.array([x + _BOX_NOSE[0] * w, y + _BOX_NOSE[1] * h])
    chin = np.array([x + _BOX_CHIN[0] * w, y + _BOX_CHIN[1] * h])
    if flipped:  # detected on the mirrored photo: face looks right on the original
        nose[0] = (w_img - 1) - nose[0]
        chin[0] = (w_img - 1) - chin[0]
    fit = register_landmarks({k: head_landmarks[k] for k in ("nose_tip", "chin")},
                             {"nose_tip": nose, "chin": chin}, mirror=not flipped)
    return fit.registration
