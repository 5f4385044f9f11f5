"""Render strands interpolated from guides."""

import numpy as np

from photohair.style.strands import interpolate_strands, resample_polylines


def _guides():
    roots = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.0, 0.0, 0.01], [0.01, 0.0, 0.01]])
    s = np.linspace(0, 1, 16)[:, None]
    shape = np.c_[0.02 * np.sin(3 * s[:, 0]), -0.2 * s[:, 0], 0 * s[:, 0]]
    guides = roots[:, None, :] + shape[None]
    return roots, guides, np.array([[0, 1, 2], [1, 3, 2]])


def test_identical_guides_give_translated_copies_on_the_triangles():
    roots, guides, tri = _guides()
    out = interpolate_strands(guides, roots, tri, 500, seed=1, variation=0.0)
    rel = out - out[:, :1]
    np.testing.assert_allclose(rel, np.broadcast_to(guides[0] - roots[0], rel.shape),
                               atol=1e-12)
    r = out[:, 0]
    assert np.all((r[:, 0] >= -1e-12) & (r[:, 0] <= 0.01 + 1e-12))
    assert np.all((r[:, 2] >= -1e-12) & (r[:, 2] <= 0.01 + 1e-12))
    assert np.allclose(r[:, 1], 0.0)
    # roots spread over the whole square: each quadrant gets a fair share
    q = (r[:, 0] > 0.005).astype(int) * 2 + (r[:, 2] > 0.005)
    assert np.bincount(q, minlength=4).min() > 80


def test_seed_reproducible_and_variation_bounded():
    roots, guides, tri = _guides()
    a = interpolate_strands(guides, roots, tri, 200, seed=5, variation=0.1)
    b = interpolate_strands(guides, roots, tri, 200, seed=5, variation=0.1)
    c = interpolate_strands(guides, roots, tri, 200, seed=6, variation=0.1)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    lengths = np.linalg.norm(np.diff(a, axis=1), axis=2).sum(1)
    guide_len = np.linalg.norm(np.diff(guides[0], axis=0), axis=1).sum()
    assert np.all(lengths <= 1.2 * guide_len) and np.all(lengths >= 0.85 * guide_len)


def test_clumping_pulls_tips_toward_the_nearest_guide():
    roots, guides, tri = _guides()
    guides = guides.copy()
    guides[1, :, 0] += np.linspace(0, 0.05, 16)  # one guide fans out
    free = interpolate_strands(guides, roots, tri, 300, seed=2, variation=0.0, clumping=0.0)
    clumped = interpolate_strands(guides, roots, tri, 300, seed=2, variation=0.0, clumping=0.8)

    def tip_gap(x):
        """Mean distance of each strand's tip (relative to its root) from the relative tip of
        the guide it clumps to (the nearest guide root)."""
        rel_tip = x[:, -1] - x[:, 0]
        nearest = np.argmin(np.linalg.norm(x[:, 0, None] - roots[None], axis=2), axis=1)
        guide_tip = guides[nearest, -1] - roots[nearest]
        return np.linalg.norm(rel_tip - guide_tip, axis=1).mean()

    assert tip_gap(clumped) < 0.5 * tip_gap(free)


def test_resample_respects_cut_length():
    pl = [np.c_[np.zeros(11), -np.linspace(0, 0.3, 11), np.zeros(11)]]
    out = resample_polylines(pl, np.array([0.12]), 7)
    np.testing.assert_allclose(out[0, :, 1], -np.linspace(0, 0.12, 7))


def test_resample_is_numpy_interp_along_arc_length():
    """The compiled resampling is np.interp of each coordinate over arc length, bit for bit
    (random polylines, some with repeated points, cut short or not)."""
    rng = np.random.default_rng(0)
    for trial in range(200):
        n = int(rng.integers(6, 80))
        pl = np.cumsum(rng.normal(size=(n, 3)), axis=0)
        if trial % 5 == 0:
            pl[3:5] = pl[3]
        length = rng.uniform(0, 200)
        got = resample_polylines([pl], np.array([length]), int(rng.integers(2, 70)))[0]
        cum = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pl, axis=0), axis=1))]
        t = np.linspace(0, min(length, cum[-1]), len(got))
        ref = np.stack([np.interp(t, cum, pl[:, a]) for a in range(3)], axis=1)
        np.testing.assert_array_equal(got, ref)


