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
