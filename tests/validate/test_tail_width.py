"""The tail's width measured on a photo's hair mask (issue 12): a synthetic photo of a tail of
known width, traced with strokes inside it, off its middle."""

from types import SimpleNamespace

import numpy as np
import pytest

from photohair.photo.registration import Registration
from photohair.validate.tail_width import MIN_WIDTH_M, PROFILE_SAMPLES, photo_tail_edges, photo_tail_widths

REG = Registration(1000.0, 0.1, (180.0, 80.0), mirror=True)  # 1 px = 1 mm
TIE = np.array([-0.10, 0.05])
AXIS = np.array([-0.2, -1.0]) / np.hypot(0.2, 1.0)
ACROSS = np.array([-AXIS[1], AXIS[0]])
LENGTH_M = 0.25


def _true_width(u):
    """The photo's tail (m): 30 mm below the tie, 70 mm in the middle, ending at 90 % of the
    drawn length."""
    return np.where(u <= 0.9, 0.03 + 0.04 * np.sin(np.pi * np.clip(u, 0, 1)), 0.0)


def _photo():
    """(hair mask, head silhouette) 420 x 420: the tail, centred 5 mm behind the drawn axis,
    and a head whose hair (4 mm thick) meets the tail's front just below the tie."""
    ys, xs = np.mgrid[0:420, 0:420]
    uv = REG.to_side_view(np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5], axis=1) - 0.5)
    rel = uv - TIE
    a, c = rel @ AXIS, rel @ ACROSS + 0.005
    u = a / LENGTH_M
    tail = (u >= 0) & (np.abs(c) <= 0.5 * _true_width(u))
    centre = TIE + np.array([0.05, 0.0])
    r = np.linalg.norm(uv - centre, axis=1)
    head = r <= 0.05
    hair = tail | (r <= 0.054)
    return hair.reshape(xs.shape), head.reshape(xs.shape)


def _project(offsets):
    u = np.linspace(0.0, 1.0, 10)
    strokes = [SimpleNamespace(kind="strand", id=f"t{k}", params={"tie_id": "tie1"},
                               points=TIE + LENGTH_M * u[:, None] * AXIS + f * ACROSS)
               for k, f in enumerate(offsets)]
    tie = SimpleNamespace(kind="tie", id="tie1", view="side", params={"radius_m": 0.012},
                          points=TIE[None])
    return SimpleNamespace(strand_strokes=strokes, ties=[tie])


def test_tail_width_is_measured_across_the_drawn_axis():
    hair, head = _photo()
    # the user drew the tail narrower than the photo shows it (strokes 8 mm either side)
    out = photo_tail_widths(_project((0.008, 0.0, -0.008)), hair, REG, head)
    w = out["tie1"]
    u = np.linspace(0.0, 1.0, PROFILE_SAMPLES)
    assert w.shape == (PROFILE_SAMPLES,)
    body = (u >= 0.25) & (u <= 0.85)  # clear of the head's hair and of the tip
    np.testing.assert_allclose(w[body], _true_width(u[body]), atol=0.0015)
    # where the tail's hair runs into the head's, its measured neighbours' width stands in,
    # not the head's hair (which would add centimetres)
    top = u < 0.25
    assert np.all(w[top] < _true_width(np.array([0.25]))[0] + 0.0015)
    assert np.all(w[top] >= 0.029)
    # beyond the photo's tail's end: a point
    np.testing.assert_allclose(w[u > 0.93], MIN_WIDTH_M)


def test_no_measurement_without_a_tail_in_the_photo():
    hair, head = _photo()
    assert photo_tail_widths(_project((0.008, -0.008)), np.zeros_like(hair), REG, head) == {}
    # a project without tail strokes has nothing to measure
    p = _project((0.0,))
    p.strand_strokes[0].params = {"tie_id": None}
    assert photo_tail_widths(p, hair, REG, head) == {}


