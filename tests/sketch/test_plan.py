"""plan_strand + infer_strand(plan=): the shape model's inference in two steps gives exactly
the one-step inference, at the stroke's own element count and at another."""

import numpy as np

from photohair.sketch import infer_strand, plan_strand
from photohair.strand import SphereObstacle

from .conftest import projected_helix


def _same(a, b):
    np.testing.assert_array_equal(a.points_m, b.points_m)
    np.testing.assert_array_equal(a.dense_points_m, b.dense_points_m)
    assert a.params == b.params
    assert a.report.elements == b.report.elements
    assert a.report.stable == b.report.stable and a.report.shape_error == b.report.shape_error


def test_two_steps_are_the_one_step_inference():
    v = np.linspace(0.0, 0.22, 160)
    wavy = np.c_[0.012 * np.sin(v / 0.22 * 5 * np.pi) - 0.1 * v, 0.1 - v]
    curl = projected_helix(0.01, 0.012, 9.0, n=300) + [0.0, 0.1]
    sphere = [SphereObstacle(np.array([0.0, 0.0, 0.03]), 0.05)]
    for stroke, obstacles in ((wavy, ()), (curl, sphere)):
        kw = dict(root_direction=np.array([0.0, -0.6, -0.8]), obstacles=obstacles)
        plan = plan_strand(stroke, **kw)
        own = infer_strand(stroke, **kw)
        assert plan.elements == own.report.elements
        _same(infer_strand(stroke, plan=plan, elements=plan.elements, **kw), own)
        finer = plan.elements + 7  # the common resolution of a finer example
        _same(infer_strand(stroke, plan=plan, elements=finer, **kw),
              infer_strand(stroke, elements=finer, **kw))
        assert len(infer_strand(stroke, plan=plan, elements=finer, **kw)
                   .params.rest_curvature) == finer
