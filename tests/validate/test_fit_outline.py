"""The fit's local outline correction (issue 12, item 2; validate/fit_outline.py): cut strokes moved
point by point onto the photo's outline.

The "photo" here is a render of the bundled bob (without its volume stroke) with a known cut
(a slanted line across its lower hair), so that an exact answer exists; the user's cut is that line drawn 8 px lower with a
wave of 4.5 px (a 40 px period).  A global cut offset can take out the 8 px but not the wave
(|4.5 sin| > 2 px over two thirds of the edge), so only a point-by-point correction brings the
hair's lower edge within 2 px of the photo's along it.  The searches are bounded by a number of
evaluations, not by the clock."""

import hashlib
from pathlib import Path

import numpy as np
import pytest

from photohair.io import Stroke, load_project, save_project
from photohair.photo import Registration
from photohair.validate import fit_outline
from photohair.validate.metrics import closed_silhouette

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
SETTINGS = {"guides": 30, "strands": 400}
X0, X1 = 190.0, 490.0  # the cut's span (px): from the jaw to past the hair's back edge


def _true_cut_px(x):
    return np.column_stack([x, 360.0 + 0.1 * (x - X0)])


def _lower_edge(mask, xs):
    """Row (px) where the hair ends below the true cut's neighbourhood in each column: the last
    hair row going down from 20 px above the true cut (NaN where that row is no hair)."""
    sil = closed_silhouette(mask, fit_outline.CLOSING_PX)
    out = []
    for x in xs:
        y = int(_true_cut_px(np.array([float(x)]))[0, 1]) - 20
        if not sil[y, int(x)]:
            out.append(np.nan)
            continue
        below = np.nonzero(~sil[y:, int(x)])[0]
        out.append(y + below[0] - 1 if len(below) else np.nan)
    return np.array(out, np.float64)


@pytest.fixture(scope="module")
def wavy_cut(tmp_path_factory):
    """(user's project path, the photo's mask, registration): the user's cut 8 px low and wavy."""
    from photohair.style import build_hairstyle
    from photohair.validate.photo_project import load_photo_context
    from photohair.validate.compare import render_for_photo

    d = tmp_path_factory.mktemp("fit_outline")
    base = load_project(SAMPLES / "photo_bob_synthetic.project.json").with_settings(**SETTINGS)
    base = base.without_stroke(base.volume.id)  # (its lower end cuts the back higher up)
    reg = Registration.from_dict(base.photo.registration)
    x = np.arange(X0, X1 + 1e-9, 3.0)
    truth = base.with_stroke(Stroke("cut", reg.to_side_view(_true_cut_px(x)), id="the-cut"))
    ctx = load_photo_context(truth)
    w, h = ctx.size
    mask = render_for_photo(build_hairstyle(truth, head=ctx.head), ctx.head, reg, w, h).hair_mask
    user_px = _true_cut_px(x) + np.column_stack([np.zeros_like(x), 8.0 + 4.5 * np.sin(2 * np.pi * x / 40.0)])
    user = base.with_stroke(Stroke("cut", reg.to_side_view(user_px), id="the-cut"))
    path = d / "wavy.project.json"
    save_project(user, path)
    return path, mask, reg


@pytest.mark.slow
def test_a_wavy_cut_drawn_8px_low_is_corrected_onto_the_edge(wavy_cut):
    from photohair.validate.fit import fit_project
    from photohair.validate.fit_levers import FitProblem
    from photohair.validate.photo_project import load_photo_context

    path, mask, reg = wavy_cut
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    xs = np.arange(225, 336, 1)  # behind the jaw, before the nape's own roots (below the cut)
    truth_edge = _lower_edge(mask, xs)
    assert np.all(np.isfinite(truth_edge))
    ctx = load_photo_context(path, mask=mask)
    prob = FitProblem(ctx, 0.0, 0.0, None, None)
    before = prob.measure(prob.build_project(ctx.project))
    off0 = _lower_edge(before["render"].hair_mask, xs) - truth_edge
    assert np.mean(np.abs(off0) <= 2.0) < 0.4 and np.median(off0) > 4.0, np.round(off0[::5])  # 8 px low, wavy

    res = fit_project(path, mask=mask, budget_s=900, max_evaluations=6, w_orient=0.0)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest  # the user's file untouched
    assert res.parameters["outline_cut_rms_m"] > 0.002  # moved about 8 px (5.5 mm)
    fitted = res.project
    cut = fitted.stroke("the-cut")
    assert cut.kind == "cut" and len(cut.points) > 20  # an ordinary stroke, resampled finely
    # the saved file rebuilds to the numbers the fit reports
    saved = path.with_name("wavy.fitted.project.json")
    save_project(fitted, saved)
    again = prob.measure(prob.build_project(load_project(saved)))
    assert again["silhouette_iou"] == pytest.approx(res.after["silhouette_iou"], abs=1e-9)
    assert again["boundary_f_score"] == pytest.approx(res.after["boundary_f_score"], abs=1e-9)
    off1 = _lower_edge(again["render"].hair_mask, xs) - truth_edge
    assert np.mean(np.abs(off1) <= 2.0) >= 0.9, np.round(off1[::10], 1)
    assert res.after["boundary_f_score"] > res.before["boundary_f_score"] + 0.05  # (0.81 -> 0.90 measured)


