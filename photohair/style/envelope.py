"""Section 3.5.1, made local: the hair's thickness around the head from the volume stroke.

The paper takes one number from the volume stroke, the largest distance of its part above the
scalp from the head, and offsets the whole head by layers up to it; it names the local version
as future work ("allow the hull volume to vary according to the stroke drawn").  Here the
stroke gives the thickness T(theta) all around the head in the side view: theta is the angle
of a side-view point about the head's centre, and T the distance from the head of the stroke
where it passes that angle (the outermost of its passes).  The strands keep their Lee & Ko
layers (a fraction from their root's height) and each layer lies at its fraction of T, so the
outer layer follows the stroke (photohair.strand.HullEnvelope; the penalty is evaluated in the
strand kernel, in metres, so its stiffness does not change with T).

Only the stroke's part above the scalp's lowest point counts (as the paper's maximum).  Where
the stroke does not pass (below the head, over the face beyond its front end), T runs linearly
in angle between the thicknesses at its two ends: near an end it is that end's, and it never
jumps (a jump in the hull would jump the contact force).  Over the face the hair is then no
thicker than the user drew it at the forehead, so a fringe combed forward is not lifted more
than the stroke says (with the maximum there, a bob's fringe guide stood 20 cm in front of the
face).  Behind the head and below it (from straight back to straight down), where long hair
hangs behind the neck, the stroke says nothing either, and T blends from the back end over
BEYOND_RAMP_DEG into the paper's single offset, the stroke's maximum, fading back out over as
much toward straight down (smoothstep in angle both ways).  Thinner there, long hair lay closer
in behind the neck, the tail's front edge hung on the few strands rooted on the skin in front
of the ear, and the fit could not take those away without losing the edge (long01: fitted IoU
0.84 at 25 evaluations against 0.91 without an envelope).
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from photohair.polyline import resample_spacing
from photohair.strand import HullEnvelope
from photohair.style.volume import BASE_OFFSET_M, side_view_to_sagittal

#: Angular bins of the thickness table around the head (2 degrees).
ENVELOPE_BINS = 180
#: Spacing (m) at which the stroke is sampled into the table.
SAMPLE_STEP_M = 1e-3
#: Standard deviation (degrees about the head's centre) of the Gaussian smoothing of the
#: table: a hand-drawn stroke's jitter and the corners between its points would otherwise
#: show in the hull's slope.
SMOOTHING_DEG = 2.5
#: Side-view distances from the head's centre, as fractions of its radius, within which the
#: thickness is the table's mean and beyond which it is the table's
#: (photohair.strand.HullEnvelope): a point beside the head (over the ear, a curl standing
#: out at the side) has a side-view angle that says nothing about the outline and turns fast
#: as it moves (a hull slope of 15 where the table's is 0.5, which left crown curls on saddles
#: and cost the solver a third more iterations).
INNER_FRACTION = 0.4
OUTER_FRACTION = 0.8
#: Angle (degrees about the head's centre) over which the thickness behind and below the head
#: blends from the stroke's back end into the maximum, and out of it toward straight down.
BEYOND_RAMP_DEG = 20.0


def head_side_view(head_vertices_m: np.ndarray, scalp_low_v: float) -> tuple[np.ndarray, float]:
    """The side-view centre (u, v) = (z, y) of the head above the scalp's lowest point, the
    middle of its bounding box (metres), which angles around the head are taken about, and
    its radius: half the box's smaller side (m)."""
    V = np.asarray(head_vertices_m, dtype=np.float64)
    top = V[V[:, 1] > scalp_low_v]
    top = top if len(top) else V
    lo, hi = top[:, [2, 1]].min(axis=0), top[:, [2, 1]].max(axis=0)
    return 0.5 * (lo + hi), 0.5 * float(np.min(hi - lo))


def volume_envelope(distance_field, volume_uv, scalp_low_v: float, max_offset_m: float,
                    centre_uv, radius_m: float, bins: int = ENVELOPE_BINS
                    ) -> HullEnvelope | None:
    """The hulls' envelope from a volume stroke; None when it gives no thickness above the
    base layer's (then the layers are offsets of the head, as without a stroke).

    Parameters
    ----------
    distance_field : photohair.head.DistanceField
    volume_uv : (n, 2) array
        The volume stroke, side-view metres.
    scalp_low_v : float
        Height (m) of the scalp's lowest point: only the stroke above it counts.
    max_offset_m : float
        The outer layer's offset (:func:`photohair.style.volume.max_offset_from_volume`):
        the thickness is capped there.
    centre_uv : (2,) array
        The side-view centre the angles are taken about, and ``radius_m`` the head's radius
        around it (:func:`head_side_view`).
    bins : int
        Angles in the table.
    """
    if max_offset_m <= BASE_OFFSET_M:
        return None
    pts = resample_spacing(np.asarray(volume_uv, dtype=np.float64), SAMPLE_STEP_M)
    pts = pts[pts[:, 1] > scalp_low_v]
    d = distance_field.sample(side_view_to_sagittal(pts)) if len(pts) else np.zeros(0)
    keep = np.isfinite(d)
    if not np.any(keep):
        return None
    pts, d = pts[keep], np.clip(d[keep], BASE_OFFSET_M, max_offset_m)
    c = np.asarray(centre_uv, dtype=np.float64)
    step = 2.0 * np.pi / bins
    theta = np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0])
    k = np.rint((theta + np.pi) / step).astype(int) % bins
    table = np.full(bins, -np.inf)
    np.maximum.at(table, k, d)  # the outermost pass of the stroke at each angle
    angles = -np.pi + step * np.arange(bins)
    have = np.isfinite(table)
    # where the stroke does not pass: linear in angle between its ends (periodic) ...
    table = np.interp(angles, angles[have], table[have], period=2.0 * np.pi)
    # ... and behind the head (side-view angles from straight back down to straight below,
    # -180..-90 deg, where long hair hangs behind the neck) blended, from the back end over
    # BEYOND_RAMP_DEG and fading out over as much toward straight below, into the paper's
    # single offset (the stroke's maximum); the face side keeps the interpolation
    idx = np.nonzero(have)[0]
    gap = np.abs(np.arange(bins)[:, None] - idx[None, :])
    gap_deg = np.minimum(gap, bins - gap).min(axis=1) * np.rad2deg(step)
    w = np.clip(gap_deg / BEYOND_RAMP_DEG, 0.0, 1.0)
    deg = np.rad2deg(angles)
    back = np.clip((-90.0 - deg) / BEYOND_RAMP_DEG, 0.0, 1.0)  # 0 at straight down, 1 past -110
    back = np.where(deg > 90.0, 1.0, back)  # (the back's upper half, +90..+180)
    w = w * back
    table = table + w * w * (3.0 - 2.0 * w) * (max_offset_m - table)
    table = gaussian_filter1d(table, SMOOTHING_DEG / np.rad2deg(step), mode="wrap")
    return HullEnvelope(c, BASE_OFFSET_M, float(max_offset_m),
                        np.clip(table, BASE_OFFSET_M, max_offset_m),
                        INNER_FRACTION * radius_m, OUTER_FRACTION * radius_m)


__all__ = ["BEYOND_RAMP_DEG", "ENVELOPE_BINS", "head_side_view", "volume_envelope"]
