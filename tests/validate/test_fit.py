"""Fit to the photo (issue 12, item 2): on the synthetic bob (exact mask), after ``propose``, in the
default (shape) strand model, the fit (hairline, outline correction point by point, then the
global levers) brings the outline of the project *as saved* closer to
the photo (its objective: IoU and boundary F), returns the best state it evaluated (never one
worse than its start), can be cancelled, and never touches the user's file.

The searches here are bounded by a number of evaluations, not by the clock, so they do the same
work on a loaded machine as on an idle one."""

import dataclasses
import hashlib
import json

import cv2
import numpy as np
import pytest

from photohair.cli import main
from photohair.io import load_project, save_project
from photohair.photo import Registration
from photohair.validate.fit import fit_project
from photohair.validate.fit_levers import HAIRLINE_INSET_PX, hairline_targets
from photohair.validate.photo_project import load_photo_context, propose_project

from pathlib import Path

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
MASK = SAMPLES / "photos" / "synthetic_bob01_side_hairmask.png"


@pytest.fixture(scope="module")
def proposed(tmp_path_factory):
    d = tmp_path_factory.mktemp("fit")
    for sub in ("heads", "photos"):
        (d / sub).symlink_to(SAMPLES / sub)
    project = load_project(SAMPLES / "photo_bob_synthetic.project.json")
    assert project.settings.strand_model == "shape"  # the default: what a user fits
    truth = cv2.imread(str(MASK), 0) > 127
    new, _ = propose_project(project, mask=truth)
    path = d / "bob.proposed.project.json"
    save_project(new, path)
    return path, truth


@pytest.mark.slow
def test_fit_raises_iou_and_keeps_the_users_file(proposed):
    path, truth = proposed
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    out = path.with_name("bob.fitted.project.json")
    rc = main(["fit", str(path), "-o", str(out), "--mask", str(MASK), "--budget", "900",
               "--max-evaluations", "12", "--quiet"])
    assert rc == 0
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest  # never edited in place
    rep = json.loads(out.with_name("bob.fitted.fit.json").read_text())
    assert rep["evaluations"] == 12 and rep["stopped"] == "evaluations"
    # "after" is the fitted file rebuilt as saved: it is the best evaluation's own project
    assert rep["after"]["silhouette_iou"] == pytest.approx(rep["after"]["search_silhouette_iou"], abs=1e-9)
    # the start is the proposal, built with the volume stroke as the hair's local envelope
    # (photohair.style.envelope): IoU 0.910, boundary F 0.38 at the project's settings (the
    # crown lies on the traced outline; before the envelope the start was 0.874 / 0.34, with a
    # band inside the outline from the crown to the back).  The cuts along the outline lie
    # 2 px outside it and the hairline's roots on the skin hang strands over the forehead.  In
    # 12 evaluations the fit moves the hairline onto the hair, then the cut and volume strokes
    # point by point onto the outline: IoU 0.927, boundary F 0.59 (measured)
    b, a = rep["before"], rep["after"]
    assert a["objective"] < b["objective"] - 0.08
    assert a["boundary_f_score"] > b["boundary_f_score"] + 0.15
    assert a["silhouette_iou"] > b["silhouette_iou"] and a["silhouette_iou"] > 0.86
    # the end quality against the exact mask, which the head's offsets alone did not reach on
    # this case (a single hull offset from the stroke's maximum: IoU 0.886, F 0.561)
    assert a["silhouette_iou"] > 0.91 and a["boundary_f_score"] > 0.58
    assert rep["parameters"]["outline_steps_kept"] >= 1 and rep["parameters"]["outline_cut_rms_m"] > 0
    # the first evaluation is the whole hairline step, kept exactly when it lowered the
    # objective (here it does, 0.567 -> 0.562; it need not: moving the hairline's front points
    # into the hair also pulls the fringe's front back, and an envelope whose start had a
    # smaller loop of strands on the forehead refused it); the fitted file's hairline is the
    # proposal's exactly when neither that step nor the last stage's hairline lever moved it
    step, lever = rep["parameters"]["hairline_step"], rep["parameters"].get("hairline", 0.0)
    assert step == (1.0 if rep["history"][0] < b["objective"] else 0.0)
    fitted = load_project(out)
    assert fitted.volume is not None
    same = np.allclose(fitted.hairline.points, load_project(path).hairline.points)
    assert same == (step == 0.0 and lever == 0.0)
    assert out.with_name("bob.fitted.fit.png").stat().st_size > 1000


