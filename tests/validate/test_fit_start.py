"""The fit's two starts (issue 12, item 2): given the user's own project (``traced``), the fit
scores it beside the project it fits (usually the proposal), starts from the better one by its
own objective and says which, so it never ends below what the user traced.

The user here traced the synthetic bob well (its strokes: the proposal from the exact mask, kept
as the user's own), then ran ``propose`` over a seeded mask that lost the hair's lower 40 %: the
new volume stroke replaces theirs and a cut comes in above the hair's end, a proposal worse than
what they traced.  Searches are bounded by evaluations, not by the clock."""

import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from photohair.cli import main
from photohair.errors import PhotohairError
from photohair.io import load_project, save_project
from photohair.photo.propose import PROPOSED_PREFIX
from photohair.validate.fit import fit_project
from photohair.validate.photo_project import propose_project

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
MASK = SAMPLES / "photos" / "synthetic_bob01_side_hairmask.png"
SETTINGS = {"guides": 30, "strands": 400}


@pytest.fixture(scope="module")
def traced_and_proposed():
    project = load_project(SAMPLES / "photo_bob_synthetic.project.json")
    truth = cv2.imread(str(MASK), 0) > 127
    good, _ = propose_project(project, mask=truth)
    traced = good  # the user keeps the good strokes as their own (own ids: a new propose keeps them)
    for s in good.strokes:
        if s.id.startswith(PROPOSED_PREFIX):
            traced = traced.replace_stroke(s.id, dataclasses.replace(s, id="user-" + s.id[len(PROPOSED_PREFIX):]))
    rows = np.nonzero(truth.any(axis=1))[0]
    lost = truth.copy()
    lost[int(rows.min() + 0.6 * (rows.max() - rows.min())):] = False  # a seeded mask short of the hair's end
    proposed, _ = propose_project(traced, mask=lost)
    assert any(s.id == PROPOSED_PREFIX + "volume" for s in proposed.strokes)  # it replaced the user's volume
    return traced, proposed, truth


def test_fit_starts_from_the_traced_project_when_the_proposal_is_worse(traced_and_proposed):
    traced, proposed, truth = traced_and_proposed
    res = fit_project(proposed, mask=truth, budget_s=900, max_evaluations=1, traced=traced, **SETTINGS)
    c = res.before["candidates"]
    assert c["traced"]["objective"] < c["given"]["objective"] - 0.01  # the case: the proposal is worse
    assert res.start == "traced" and res.before["start"] == "traced"
    assert res.before["objective"] == c["traced"]["objective"]
    # its end is at least as good as either start, by its own objective
    assert res.after["objective"] <= min(c["traced"]["objective"], c["given"]["objective"]) + 1e-12
    # and it is the user's strokes that were fitted: their volume, no proposed stroke
    ids = {s.id for s in res.project.strokes}
    assert "user-volume" in ids and not any(i.startswith(PROPOSED_PREFIX) for i in ids)
    assert res.to_dict()["start"] == "traced"


def test_fit_keeps_the_given_start_when_it_is_better(traced_and_proposed, tmp_path, capsys):
    """Roles swapped (the better project given, the worse as ``--traced``), through the command
    line: the given one starts, and the report says so."""
    traced, proposed, truth = traced_and_proposed
    for sub in ("heads", "photos"):
        (tmp_path / sub).symlink_to(SAMPLES / sub)
    good, worse, out = tmp_path / "good.project.json", tmp_path / "worse.project.json", tmp_path / "f.project.json"
    save_project(traced.with_settings(**SETTINGS), good)
    save_project(proposed.with_settings(**SETTINGS), worse)
    assert main(["fit", str(good), "-o", str(out), "--traced", str(worse), "--mask", str(MASK),
                 "--max-evaluations", "1", "--budget", "900"]) == 0
    assert "start: given" in capsys.readouterr().out
    rep = json.loads(out.with_name("f.fit.json").read_text())
    assert rep["start"] == "given"
    c = rep["before"]["candidates"]
    assert c["given"]["objective"] < c["traced"]["objective"]
    assert rep["after"]["objective"] <= c["given"]["objective"] + 1e-12
    assert not any(s.id.startswith(PROPOSED_PREFIX) for s in load_project(out).strokes)


def test_a_traced_project_over_another_photo_is_refused(traced_and_proposed):
    traced, proposed, truth = traced_and_proposed
    other = traced.with_photo(dataclasses.replace(traced.photo, image=str(SAMPLES / "photos" / "elsewhere.png")))
    with pytest.raises(PhotohairError, match="same photo"):
        fit_project(proposed, mask=truth, budget_s=900, max_evaluations=0, traced=other, **SETTINGS)