def test_groups_are_not_blended_yet_cover_the_triangles_between_them():
    # two groups (the left and right guides go to two different ends, as hair going round
    # either side of the head to a tie): every triangle mixes them
    roots, guides, tri = _guides()
    ends = np.array([[-0.05, -0.2, 0.0], [0.06, -0.2, 0.0], [-0.05, -0.2, 0.01],
                     [0.06, -0.2, 0.01]])
    s = np.linspace(0, 1, 16)[None, :, None]
    guides = roots[:, None, :] * (1 - s) + ends[:, None, :] * s
    groups = np.array([0, 1, 0, 1])
    out, g = interpolate_strands(guides, roots, tri, 2000, seed=2, variation=0.0,
                                 groups=groups)
    r = out[:, 0]
    # the roots stay spread over the whole square (not drawn onto the guide roots)...
    near = np.linalg.norm(r[:, None, :] - roots[None], axis=2).min(axis=1)
    assert np.mean(near < 0.001) < 0.05
    q = (r[:, 0] > 0.005).astype(int) * 2 + (r[:, 2] > 0.005)
    assert np.bincount(q, minlength=4).min() > 300
    # ...and each strand ends where its own group's guides end, never between the groups
    tip_x = out[:, -1, 0]
    assert np.allclose(tip_x[g == 0], -0.05) and np.allclose(tip_x[g == 1], 0.06)
    # from its root it moves smoothly (evenly) toward that end
    steps = np.linalg.norm(np.diff(out, axis=1), axis=2)
    assert steps.max() < 1.01 * steps.min(axis=1).max()


def _helix_guides(phases):
    """Guides hanging straight down from the corners of a 1 cm square, each a helix of radius
    8 mm and 2.5 cm pitch (a ringlet) starting at its own phase."""
    roots = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.0, 0.0, 0.01], [0.01, 0.0, 0.01]])
    s = np.linspace(0.0, 0.25, 81)  # 8 points a turn
    out = []
    for p in phases:
        t = 2 * np.pi * s / 0.025 + p
        ramp = np.minimum(s / 0.02, 1.0)  # from the root, whose point is the root
        out.append(np.c_[0.008 * ramp * (np.cos(t) - np.cos(p)), -s,
                         0.008 * ramp * (np.sin(t) - np.sin(p))])
    guides = roots[:, None, :] + np.array(out)
    return roots, guides, np.array([[0, 1, 2], [1, 3, 2]])


def _curl_radius(strands):
    """Median distance of the points past the first 2.5 cm from each strand's own axis (its
    mean position over the turn around it): a ringlet's radius, 0 for a straight strand."""
    p = strands[:, 8:]
    turn = np.r_[0.5, np.ones(7), 0.5] / 8
    centre = np.stack([np.convolve(p[n, :, a], turn, mode="same")
                       for n in range(len(p)) for a in (0, 2)]).reshape(len(p), 2, -1)
    off = np.hypot(p[:, :, 0] - centre[:, 0], p[:, :, 2] - centre[:, 1])[:, 4:-4]
    return float(np.median(off))


def test_strands_between_guides_curling_out_of_phase_keep_their_curls():
    """Blending the positions of guides that curl out of phase cancels the curls (at equal
    weights of opposite phases the strand is straight): each strand takes its smooth path
    from the blend and its curl from one guide, so the strands between curly guides are as
    curly as the guides (ringlets, not a frizzy mass)."""
    roots, guides, tri = _helix_guides([0.0, np.pi, np.pi, 0.0])
    out = interpolate_strands(guides, roots, tri, 400, seed=3, variation=0.0)
    guide_r = _curl_radius(guides)
    assert 0.006 < guide_r < 0.009
    assert _curl_radius(out) > 0.85 * guide_r
    # the old blend of positions loses most of it
    w = np.full(3, 1 / 3)
    plain = np.einsum("k,kmd->md", w, guides[[0, 1, 2]] - roots[[0, 1, 2], None])
    assert _curl_radius(plain[None]) < 0.5 * guide_r
    # each strand keeps its own root and the guides' length; its axis lies between the
    # guides' axes (x within [-8, 18] mm: the square shifted by the curls' phases)
    assert np.all(np.abs(out[:, 0, 1]) < 1e-12)
    lengths = np.linalg.norm(np.diff(out, axis=1), axis=2).sum(axis=1)
    guide_len = np.linalg.norm(np.diff(guides[0], axis=0), axis=1).sum()
    assert np.all(np.abs(lengths / guide_len - 1) < 0.1)
    axis = out[:, 20:].mean(axis=1)
    assert np.all((axis[:, 0] > -0.0095) & (axis[:, 0] < 0.0195))


def test_a_strand_rooted_at_a_guide_is_that_guide():
    roots, guides, tri = _helix_guides([0.0, 1.0, 2.0, 3.0])
    out = interpolate_strands(guides, roots, tri, 4000, seed=1, variation=0.0)
    near = np.linalg.norm(out[:, 0, None] - roots[None], axis=2)
    n, g = np.unravel_index(np.argmin(near), near.shape)
    assert near[n, g] < 5e-4
    np.testing.assert_allclose(out[n] - out[n, 0], guides[g] - roots[g], atol=1.5e-3)
