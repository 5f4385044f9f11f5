"""The volume stroke as a local envelope of the layered hulls (Section 3.5.1 made local)."""

import numpy as np
import pytest

from photohair.head import distance_field
from photohair.strand import HullEnvelope, SignedDistanceObstacle, StrandParams, solve_statics
from photohair.strand._kernel import HULL_BLEND_M
from photohair.style.envelope import BEYOND_RAMP_DEG, SMOOTHING_DEG, volume_envelope
from photohair.style.volume import BASE_OFFSET_M

RADIUS_M = 0.1


@pytest.fixture(scope="module")
def sphere_field():
    import trimesh

    return distance_field(trimesh.creation.icosphere(subdivisions=5, radius=RADIUS_M),
                          spacing_m=0.004, margin_m=0.1, cache_dir=False)


def thickness(theta):
    """The drawn thickness (m) at side-view angle theta (rad, from +u = the face): 4 mm over
    the top (90 deg) growing to 30 mm at the back (180 deg) -- far from any offset of the
    head."""
    t = np.clip((np.asarray(theta) - np.pi / 2) / (np.pi / 2), 0.0, 1.0)
    return 0.004 + 0.026 * t ** 1.5


def stroke(a0=np.deg2rad(40.0), a1=np.deg2rad(200.0), n=60):
    """(n, 2) side-view stroke (u, v) = (z, y) from the front over the top to the back."""
    a = np.linspace(a0, a1, n)
    r = RADIUS_M + thickness(a)
    return np.c_[r * np.cos(a), r * np.sin(a)]


def side_point(theta, r):
    """(.., 3) points at side-view angle theta and radius r on the sagittal plane."""
    theta = np.asarray(theta, dtype=np.float64)
    return np.stack([np.zeros_like(theta), r * np.sin(theta), r * np.cos(theta)], axis=-1)


def test_the_outer_layer_lies_on_the_stroke_and_the_others_keep_their_fraction(sphere_field):
    uv = stroke()
    env = volume_envelope(sphere_field, uv, scalp_low_v=-0.05, max_offset_m=0.030,
                          centre_uv=[0.0, 0.0], radius_m=RADIUS_M)
    theta = np.deg2rad(np.arange(60.0, 200.0, 5.0))
    pts = side_point(theta, 0.12)  # (where along the ray does not matter)
    np.testing.assert_allclose(env.hull(0.030, pts), thickness(theta), atol=1e-3)
    # a layer halfway keeps half the thickness above the base layer; the base layer is
    # the base everywhere, and offsets below it (the ramp at a root) are not touched
    half = BASE_OFFSET_M + 0.5 * (0.030 - BASE_OFFSET_M)
    np.testing.assert_allclose(env.hull(half, pts),
                               BASE_OFFSET_M + 0.5 * (thickness(theta) - BASE_OFFSET_M),
                               atol=1e-3)
    np.testing.assert_allclose(env.hull(BASE_OFFSET_M, pts), BASE_OFFSET_M)
    np.testing.assert_allclose(env.hull(0.001, pts), 0.001)


