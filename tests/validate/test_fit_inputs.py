"""What propose and fit see (issue 12): the hair mask seeded by the user's strand strokes, against
the exact masks of the bundled synthetic photo projects, and the hair the fit builds, against the
project's own build: what the fit optimises must be the photo's hair and the project's hair, or a
better fit scores worse."""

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


def test_the_fit_scores_the_hair_the_project_builds():
    # the fit's evaluations build the project at its own settings: the ponytail's tail is the
    # guides gathered at its tie, and at 50 of its 100 guides it was thinner (IoU 0.847 against
    # 0.872 at the project's settings), so a fit there lowered the project's IoU; and 1,000
    # render strands (capped ribbons) scored boundary F 0.1 lower than the project's 3,000
    from photohair.style import build_hairstyle
    from photohair.validate.compare import render_for_photo
    from photohair.validate.fit import evaluate

    ctx = load_photo_context(SAMPLES / "photo_ponytail_synthetic.project.json")
    seen = evaluate(ctx.project, context=ctx)["silhouette_iou"]
    w, h = ctx.size
    hs = build_hairstyle(ctx.project, head=ctx.head)  # the project's settings: 100 guides, 3000 strands
    r = render_for_photo(hs, ctx.head, ctx.registration, w, h, colour=ctx.colour)
    assert seen == pytest.approx(silhouette_iou(ctx.mask, r.hair_mask), abs=0.01)
