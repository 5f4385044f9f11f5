"""Partings (issue 16): roots beside a parting lean away from it, the blend does not cross it,
and it stays a line of bare scalp; a parting off the scalp is a clear error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from photohair.errors import StrokeError
from photohair.io import Stroke, load_project
from photohair.style import build_hairstyle
from photohair.style.directions import clamp_directions
from photohair.style.partings import parting_lines

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
#: A side parting seen from above (top view (u, v) = (x, -z)): 2 cm left of the midline, from
#: behind the front hairline back over the crown.
PARTING_TOP = np.array([[0.02, -0.07], [0.021, -0.03], [0.02, 0.01], [0.018, 0.04]])


@pytest.fixture
def scene(scalp_scene):
    return scalp_scene


def _parting(**params):
    return Stroke("parting", PARTING_TOP, view="top", id="part", params=params)


def _across(line, points):
    """Signed across-the-parting frame at points: (distance, side, across unit vector), from
    an independent nearest-point search on the line's samples (not PartingLine.nearest)."""
    p = line.points_m
    d = np.linalg.norm(points[:, None] - p[None], axis=2)
    j = np.argmin(d, axis=1)
    j = np.clip(j, 1, len(p) - 2)
    t = p[j + 1] - p[j - 1]
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    n = line.normals[j]
    b = np.cross(n, t)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    side = np.sign(np.einsum("ij,ij->i", points - p[j], b))
    return d.min(axis=1), side, side[:, None] * b


@pytest.mark.parametrize("base_tilt_deg", [0.0, 60.0])
def test_roots_within_1cm_tilt_away_on_both_sides(scene, base_tilt_deg):
    head, project, scalp, roots = scene
    partings = parting_lines(head, scalp, [_parting()])
    line = partings.lines[0]
    # a drawn flow across the parting (toward +x): with a 60 degree root tilt the roots on the
    # -x side lean toward the parting before it acts
    flows = np.array([[1.0, -0.3, 0.0]]) / np.linalg.norm([1.0, -0.3, 0.0])
    ex_root = roots.positions_m[:1]
    weights = np.ones((len(roots), 1))
    for parted in (False, True):
        dirs, _ = clamp_directions(head, roots, ex_root, roots.normals[:1], flows, weights,
                                   tilt_rad=np.deg2rad(base_tilt_deg),
                                   partings=partings if parted else None)
        dist, side, across = _across(line, roots.positions_m)
        near = dist < 0.01
        assert (side[near] > 0).sum() >= 5 and (side[near] < 0).sum() >= 5
        comp = np.einsum("ij,ij->i", dirs[near], across[near])
        if not parted:
            base_comp = comp
            continue
        # every root within 1 cm leans away from the line, on both sides
        assert np.all(comp > 0.05), comp.min()
        # the lean grows toward the line: the closest roots lean about angle_deg (60) away
        closest = dist[near] < 0.004
        if closest.any():
            assert np.all(comp[closest] > np.sin(np.deg2rad(20)))
        # far roots are untouched
        far = dist > line.falloff_m + 1e-3
        base, _ = clamp_directions(head, roots, ex_root, roots.normals[:1], flows, weights,
                                   tilt_rad=np.deg2rad(base_tilt_deg))
        np.testing.assert_allclose(dirs[far], base[far], atol=1e-12)
    if base_tilt_deg > 0:
        assert base_comp.min() < 0  # without the parting some of them leaned toward it


def test_the_tilt_follows_the_angle_and_falls_off(scene):
    head, project, scalp, roots = scene
    small = parting_lines(head, scalp, [_parting(angle_deg=10.0, falloff_m=0.03, gap_m=0.002)])
    big = parting_lines(head, scalp, [_parting(angle_deg=50.0, falloff_m=0.03, gap_m=0.002)])
    n = roots.normals
    lean = {}
    for name, p in (("small", small), ("big", big)):
        d = p.tilt(roots.positions_m, n, n.copy())  # from the normals
        lean[name] = np.degrees(np.arccos(np.clip(np.sum(d * n, axis=1), -1, 1)))
    dist, _, _ = _across(small.lines[0], roots.positions_m)
    at_line = dist < small.lines[0].gap_m + 1e-4
    mid = (dist > 0.012) & (dist < 0.018)
    if at_line.any():
        np.testing.assert_allclose(lean["big"][at_line], 50.0, atol=0.5)
    assert np.all(lean["big"][mid] < 50.0) and np.all(lean["big"][mid] > 5.0)
    assert np.all(lean["small"][mid] < lean["big"][mid])
    assert np.all(lean["big"][dist > 0.031] < 1e-4)


def test_a_parting_off_the_scalp_or_the_head_is_refused(scene):
    head, project, scalp, roots = scene
    down_the_face = Stroke("parting", [[0.0, -0.02], [0.0, -0.09], [0.0, -0.13]], view="top")
    with pytest.raises(StrokeError, match="leaves the scalp"):
        parting_lines(head, scalp, [down_the_face])
    beside = Stroke("parting", [[0.02, -0.02], [0.3, -0.02]], view="top")
    with pytest.raises(StrokeError, match="leaves the head"):
        parting_lines(head, scalp, [beside])
    with pytest.raises(StrokeError, match="parting stroke 1"):
        build_hairstyle(project.with_settings(guides=20, strands=10).with_stroke(beside))


