"""Lines proposed from the photo (issue 12, item 1): on the synthetic bob with its exact hair mask,
the proposed volume stroke follows the hair's outline above the scalp, the proposed cut strokes
follow its outline, the user's strokes stay, and the hair built with the proposals matches the
photo better and stays inside its outline."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from photohair.io import load_project
from photohair.validate.compare import render_for_photo
from photohair.validate.metrics import silhouette_iou
from photohair.validate.photo_project import load_photo_context, propose_project

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _dist_to_outline(mask):
    u8 = mask.astype(np.uint8)
    edge = u8 - cv2.erode(u8, np.ones((3, 3), np.uint8))
    return cv2.distanceTransform((edge == 0).astype(np.uint8), cv2.DIST_L2, 5)


@pytest.fixture(scope="module")
def bob():
    project = load_project(SAMPLES / "photo_bob_synthetic.project.json").with_settings(guides=50, strands=1500)
    truth = cv2.imread(str(SAMPLES / "photos" / "synthetic_bob01_side_hairmask.png"), 0) > 127
    ctx = load_photo_context(project, mask=truth)
    new, proposal = propose_project(project, context=ctx)
    return project, truth, ctx, new, proposal


def test_proposed_strokes_follow_the_photo_outline(bob):
    project, truth, ctx, new, proposal = bob
    d = _dist_to_outline(truth)
    reg = ctx.registration
    vol = reg.to_pixels(proposal.volume_uv)
    ix = np.clip(np.round(vol).astype(int), 0, 511)
    assert np.median(d[ix[:, 1], ix[:, 0]]) < 2.5
    # the volume stroke is outside the head (the builder accepts it) and runs front to back
    assert proposal.volume_uv[0, 0] > proposal.volume_uv[-1, 0]
    assert proposal.cuts_uv, "the bob's lower edge gives a cut stroke"
    for c in proposal.cuts_uv:
        px = reg.to_pixels(c)[2:-2]  # the extended ends leave the outline on purpose
        ix = np.clip(np.round(px).astype(int), 0, 511)
        assert np.median(d[ix[:, 1], ix[:, 0]]) < 3.0
    # ordinary strokes with ids the user can tell apart; the user's strokes are all still there
    ids = {s.id for s in new.strokes}
    assert {s.id for s in project.strokes if s.kind != "volume"} <= ids
    assert all(s.id.startswith("proposed-") for s in new.cut_strokes)
    assert new.face_sphere is not None  # from the landmarks: the project had none


def test_proposals_bring_the_render_closer_to_the_photo(bob):
    from photohair.style import build_hairstyle

    project, truth, ctx, new, _ = bob
    ious = []
    for p in (project, new):
        hs = build_hairstyle(p, head=ctx.head)
        r = render_for_photo(hs, ctx.head, ctx.registration, 512, 512)
        ious.append(silhouette_iou(r.hair_mask, truth))
    assert ious[1] > ious[0] + 0.1, ious
    # the cut strokes along the outline hold: hardly any hair beyond it (the cut lies
    # CUT_OUTSIDE_PX out; a coverage-true ribbon reaches half its width past its centreline)
    from photohair.photo.propose import CUT_OUTSIDE_PX
    from photohair.validate.compare import coverage_widths_m

    half_px = 0.5 * float(coverage_widths_m(new.settings.strand_width_m, len(hs.strands_m))) \
        * ctx.registration.scale_px_per_m
    k = 2 * int(np.ceil(CUT_OUTSIDE_PX + half_px)) + 1
    grown = cv2.dilate(truth.astype(np.uint8), np.ones((k, k), np.uint8)) > 0
    assert (r.hair_mask & ~grown).sum() < 0.01 * truth.sum()


def test_reproposing_replaces_the_earlier_proposals(bob):
    project, truth, ctx, new, proposal = bob
    from photohair.photo.propose import apply_proposal

    again = apply_proposal(new, proposal)
    assert len(again.cut_strokes) == len(new.cut_strokes)
    assert sum(s.kind == "volume" for s in again.strokes) == 1


def test_hairline_proposed_where_the_photo_shows_one():
    """short01 shows its hairline (forehead, temple, around the ear): without a traced hairline,
    propose gives one that makes a scalp; on the bob (hair over the cheek) it proposes none and
    says why."""
    import json

    from photohair.head import default_head, scalp_from_hairline
    from photohair.photo import Registration
    from photohair.photo.propose import propose_strokes

    views = Path(__file__).resolve().parents[1] / "data" / "synthetic_side_views"
    meta = json.loads((views / "short01_side_meta.json").read_text())
    a, b = meta["world_min"]
    p, res = meta["pixels_per_metre"], meta["res"]
    ty, tz = -0.719265, -0.064455  # the bundled head's centring (samples/heads/makehuman/landmarks.json)
    reg = Registration(p, 0.0, (-p * (a - tz) - 0.5, res - 0.5 - (-ty - b) * p), True)
    mask = cv2.imread(str(views / "short01_side_hairmask.png"), 0) > 127
    head = default_head()
    prop = propose_strokes(mask, head, reg, has_hairline=False)
    assert prop.hairline_uv is not None, prop.notes
    scalp = scalp_from_hairline(head, prop.hairline_uv)
    assert scalp.interior_area_m2 > 0.01
    # the proposed hairline lies on the photo's hair/skin boundary
    d = _dist_to_outline(mask)
    ix = np.clip(np.round(reg.to_pixels(prop.hairline_uv)).astype(int), 0, 511)
    assert np.median(d[ix[:, 1], ix[:, 0]]) < 2.5
    bob_mask = cv2.imread(str(SAMPLES / "photos" / "synthetic_bob01_side_hairmask.png"), 0) > 127
    bob = load_project(SAMPLES / "photo_bob_synthetic.project.json")
    from photohair.photo import Registration as R
    none = propose_strokes(bob_mask, head, R.from_dict(bob.photo.registration), has_hairline=False)
    assert none.hairline_uv is None and any("no hairline" in n for n in none.notes)
