"""Coverage-true comparison renders (issue 12, item 4): the silhouette IoU of a photo render does
not depend on the number of render strands, because each strand is drawn as wide as the fibres
it stands for, and the scalp under the hair is hidden as a real head of hair hides it."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from photohair.io import load_project
from photohair.photo import Registration
from photohair.style import build_hairstyle
from photohair.photo.headmask import head_silhouette_px
from photohair.validate.compare import (MAX_COVERAGE_WIDTH_M, REAL_HEAD_FIBRES, coverage_widths_m,
                                        render_for_photo, scalp_cap_mesh)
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
    out["no cap"] = render_for_photo(hs, hs.head, reg, 512, 512, scalp_cap=False).hair_mask
    # where the scalp lies in the photo: its triangles projected (an independent rasterisation)
    out["scalp px"] = head_silhouette_px(scalp_cap_mesh(hs.head.mesh, hs.scalp), reg, (512, 512))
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


def test_the_scalp_under_the_hair_is_hidden(bob_renders):
    """Strands leaving the crown in every direction leave gaps a real head's 100,000 fibres do
    not: the comparison render draws the scalp as hair under them.  Every pixel well inside the
    scalp's projection is hair (without the cap some are the head's skin), and the cap adds
    hair nowhere else."""
    _, masks = bob_renders
    scalp = masks["scalp px"]
    inner = cv2.erode(scalp.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    with_cap, without = masks[6000, REAL_HEAD_FIBRES], masks["no cap"]
    assert inner.sum() > 20_000
    assert with_cap[inner].all()
    assert np.count_nonzero(~without[inner]) > 200  # measured: 630 skin pixels
    added = with_cap & ~without  # (one pixel of slack for the two rasterisers' edge rules)
    assert added.any() and not (added & ~cv2.dilate(scalp.astype(np.uint8), np.ones((3, 3), np.uint8))).any()
