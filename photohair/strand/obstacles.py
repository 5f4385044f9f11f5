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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from photohair.errors import ParameterError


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
    """

    origin: np.ndarray
    spacing_m: float
    values: np.ndarray
    offset_m: float | np.ndarray = 0.0
    stiffness_n_m: float | None = None
    ramp: float = 0.8
    min_stiffness_n_m: float | np.ndarray = 0.0

    def __post_init__(self) -> None:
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
                   min_stiffness_n_m=0.0) -> "SignedDistanceObstacle":
        """Build from any object with ``origin``, ``spacing_m`` and ``values`` (the head's
        ``DistanceField``)."""
        return cls(dist.origin, float(dist.spacing_m), dist.values, offset_m, stiffness_n_m,
                   ramp, min_stiffness_n_m)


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