def test_fit_returns_the_best_state_it_evaluated(proposed):
    """After three evaluations the result is the best of the start and what was evaluated (never
    the last one when it is worse), and its number is the saved file's."""
    path, truth = proposed
    res = fit_project(path, mask=truth, budget_s=900, max_evaluations=3, guides=30, strands=400)
    assert res.evaluations == 3 and res.stopped == "evaluations"
    assert res.after["objective"] <= res.before["objective"] + 1e-12
    if not res.after["kept_start"]:
        assert res.after["objective"] <= min(res.history) + 1e-9  # history holds the prior too


def test_fit_keeps_the_start_when_nothing_beats_it(proposed):
    """With a prior that forbids any move, every evaluation is worse than the start: the fit
    returns the start itself (the same strokes), and says so."""
    path, truth = proposed
    start = load_project(path)
    res = fit_project(path, mask=truth, budget_s=900, max_evaluations=4, w_prior=1e3, guides=30, strands=400)
    assert res.evaluations == 4
    assert res.after["kept_start"] is True
    assert res.after["silhouette_iou"] == res.before["silhouette_iou"]
    assert all(v == 0.0 for v in res.parameters.values())
    for a, b in zip(res.project.strokes, start.strokes):
        assert a.id == b.id and np.array_equal(a.points, b.points)


def test_fit_refuses_to_overwrite_its_input(proposed, capsys):
    path, _ = proposed
    assert main(["fit", str(path), "-o", str(path), "--quiet"]) == 2
    assert "never overwrites" in capsys.readouterr().err
    assert main(["fit", str(path), "-o", str(path.with_name("x.project.json")), "--max-evaluations", "0",
                 "--quiet"]) == 2
    assert "--max-evaluations" in capsys.readouterr().err


def test_fit_can_be_cancelled(proposed):
    path, truth = proposed
    calls = []

    def progress(frac, msg):
        calls.append(msg)

    res = fit_project(path, mask=truth, budget_s=900, progress=progress, guides=30, strands=400,
                      cancel=lambda: sum(m.startswith("evaluation") for m in calls) >= 2)
    assert res.stopped == "cancelled"
    assert res.evaluations == 2
    assert res.project.volume is not None


def test_hairline_lever_moves_points_on_the_edge_into_the_hair(proposed):
    """The "hairline" lever's targets: the points on the edge of the photo's hair or outside it
    go HAIRLINE_INSET_PX inside it, the ends (on the head's outline) and the points already that
    deep stay (distances from an independent distance transform of the mask)."""
    path, truth = proposed
    project = load_project(path)
    reg = Registration.from_dict(project.photo.registration)
    # a hairline traced 6 px toward the face: on the skin
    shifted = project.replace_stroke(project.hairline.id, dataclasses.replace(
        project.hairline, points=reg.to_side_view(reg.to_pixels(project.hairline.points) - [6.0, 0.0])))
    depth = cv2.distanceTransform(np.pad(truth, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    for p in (project, shifted):
        before = reg.to_pixels(p.hairline.points)
        after = reg.to_pixels(hairline_targets(p, reg, truth))
        d0 = depth[np.round(before[:, 1]).astype(int), np.round(before[:, 0]).astype(int)]
        d1 = depth[np.round(after[:, 1]).astype(int), np.round(after[:, 0]).astype(int)]
        moved = np.linalg.norm(after - before, axis=1) > 1e-6
        assert not moved[0] and not moved[-1]
        assert moved.any()
        assert np.all(d1[moved] >= HAIRLINE_INSET_PX - 1.0)
        assert np.all(d0[moved] < HAIRLINE_INSET_PX + 1.0)  # only shallow points move
        assert np.all(d0[1:-1][~moved[1:-1]] >= HAIRLINE_INSET_PX - 1.0)
    assert np.count_nonzero(np.linalg.norm(reg.to_pixels(hairline_targets(shifted, reg, truth))
                                           - reg.to_pixels(shifted.hairline.points), axis=1) > 5) >= 2
