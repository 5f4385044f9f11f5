"""The controller on the real library (photohair.head, photohair.style): strokes in, strands out."""

import numpy as np
import pytest

from photohair.app.controller import Controller
from photohair.app.files import DEFAULT_HEAD_MESH
from photohair.app.state import AppState
from photohair.io import Project

from .conftest import HAIRLINE, strand_stroke


@pytest.fixture
def real(config, clock):
    c = Controller(AppState(project=Project(DEFAULT_HEAD_MESH).with_settings(guides=12,
                                                                            strands=60)),
                   config_folder=config, clock=clock, synchronous=True)
    yield c
    c.shutdown()


def test_stroke_gives_a_strand_rooted_on_the_scalp(real):
    c = real
    c.set_mode("hairline")
    c.add_stroke(HAIRLINE)
    assert c.state.scalp is not None
    c.set_mode("strand")
    stroke = strand_stroke((-0.02, 0.118), 0.25, 60)
    sid = c.add_stroke(stroke)
    assert not c.state.errors, c.state.errors
    ex = c.state.examples[sid]
    head = c.head()
    root = ex.points_m[0]
    # the root is on the head (distance field ~ 0), under the drawn root in the side view
    assert abs(float(head.distance_field.sample(root[None])[0])) < 0.004
    np.testing.assert_allclose(root[[2, 1]], stroke[0], atol=0.01)
    assert root[0] < 0                          # on the viewer's (-X) side of the head
    arc = np.linalg.norm(np.diff(ex.points_m, axis=0), axis=1).sum()
    assert arc == pytest.approx(ex.params.length_m, rel=0.05)
    # the drawn length, a little more where the shape model lays the strand over the head
    assert 0.9 < ex.params.length_m / (np.hypot(0.3, 1.0) * 0.25) < 1.3
    # a curvature override re-solves from the same root
    c.set_override("curvature_per_m", 60.0)
    ex2 = c.state.examples[sid]
    assert ex2.params.curvature_per_m == 60.0 and ex2.inferred.curvature_per_m == \
        ex.params.curvature_per_m
    np.testing.assert_allclose(ex2.points_m[0], root, atol=1e-9)
    assert not np.allclose(ex2.points_m[-1], ex.points_m[-1], atol=1e-3)


def test_full_update_on_the_real_library(real, tmp_path):
    c = real
    c.set_mode("hairline")
    c.add_stroke(HAIRLINE)
    c.set_mode("strand")
    c.add_stroke(strand_stroke((-0.02, 0.118), 0.25, 60))
    c.add_stroke(strand_stroke((0.045, 0.10), 0.2, 40))
    assert c.update_all()
    assert not c.state.errors, c.state.errors
    hs = c.state.hairstyle
    assert c.state.hairstyle_current and hs.guides_m.shape[0] == 12
    assert len(hs.strands_m) == 60
    paths = c.export(tmp_path / "hair.ply")
    assert paths and all(p.exists() for p in map(__import__("pathlib").Path, paths))
    # exported in the head mesh file's own frame, like photohair build (issue 13)
    from plyfile import PlyData
    v = PlyData.read(str(paths[0]))["vertex"].data
    got = np.stack([v["x"], v["y"], v["z"]], 1)
    np.testing.assert_allclose(got, hs.strands_m.reshape(-1, 3) - hs.head.translation_m,
                               atol=1e-6)
    assert "red" in v.dtype.names


def test_the_project_strand_model_reaches_the_example_preview(config, clock):
    c = Controller(AppState(project=Project(DEFAULT_HEAD_MESH).with_settings(
        guides=12, strands=60, strand_model="shape")), config_folder=config, clock=clock,
        synchronous=True)
    try:
        c.set_mode("hairline")
        c.add_stroke(HAIRLINE)
        c.set_mode("strand")
        sid = c.add_stroke(strand_stroke((-0.02, 0.118), 0.25, 60))
        assert not c.state.errors, c.state.errors
        ex = c.state.examples[sid]
        # the shape model's preview, with the numbers the parameter panel shows
        assert ex.report["strand_model"] == "shape"
        assert ex.params.rest_curvature is not None
        for key in ("shape_error", "stiffness_factor", "parametric_residual"):
            assert ex.report[key] is not None, key
    finally:
        c.shutdown()


