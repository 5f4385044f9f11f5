"""Contact terms for the strand statics: the head's hull (signed distance) and spheres.

Section 3.5 of the paper (after Lee & Ko 2001, as in Bertails et al. 2005): strands collide with
offsets of the head ("multiple-layer hulls"): a strand rooted higher collides with a larger
offset, which gives the hair its volume.  Both terms are penalties inside the energy the solver
minimises, ``kp/2 max(0, h - phi(x))^2`` per node for the hull (``phi`` the signed distance to
the head, negative inside, ``h`` the strand's offset) and ``kp/2 max(0, r - |x - c|)^2`` for a
sphere (the push-back sphere in front of the face, Section 3.5.3).

The hull offset grows from 0 at the root to ``offset_m`` along the first arc length
(``h(s) = min(offset, ramp s)``, ramp 0.8 by default), so that the root, which sits on the head,
is not inside its own hull.

A :class:`HullEnvelope` makes the hulls follow the volume stroke instead of offsets of the head
(the paper's future work, Section 4: "allow the hull volume to vary according to the stroke
drawn"): a strand's layer keeps its fraction of the hair's thickness, and the thickness is the
envelope's around the head, so the outer layer lies on the stroke everywhere.  The penalty stays
in metres of penetration (the kernel's ``hull_at``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from photohair.errors import ParameterError


@dataclass(frozen=True)
class HullEnvelope:
    """The hair's thickness around the head in the side view: where the layered hulls lie.

    The hull of layer offset ``h`` (a strand's ``offset_m``) at a point x is ``h`` where
    ``h <= base_m``, else ``base_m + (h - base_m) w(x)`` with ``w = (T(x) - base_m) /
    (max_m - base_m)``: a layer keeps its fraction of the thickness T, so the layer of offset
    ``max_m`` lies at T everywhere; near the root the hull's ramp caps it as without an
    envelope.  T is the table's value at theta, the angle of x's side-view point (u, v) =
    (z, y) about ``centre_uv``, at a side-view distance r from the centre of ``outer_m`` or
    more; within ``inner_m`` (points beside the head, whose side view falls well inside its
    outline: the angle there says nothing and turns fast) it is the table's mean, and
    between the two it blends (smoothstep in r), so the hull's slope stays bounded.

    Parameters
    ----------
    centre_uv : (2,) float
        Side-view centre (m) the angles are measured about.
    base_m : float
        Offset of the lowest layer (m): it does not change.
    max_m : float
        The layer offset that lies at the thickness T (m), > ``base_m``.
    thickness_m : (m,) float
        T at the angles ``-pi + 2 pi k / m`` (m), each in [base_m, max_m]; m >= 4.
    inner_m, outer_m : float
        Side-view distances (m) from the centre, 0 <= inner_m < outer_m, within which T is
        the table's mean, and beyond which it is the table's (default 0 and 1 mm: the table
        everywhere but at the centre).
    """

    centre_uv: np.ndarray
    base_m: float
    max_m: float
    thickness_m: np.ndarray
    inner_m: float = 0.0
    outer_m: float = 1e-3

    def __post_init__(self) -> None:
        c = np.asarray(self.centre_uv, dtype=np.float64).reshape(-1)
        t = np.array(self.thickness_m, dtype=np.float64).reshape(-1)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ParameterError("HullEnvelope.centre_uv must be 2 finite numbers")
        if not (np.isfinite(self.base_m) and np.isfinite(self.max_m)
                and 0.0 <= self.base_m < self.max_m):
            raise ParameterError(f"HullEnvelope needs 0 <= base_m < max_m, got "
                                 f"{self.base_m!r}, {self.max_m!r}")
        if len(t) < 4 or not np.all(np.isfinite(t)) or np.any(t < self.base_m - 1e-12) \
                or np.any(t > self.max_m + 1e-12):
            raise ParameterError("HullEnvelope.thickness_m must hold >= 4 finite values in "
                                 "[base_m, max_m]")
        if not (np.isfinite(self.inner_m) and np.isfinite(self.outer_m)
                and 0.0 <= self.inner_m < self.outer_m):
            raise ParameterError(f"HullEnvelope needs 0 <= inner_m < outer_m, got "
                                 f"{self.inner_m!r}, {self.outer_m!r}")
        c.flags.writeable = False
        t.flags.writeable = False
        object.__setattr__(self, "centre_uv", c)
        object.__setattr__(self, "thickness_m", t)

    def packed(self) -> np.ndarray:
        """(7 + m,) what the kernel reads after the grid's origin (``_kernel.hull_at``):
        centre (u, v), base and maximum offsets, inner and outer distances, the table's mean,
        the table."""
        return np.r_[self.centre_uv, self.base_m, self.max_m, self.inner_m, self.outer_m,
                     float(np.mean(self.thickness_m)), self.thickness_m]

    def hull(self, offset_m, points_m, ramped_m=None) -> np.ndarray:
        """The hull offsets (m) that strands of layer offsets ``offset_m``, ramped up to
        ``ramped_m`` (default: not ramped), meet at ``points_m`` (..., 3) (both broadcast to
        the points' leading shape; ``_kernel.hull_at``)."""
        from photohair.strand._kernel import hulls_at  # (the kernel imports nothing here)

        p = np.asarray(points_m, dtype=np.float64)
        off = np.broadcast_to(np.asarray(offset_m, dtype=np.float64), p.shape[:-1])
        h = off if ramped_m is None else np.minimum(
            off, np.broadcast_to(np.asarray(ramped_m, dtype=np.float64), p.shape[:-1]))
        out = np.empty((off.size, 3))
        hulls_at(np.r_[np.zeros(3), self.packed()], np.ascontiguousarray(h.reshape(-1)),
                 np.ascontiguousarray(off.reshape(-1)), np.ascontiguousarray(p.reshape(-1, 3)),
                 out)
        return out[:, 0].reshape(off.shape)


def ramped_offsets(s_m, ramp: float, root_zone_m: float | None = None,
                   ramp_beyond: float = 0.8) -> np.ndarray:
    """The hull offset (m) at arc lengths ``s_m`` from a root before the strand's own offset
    caps it: ``ramp * s``; with a ``root_zone_m``, ``ramp`` only over that first arc length
    (what keeps a root leaving along the scalp clear of its hull), then rising at
    ``max(ramp, ramp_beyond)``: past its root a strand lies on its layer, as the hair under
    it holds it there (Lee & Ko), instead of along the scalp for decimetres."""
    s = np.asarray(s_m, dtype=np.float64)
    if root_zone_m is None:
        return ramp * s
    z = float(root_zone_m)
    return ramp * np.minimum(s, z) + max(ramp, ramp_beyond) * np.maximum(s - z, 0.0)


#: The last frozen grid found finite (checking 6 M values costs ~10 ms per obstacle).
_CHECKED: dict = {}


def frozen(a) -> bool:
    """Whether no array can write into ``a``'s memory: it and every array it views are
    read-only, down to memory of its own or immutable bytes (a head's distance grid, an
    obstacle's grid)."""
    while isinstance(a, np.ndarray):
        if a.flags.writeable:
            return False
        a = a.base
    return a is None or isinstance(a, bytes)


@dataclass(frozen=True)
class SignedDistanceObstacle:
    """The head as a signed distance grid, offset per strand (the hull layers).

    Parameters
    ----------
    origin : (3,) float
        World position (m) of grid index (0, 0, 0).
    spacing_m : float
        Grid spacing (m).
    values : (nx, ny, nz) float64
        Signed distance (m) at ``origin + spacing_m * (i, j, k)``, negative inside.  Held
        read-only; a grid that can still be written (the caller's own array, or a view of
        one) is copied, so writing into it later does not change the obstacle (the head's
        frozen grid is used as it is).
    offset_m : float or (S,) array
        Hull offset of each strand (m), >= 0.
    stiffness_n_m : float or None
        Penalty stiffness per node (N/m); None picks one per strand so the strand's own
        weight and bending load push it about 1 mm into the hull.
    ramp : float
        The hull offset at arc length s from the root is ``min(offset, ramp * s)``; a root
        leaving at angle a from the normal needs ``ramp < cos(a)`` to start clear of its hull.
    min_stiffness_n_m : float or (S,) array
        A floor on the automatic penalty stiffness of each strand (N/m), e.g. so that the
        pushes inverse statics counted on are carried at a small penetration
        (photohair.strand.inverse.InverseResult.hull_stiffness_n_m).
    envelope : HullEnvelope or None
        Where the layers lie (the volume stroke's envelope); None: offsets of the head.
    root_zone_m : float or None
        With it, ``ramp`` holds over this first arc length only, then the hull rises at the
        default ramp (:func:`ramped_offsets`); None: ``ramp`` all along.
    """

    origin: np.ndarray
    spacing_m: float
    values: np.ndarray
    offset_m: float | np.ndarray = 0.0
    stiffness_n_m: float | None = None
    ramp: float = 0.8
    min_stiffness_n_m: float | np.ndarray = 0.0
    envelope: HullEnvelope | None = None
    root_zone_m: float | None = None

    def __post_init__(self) -> None:
        if self.root_zone_m is not None and not (np.isfinite(self.root_zone_m)
                                                 and self.root_zone_m >= 0):
            raise ParameterError("SignedDistanceObstacle.root_zone_m must be >= 0 or None, "
                                 f"got {self.root_zone_m!r}")
        if self.envelope is not None and not isinstance(self.envelope, HullEnvelope):
            raise ParameterError("SignedDistanceObstacle.envelope must be a HullEnvelope or "
                                 f"None, got {type(self.envelope).__name__}")
        if not (np.isfinite(self.ramp) and 0.0 < self.ramp <= 1.0):
            raise ParameterError(f"SignedDistanceObstacle.ramp must be in (0, 1], got {self.ramp!r}")
        origin = np.asarray(self.origin, dtype=np.float64).reshape(-1)
        values = np.ascontiguousarray(self.values, dtype=np.float64)
        if origin.shape != (3,) or not np.all(np.isfinite(origin)):
            raise ParameterError("SignedDistanceObstacle.origin must be 3 finite numbers")
        if values.ndim != 3 or min(values.shape) < 2:
            raise ParameterError(
                f"SignedDistanceObstacle.values must be a 3-D grid of at least 2x2x2, "
                f"got shape {values.shape}")
        key = (id(self.values), values.shape)
        if _CHECKED.get(key) is not self.values:  # a big grid is checked once, not per solve
            if not np.all(np.isfinite(values)):
                raise ParameterError("SignedDistanceObstacle.values contains NaN or inf")
            if frozen(values):
                _CHECKED.clear()
                _CHECKED[key] = self.values
        if not (np.isfinite(self.spacing_m) and self.spacing_m > 0):
            raise ParameterError(
                f"SignedDistanceObstacle.spacing_m must be > 0, got {self.spacing_m!r}")
        offset = np.asarray(self.offset_m, dtype=np.float64)
        if not np.all(np.isfinite(offset)) or np.any(offset < 0):
            raise ParameterError("SignedDistanceObstacle.offset_m must be finite and >= 0")
        if not frozen(values):  # a grid that can change: the obstacle holds a read-only copy,
            if isinstance(self.values, np.ndarray) and np.may_share_memory(values, self.values):
                values = values.copy()  # so what it is (and a memo's digest of it) stays
            values.flags.writeable = False
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "offset_m", offset)
        floor = np.asarray(self.min_stiffness_n_m, dtype=np.float64)
        if not np.all(np.isfinite(floor)) or np.any(floor < 0):
            raise ParameterError(
                "SignedDistanceObstacle.min_stiffness_n_m must be finite and >= 0")
        object.__setattr__(self, "min_stiffness_n_m", floor)

    @classmethod
    def from_field(cls, dist, offset_m=0.0, stiffness_n_m=None, ramp: float = 0.8,
                   min_stiffness_n_m=0.0, envelope: HullEnvelope | None = None,
                   root_zone_m: float | None = None) -> "SignedDistanceObstacle":
        """Build from any object with ``origin``, ``spacing_m`` and ``values`` (the head's
        ``DistanceField``)."""
        return cls(dist.origin, float(dist.spacing_m), dist.values, offset_m, stiffness_n_m,
                   ramp, min_stiffness_n_m, envelope, root_zone_m)

    def ramped(self, s_m) -> np.ndarray:
        """The ramp's offset (m) at arc lengths ``s_m`` from the root (:func:`ramped_offsets`)."""
        return ramped_offsets(s_m, self.ramp, self.root_zone_m)

    def kernel_origin(self) -> np.ndarray:
        """The grid's origin, then the envelope packed, as the kernel reads them."""
        return self.origin if self.envelope is None else np.r_[self.origin,
                                                               self.envelope.packed()]


@dataclass(frozen=True)
class SphereObstacle:
    """A sphere the strands stay out of (e.g. the push-back sphere in front of the face)."""

    center_m: np.ndarray
    radius_m: float
    stiffness_n_m: float | None = None

    def __post_init__(self) -> None:
        c = np.asarray(self.center_m, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ParameterError("SphereObstacle.center_m must be 3 finite numbers")
        if not (np.isfinite(self.radius_m) and self.radius_m > 0):
            raise ParameterError(f"SphereObstacle.radius_m must be > 0, got {self.radius_m!r}")
        object.__setattr__(self, "center_m", c)