def test_only_the_stroke_above_the_scalp_counts_and_behind_the_neck_the_hair_is_the_maximum(
        sphere_field):
    # the stroke's part below the scalp (200 deg, 30 mm out, v < -0.05) does not set the
    # thickness; where the stroke does not pass it says nothing: over the face (down to
    # straight below, -90 deg) the thickness runs between its two ends' (a fringe is not lifted
    # more than drawn), behind and below the head (straight below to the back end) it is the
    # maximum, the paper's one offset, blended over BEYOND_RAMP_DEG; it never jumps
    uv = stroke(a1=np.deg2rad(215.0))
    low_v = -0.04
    max_m = 0.036  # above the stroke's own thickest, 30 mm: the two differ
    env = volume_envelope(sphere_field, uv, scalp_low_v=low_v, max_offset_m=max_m,
                          centre_uv=[0.0, 0.0], radius_m=RADIUS_M)
    # the back end: where the stroke (30 mm out there) goes below the scalp, at 198 deg (on
    # the arctan2 branch -162 deg); its part below, down to 215 deg, does not count
    a_end = -np.pi - np.arcsin(low_v / (RADIUS_M + 0.03))
    a_front = np.deg2rad(40.0)
    t_front, t_back = float(thickness(a_front)), float(thickness(a_end + 2 * np.pi))
    margin = np.deg2rad(3 * SMOOTHING_DEG)  # past the blends' smoothing
    ramp = np.deg2rad(BEYOND_RAMP_DEG)
    behind = np.linspace(a_end + ramp + margin, -np.pi / 2 - ramp - margin, 10)
    # (the outer layer's hull meets its ramped offset there: the kernel's C1 minimum of the
    # two lies at most HULL_BLEND_M / 4 below)
    np.testing.assert_allclose(env.hull(max_m, side_point(behind, 0.12)), max_m,
                               atol=HULL_BLEND_M / 4 + 1e-6)
    face = np.linspace(-np.pi / 2 + margin, a_front - margin, 30)
    t_face = env.hull(max_m, side_point(face, 0.12))
    assert np.all(t_face >= t_front - 1e-3) and np.all(t_face <= t_back + 1e-3)
    assert np.all(np.diff(t_face) <= 1e-6)  # thinning toward the front end, as interpolated
    gap = np.linspace(a_end, a_front, 600)  # 0.3 deg steps across the whole gap
    t_gap = env.hull(max_m, side_point(gap, 0.12))
    assert np.all(t_gap >= t_front - 1e-3) and np.all(t_gap <= max_m + 1e-9)
    # no jump: the blend in and out (each smoothstep over BEYOND_RAMP_DEG) is at most 3 x
    # (max - thinnest) / BEYOND_RAMP_DEG steep
    assert np.max(np.abs(np.diff(t_gap))) < 3 * (max_m - t_front) / BEYOND_RAMP_DEG * 0.3 + 1e-4
    # the stroke's own thickness holds up to its ends (within the smoothing)
    inside = np.deg2rad(np.arange(60.0, 160.0, 5.0))
    np.testing.assert_allclose(env.hull(max_m, side_point(inside, 0.12)), thickness(inside),
                               atol=1e-3)
    # without a thickness above the base layer's there is no envelope
    assert volume_envelope(sphere_field, uv, -0.04, BASE_OFFSET_M, [0.0, 0.0], RADIUS_M) is None


def test_draped_strands_follow_the_stroke_not_an_offset_of_the_head(sphere_field):
    # soft heavy strands rooted on the top of a sphere head, combed back, in the outer layer
    # (the largest offset, 30 mm): with the envelope their side-view outline follows the
    # stroke, 4 mm over the top to 30 mm at the back, within a few mm where they drape;
    # the layered hulls without it hold them 30 mm out all over (the outline of the head's
    # offset that the bob's render showed over its crown)
    uv = stroke()
    env = volume_envelope(sphere_field, uv, scalp_low_v=-0.05, max_offset_m=0.030,
                          centre_uv=[0.0, 0.0], radius_m=RADIUS_M)
    xs = np.linspace(-0.02, 0.02, 5)
    a0 = np.deg2rad(95.0)
    roots = np.stack([xs, np.sqrt(RADIUS_M ** 2 - xs ** 2) * np.sin(a0),
                      np.sqrt(RADIUS_M ** 2 - xs ** 2) * np.cos(a0)], axis=1)
    normal = roots / np.linalg.norm(roots, axis=1, keepdims=True)
    back = np.array([0.0, 0.0, -1.0])
    dirs = normal + 0.3 * back  # leaving the scalp a little combed back
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    params = StrandParams(length_m=0.3, curvature_per_m=0.0, young_modulus_pa=2e9,
                          radius_m=4e-5)

    def outline(envelope):
        ob = SignedDistanceObstacle.from_field(sphere_field, offset_m=0.030, ramp=0.8,
                                               envelope=envelope)
        res = solve_statics([params] * len(roots), roots, dirs, elements=40, obstacles=[ob])
        assert res.converged.all()
        P = res.points
        uvp = P[..., [2, 1]]
        th = np.arctan2(uvp[..., 1], uvp[..., 0]) % (2 * np.pi)
        r = np.linalg.norm(uvp, axis=-1)
        bins = np.deg2rad(np.arange(115.0, 170.0, 5.0))
        out = np.array([r[(th >= b) & (th < b + np.deg2rad(5.0))].max() for b in bins])
        return bins + np.deg2rad(2.5), out - RADIUS_M

    theta, thick = outline(env)
    assert np.max(np.abs(thick - thickness(theta))) < 0.003
    theta, flat = outline(None)
    assert np.max(np.abs(flat - thickness(theta))) > 0.01