def test_full_update_reuses_the_examples_an_edit_did_not_touch(real, monkeypatch):
    """A slider or a cut stroke does not infer the examples again; a changed stroke is
    inferred again; the same inputs are never inferred twice; and a build from remembered
    inferences is the fresh build."""
    import photohair.sketch
    from photohair.sketch.memo import InferenceMemo
    from photohair.style import build_hairstyle

    original = photohair.sketch.infer_strand
    key = InferenceMemo(original).key
    inferred, seen = [], set()  # each inference's stroke start; every input set inferred

    def recording(points, plan=None, **kw):
        k = key(points, **kw)
        assert k not in seen, "the same inputs were inferred twice"
        seen.add(k)
        inferred.append(tuple(np.round(np.asarray(points)[0], 6)))
        return original(points, plan=plan, **kw)

    monkeypatch.setattr(photohair.sketch, "infer_strand", recording)
    c = real
    c.set_mode("hairline")
    c.add_stroke(HAIRLINE)
    c.set_mode("strand")
    a, b = (-0.02, 0.118), (0.045, 0.10)
    sa = c.add_stroke(strand_stroke(a, 0.25, 60))
    sb = c.add_stroke(strand_stroke(b, 0.2, 40))
    assert c.update_all() and not c.state.errors, c.state.errors
    assert {a, b} <= set(inferred)
    first = len(inferred)
    c.set_override("curvature_per_m", 40.0, sa)   # a slider
    assert c.update_all() and not c.state.errors, c.state.errors
    c.set_mode("cut")                              # a cut line across the long strand
    c.add_stroke(np.array([[-0.12, -0.04], [0.0, -0.06]]))
    assert c.update_all() and not c.state.errors, c.state.errors
    assert len(inferred) == first, inferred[first:]
    # the remembered inferences build what a fresh build does
    fresh = build_hairstyle(c.state.project, head=c.head(), overrides=c.state.overrides,
                            infer=original)
    assert c.state.hairstyle_current
    np.testing.assert_array_equal(c.state.hairstyle.guides_m, fresh.guides_m)
    np.testing.assert_array_equal(c.state.hairstyle.strands_m, fresh.strands_m)
    # a changed stroke is inferred again (an unchanged one only where its inputs changed:
    # the hull ramp follows the steepest clamp of all strokes)
    c.set_mode("strand")
    c.delete_example(sb)
    b2 = (0.045, 0.095)
    c.add_stroke(strand_stroke(b2, 0.2, 40, wiggle_m=0.01))
    assert c.update_all() and not c.state.errors, c.state.errors
    assert b2 in inferred[first:]


def test_the_worker_full_update_reuses_its_examples(real, monkeypatch):
    """The GUI's worker process (photohair.app.jobs.build_job) keeps the examples it
    inferred: a slider edit is built without inferring them again."""
    from photohair.app import jobs

    monkeypatch.setattr(jobs, "_MEMO", None)
    c = real
    c.set_mode("hairline")
    c.add_stroke(HAIRLINE)
    c.set_mode("strand")
    sid = c.add_stroke(strand_stroke((-0.02, 0.118), 0.25, 60))
    view = jobs.build_job(c.state.project, None, 1)
    misses = jobs._MEMO.misses
    assert misses >= 1 and jobs._MEMO.hits == 0
    slid = jobs.build_job(c.state.project, None, 2, {sid: {"curvature_per_m": 40.0}})
    assert jobs._MEMO.misses == misses and jobs._MEMO.hits >= 1
    assert not np.allclose(slid.guides_m, view.guides_m)  # the slider did act
