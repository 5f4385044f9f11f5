"""The ponytail's tie region against the exact mask of a synthetic side view (issue 12): the
tied hair over the back of the head and the gap between the nape's hair and the tail.

The bundled photo_ponytail_synthetic (a CC0 MakeHuman ponytail rendered by a software rasteriser,
with its exact hair mask) is built as traced, without ``fit``, and rendered from its registered
camera as the report renders it (coverage-true).  Its tied hair, combed tight to the tie, lies in
a thin layer over the back of the head and leaves the scalp where the tie gathers it; below the
tie the photo shows the background between the nape's hair and the tail's front edge.
"""

from pathlib import Path

import cv2
import numpy as np
import pytest

from photohair.photo.headmask import head_silhouette_px
from photohair.style import build_hairstyle
from photohair.style.ponytail import place_tie
from photohair.validate.compare import render_for_photo
from photohair.validate.photo_project import load_photo_context

SAMPLES = Path(__file__).resolve().parents[2] / "photohair" / "samples"


@pytest.fixture(scope="module")
def tie_region():
    truth = cv2.imread(str(SAMPLES / "photos" / "synthetic_ponytail01_side_hairmask.png"), 0) > 127
    ctx = load_photo_context(SAMPLES / "photo_ponytail_synthetic.project.json", mask=truth)
    hs = build_hairstyle(ctx.project, head=ctx.head)
    w, h = ctx.size
    render = render_for_photo(hs, ctx.head, ctx.registration, w, h).hair_mask
    head = head_silhouette_px(ctx.head, ctx.registration, truth.shape)
    tie = place_tie(ctx.project.ties[0], ctx.head)
    reg = ctx.registration
    tie_px = reg.to_pixels(tie.center_m[None, [2, 1]])[0]
    c = ctx.head.mesh.bounds.mean(axis=0)
    centre_px = reg.to_pixels(np.array([[c[2], c[1]]]))[0]
    return truth, render, head, tie_px, centre_px


def _extent(mask, centre_px, angle_deg):
    """Distance (px) from ``centre_px`` to the last mask pixel along the ray at ``angle_deg``
    (0: toward the back of the head, which is to the right; 90: up)."""
    a = np.deg2rad(angle_deg)
    t = np.arange(0.0, 300.0, 0.5)
    q = np.round(centre_px[None] + t[:, None] * np.array([np.cos(a), -np.sin(a)])).astype(int)
    ok = (q[:, 0] >= 0) & (q[:, 0] < mask.shape[1]) & (q[:, 1] >= 0) & (q[:, 1] < mask.shape[0])
    hit = np.zeros(len(t), bool)
    hit[ok] = mask[q[ok, 1], q[ok, 0]]
    return float(t[np.nonzero(hit)[0].max()])


def _gap_top(hair, head, tie_px, rows=80):
    """Highest row below the tie where, going back from the head's silhouette, the hair gives way
    to the background and then to hair again: the top of the gap between the nape's hair and
    the tail."""
    cx, cy = int(round(tie_px[0])), int(round(tie_px[1]))
    for y in range(cy, cy + rows):
        x0 = int(np.nonzero(head[y])[0].max())
        run = hair[y, x0 + 1:cx + 40]
        h = np.nonzero(run)[0]
        if len(h) and (~run[h[0]:]).any():
            bg = h[0] + int(np.nonzero(~run[h[0]:])[0][0])
            if run[bg:].any():
                return y
    return None


def test_tied_hair_over_the_back_of_the_head_lies_on_the_photos_outline(tie_region):
    truth, render, head, tie_px, centre_px = tie_region
    tie_angle = np.rad2deg(np.arctan2(centre_px[1] - tie_px[1], tie_px[0] - centre_px[0]))
    assert 20.0 < tie_angle < 35.0  # the tie, at the back of the head
    # from just above the tie to the crown the render's outline stands at most 3 px (2.4 mm)
    # beyond the photo's, 1.5 px on average (a guide pulled taut to the tie's centre bridged to
    # it from 4-5 cm away, 17 px above the photo's hair; the strands capped at the thickest
    # layer + 2 mm stood 2-4 px above it between the crown and the tie), and never 3 px short
    excess = np.array([_extent(render, centre_px, a) - _extent(truth, centre_px, a)
                       for a in np.arange(tie_angle + 12.0, 90.0, 2.5)])
    assert excess.max() <= 3.0, excess
    assert np.abs(excess).mean() <= 1.5, excess
    assert excess.min() >= -3.0, excess


def test_gap_between_the_nape_hair_and_the_tail_starts_where_the_photos_does(tie_region):
    truth, render, head, tie_px, _ = tie_region
    photo_top = _gap_top(truth, head, tie_px)
    assert photo_top is not None and 20 <= photo_top - tie_px[1] <= 40  # the sample's gap
    render_top = _gap_top(render, head, tie_px)
    # the tied nape hair lies in its own thin layer up to the tie's stalk (it bridged the
    # back of the neck to the tie's centre, filling the gap's top 27 px down); the render's gap
    # now reaches 5-9 px higher than the photo's (the fillet under the stalk holds little hair)
    assert render_top is not None and abs(render_top - photo_top) <= 10, (render_top, photo_top)
