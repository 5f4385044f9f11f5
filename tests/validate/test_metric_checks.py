"""How the photo metrics were checked (issue 12, item 5): each metric measures what it says.

* Orientation agreement on synthetic strand images whose direction is known: two different
  sets of strands that follow the same flow agree within 5 deg; unrelated flows give about 45.
* Boundary F on the closed silhouette: a mask made of separate strands has the outline of the
  solid region it fills (F near 1), and the score falls when the outline moves by more than the
  tolerance.
"""

import cv2
import numpy as np
import pytest

from photohair.photo.orientation import orientation_field
from photohair.photo.synthetic import flow_strand_image
from photohair.validate.metrics import (boundary_f_score, closed_silhouette, orientation_agreement_deg,
                                        orientation_agreement_images)


def _flow(x, y):
    return 1.2 + 0.6 * np.sin(x / 60.0) + 0.3 * np.cos(y / 45.0)


_CELLS = np.random.default_rng(5).uniform(0, np.pi, (8, 8))


def _random_flow(x, y):
    return _CELLS[min(int(y // 32), 7), min(int(x // 32), 7)]


@pytest.fixture(scope="module")
def flows():
    a, truth = flow_strand_image(_flow, seed=1)
    b, _ = flow_strand_image(_flow, seed=2)
    c, _ = flow_strand_image(_random_flow, seed=3)
    m = np.zeros(a.shape, bool)
    m[8:-8, 8:-8] = True
    return a, b, c, truth, m


def test_orientation_field_matches_the_known_direction(flows):
    a, _, _, truth, m = flows
    f = orientation_field(a, method="structure_tensor", sigma_px=3.0)
    assert orientation_agreement_deg(f.angle_rad, truth, m) < 5.0


def test_orientation_agreement_same_flow_under_5_deg_unrelated_about_45(flows):
    a, b, c, _, m = flows
    assert orientation_agreement_images(a, m, a, m) == 0.0
    same = orientation_agreement_images(a, m, b, m)  # other strands, same directions
    assert same < 5.0
    unrelated = orientation_agreement_images(a, m, c, m)
    assert 38.0 < unrelated < 52.0


def _strand_mask(shape, blob, spacing=4, seed=0):
    """A mask of separate 2-px strands (gaps between them) filling ``blob``, plus 3 flyaways."""
    strands = np.zeros(shape, np.uint8)
    for x in range(0, shape[1], spacing):
        cv2.line(strands, (x, 0), (x + 20, shape[0]), 1, 2)
    m = (strands > 0) & blob
    rng = np.random.default_rng(seed)
    ys, xs = np.nonzero(blob)
    for _ in range(3):  # flyaways: single 1-px strands leaving the outline
        i = rng.integers(len(xs))
        cv2.line(strands, (int(xs[i]), int(ys[i])), (int(xs[i]) + 25, int(ys[i]) - 25), 2, 1)
    return m | (strands == 2)


def test_boundary_f_measures_the_outline_not_the_strands():
    shape = (200, 200)
    blob = np.zeros(shape, np.uint8)
    cv2.ellipse(blob, (100, 110), (60, 75), 0, 0, 360, 1, -1)
    blob = blob > 0
    render = _strand_mask(shape, blob)
    # the raw strand edges are not an outline: F near 0 against the solid region
    assert boundary_f_score(render, blob, closing_px=0).f_score < 0.3
    # the closed silhouette is the region's outline
    assert boundary_f_score(render, blob, tolerance_px=2).f_score > 0.9
    sil = closed_silhouette(render)
    assert abs(int(sil.sum()) - int(blob.sum())) < 0.03 * blob.sum()
    # moving the outline by more than the tolerance is seen
    fs = [boundary_f_score(np.roll(render, d, axis=1), blob, tolerance_px=2).f_score for d in (0, 1, 3, 6)]
    assert fs[0] >= fs[1] > fs[2] > fs[3]
    assert fs[1] > 0.85 and fs[3] < 0.5
