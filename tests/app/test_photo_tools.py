"""The app's "Propose from photo" and "Fit to photo" (issue 12): one undo step each, through the
same library calls as the CLI, the fit on a thread that can be cancelled."""

import time
from pathlib import Path

import pytest

from photohair.app.controller import Controller
from photohair.app.photo_tools import PhotoTools
from photohair.io import load_project, save_project

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


@pytest.fixture
def bob_controller(tmp_path):
    """The bundled bob photo project with a small build (30 guides, 500 strands: the tools'
    threading, progress and undo are checked here, not the hair), open in a controller."""
    for sub in ("heads", "photos"):
        (tmp_path / sub).symlink_to(SAMPLES / sub)
    path = tmp_path / "bob.project.json"
    save_project(load_project(SAMPLES / "photo_bob_synthetic.project.json").with_settings(
        guides=30, strands=500), path)
    c = Controller(processes=False)
    assert c.open(str(path))
    assert c.state.project.photo is not None and c.state.photo is not None
    return c


def test_propose_adds_ordinary_strokes_in_one_undo_step(bob_controller):
    c = bob_controller
    tools = PhotoTools(c)
    n_before = len(c.state.project.strokes)
    undo = len(c.state.undo_stack)
    assert tools.propose()
    p = c.state.project
    assert p.cut_strokes and all(s.id.startswith("proposed-") for s in p.cut_strokes)
    assert p.volume.id == "proposed-volume"
    assert len(c.state.undo_stack) == undo + 1
    c.undo()
    assert len(c.state.project.strokes) == n_before


def test_fit_runs_on_a_thread_shows_progress_and_can_be_cancelled(bob_controller):
    c = bob_controller
    tools = PhotoTools(c)
    assert tools.propose()
    volume_before = c.state.project.volume.points.copy()
    # (the budget and the waits only guard against a hang: on a loaded machine one evaluation
    # may take minutes, and the fit must be cancelled, not run out of time)
    assert tools.start_fit(budget_s=3600)
    assert tools.fitting and not tools.start_fit()  # one at a time
    t0 = time.time()
    while "evaluation" not in str(c.state.progress) and time.time() - t0 < 900:
        tools.poll()
        time.sleep(0.2)
    assert "fit" in c.state.progress[0]
    tools.cancel()
    tools.wait(900)
    assert tools.poll()
    assert "cancelled" in c.state.status
    assert c.state.project.volume is not None
    c.undo()  # the fit is one undo step
    assert (c.state.project.volume.points == volume_before).all()


def test_fit_after_propose_scores_the_traced_strokes_as_a_second_start(bob_controller, monkeypatch):
    """While the proposal is the open project, unedited, the fit gets the project propose ran on
    as its ``traced`` start; after an edit of the proposal it gets none (the project propose ran
    on no longer holds what the user drew since)."""
    import photohair.validate.fit as fit

    c = bob_controller
    tools = PhotoTools(c)
    seen = []

    def fake_fit(project, **kw):
        seen.append(kw.get("traced"))
        numbers = {"silhouette_iou": 0.5, "orientation_deg": 30.0}
        return type("R", (), {"project": project, "before": numbers, "after": numbers, "stopped": "evaluations",
                              "evaluations": 1, "elapsed_s": 0.1, "start": "traced"})()

    monkeypatch.setattr(fit, "fit_project", fake_fit)
    traced = c.state.project
    assert tools.propose()
    assert tools.start_fit()
    tools.wait(60)
    assert tools.poll() and "from your traced strokes" in c.state.status
    assert seen[-1] is traced
    c.undo()  # undoes the fit: the proposal again, unedited
    assert tools.start_fit()
    tools.wait(60)
    tools.poll()
    assert seen[-1] is traced
    c.undo()
    c.undo()  # undoes the proposal too: nothing proposed, no second start
    assert tools.start_fit()
    tools.wait(60)
    tools.poll()
    assert seen[-1] is None
    assert tools.propose()
    assert c.delete_example(next(s.id for s in c.state.project.cut_strokes))  # the user edits the proposal
    assert tools.start_fit()
    tools.wait(60)
    tools.poll()
    assert seen[-1] is None
