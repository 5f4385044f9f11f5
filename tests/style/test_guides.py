"""Guides on the head hold the examples' shapes (issue 11, item 5), in both strand models.

Independent references: a guide rooted where an example is rooted must look like that example
(the example is solved by the sketch inference, the guide by the build's blending and its own
solve); guides between a combed-back fringe and a hanging strand must comb back by an amount
between the two (measured on the polylines); the sliders must move the guides the way they move
a strand (curl: curlier; stiffness: sags less; length: longer).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from photohair.head.body import BodyPose
from photohair.io import Project, Stroke, load_project
from photohair.sketch.lift import chamfer_over_length, curliness_by_quarter
from photohair.style import build_hairstyle, hairstyle, locate_root
from photohair.style.hairstyle import load_project_head, project_scalp

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _length(p):
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _at_arc(p, n):
    """n points of polyline p evenly spaced by arc length."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, p[:, a]) for a in range(3)], axis=1)


def _with_guides_at_example_roots(monkeypatch, project):
    """Make the build's first guides sit exactly at the examples' roots (same position,
    normal and face as the example's), the other guides where the build spreads them."""
    head = load_project_head(project)
    scalp = project_scalp(head, project.hairline.points)
    at = [locate_root(head, scalp, st.points) for st in project.strand_strokes]
    real = hairstyle.spread_roots

    def spread(*args, **kwargs):
        roots = real(*args, **kwargs)
        pos, nor, fac = (roots.positions_m.copy(), roots.normals.copy(), roots.face_ids.copy())
        for k, (root, normal, face) in enumerate(at):
            pos[k], nor[k], fac[k] = root, normal, face
        return dataclasses.replace(roots, positions_m=pos, normals=nor, face_ids=fac)

    monkeypatch.setattr(hairstyle, "spread_roots", spread)


@pytest.mark.parametrize("model", ["shape", "paper"])
def test_a_guide_rooted_at_an_example_root_reproduces_that_example(monkeypatch, model):
    # no volume stroke: its cut would shorten the guides and not the examples; no body under
    # the head: a guide drapes over it where an example is drawn through it, and the example
    # is shown as drawn (its drawn shape is what the guide at its root holds without the body)
    full = load_project(SAMPLES / "long_wavy.project.json")
    project = Project(full.head_mesh, settings=full.settings, strokes=tuple(
        st for st in full.strokes if st.kind != "volume"), body=BodyPose(enabled=False)).with_settings(
        guides=40, strands=50, strand_model=model)
    _with_guides_at_example_roots(monkeypatch, project)
    hs = build_hairstyle(project)
    for k, ex in enumerate(hs.examples):
        guide, shown = hs.guides_m[k], ex.points_m
        np.testing.assert_allclose(guide[0], ex.root_m, atol=1e-9)
        L = ex.params.length_m
        assert hs.guide_params[k].length_m == pytest.approx(L, rel=1e-9)
        assert _length(guide) == pytest.approx(_length(shown), rel=0.03), ex.stroke_id
        # the same strand: in the side view (what was drawn) and in 3-D (the depth the side
        # view hides: mean distance at the same arc length)
        side = chamfer_over_length(guide[:, [2, 1]], shown[:, [2, 1]], L)
        depth = np.mean(np.linalg.norm(_at_arc(guide, 65) - _at_arc(shown, 65), axis=1)) / L
        assert side < 0.01 and depth < 0.02, (ex.stroke_id, side, depth)


def _comb_project():
    """The bundled head and hairline with two examples: a fringe combed back over the crown
    (root at the front of the scalp) and a strand hanging straight down (root at the back)."""
    base = load_project(SAMPLES / "long_wavy.project.json")
    head = load_project_head(base)
    v = head.mesh.vertices
    us = np.linspace(0.06, -0.095, 120)
    top = np.array([v[np.abs(v[:, 2] - u) < 0.006, 1].max() for u in us])  # the silhouette
    top = np.polyval(np.polyfit(us, top, 4), us)  # as smooth as a hand draws it
    comb = np.column_stack([us, top + 0.004])
    comb[:6, 1] = top[:6] - np.linspace(0.006, 0.0, 6)  # the root on the scalp
    back_root = np.array([-0.085, 0.045])
    hang = back_root + np.column_stack([-0.01 * np.linspace(0, 1, 80) ** 2,
                                        -0.2 * np.linspace(0, 1, 80)])
    p = Project(base.head_mesh, settings=base.settings).with_stroke(base.hairline)
    p = p.with_stroke(Stroke("strand", comb)).with_stroke(Stroke("strand", hang))
    return p.with_settings(guides=80, strands=50, strand_model="shape", root_tilt_deg=0.0)


