"""Tied and braided projects built whole (issue 16): the ponytail and braid samples."""

from pathlib import Path

import numpy as np
import pytest

from photohair.errors import StrokeError
from photohair.io import Stroke, load_project
from photohair.style import build_hairstyle

SAMPLES = Path(__file__).resolve().parents[2] / "photohair" / "samples"


@pytest.fixture(scope="module")
def ponytail():
    project = load_project(SAMPLES / "photo_ponytail_synthetic.project.json").with_settings(
        guides=50, strands=800)
    return project, build_hairstyle(project)


def test_ponytail_guides_pass_through_the_tie_and_no_strand_enters_the_head(ponytail):
    project, hs = ponytail
    (tie,) = hs.updo.ties
    held = hs.updo.guide_tie == 0
    assert held.all()  # the tie has no region: it gathers the whole scalp
    assert np.all(hs.updo.tip_distance_m[held] <= tie.radius_m)
    ends = hs.guides_m[held, -1]
    assert np.linalg.norm(ends - tie.center_m, axis=1).max() <= tie.radius_m
    assert hs.guide_converged.mean() > 0.95
    dist = hs.head.distance_field
    assert dist.sample(hs.guides_m[:, 1:].reshape(-1, 3)).min() > -0.0005
    assert dist.sample(hs.strands_m[:, 1:].reshape(-1, 3)).min() > -0.0005
    tail = hs.updo.tails[tie.stroke_id]
    assert dist.sample(np.concatenate([g[1:] for g in tail.guides])).min() > -0.0005
    # every render strand is one hair from the scalp through the tie into the tail...
    assert np.all(hs.updo.strand_tie == 0)
    near = np.linalg.norm(hs.strands_m - tie.center_m, axis=2).min(axis=1)
    assert near.max() <= 1.5 * tie.radius_m
    band = hs.updo.strand_band
    hair = hs.strands_m[~band]
    assert np.abs(hs.head.distance_field.sample(hair[:, 0])).max() < 0.002  # on the scalp
    assert np.all(hair[:, -1, 1] < tie.center_m[1] - 0.1)  # ...down the tail
    # ...but the band's: the elastic wrapped in hair, winding round the tail's root
    wrap = hs.strands_m[band]
    assert 0 < len(wrap) < 0.2 * len(hair)
    axis = hs.updo.tails[tie.stroke_id].frame[:, 2]
    rel = wrap - tie.center_m
    along = rel @ axis
    radial = np.linalg.norm(rel - along[..., None] * axis, axis=2)
    assert np.abs(along).max() <= 0.01  # a band 1 cm wide at the tie
    assert np.all(radial > tie.radius_m) and np.all(radial < 1.3 * tie.radius_m)
    frame = hs.updo.tails[tie.stroke_id].frame
    turn = np.unwrap(np.arctan2(rel @ frame[:, 1], rel @ frame[:, 0]), axis=1)
    assert np.all(np.abs(turn[:, -1] - turn[:, 0]) > 2 * np.pi)  # each winds round it
    assert hs.summary()["ties"][0]["band_strands"] == len(wrap)
    # the examples in stroke order: the scalp stroke, then the three tail strokes at the tie
    assert [e.stroke_id for e in hs.examples] == [s.id for s in project.strand_strokes]
    for e in hs.examples[1:]:
        assert np.linalg.norm(e.root_m - tie.center_m) <= tie.radius_m + 1e-9
    summary = hs.summary()["ties"][0]
    assert summary["all_guides_within_radius"] and summary["guides"] == 50


def test_ponytail_render_strands_lie_in_their_own_layer_up_to_the_ties_stalk(ponytail):
    """Tied hair is combed tight to the tie: away from the tie's stalk (and its fillet) each render
    strand lies no farther off the skin than its own layer (its root height's hull offset: the
    nape's hair lowest, the crown's on top), though the guides, pulled taut to the tie, bridge the
    hollow of the neck and leave the head a few centimetres before the tie."""
    from photohair.style.ponytail import STALK_FILLET_RADII, tie_foot, tied_layers

    project, hs = ponytail
    (tie,) = hs.updo.ties
    dist = hs.head.distance_field
    hair = hs.strands_m[~hs.updo.strand_band]
    y = hs.roots.positions_m[:, 1]
    own = tied_layers(hair[:, 0, 1], (float(y.min()), float(y.max())))
    foot = tie_foot(tie.center_m, dist)
    seg = tie.center_m - foot
    near = np.argmin(np.linalg.norm(hair - tie.center_m, axis=2), axis=1)  # where each reaches the tie
    over, count, guides_off = 0.0, 0, 0
    for k, s in enumerate(hair):
        p = s[1:near[k]]
        t = np.clip((p - foot) @ seg / (seg @ seg), 0.0, 1.0)
        rho = np.linalg.norm(p - (foot + t[:, None] * seg), axis=1)
        p = p[rho > tie.radius_m * (1.0 + STALK_FILLET_RADII) + 0.002]
        if len(p):
            over = max(over, float(np.max(dist.sample(p) - own[k])))
            count += len(p)
    assert count > 10 * len(hair)
    assert over <= 5e-4, over  # the field's accuracy; chords over the hollow behind the ear
    # the guides (physics, taut) do stand off there: the render strands are laid, not the guides
    g = np.concatenate([q[1:-1] for q in hs.guides_m[hs.updo.guide_tie == 0]])
    assert np.percentile(dist.sample(g), 95) > 0.008