def test_edge_offsets_find_the_nearest_outward_edge_subpixel():
    """Along a ray out of a disc of radius 20 the edge lies at 20 - |p - centre| (bilinear
    crossing: within 0.5 px); a ray that stays inside or outside has none."""
    yy, xx = np.mgrid[0:100, 0:100]
    disc = (xx - 50.0) ** 2 + (yy - 50.0) ** 2 <= 20.0 ** 2
    pts = np.array([[50.0, 50.0 + r] for r in (5.0, 15.0, 25.0, 35.0)])
    dirs = np.tile([0.0, 1.0], (4, 1))
    t = fit_outline.edge_offsets_px(disc, pts, dirs, reach_px=30.0)
    assert np.allclose(t[:3], [15.0, 5.0, -5.0], atol=0.6)
    assert np.isnan(t[3]) or abs(t[3] + 15.0) < 0.6  # 15 px back: within reach
    assert np.isnan(fit_outline.edge_offsets_px(disc, [[50.0, 50.0]], [[0.0, 1.0]], reach_px=10.0))[0]


def test_a_step_is_bounded_and_keeps_the_users_stroke_where_nothing_is_seen():
    """With the render's edge 10 px inside the photo's along a straight cut, one full step moves
    the cut's points 10 px out along its normal (the identity Jacobian), never beyond
    ``MAX_SHIFT_M``; points whose rays see no edge move only as far as smoothing carries their
    neighbours' shift."""
    reg = Registration(1000.0, 0.0, (0.0, 0.0))  # 1 px = 1 mm, v up -> y down
    photo = np.zeros((200, 300), bool)
    photo[:120, 50:250] = True  # hair ends at row 120
    render = np.zeros_like(photo)
    render[:110, 50:250] = True  # the render's ends at row 110, where the cut lies
    x = np.arange(60.0, 241.0, 3.0)
    px = np.column_stack([x, np.full_like(x, 110.0)])
    tr = fit_outline.outline_tracks(_FakeProject(reg.to_side_view(px)), reg, photo)[0]
    zero = {"c": np.zeros_like(px)}
    new = fit_outline.outline_step([tr], zero, render, photo, reg, None, kinds=("cut",), step=1.0)
    assert np.allclose(new["c"][:, 1], 10.0, atol=0.7) and np.allclose(new["c"][:, 0], 0.0, atol=0.3)
    far = np.zeros_like(photo)
    far[:190, 50:250] = True  # the photo's edge 80 px lower: out of reach, nothing moves
    new = fit_outline.outline_step([tr], zero, render, far, reg, None, kinds=("cut",), step=1.0)
    assert np.allclose(new["c"], 0.0)
    # a bound of 5 mm: 5 px here
    old = fit_outline.MAX_SHIFT_M["cut"]
    try:
        fit_outline.MAX_SHIFT_M["cut"] = 0.005
        new = fit_outline.outline_step([tr], zero, render, photo, reg, None, kinds=("cut",), step=1.0)
    finally:
        fit_outline.MAX_SHIFT_M["cut"] = old
    assert np.all(np.linalg.norm(new["c"], axis=1) <= 5.0 + 1e-9)


class _FakeProject:
    """Just the strokes :func:`fit_outline.outline_tracks` reads."""

    def __init__(self, cut_uv):
        self.cut_strokes = (Stroke("cut", cut_uv, id="c"),)
        self.volume = None
