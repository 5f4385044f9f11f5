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
