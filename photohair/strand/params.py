"""Physical parameters of one hair fiber (the paper's l, kappa0, e, k) and derived stiffnesses.

Section 2 of Wither et al. (2007) drives the static rod model of Bertails et al. (2005) with four
parameters: length ``l``, natural curvature ``kappa0``, ellipticity ``e`` and stiffness ``k`` (the
Young's modulus).  This module holds them, in SI units, together with the material constants of
natural hair, and derives the rod's stiffnesses from the elliptic cross-section.

Cross-section convention (docs/strand.md): ``e = 1 - b / a`` with semi-axes ``a >= b``; the area
``pi a b`` is kept equal to ``pi radius_m**2`` as ``e`` changes (so the mass per length does not
change), hence ``a = r / sqrt(1 - e)`` and ``b = r * sqrt(1 - e)``.  The natural curl lies in the
plane of the *minor* axis: the fiber curls toward its flat side, about its major axis, which is the
easy bending direction.  Material frame: ``d1`` along the minor axis (the direction the natural curl
first turns the tangent toward), ``d2 = d3 x d1`` along the major axis, ``d3`` the tangent.
With Darboux vector ``Omega = k1 d1 + k2 d2 + tau d3`` the natural state is ``(0, kappa0, 0)``,
``d3' = k2 d1 - k1 d2``, and the energy density is
``1/2 [EI_1 k1^2 + EI_2 (k2 - kappa0)^2 + GJ tau^2]`` with
``I_1 = pi a^3 b / 4`` (bending toward d2, stiff), ``I_2 = pi a b^3 / 4`` (bending toward d1,
the curl, soft) and ``J = pi a^3 b^3 / (a^2 + b^2)``, ``G = E / (2 (1 + nu))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from photohair.errors import ParameterError

#: Standard gravity, m/s^2.
GRAVITY_M_S2 = 9.81
#: Natural hair: Young's modulus (Pa), density (kg/m^3), fiber radius (m), Poisson ratio.
#: Ranges from PHYSICS.md / Bertails et al. 2005: E 1.5-4 GPa, rho ~1300, r 25-60 um, nu 0.3-0.5.
NATURAL_YOUNG_MODULUS_PA = 2.0e9
NATURAL_DENSITY_KG_M3 = 1300.0
NATURAL_RADIUS_M = 40e-6
NATURAL_POISSON_RATIO = 0.4
#: Largest ellipticity accepted (real hair: 0 .. ~0.2; the sketch maps to 0 .. 0.3).
MAX_ELLIPTICITY = 0.6
#: Accepted range of each dimensional parameter (inclusive), far wider than hair but narrow
#: enough that the solver's arithmetic stays finite (issue 14: 1e300 or 1e-300 overflowed).
LIMITS = {
    "length_m": (1e-4, 10.0),
    "curvature_per_m": (0.0, 1e4),
    "young_modulus_pa": (1e2, 1e13),
    "density_kg_m3": (1e-3, 1e5),
    "radius_m": (1e-7, 1e-2),
}
#: Largest magnitude of a rest-curvature profile entry, 1/m (a 1 mm curl radius).
MAX_REST_CURVATURE_PER_M = 1000.0
#: Most rows of a rest-curvature profile.
MAX_PROFILE_ROWS = 1000


class _Profile(tuple):
    """A validated rest-curvature profile: a tuple of M 3-tuples of floats (what
    StrandParams stores; equal to, and hashed as, the plain tuple), which also keeps its
    (M, 3) read-only array, so that copies of a StrandParams (``replace``) are not validated
    again and the statics need not convert it back."""

    def __new__(cls, rows, array: np.ndarray | None = None):
        self = super().__new__(cls, rows)
        if array is None:  # (dataclasses.asdict and copies rebuild it from its rows)
            array = np.array(tuple(self), dtype=np.float64).reshape(-1, 3)
            array.flags.writeable = False
        self.array = array
        return self

    def __reduce__(self):
        return (_Profile, (tuple(self), self.array))


def _profile_array(profile) -> np.ndarray:
    """The (M, 3) array of a stored profile (read-only for a validated one)."""
    return profile.array if isinstance(profile, _Profile) else np.array(profile)


def _as_profile(value) -> tuple | None:
    """Validate a rest-curvature profile: None, or M >= 1 rows of finite (k1, k2, tau) in 1/m,
    returned as a tuple of 3-tuples of floats (hashable, so StrandParams stays frozen)."""
    if value is None:
        return None
    if type(value) is _Profile:  # validated when it was made
        return value
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError("StrandParams.rest_curvature must be an (M, 3) array of numbers, "
                             f"got {type(value).__name__}") from None
    if arr.ndim != 2 or arr.shape[1] != 3 or not 1 <= arr.shape[0] <= MAX_PROFILE_ROWS:
        raise ParameterError("StrandParams.rest_curvature must have shape (M, 3) with "
                             f"1 <= M <= {MAX_PROFILE_ROWS}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError("StrandParams.rest_curvature contains NaN or inf")
    big = float(np.max(np.abs(arr)))
    if big > MAX_REST_CURVATURE_PER_M:
        raise ParameterError(f"StrandParams.rest_curvature has |entry| {big:.4g} 1/m, more than "
                             f"{MAX_REST_CURVATURE_PER_M:g} 1/m (a curl radius under 1 mm)")
    rows = tuple(map(tuple, arr.tolist()))  # Python floats
    arr = np.array(arr)  # a copy: the caller's array may change later
    arr.flags.writeable = False
    return _Profile(rows, arr)


def clip_profile(profile, fraction: float = 0.9) -> np.ndarray:
    """A profile (M, 3) with each row's magnitude at most ``fraction`` of
    MAX_REST_CURVATURE_PER_M (what a validated profile may hold)."""
    q0 = np.asarray(profile, dtype=np.float64)
    cap = fraction * MAX_REST_CURVATURE_PER_M
    mag = np.linalg.norm(q0, axis=1, keepdims=True)
    return q0 * np.minimum(1.0, cap / np.maximum(mag, 1e-300))


def resample_profile(profile: np.ndarray, elements: int) -> np.ndarray:
    """Arc-length average of a piecewise-constant profile (M, 3) over ``elements`` equal
    elements of normalised arc length: (elements, 3).  Exact (a copy) when M == elements."""
    prof = np.asarray(profile, dtype=np.float64)
    m = prof.shape[0]
    if m == elements:
        return prof.copy()
    cum = np.vstack([np.zeros((1, 3)), np.cumsum(prof, axis=0) / m])  # integral at u = i / M
    u_old = np.arange(m + 1) / m
    u_new = np.arange(elements + 1) / elements
    at = np.stack([np.interp(u_new, u_old, cum[:, a]) for a in range(3)], axis=1)
    return np.diff(at, axis=0) * elements


@dataclass(frozen=True)
class StrandParams:
    """Parameters of one strand, SI units.

    Parameters
    ----------
    length_m : float
        Arc length L of the fiber, metres (> 0).
    curvature_per_m : float
        Natural curvature kappa0, 1/m (>= 0; 0 is straight hair).
    ellipticity : float
        e = 1 - b/a of the elliptic cross-section, in [0, MAX_ELLIPTICITY).
    young_modulus_pa : float
        Young's modulus E (the paper's stiffness k), pascals (> 0).
    density_kg_m3 : float
        Mass per unit volume rho, kg/m^3 (> 0).  The sketch fit lowers it for curls too big to
        be held by natural hair (paper Section 2.4, Figure 4g).
    radius_m : float
        Radius of the round fiber of the same area, metres (> 0).
    poisson_ratio : float
        nu in [0, 0.5]; gives the shear modulus G = E / (2 (1 + nu)).
    rest_curvature : (M, 3) array_like or None
        Rest (natural) Darboux vector per element, material components (k1, k2, tau) in 1/m,
        row i holding on the normalised arc length [i / M, (i + 1) / M) (see
        :func:`resample_profile` for other element counts).  None: the paper's constant
        natural curvature, ``(0, curvature_per_m, 0)`` everywhere.  Stored as a tuple of
        3-tuples.  Inverse statics (``photohair.strand.inverse``) computes such profiles so that
        a drawn shape is the equilibrium; ``curvature_per_m`` then stays the paper's reading
        (what the report shows) and does not enter the statics.
    """

    length_m: float
    curvature_per_m: float = 0.0
    ellipticity: float = 0.0
    young_modulus_pa: float = NATURAL_YOUNG_MODULUS_PA
    density_kg_m3: float = NATURAL_DENSITY_KG_M3
    radius_m: float = NATURAL_RADIUS_M
    poisson_ratio: float = NATURAL_POISSON_RATIO
    rest_curvature: tuple | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "rest_curvature", _as_profile(self.rest_curvature))
        for f in fields(self):
            if f.name == "rest_curvature":
                continue
            value = getattr(self, f.name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(
                    f"StrandParams.{f.name} must be a number, got {value!r}") from None
            if not math.isfinite(value):
                raise ParameterError(f"StrandParams.{f.name} must be finite, got {value!r}")
            object.__setattr__(self, f.name, value)
        positive = ("length_m", "young_modulus_pa", "density_kg_m3", "radius_m")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ParameterError(
                    f"StrandParams.{name} must be > 0, got {getattr(self, name)!r}")
        if self.curvature_per_m < 0.0:
            raise ParameterError(
                f"StrandParams.curvature_per_m must be >= 0, got {self.curvature_per_m!r}")
        for name, (low, high) in LIMITS.items():
            if not low <= getattr(self, name) <= high:
                raise ParameterError(f"StrandParams.{name} must be in [{low:g}, {high:g}], "
                                     f"got {getattr(self, name)!r}")
        if not 0.0 <= self.ellipticity < MAX_ELLIPTICITY:
            raise ParameterError(
                f"StrandParams.ellipticity must be in [0, {MAX_ELLIPTICITY}), "
                f"got {self.ellipticity!r}")
        if not 0.0 <= self.poisson_ratio <= 0.5:
            raise ParameterError(
                f"StrandParams.poisson_ratio must be in [0, 0.5], got {self.poisson_ratio!r}")

    # --- derived quantities -------------------------------------------------------------
    @property
    def semi_axes_m(self) -> tuple[float, float]:
        """Semi-axes (a, b) of the cross-section, a >= b, at the area of radius_m."""
        q = math.sqrt(1.0 - self.ellipticity)
        return self.radius_m / q, self.radius_m * q

    @property
    def area_m2(self) -> float:
        """Cross-section area pi a b = pi r^2, m^2."""
        return math.pi * self.radius_m ** 2

    @property
    def shear_modulus_pa(self) -> float:
        """G = E / (2 (1 + nu)), pascals."""
        return self.young_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def stiffness_nm2(self) -> tuple[float, float, float]:
        """(E I_1, E I_2, G J) in N m^2: bending toward d2 (stiff), toward d1 (the curl), twist."""
        a, b = self.semi_axes_m
        ei1 = self.young_modulus_pa * math.pi * a ** 3 * b / 4.0
        ei2 = self.young_modulus_pa * math.pi * a * b ** 3 / 4.0
        gj = self.shear_modulus_pa * math.pi * a ** 3 * b ** 3 / (a * a + b * b)
        return ei1, ei2, gj

    @property
    def weight_per_length_n_m(self) -> float:
        """rho A g, newtons per metre of fiber under standard gravity."""
        return self.density_kg_m3 * self.area_m2 * GRAVITY_M_S2

    @property
    def gravity_parameter(self) -> float:
        """gamma = rho A g L^3 / (E I) with the round-fiber I = pi r^4 / 4 (dimensionless)."""
        ei = self.young_modulus_pa * math.pi * self.radius_m ** 4 / 4.0
        return self.weight_per_length_n_m * self.length_m ** 3 / ei

    def rest_profile(self, elements: int) -> np.ndarray:
        """(elements, 3) rest Darboux vector per element, 1/m: the profile resampled, or
        ``(0, curvature_per_m, 0)`` on every element when there is none."""
        if self.rest_curvature is None:
            out = np.zeros((int(elements), 3))
            out[:, 1] = self.curvature_per_m
            return out
        return resample_profile(_profile_array(self.rest_curvature), int(elements))

    @property
    def rest_curvature_scale_per_m(self) -> float:
        """Largest rest curvature magnitude, 1/m (kappa0 without a profile)."""
        if self.rest_curvature is None:
            return self.curvature_per_m
        return float(np.max(np.linalg.norm(_profile_array(self.rest_curvature), axis=1)))

    def truncated(self, length_m: float) -> "StrandParams":
        """The same strand cut to ``length_m`` (<= its length): a rest-curvature profile keeps
        the part that remains (its first length_m / L, at the same row count) instead of being
        stretched over the shorter strand."""
        if self.rest_curvature is None or length_m >= self.length_m:
            return self.replace(length_m=length_m)
        prof = _profile_array(self.rest_curvature)
        m = len(prof)
        frac = length_m / self.length_m
        u = frac * (np.arange(m) + 0.5) / m
        return self.replace(length_m=length_m,
                            rest_curvature=prof[np.minimum((u * m).astype(int), m - 1)])

    def replace(self, **changes) -> "StrandParams":
        """A copy with some fields changed (validated again)."""
        from dataclasses import replace
        return replace(self, **changes)