@pytest.fixture(scope="module")
def parted_build():
    project = load_project(SAMPLES / "short_straight.project.json").with_settings(
        guides=150, strands=3000, strand_model="paper")
    return build_hairstyle(project.with_stroke(_parting())), project


def test_a_parted_build_leaves_a_line_of_scalp(parted_build):
    hs, project = parted_build
    partings = parting_lines(hs.head, hs.scalp, project.with_stroke(_parting()).partings)
    line = partings.lines[0]
    assert len(hs.strands_m) == 3000  # the roots kept out of the strip are drawn elsewhere
    dist, side, across = _across(line, hs.strands_m[:, 0])
    # beside the line, not past its ends (within 1 cm of an end the parting fades out: strands
    # there blend guides from around the end)
    inside = np.linalg.norm(hs.strands_m[:, 0] - line.points_m[0], axis=1) > 0.01
    inside &= np.linalg.norm(hs.strands_m[:, 0] - line.points_m[-1], axis=1) > 0.01
    # no render strand grows from the bare strip along the line
    assert dist[inside].min() >= line.gap_m - 2e-4
    # strands beside the line leave it on their own side: their first centimetre goes away
    near = inside & (dist < 0.01)
    assert near.sum() > 50
    first = hs.strands_m[near, 3] - hs.strands_m[near, 0]
    away = np.einsum("ij,ij->i", first, across[near])
    assert np.mean(away > 0) > 0.95
    # the guides there leave away from it too (their clamped first segment)
    gdist, gside, gacross = _across(line, hs.roots.positions_m)
    g = gdist < 0.01
    seg = hs.guides_m[g, 1] - hs.guides_m[g, 0]
    assert np.all(np.einsum("ij,ij->i", seg, gacross[g]) > 0)
    assert (gside[g] > 0).any() and (gside[g] < 0).any()


def test_no_render_strand_blends_guides_across_the_parting(parted_build, scene):
    hs, project = parted_build
    head, _, scalp, roots = scene
    partings = parting_lines(head, scalp, [_parting()])
    tri = hs.roots.triangles
    crossing = partings.crosses(hs.roots.positions_m[tri[:, 0]], hs.roots.positions_m[tri[:, 1]])
    assert crossing.sum() >= 5  # some triangles straddle the line ...
    w = np.array([[0.5, 0.3, 0.2]] * 4)
    r = hs.roots.positions_m[tri[np.flatnonzero(crossing)[:4]]]
    root = r[:, 0] * 0.98 + r[:, 1] * 0.02
    w2, keep = partings.split_weights(root, r, w)
    assert keep.any()
    # ... and a strand rooted beside vertex 0 drops vertex 1, across the line
    assert np.all(w2[keep, 1] == 0.0)
    np.testing.assert_allclose(w2[keep].sum(axis=1), 1.0)


def test_the_command_line_builds_a_parted_project_and_names_a_bad_parting(tmp_path, capsys):
    from photohair.cli import main
    from photohair.io import read_hair_file, save_project

    project = load_project(SAMPLES / "short_straight.project.json")
    good = tmp_path / "parted.project.json"
    save_project(project.with_stroke(_parting()), good)
    rc = main(["build", str(good), "-o", str(tmp_path / "out"), "--formats", "hair",
               "--guides", "30", "--strands", "300", "--quiet"])
    assert rc == 0, capsys.readouterr().err
    assert len(read_hair_file(tmp_path / "out" / "hair.hair").counts) == 300
    bad = tmp_path / "bad.project.json"
    off = Stroke("parting", [[0.0, -0.02], [0.0, -0.09], [0.0, -0.13]], view="top", id="face")
    save_project(project.with_stroke(off), bad)
    rc = main(["build", str(bad), "-o", str(tmp_path / "out2"), "--formats", "hair",
               "--guides", "30", "--strands", "300", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and "parting stroke 1 (id face, top view) leaves the scalp" in err, err
    assert not (tmp_path / "out2" / "hair.hair").exists()


def test_a_parting_in_a_tied_style_keeps_its_line_of_scalp():
    """A centre parting with a ponytail (issue 16 items 2 and 4 together): the render strands of
    the tied style keep out of the parting's strip too."""
    project = load_project(SAMPLES / "photo_bob_synthetic.project.json").with_settings(
        guides=60, strands=2000)
    tie = Stroke("tie", [[-0.113, 0.068]], id="t1", params={"radius_m": 0.015})
    tail = Stroke("strand", [[-0.113, 0.068], [-0.12, 0.0], [-0.125, -0.08], [-0.12, -0.15]],
                  id="tail", params={"tie_id": "t1"})
    part = Stroke("parting", [[0.0, -0.07], [0.0, -0.03], [0.0, 0.01], [0.0, 0.04]], view="top",
                  id="pa")
    hs = build_hairstyle(project.with_stroke(tie).with_stroke(tail).with_stroke(part))
    assert hs.updo is not None and len(hs.strands_m) == 2000
    line = parting_lines(hs.head, hs.scalp, [part]).lines[0]
    dist, _, _ = _across(line, hs.strands_m[:, 0])
    assert dist.min() >= line.gap_m - 2e-4
