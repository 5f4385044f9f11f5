"""Ponytails (issue 16): a tie holds a scalp region's guides; the tail hangs from it."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from photohair.errors import StrokeError
from photohair.head import spread_roots
from photohair.io import load_project
from photohair.strand import StrandParams
from photohair.style.hairstyle import load_project_head, project_scalp
from photohair.style.ponytail import (LAY_TIGHT_KNEE_M, STALK_FILLET_RADII, TIE_FREE_ZONE_M, TIE_HOLD_FRACTION,
                                      TIED_MAX_OFFSET_M, assign_roots, lay_tight, place_tie,
                                      solve_tied_guides, stalk_allowance, taut_paths, tie_foot)
from photohair.style.tail import (build_tail, continue_strands, cut_polyline, fill_disc, rank_weights,
                                  resample_by_length, tail_shapes)

SAMPLES = Path(__file__).resolve().parents[2] / "photohair" / "samples"


def _stroke(kind, points, view="side", **params):
    return SimpleNamespace(kind=kind, id=f"{kind}1", points=np.asarray(points, float), view=view,
                           params=params)


@pytest.fixture(scope="module")
def tied():
    project = load_project(SAMPLES / "photo_bob_synthetic.project.json")
    head = load_project_head(project)
    scalp = project_scalp(head, project.hairline.points)
    roots = spread_roots(head, scalp, 60, seed=0)
    # a high ponytail: the tie just behind the back of the head, on the sagittal plane
    tie = place_tie(_stroke("tie", [[-0.113, 0.068]], radius_m=0.015), head)
    group = assign_roots(roots.positions_m, [tie])
    idx = np.nonzero(group == 0)[0]
    tg = solve_tied_guides(idx, [StrandParams(0.2)] * len(idx), roots.positions_m[idx],
                           roots.normals[idx], tie, head, elements=40)
    return head, scalp, roots, tie, tg


def test_every_tied_guide_passes_within_the_tie_radius(tied):
    head, scalp, roots, tie, tg = tied
    assert len(tg.index) == len(roots.positions_m)  # a region-less tie takes the whole scalp
    assert tg.converged.mean() > 0.95
    ends = np.array([p[-1] for p in tg.polylines])
    d = np.linalg.norm(ends - tie.center_m, axis=1)
    np.testing.assert_allclose(d, tg.tip_distance_m, atol=2e-3)  # the dense curve's end
    assert d.max() <= tie.radius_m, d.max()


def test_tied_guides_lie_tight_on_the_head_and_never_enter_it(tied):
    head, scalp, roots, tie, tg = tied
    dist = head.distance_field
    pts = np.concatenate([p[1:] for p in tg.polylines])
    phi = dist.sample(pts)
    assert phi.min() > -0.0005, phi.min()  # the grid's accuracy, no deeper
    # tight: away from the tie (which sits on the hair, off the skin) the guides lie on their
    # layer of the head (2-6 mm off the skin), half of all points within 2 mm of it; a taut
    # strand bridges hollows: the nape's hair pulled up to a high tie stands up to 3-4 cm off the
    # hollow of the neck below the ear (a loose strand hangs further off everywhere) ...
    far = [np.linalg.norm(p - tie.center_m, axis=1) > 0.03 for p in tg.polylines]
    above = np.concatenate([dist.sample(p[f]) - off
                            for p, f, off in zip(tg.polylines, far, tg.offsets_m)])
    assert np.median(np.abs(above)) < 0.002
    assert np.max(above) < 0.04
    # ... under tension: the tie pulls each (its end at the edge of the held ball, not inside)
    assert np.mean(tg.tip_distance_m >= 0.95 * TIE_HOLD_FRACTION * tie.radius_m) > 0.9
    # each guide is about as long as its path over the head (tight: little slack)
    hub = head.mesh.bounds.mean(axis=0)
    _, lengths = taut_paths(roots.positions_m[tg.index], tie.center_m, hub, dist, tg.offsets_m)
    L = np.array([p.length_m for p in tg.params])
    assert np.all(L <= lengths) and np.all(L >= lengths - tie.radius_m)


def test_tie_errors(tied):
    head = tied[0]
    with pytest.raises(StrokeError, match="inside the head"):
        place_tie(_stroke("tie", [[0.0, 0.05]], radius_m=0.015), head)
    with pytest.raises(StrokeError, match="from the head"):
        place_tie(_stroke("tie", [[-0.4, 0.3]], radius_m=0.015), head)


def test_region_sends_only_its_roots_to_the_tie(tied):
    head, scalp, roots, _, _ = tied
    # the back half of the head (side view u < -0.02) to the tie, the rest loose
    poly = [[-0.02, 0.3], [-0.3, 0.3], [-0.3, -0.3], [-0.02, -0.3]]
    tie = place_tie(_stroke("tie", [[-0.113, 0.068]], radius_m=0.015, region=poly), head)
    group = assign_roots(roots.positions_m, [tie])
    back = roots.positions_m[:, 2] < -0.02
    assert np.array_equal(group == 0, back) and 0 < back.sum() < len(back)
    # two region-less ties (pigtails) share the scalp by nearest tie
    left = place_tie(_stroke("tie", [[-0.09, 0.02]], radius_m=0.012, depth_m=0.07), head)
    right = place_tie(_stroke("tie", [[-0.09, 0.02]], radius_m=0.012, depth_m=-0.07), head)
    g2 = assign_roots(roots.positions_m, [left, right])
    x = roots.positions_m[:, 0]
    assert np.all(g2[x > 1e-3] == 0) and np.all(g2[x < -1e-3] == 1)


def test_rank_weights_follow_the_order_strokes_leave_the_tie():
    W = rank_weights(np.array([0.01, -0.01]), np.array([-1.0, 0.0, 1.0]))
    np.testing.assert_allclose(W, [[0, 1], [0.5, 0.5], [1, 0]])
    np.testing.assert_allclose(rank_weights(np.array([0.3]), np.array([-1, 1.0])), [[1], [1]])


@pytest.mark.parametrize("model", ["paper", "shape"])
def test_tail_hangs_from_the_tie_like_its_strokes(tied, model):
    head, scalp, roots, tie, tg = tied
    c = tie.center_m
    # two tail strokes leaving the tie: the front one falls straight, the back one out and down
    front = np.array([[c[2] + 0.006, c[1]], [c[2] + 0.004, c[1] - 0.08],
                      [c[2] + 0.0, c[1] - 0.2]])
    back = np.array([[c[2] - 0.006, c[1]], [c[2] - 0.05, c[1] - 0.06],
                     [c[2] - 0.07, c[1] - 0.2]])
    strokes = [SimpleNamespace(kind="strand", id=f"t{i}", points=p, params={"tie_id": "tie1"})
               for i, p in enumerate((front, back))]
    tail = build_tail(tie, strokes, head, guides=16, model=model, elements=40)
    assert tail.converged.mean() > 0.9
    roots_d = np.linalg.norm(tail.roots_m - c, axis=1)
    assert roots_d.max() <= tie.radius_m + 1e-9
    dist = head.distance_field
    g = np.concatenate([p[1:] for p in tail.guides])
    assert dist.sample(g).min() > -0.0005
    # the tail hangs down from the tie, about as long as its strokes
    tips = np.array([p[-1] for p in tail.guides])
    assert np.all(tips[:, 1] < c[1] - 0.1)
    # the back of the bundle follows the back stroke (further back), the front the front one
    across = (tail.roots_m - c) @ tail.frame[:, 0]
    back_half, front_half = across < -0.3 * tie.radius_m, across > 0.3 * tie.radius_m
    if tail.frame[2, 0] < 0:  # across points backward: swap
        back_half, front_half = front_half, back_half
    assert tips[back_half, 2].mean() < tips[front_half, 2].mean() - 0.02
    # render strands continue from the tied guides into the tail: one curve each
    scalp_part = np.stack([p[np.linspace(0, len(p) - 1, 32).astype(int)] for p in tg.polylines])
    rest = tail_shapes(tail, scalp_part[:, -1], 64)
    whole = continue_strands(scalp_part, rest, 96)
    assert np.linalg.norm(rest[:, 0] - c, axis=1).max() <= tie.radius_m + 1e-9
    gap = np.linalg.norm(rest[:, 0] - scalp_part[:, -1], axis=1)
    assert gap.max() <= 2 * tie.radius_m
    steps = np.linalg.norm(np.diff(whole, axis=1), axis=2)
    assert steps.max() < 3 * np.median(steps)  # evenly resampled, no jump at the tie
    # the held guides all arrive on the side of the tie they come from, yet the tie packs
    # them into its whole disc: the render strands' tail spans the tail guides' bundle, front
    # to back, in the side view (the tail strokes' width), not the part of it they arrive in
    arrive = (scalp_part[:, -1] - c) @ tail.frame[:, 0] / tie.radius_m
    assert np.ptp(arrive) < 1.5  # (they do arrive bunched: the check means something)
    guides = resample_by_length(np.stack([cut_polyline(g, p.length_m) for g, p in
                                          zip(tail.guides, tail.params)]), rest.shape[1])
    for frac in (0.5, 1.0):
        k = int(frac * (rest.shape[1] - 1))
        g = guides[:, k, 2]
        assert rest[:, k, 2].min() < g.min() + 0.15 * np.ptp(g)
        assert rest[:, k, 2].max() > g.max() - 0.15 * np.ptp(g)


def test_fill_disc_packs_any_cluster_evenly_into_the_disc_keeping_its_order():
    rng = np.random.default_rng(3)
    # a tie's arrivals: all on one side of the centre, in a small off-centre blob
    pts = np.array([-0.4, 0.1]) + rng.normal(0.0, [0.08, 0.2], (4000, 2))
    out = fill_disc(pts)
    r = np.linalg.norm(out, axis=1)
    assert r.max() <= 1.0 + 1e-9
    # evenly over the disc: a quarter of the points in each quadrant and within radius 1/2
    for sx in (-1, 1):
        for sy in (-1, 1):
            assert np.mean((np.sign(out[:, 0]) == sx) & (np.sign(out[:, 1]) == sy)) \
                == pytest.approx(0.25, abs=0.02)
    assert np.mean(r < 0.5) == pytest.approx(0.25, abs=0.02)
    assert np.mean(r > 0.9) == pytest.approx(1.0 - 0.81, abs=0.02)
    # front stays in front: the order along the first axis is kept exactly, along the second
    # within a strip of neighbours
    assert np.all(np.diff(out[np.argsort(pts[:, 0]), 0]) >= 0.0)
    assert np.corrcoef(pts[:, 1], out[:, 1])[0, 1] > 0.9
    assert fill_disc(np.zeros((0, 2))).shape == (0, 2)
    np.testing.assert_allclose(fill_disc(np.array([[5.0, -2.0]])), [[0.0, 0.0]])


def test_lay_tight_caps_the_standoff_softly_and_leaves_the_rise_to_the_tie(tied):
    head, scalp, roots, tie, tg = tied
    dist = head.distance_field
    g = np.asarray(tg.polylines[0])
    normal = dist.gradient(g)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    d0 = dist.sample(g)
    lifted = g + (0.03 - d0)[:, None] * normal  # the guide's path, 3 cm off the skin
    out = lay_tight(lifted[None], dist, tie.center_m, tie.radius_m)[0]
    d = dist.sample(out)
    far = np.linalg.norm(g - tie.center_m, axis=1) > 1.5 * TIE_FREE_ZONE_M
    assert far.sum() > 5
    assert np.all(d[far] <= TIED_MAX_OFFSET_M + 2e-4)
    assert np.all(d[far] > 0.8 * TIED_MAX_OFFSET_M)  # a cap, not a flattening
    assert np.all(np.diff(d[far]) < 1e-3)  # smooth along the strand, no step
    # the guide itself, where it lies in its own layer (away from the tie, where it rises to
    # it), is left there: under the knee not pulled in, at most the knee's half millimetre
    own = tg.offsets_m[0]
    on = lay_tight(g[None], dist, tie.center_m, tie.radius_m, own)[0]
    moved_in = d0 - dist.sample(on)
    assert np.all(np.abs(moved_in[far & (d0 <= own - LAY_TIGHT_KNEE_M)]) < 2e-4)
    assert np.all(moved_in[far & (d0 <= own + 1e-4)] < 1e-3)
    # near the tie the hair may rise to it: the tie's centre itself is not pulled down
    at_tie = lay_tight(tie.center_m[None, None], dist, tie.center_m, tie.radius_m)[0, 0]
    np.testing.assert_allclose(at_tie, tie.center_m, atol=1e-4)


def _stalk_distance(p, tie, foot):
    seg = tie.center_m - foot
    t = np.clip((p - foot) @ seg / (seg @ seg), 0.0, 1.0)
    return np.linalg.norm(p - (foot + t[:, None] * seg), axis=1)


def test_tied_hair_rises_off_its_layer_only_in_the_ties_stalk(tied):
    """Tied hair leaves its layer where the tie gathers it: within the stalk (the tie's radius
    round the segment from the skin under the tie to its centre) and over the stalk base's
    concave fillet, not from a few centimetres away along a straight line to the tie."""
    head, scalp, roots, tie, tg = tied
    dist = head.distance_field
    foot = tie_foot(tie.center_m, dist)
    np.testing.assert_allclose(np.linalg.norm(foot - tie.center_m),
                               dist.sample(tie.center_m[None])[0], atol=5e-4)
    assert abs(dist.sample(foot[None])[0]) < 5e-4  # on the skin
    # every guide's path, lifted 3 cm off the skin, pulled in
    lifted = []
    for g in tg.polylines:
        g = np.asarray(g)
        n = dist.gradient(g)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        lifted.append(g + (0.03 - dist.sample(g))[:, None] * n)
    k = min(len(g) for g in lifted)
    lifted = np.stack([g[:k] for g in lifted])
    layer = 0.004
    out = lay_tight(lifted, dist, tie.center_m, tie.radius_m, layer).reshape(-1, 3)
    before = lifted.reshape(-1, 3)
    rho = _stalk_distance(out, tie, foot)
    rf = STALK_FILLET_RADII * tie.radius_m
    d = dist.sample(out)
    # near the tie (within the old free zone) but off the stalk's base: on the layer
    near_off = (np.linalg.norm(out - tie.center_m, axis=1) < 1.5 * TIE_FREE_ZONE_M) & (rho > tie.radius_m + rf + 0.002)
    assert near_off.sum() > 20
    assert np.all(d[near_off] <= layer + 2e-4), d[near_off].max()
    # in the stalk nothing moves (a strand up the stalk, 0.8 radii off its axis, to the tie)
    side = np.cross(tie.center_m - foot, [1.0, 0.0, 0.0])
    up = foot + np.linspace(0.2, 1.0, 12)[:, None] * (tie.center_m - foot) \
        + 0.8 * tie.radius_m * side / np.linalg.norm(side)
    assert dist.sample(up).max() > layer + 0.005
    np.testing.assert_allclose(lay_tight(up[None], dist, tie.center_m, tie.radius_m, layer)[0], up,
                               atol=1e-9)
    # over the fillet at most its quarter circle above the layer
    fillet = (rho > tie.radius_m + 0.001) & (rho < tie.radius_m + rf)
    assert fillet.sum() > 5
    assert np.all(d[fillet] <= layer + rf + 2e-4)
    # the allowance: inf in the stalk, layer + rf at its wall, falling concavely to the layer
    x = np.linspace(0.0, rf, 9)
    probe = foot[None] + np.outer(tie.radius_m + 1e-6 + x, side / np.linalg.norm(side))
    a = stalk_allowance(probe, tie.center_m, foot, tie.radius_m, layer) - layer
    assert np.isinf(stalk_allowance(foot[None], tie.center_m, foot, tie.radius_m, layer)[0])
    np.testing.assert_allclose(a[[0, -1]], [rf, 0.0], atol=3e-4)  # vertical at the wall
    assert np.all(np.diff(a) < 0) and np.all(np.diff(a, 2) > -1e-12)  # falling, concave up


def test_each_tied_strand_lies_in_its_own_layer(tied):
    """A strand from a low root (the nape: the bottom layer) is held to its layer, a strand from
    the crown to its own, higher one: a taut nape guide bridges the hollow of the neck, the
    combed hair under the upper layers does not."""
    head, scalp, roots, tie, tg = tied
    dist = head.distance_field
    g = np.asarray(tg.polylines[0])
    n = dist.gradient(g)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    lifted = g + (0.03 - dist.sample(g))[:, None] * n
    layers = np.array([0.003, 0.006])
    out = lay_tight(np.stack([lifted, lifted]), dist, tie.center_m, tie.radius_m, layers)
    foot = tie_foot(tie.center_m, dist)
    off = _stalk_distance(lifted, tie, foot) > tie.radius_m * (1.0 + STALK_FILLET_RADII) + 0.002
    assert off.sum() > 5
    for k in range(2):
        d = dist.sample(out[k][off])
        assert np.all(d <= layers[k] + 2e-4) and np.all(d > layers[k] - 0.003)