def test_guides_between_a_combed_back_fringe_and_a_hanging_strand_comb_back_partly():
    project = _comb_project()
    hs = build_hairstyle(project)
    comb, hang = hs.examples
    a, b = comb.root_uv, hang.root_uv
    ab = b - a

    def back(p):  # side-view angle of the root-to-tip chord: 0 hanging down, 90 degrees back
        d = p[-1] - p[0]
        return float(np.degrees(np.arctan2(-d[2], -d[1])))

    def t_of(root):  # position between the examples: 0 at the fringe, 1 at the hanging one
        return float(np.clip((root[[2, 1]] - a) @ ab / (ab @ ab), 0.0, 1.0))

    b_comb, b_hang = back(comb.points_m), back(hang.points_m)
    assert b_comb > b_hang + 45.0, (b_comb, b_hang)  # the two examples differ as drawn
    t = np.array([t_of(r) for r in hs.roots.positions_m])
    reach = np.array([back(g) for g in hs.guides_m])
    mid = (t > 0.3) & (t < 0.7)
    assert mid.sum() >= 5
    # guides half way comb back, less than the fringe and more than the hanging strand
    assert b_hang + 0.1 * (b_comb - b_hang) < np.median(reach[mid]) < b_comb - 0.1 * (
        b_comb - b_hang), (np.median(reach[mid]), b_comb, b_hang)
    # and the nearer the fringe, the further back (rank correlation over all guides)
    rank = lambda x: np.argsort(np.argsort(x))  # noqa: E731
    rho = np.corrcoef(rank(t), rank(reach))[0, 1]
    assert rho < -0.5, rho


@pytest.mark.parametrize("model", ["shape", "paper"])
def test_sliders_act_on_the_guides(model):
    # without the body under the head: its shoulders and back hold long hair up, so softer
    # hair would sag less there (hair resting on the body: tests/head/test_body.py)
    project = load_project(SAMPLES / "long_wavy.project.json").with_settings(
        guides=30, strands=50, strand_model=model).with_body(BodyPose(enabled=False))
    base = build_hairstyle(project)
    wavy = [ex for ex in base.examples if ex.params.curvature_per_m > 0]
    assert wavy, "long_wavy has wavy examples"
    curl = {ex.stroke_id: {"curvature_per_m": 2.0 * ex.params.curvature_per_m}
            for ex in base.examples if ex.params.curvature_per_m > 0}
    curlier = build_hairstyle(project, overrides=curl)
    soft = {ex.stroke_id: {"young_modulus_pa": 0.2 * ex.params.young_modulus_pa}
            for ex in base.examples}
    softer = build_hairstyle(project, overrides=soft)
    longer_by = {ex.stroke_id: {"length_m": 1.2 * ex.params.length_m} for ex in base.examples}
    longer = build_hairstyle(project, overrides=longer_by)

    def curliness(hs):
        return np.median([curliness_by_quarter(g[:, [2, 1]]).mean() for g in hs.guides_m])

    # curl: twice the curl reads curlier on the guides' side views
    assert curliness(curlier) > 1.3 * curliness(base), (curliness(curlier), curliness(base))
    # on (almost) every guide, in 3-D: a guide on the side of the head or over the forehead
    # waves toward and away from the head (the head frame), which the side view sees edge-on
    each = [curliness_by_quarter(g1).mean() > curliness_by_quarter(g0).mean()
            for g0, g1 in zip(base.guides_m, curlier.guides_m)]
    assert np.mean(each) > 0.9, np.mean(each)
    # stiffness: softer hair sags: its guides' tips drop, and so does their mean height (the
    # paper model, 0.2x: tips 2.6 cm, mean 2.8 mm; it was 3.9 mm while three of the base's
    # guides escaped phantom saddles of the stability check to higher shapes)
    assert softer.guides_m[:, -1, 1].mean() < base.guides_m[:, -1, 1].mean() - 0.01
    assert softer.guides_m[..., 1].mean() < base.guides_m[..., 1].mean() - 0.002
    # length: 20 % longer examples, 20 % longer uncut guides
    uncut = ~(base.cut | longer.cut)
    ratio = (np.array([p.length_m for p in longer.guide_params])[uncut]
             / np.array([p.length_m for p in base.guide_params])[uncut])
    np.testing.assert_allclose(ratio, 1.2, rtol=1e-6)
