"""Coverage-true comparison renders (issue 12, item 4): the silhouette IoU of a photo render does
not depend on the number of render strands, because each strand is drawn as wide as the fibres
it stands for."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from photohair.io import load_project
from photohair.photo import Registration
from photohair.style import build_hairstyle
from photohair.validate.compare import (MAX_COVERAGE_WIDTH_M, REAL_HEAD_FIBRES, coverage_widths_m,
                                        render_for_photo)
from photohair.validate.metrics import silhouette_iou

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def test_coverage_widths_keep_the_total_width_of_a_real_head():
    w = coverage_widths_m(6e-5, 3000)
    assert w * 3000 == pytest.approx(6e-5 * REAL_HEAD_FIBRES)
    assert coverage_widths_m(6e-5, 200_000) == pytest.approx(6e-5)  # never thinner than a fibre
    assert coverage_widths_m(6e-5, 10) == pytest.approx(MAX_COVERAGE_WIDTH_M)


@pytest.fixture(scope="module")
def bob_renders():
    project = load_project(SAMPLES / "photo_bob_synthetic.project.json").with_settings(guides=40)
    reg = Registration.from_dict(project.photo.registration)
    truth = cv2.imread(str(SAMPLES / "photos" / "synthetic_bob01_side_hairmask.png"), 0) > 127
    out = {}
    for n in (1500, 6000):
        hs = build_hairstyle(project.with_settings(strands=n))
        for fibres in (None, REAL_HEAD_FIBRES):
            r = render_for_photo(hs, hs.head, reg, 512, 512, fibres=fibres)
            out[n, fibres] = r.hair_mask
    return truth, out


def test_iou_does_not_depend_on_the_strand_count(bob_renders):
    truth, masks = bob_renders
    a = silhouette_iou(masks[1500, REAL_HEAD_FIBRES], truth)
    b = silhouette_iou(masks[6000, REAL_HEAD_FIBRES], truth)
    assert abs(a - b) < 0.015
    # the two renders cover the same pixels
    assert silhouette_iou(masks[1500, REAL_HEAD_FIBRES], masks[6000, REAL_HEAD_FIBRES]) > 0.9


def test_strands_at_their_own_width_are_see_through(bob_renders):
    """The failure the coverage fixes: drawn at the fibre width, fewer strands leave holes."""
    truth, masks = bob_renders
    thin = masks[1500, None].sum()
    assert thin < 0.7 * masks[1500, REAL_HEAD_FIBRES].sum()
    assert silhouette_iou(masks[6000, None], truth) - silhouette_iou(masks[1500, None], truth) > 0.05