def test_tail_lever_moves_the_tail_width_toward_the_photo():
    """The fit's lever on the bundled ponytail photo sample: x = 0 keeps the project's tail,
    x = 1 gives it the photo's width (less one comparison strand), x = 0.5 half way."""
    from pathlib import Path

    from photohair.validate.photo_project import load_photo_context
    from photohair.validate.tail_width import TailLever, project_tail_widths

    sample = Path(__file__).resolve().parents[2] / "samples" / "photo_ponytail_synthetic.project.json"
    ctx = load_photo_context(sample)
    lever = TailLever(ctx, ctx.project.settings.strands)
    assert lever.ties == ("tie1",)
    assert 0.001 < lever.inset_m < 0.004  # 3000 strands standing for 100,000 fibres of 60 um
    own = project_tail_widths(ctx.project)["tie1"]
    assert lever.apply(ctx.project, {"tie1": 0.0}) is ctx.project
    full = lever.apply(ctx.project, {"tie1": 1.0})
    photo = photo_tail_widths(ctx.project, ctx.mask, ctx.registration, lever.head_px)["tie1"]
    w1 = np.asarray(next(t for t in full.ties if t.id == "tie1").params["tail_width_m"])
    np.testing.assert_allclose(w1, np.maximum(photo - lever.inset_m, MIN_WIDTH_M))
    half = lever.apply(ctx.project, {"tie1": 0.5})
    w5 = np.asarray(next(t for t in half.ties if t.id == "tie1").params["tail_width_m"])
    np.testing.assert_allclose(w5, 0.5 * (own + w1))
    # the photo's tail (exact mask: 45-96 px at 1258 px/m) is wider than the tie's disc
    assert 0.03 < w1.max() < 0.09 and w1.max() > 2 * 0.012
    # and its middle: the tail strokes move there (not at the tie)
    before = photo_tail_edges(ctx.project, ctx.mask, ctx.registration, lever.head_px)["tie1"]
    after = photo_tail_edges(full, ctx.mask, ctx.registration, lever.head_px)["tie1"]
    off0, off1 = (0.5 * np.abs(e[:, 1] - e[:, 0]) for e in (before, after))
    body = slice(3, 13)
    # the trace's middle is off the photo's by 2-4 px over most of the tail; after: within a
    # fraction of a pixel but where the photo's front edge is wisps (two places of 16)
    assert np.median(off0[body]) > 0.0015
    assert np.median(off1[body]) < 0.0005
    for st in (s for s in ctx.project.strand_strokes if s.params.get("tie_id") == "tie1"):
        moved = next(s for s in full.strand_strokes if s.id == st.id)
        np.testing.assert_allclose(moved.points[0], st.points[0], atol=1e-4)  # at the tie


@pytest.mark.slow
def test_fit_gives_the_ponytail_the_photos_tail(tmp_path):
    """``fit`` on the bundled ponytail photo sample: its first steps move the tail to the outline
    the photo shows (measured, not searched), and the fitted project scores better against the
    photo's exact mask than the traced one (boundary F at 2 px: the tail's edges)."""
    from pathlib import Path

    import cv2

    from photohair.io import load_project
    from photohair.validate.fit import fit_project, write_fit
    from photohair.validate.metrics import boundary_f_score
    from photohair.validate.compare import render_for_photo
    from photohair.validate.photo_project import load_photo_context
    from photohair.style import build_hairstyle

    samples = Path(__file__).resolve().parents[2] / "samples"
    for sub in ("heads", "photos"):
        (tmp_path / sub).symlink_to(samples / sub)
    src = tmp_path / "ponytail.project.json"
    src.write_text((samples / "photo_ponytail_synthetic.project.json").read_text())
    res = fit_project(src, max_evaluations=4, budget_s=1e6)  # the hairline, the tail, then the outline
    assert res.parameters.get("tail:tie1_step") == 1.0
    out = tmp_path / "fitted.project.json"
    write_fit(res, src, out, source_path=src)
    fitted = load_project(out)
    tie = next(t for t in fitted.ties if t.id == "tie1")
    assert tie.params["tail_width_m"] is not None
    truth = cv2.imread(str(samples / "photos" / "synthetic_ponytail01_side_hairmask.png"), 0) > 127

    def f_score(path):
        ctx = load_photo_context(path, mask=truth)
        hs = build_hairstyle(ctx.project, head=ctx.head)
        w, h = ctx.size
        r = render_for_photo(hs, ctx.head, ctx.registration, w, h, colour=ctx.colour)
        return boundary_f_score(r.hair_mask, truth, tolerance_px=2.0).f_score

    assert f_score(out) > f_score(src) + 0.05
