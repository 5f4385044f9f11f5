"""The hair mask propose and fit see (seeded by the user's strand strokes, issue 12) against the
exact masks of the bundled synthetic photo projects: what the fit optimises must be the photo's
hair, or a better fit scores worse."""

from pathlib import Path

import cv2
import pytest

from photohair.validate.metrics import silhouette_iou
from photohair.validate.photo_project import load_photo_context

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


@pytest.mark.parametrize("project, exact", [
    ("photo_bob_synthetic.project.json", "photos/synthetic_bob01_side_hairmask.png"),
    ("photo_ponytail_synthetic.project.json", "photos/synthetic_ponytail01_side_hairmask.png"),
])
def test_the_stroke_seeded_mask_is_the_exact_one(project, exact):
    # the bob's back stroke runs past the hair onto the background, and the ponytail's tail
    # strokes pass the background between the nape and the tail: seeded as sure hair, those
    # pixels made the mask 4,300 / 7,800 px too large (IoU 0.960 / 0.881 against the exact
    # mask); only hair-coloured stroke pixels are sure hair now
    ctx = load_photo_context(SAMPLES / project)
    truth = cv2.imread(str(SAMPLES / exact), cv2.IMREAD_GRAYSCALE) > 127
    assert silhouette_iou(truth, ctx.mask) > 0.98
    assert (ctx.mask & ~truth).sum() < 0.015 * truth.sum()  # (was 4 % and 13 %)