def _stroke_at_thickness(dist, centre, angles, thick):
    """(n, 2) side-view points on rays from ``centre`` at the angles where the head's
    distance first reaches ``thick`` (on the sagittal plane)."""
    r = np.linspace(0.02, 0.3, 2801)
    out = []
    for a, t in zip(angles, thick):
        uv = centre + r[:, None] * np.array([np.cos(a), np.sin(a)])
        phi = dist.sample(np.c_[np.zeros(len(r)), uv[:, 1], uv[:, 0]])
        k = int(np.argmax(phi >= t))
        out.append(uv[k])
    return np.array(out)


def test_built_guides_follow_a_stroke_thick_at_the_back_and_thin_on_top():
    # the bundled bob traced over its photo, its volume stroke replaced by one far from any
    # offset of the head: 4 mm over the top and front, 30 mm at the back.  The outermost
    # guides' side-view outline, measured around the head, follows it where it lies above
    # the scalp: thin on top (layers of the head's offset would stand 30 mm x their fraction
    # there) and out to it over the back (an offset of the head up to one maximum: the bob's
    # band inside its photo's outline)
    from pathlib import Path

    from photohair.io import Stroke, load_project
    from photohair.style import build_hairstyle
    from photohair.style.envelope import head_side_view
    from photohair.style.hairstyle import load_project_head, project_scalp

    samples = Path(__file__).resolve().parents[2] / "samples"
    project = load_project(samples / "photo_bob_synthetic.project.json").with_settings(
        guides=80, strands=100)
    head = load_project_head(project)
    scalp = project_scalp(head, project.hairline.points)
    low = float(scalp.contour_m[:, 1].min())
    centre = head_side_view(head.mesh.vertices, low)[0]
    angles = np.deg2rad(np.arange(20.0, 215.0, 3.0))
    want = 0.004 + 0.026 * np.clip((np.rad2deg(angles) - 100.0) / 60.0, 0.0, 1.0)
    uv = _stroke_at_thickness(head.distance_field, centre, angles, want)
    vol = project.volume
    project = project.replace_stroke(vol.id, Stroke("volume", uv, id=vol.id))
    hs = build_hairstyle(project, head=head, scalp=scalp)

    G = hs.guides_m[..., [2, 1]] - centre
    th = np.arctan2(G[..., 1], G[..., 0]) % (2 * np.pi)
    r = np.linalg.norm(G, axis=-1)
    rs = np.linalg.norm(uv - centre, axis=1)

    def gap(a0, a1):  # outermost guide radius minus the stroke's, per 6 deg, mm
        out = []
        for a in np.arange(a0, a1, 6.0):
            m = (th >= np.deg2rad(a)) & (th < np.deg2rad(a + 6.0)) & (hs.guides_m[..., 1] > low)
            sel = (angles >= np.deg2rad(a)) & (angles < np.deg2rad(a + 6.0))
            out.append(1000 * (r[m].max() - rs[sel].mean()))
        return np.array(out)

    # (the crown's own roots, 110-140 deg, leave the scalp nearly along it and rise to
    # their layer along the hull's ramp: there the outline is 9-15 mm short, as with the
    # head's offset; measured from 142 deg, where the hair has left its roots.  The head's
    # offset, today's main: top 8-26 mm over, back 6-11 mm short)
    top, back = gap(70.0, 100.0), gap(142.0, 166.0)
    assert np.all(top < 5.0)  # not lifted above the thin stroke over the top
    assert np.all(np.abs(back) < 7.0) and np.mean(np.abs(back)) < 4.0  # out to the stroke


def test_the_ramp_keeps_its_slope_over_the_root_zone_only():
    # ramped_offsets: `ramp` over the root zone, then the default ramp's 0.8 mm per mm (or
    # `ramp` itself where it is steeper); without a zone, `ramp` all along
    from photohair.strand.obstacles import ramped_offsets

    s = np.linspace(0.0, 0.1, 11)
    np.testing.assert_allclose(ramped_offsets(s, 0.3), 0.3 * s)
    np.testing.assert_allclose(ramped_offsets(s, 0.3, 0.03),
                               np.where(s <= 0.03, 0.3 * s, 0.009 + 0.8 * (s - 0.03)))
    np.testing.assert_allclose(ramped_offsets(s, 0.9, 0.03), 0.9 * s)
