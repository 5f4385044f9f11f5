"""Contact terms for the strand statics: the head's hull (signed distance) and spheres.

Section 3.5 of the paper (after Lee & Ko 2001, as in Bertails et al. 2005): strands collide with
offsets of the head ("multiple-layer hulls"): a strand rooted higher collides with a larger
offset, which gives the hair its volume.  Both terms are penalties inside the energy the solver
minimises, ``kp/2 max(0, h - phi(x))^2`` per node for the hull (``phi`` the signed distance to
the head, negative inside, ``h`` the strand's offset) and ``kp/2 max(0, r - |x - c|)^2`` for a
sphere (the push-back sphere in front of the face, Section 3.5.3).

The hull offset grows from 0 at the root to ``offset_m`` along the strand: the root sits on the
skin, so its hull must let it leave.  At arc length ``s`` the hull is ``h(s) = min(offset, ramp
c(s))`` with ``c(s)`` the clearance of the root's own straight continuation (the ray ``root + s
direction``) above the head: how far a strand that left its clamp without bending would be from
the head there (its running maximum, so the hull never shrinks).  On a flat scalp ``c(s) = s
cos(a)`` for a root leaving at angle ``a`` from the normal; on the curved head the ray rises
faster (by about ``s^2 sin(a)^2 / 2R`` over a head of radius ``R``).  So, whatever the root tilt and
the head's shape, the hull never pushes a strand that leaves its clamp straight (``ramp`` < 1:
it stays a fraction below that), and holds out, at the layer's full offset as soon as the
geometry allows, a strand that bends back toward the head (gravity, its curl): the layers
stand where the volume stroke measured the hair (Section 3.5.1), also above a tilted crown.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from photohair.errors import ParameterError


#: Default ``ramp`` of a hull: it stays this fraction of the clearance of a root's straight
#: continuation, so a strand leaving its clamp without bending is just clear of it and the
#: layers lift the hair near the roots, which gives a head of hair its volume (Lee & Ko 2001).
HULL_RAMP = 0.9

#: The last read-only grid found finite (checking 6 M values costs ~10 ms per obstacle).
_CHECKED: dict = {}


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
        Signed distance (m) at ``origin + spacing_m * (i, j, k)``, negative inside.
    offset_m : float or (S,) array
        Hull offset of each strand (m), >= 0.
    stiffness_n_m : float or None
        Penalty stiffness per node (N/m); None picks one per strand so the strand's own
        weight and bending load push it about 1 mm into the hull.
    ramp : float
        The hull offset at arc length s from the root is ``min(offset, ramp * c(s))``, ``c(s)``
        the clearance of the root's straight continuation above the head (the module's
        docstring; :meth:`hull_m`); below 1 a strand leaving its clamp straight is clear.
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
    ramp: float = HULL_RAMP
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
            if not values.flags.writeable:
                _CHECKED.clear()
                _CHECKED[key] = self.values
        if not (np.isfinite(self.spacing_m) and self.spacing_m > 0):
            raise ParameterError(
                f"SignedDistanceObstacle.spacing_m must be > 0, got {self.spacing_m!r}")
        offset = np.asarray(self.offset_m, dtype=np.float64)
        if not np.all(np.isfinite(offset)) or np.any(offset < 0):
            raise ParameterError("SignedDistanceObstacle.offset_m must be finite and >= 0")
        if values.flags.writeable:  # one compiled kernel: always pass a read-only grid
            values = values.view()
            values.flags.writeable = False
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "offset_m", offset)
        floor = np.asarray(self.min_stiffness_n_m, dtype=np.float64)
        if not np.all(np.isfinite(floor)) or np.any(floor < 0):
            raise ParameterError(
                "SignedDistanceObstacle.min_stiffness_n_m must be finite and >= 0")
        object.__setattr__(self, "min_stiffness_n_m", floor)

    def hull_m(self, roots_m, directions, s_m) -> np.ndarray:
        """(S, n) hull offset (m) at arc lengths ``s_m`` ((S, n) or (n,), from each root) of S
        strands clamped at ``roots_m`` (S, 3) along ``directions`` (S, 3):
        ``min(offset, ramp * c(s))`` (the module's docstring)."""
        roots = np.asarray(roots_m, dtype=np.float64).reshape(-1, 3)
        S = len(roots)
        c = ray_clearance(lambda q: _sample(self, q), roots, directions,
                          np.broadcast_to(np.asarray(s_m, dtype=np.float64), (S, np.shape(s_m)[-1])))
        off = np.broadcast_to(self.offset_m, (S,))
        return np.minimum(off[:, None], self.ramp * c)

    @classmethod
    def from_field(cls, dist, offset_m=0.0, stiffness_n_m=None, ramp: float = HULL_RAMP,
                   min_stiffness_n_m=0.0) -> "SignedDistanceObstacle":
        """Build from any object with ``origin``, ``spacing_m`` and ``values`` (the head's
        ``DistanceField``)."""
        return cls(dist.origin, float(dist.spacing_m), dist.values, offset_m, stiffness_n_m,
                   ramp, min_stiffness_n_m)


def ray_clearance(sample, roots_m, directions, s_m) -> np.ndarray:
    """(S, n) clearance (m) above the head of each root's straight continuation: at arc length
    ``s_m[i, k]`` the signed distance of ``roots_m[i] + s directions[i]`` over the root's own
    (the root sits on the skin), at least 0, its running maximum along ``s`` (nondecreasing).
    ``sample``: points (m, 3) -> signed distances (m,) (the head's distance field)."""
    roots = np.asarray(roots_m, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    s = np.asarray(s_m, dtype=np.float64)
    pts = roots[:, None, :] + s[:, :, None] * d[:, None, :]
    phi = np.asarray(sample(pts.reshape(-1, 3)), dtype=np.float64).reshape(s.shape)
    phi0 = np.asarray(sample(roots), dtype=np.float64)
    return np.maximum.accumulate(np.maximum(phi - phi0[:, None], 0.0), axis=1)


def _sample(ob: SignedDistanceObstacle, points) -> np.ndarray:
    """The obstacle's signed distance at points (m, 3): the trilinear lookup the solver uses."""
    from photohair.head.distance import _trilinear

    q = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    out = np.empty(len(q))
    _trilinear(ob.values, ob.origin, float(ob.spacing_m), q, False, out, np.empty((0, 3)))
    return out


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