def _with(project, *strokes):
    for s in strokes:
        project = project.with_stroke(s)
    return project


def test_ponytail_errors(ponytail):
    project, _ = ponytail
    tie = project.ties[0]
    inside = project.replace_stroke(tie.id, Stroke("tie", [[-0.05, 0.05]], id=tie.id,
                                                   params=dict(tie.params)))
    with pytest.raises(StrokeError, match="inside the head"):
        build_hairstyle(inside)
    far = [s for s in project.strokes if s.kind == "strand" and s.params.get("tie_id")][0]
    moved = project.replace_stroke(far.id, Stroke("strand", far.points + [0.1, -0.1], id=far.id,
                                                  params=dict(far.params)))
    with pytest.raises(StrokeError, match="start tail strokes at the tie"):
        build_hairstyle(moved)
    bare = _with(project, Stroke("tie", [[-0.115, 0.0]], params={"radius_m": 0.01}))
    with pytest.raises(StrokeError, match="has no tail"):
        build_hairstyle(bare)


@pytest.fixture(scope="module")
def braided():
    project = load_project(SAMPLES / "braid.project.json").with_settings(guides=50,
                                                                         strands=900)
    return project, build_hairstyle(project)


def test_braid_sample_plaits_the_tied_hair(braided):
    project, hs = braided
    (braid,) = hs.updo.braids
    stroke = project.braids[0]
    drawn = float(np.linalg.norm(np.diff(stroke.points, axis=0), axis=1).sum())
    assert braid.length_m == pytest.approx(drawn, rel=0.03)
    across = np.einsum("bkd,kd->bk", braid.bundles_m - braid.centre_m[None],
                       braid.frame[:, :, 0])
    plaited = braid.arc_m <= braid.plait_end_m
    for i, j in ((0, 1), (1, 2), (0, 2)):
        d = np.sign(across[i, plaited] - across[j, plaited])
        n = int(np.sum(d[1:] * d[:-1] < 0))
        assert abs(n - braid.plait_end_m / (braid.period_m / 2)) <= 1
    dist = hs.head.distance_field
    assert dist.sample(hs.strands_m[:, 1:].reshape(-1, 3)).min() > -0.0005
    # the tied hair runs into the braid: each tied render strand ends near the braid's end
    tied = hs.updo.strand_tie == 0
    assert tied.all()
    end = braid.centre_m[-1]
    assert np.median(np.linalg.norm(hs.strands_m[:, -1] - end, axis=1)) < 0.35 * braid.length_m


def test_braid_without_a_root(braided):
    project, _ = braided
    b = project.braids[0]
    loose = project.replace_stroke(b.id, Stroke("braid", b.points + [-0.3, 0.0], id=b.id,
                                                params={**b.params, "tie_id": None}))
    loose = loose.without_stroke(project.ties[0].id)
    with pytest.raises(StrokeError, match="has no root"):
        build_hairstyle(loose)


def _count_solves(monkeypatch, module):
    """Record the strand count of each solve_statics call made from ``module``."""
    calls = []
    real = module.solve_statics

    def counting(params, *args, **kwargs):
        calls.append(len(params))
        return real(params, *args, **kwargs)

    monkeypatch.setattr(module, "solve_statics", counting)
    return calls


def test_a_tied_build_solves_held_guides_only_held(monkeypatch):
    import photohair.style.hairstyle as loose_build
    import photohair.style.ponytail as tied_solve

    project = load_project(SAMPLES / "photo_ponytail_synthetic.project.json").with_settings(
        guides=24, strands=200)
    loose_calls = _count_solves(monkeypatch, loose_build)
    tied_calls = _count_solves(monkeypatch, tied_solve)
    hs = build_hairstyle(project)
    # the tie gathers the whole scalp: the loose build solves only the scalp stroke's example
    assert np.all(hs.updo.guide_tie == 0)
    assert loose_calls == [1]
    assert tied_calls == [24]
    assert hs.guide_converged.mean() > 0.9  # the held solve's flags, not the loose build's
    # a tie holding a region: the guides outside it are solved (loose, hanging), once
    tie = project.ties[0]
    back = [[-0.2, 0.2], [-0.06, 0.2], [-0.06, -0.2], [-0.2, -0.2]]  # z < -6 cm
    part = project.replace_stroke(tie.id, Stroke("tie", tie.points, id=tie.id,
                                                 params={**tie.params, "region": back}))
    loose_calls.clear()
    tied_calls.clear()
    hs2 = build_hairstyle(part)
    held = hs2.updo.guide_tie == 0
    assert 0 < held.sum() < 24
    n_free = int(24 - held.sum())  # (the shape model first lays them on the head, weightless,
    # and solves again, stiffer, the free guides that slid off their shapes: fewer)
    assert max(loose_calls) == n_free + 1 and loose_calls.count(n_free + 1) == 1
    assert tied_calls == [held.sum()]
    free = hs2.guides_m[~held]
    assert hs2.guide_converged[~held].mean() > 0.9
    # solved, not left as straight clamp lines: they bend over the head and stay out of it
    chord = np.linalg.norm(free[:, -1] - free[:, 0], axis=1)
    arc = np.linalg.norm(np.diff(free, axis=1), axis=2).sum(axis=1)
    assert np.median(chord / arc) < 0.97
    assert hs2.head.distance_field.sample(free[:, 1:].reshape(-1, 3)).min() > -0.0005
