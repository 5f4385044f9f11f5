"""A fit's honest ``stopped`` flag and its output, whole or absent (issue 12, item 2).

``stopped="converged"`` only when the global search's convergence test passed: checked on the
real fit driver (:func:`photohair.validate.fit.fit_project`) with a stand-in problem whose
objective is an analytic bowl (so COBYLA's own test is what ends it), one with no global lever
(the stages end, nothing converges) and one cut short by its evaluation count.

``write_fit``'s three files are one output: a run killed (``os._exit``, nothing after it runs) at
each rename it makes leaves either the old three files or the new three, as :func:`read_fit`
reads them, never a new project beside an old report."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from photohair.errors import OutputError
from photohair.io import FaceSphere, load_project, save_project
from photohair.validate import fit as fit_mod
from photohair.validate import fit_outline
from photohair.validate.fit import FitResult, fit_project, read_fit, write_fit
from photohair.validate.fit_output import fit_paths, recover_fit

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "samples"
SPHERE = FaceSphere((0.0, 0.0, 0.09), 0.06, True)


def _sample():
    """The bundled synthetic bob project, with a face sphere (the stand-ins move its radius)."""
    return load_project(SAMPLES / "photo_bob_synthetic.project.json").with_face_sphere(SPHERE)


class _BowlProblem:
    """The :class:`FitProblem` interface with an analytic objective: the levers' distance to a
    target (``(1 - IoU) = |x - target|^2``), the project a real one with its sphere moved by them."""

    def __init__(self, ctx, n, target):
        self.ctx, self.base, self.local_prior = ctx, ctx.project, 0.0
        self.names = [f"lever{i}" for i in range(n)]
        self.scale, self.lo, self.hi = np.ones(n), -np.ones(n), np.ones(n)
        self.target = np.asarray(target, float)[:n]
        self.evaluations, self.history = 0, []

    def rebase(self, project, local_prior=0.0):
        self.base, self.local_prior = project, local_prior

    def project_for(self, x):  # x (up to 3 levers) is the sphere centre's offset, in cm
        fs, off = self.base.face_sphere, np.zeros(3)
        off[:len(x)] = x
        return self.base.with_face_sphere(FaceSphere(tuple(np.add(SPHERE.center_m, 0.01 * off)), fs.radius_m))

    def build_project(self, project):
        return project

    def measure(self, built):
        x = (np.subtract(built.face_sphere.center_m, SPHERE.center_m) / 0.01)[:len(self.names)]
        err = float(np.sum((x - self.target) ** 2)) if len(x) else 0.3
        return {"silhouette_iou": 1.0 - err, "boundary_f_score": 0.5, "orientation_deg": 20.0,
                "render": SimpleNamespace(hair_mask=self.ctx.mask)}

    def score(self, m, x=None, local_prior=None):
        return 1.0 - m["silhouette_iou"]

    def objective(self, x):
        m = self.measure(self.project_for(x))
        v = self.score(m)
        self.evaluations += 1
        self.history.append(v)
        return v, m


@pytest.fixture()
def bowl(monkeypatch):
    project = _sample()
    ctx = SimpleNamespace(project=project, photo=SimpleNamespace(rgb=np.zeros((32, 32, 3), np.uint8)),
                          mask=np.zeros((32, 32), bool))
    outline_evals = []

    def outline(prob, m1, f1, may_evaluate, after_local):  # two steps, neither pays
        for _ in range(2):
            if not may_evaluate():
                break
            outline_evals.append(1)
            prob.evaluations += 1
            after_local(f1 + 0.1, m1)
        return prob.base, 0.0, f1, m1, {}

    monkeypatch.setattr(fit_outline, "correct_outline", outline)

    def run(n, **kw):
        monkeypatch.setattr(fit_mod, "FitProblem", lambda c, *a, **k: _BowlProblem(c, n, [0.3, -0.2, 0.1]))
        return fit_project(project, context=ctx, budget_s=900, **kw)

    run.outline_evals = outline_evals
    return run


def test_converged_means_the_search_passed_its_convergence_test(bowl):
    res = bowl(2)
    assert res.stopped == "converged" and res.converged
    # it is at the bowl's bottom (to COBYLA's tolerance) after a few dozen evaluations
    np.testing.assert_allclose([res.parameters["lever0"], res.parameters["lever1"]], [0.3, -0.2], atol=0.05)
    assert 2 + 4 < res.evaluations < 100


def test_without_a_global_lever_the_fit_does_not_claim_convergence(bowl):
    # the outline rounds ran to their end and there was nothing to search: no convergence test
    # was passed (old main said "converged" here)
    res = bowl(0)
    assert bowl.outline_evals == [1, 1]
    assert res.stopped == "stages_done" and not res.converged


def test_a_search_cut_short_says_why(bowl):
    res = bowl(3, max_evaluations=5)
    assert res.stopped == "evaluations" and not res.converged and res.evaluations == 5


# ---------------------------------------------------------------------------------------------
# write_fit: whole or absent

def _result(project, tag: int) -> FitResult:
    fs = project.face_sphere
    p = project.with_face_sphere(FaceSphere(fs.center_m, fs.radius_m * (1 + 0.01 * tag), fs.enabled))
    rgb = np.full((20, 30, 3), 40 * tag, np.uint8)
    return FitResult(p, {"objective": 1.0}, {"objective": 1.0 - 0.1 * tag}, {"tag": float(tag)}, tag, 1.0,
                     "evaluations", [1.0], rgb)


@pytest.fixture()
def fit_dir(tmp_path):
    for sub in ("heads", "photos"):
        (tmp_path / sub).symlink_to(SAMPLES / sub)
    src = tmp_path / "bob.project.json"
    save_project(_sample(), src)
    return tmp_path, src


def _state(out: Path) -> int:
    """Which fit the output holds (its ``tag``), after checking that its three files agree."""
    tag = int(read_fit(out)["parameters"]["tag"])
    assert _report_describes_the_files(out, "read_fit") == tag
    return tag


def _report_describes_the_files(out: Path, when: str):
    """The output as a reader opening ``.fit.json`` directly finds it: no report, or one whose
    fit (``tag``) is that of the project and overlay beside it.  Returns the tag (None: no report)."""
    import cv2

    path = fit_paths(out)["json"]
    if not path.exists():
        return None
    tag = int(json.loads(path.read_text())["parameters"]["tag"])
    radius = load_project(out).face_sphere.radius_m
    assert radius == pytest.approx(SPHERE.radius_m * (1 + 0.01 * tag), rel=1e-9), \
        f"{when}: the report of fit {tag} beside another fit's project"
    assert int(cv2.imread(str(fit_paths(out)["png"]))[0, 0, 0]) == 40 * tag, \
        f"{when}: the report of fit {tag} beside another fit's overlay"
    return tag


def test_a_reader_between_two_renames_never_sees_a_report_beside_other_files(fit_dir, monkeypatch):
    """Opening ``.fit.json`` directly (not through read_fit) while a fit is written: before and
    after every rename and removal the write makes, the report there (if any) describes the
    project and overlay beside it."""
    import os
    from pathlib import Path as _Path

    from photohair.validate import fit_output

    d, src = fit_dir
    out = d / "bob.fitted.project.json"
    write_fit(_result(load_project(src), 1), src, out, source_path=src)
    seen = []
    real_replace, real_unlink = os.replace, _Path.unlink

    def replace(a, b):
        seen.append(_report_describes_the_files(out, f"before renaming {_Path(a).name}"))
        real_replace(a, b)
        seen.append(_report_describes_the_files(out, f"after renaming {_Path(a).name}"))

    def unlink(self, missing_ok=False):
        real_unlink(self, missing_ok=missing_ok)
        seen.append(_report_describes_the_files(out, f"after removing {self.name}"))

    monkeypatch.setattr(fit_output.os, "replace", replace)
    monkeypatch.setattr(_Path, "unlink", unlink)
    write_fit(_result(load_project(src), 2), src, out, source_path=src)
    monkeypatch.undo()
    assert seen[0] == 1 and seen[-1] == 2 and None in seen  # old, then none, then new
    assert [t for i, t in enumerate(seen) if i == 0 or t != seen[i - 1]] == [1, None, 2]
    assert _state(out) == 2


def test_write_fit_records_and_read_fit_checks_the_files(fit_dir):
    d, src = fit_dir
    out = d / "bob.fitted.project.json"
    paths = write_fit(_result(load_project(src), 1), src, out, source_path=src)
    assert paths["json"] == d / "bob.fitted.fit.json" and paths["png"].exists()
    assert _state(out) == 1
    assert not [p.name for p in d.iterdir() if "fit-staging" in p.name or "fit-commit" in p.name]
    # the fitted file edited afterwards: the report does not describe it any more
    text = out.read_text()
    out.write_text(text.replace('"version"', '"version"', 1) + " ")
    with pytest.raises(OutputError, match="not the file"):
        read_fit(out)
    with pytest.raises(OutputError, match="never overwrites"):
        write_fit(_result(load_project(src), 1), src, src, source_path=src)


#: A process that imports photohair once and forks one writer per line of stdin (each write then
#: costs the write, not the interpreter's start): the writer counts the renames of its
#: ``write_fit`` and is killed (``os._exit``: nothing after it runs, no cleanup) at the one the
#: line names; the parent prints the renames a finished write made, or the exit status.
_KILLER = textwrap.dedent("""
    import os, sys
    from pathlib import Path
    sys.path.insert(0, {root!r})
    sys.path.insert(0, {here!r})
    from test_fit_output import _result
    from photohair.io import load_project
    from photohair.validate.fit import write_fit
    src = Path(sys.argv[1])
    print("ready", flush=True)
    for line in sys.stdin:
        kill_at = int(line)
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:
            os.close(r)
            real, calls = os.replace, [0]
            def replace(a, b):
                if calls[0] == kill_at:
                    os._exit(9)
                calls[0] += 1
                real(a, b)
            os.replace = replace
            write_fit(_result(load_project(src), 2), src, src.with_name("bob.fitted.project.json"),
                      source_path=src)
            os.write(w, str(calls[0]).encode())
            os._exit(0)
        os.close(w)
        renames = os.read(r, 64).decode()
        os.close(r)
        _, status = os.waitpid(pid, 0)
        print(os.waitstatus_to_exitcode(status), renames or -1, flush=True)
""")


def test_a_kill_at_any_rename_leaves_the_old_fit_or_the_new_one(fit_dir):
    d, src = fit_dir
    out = d / "bob.fitted.project.json"
    script = d / "killer.py"
    script.write_text(_KILLER.format(root=str(ROOT), here=str(Path(__file__).parent)))
    z = subprocess.Popen([sys.executable, str(script), str(src)], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)

    def run(kill_at):
        write_fit(_result(load_project(src), 1), src, out, source_path=src)  # the old, whole output
        assert _state(out) == 1
        z.stdin.write(f"{kill_at}\n")
        z.stdin.flush()
        code, renames = (int(v) for v in z.stdout.readline().split())
        return code, renames

    try:
        assert z.stdout.readline().strip() == "ready"
        code, renames = run(10_000)  # not killed: how many renames a write makes
        assert code == 0
        assert renames >= 7  # 3 staged files + the journal + 3 commits
        assert _state(out) == 2
        seen = []
        for k in range(renames):
            assert run(k)[0] == 9  # killed at rename k
            # what a kill leaves, before anything reads it: a report only beside the files it describes
            _report_describes_the_files(out, f"kill at rename {k}")
            seen.append(_state(out))  # read_fit finishes a committed write, or the old output stands
            assert not [p.name for p in d.iterdir() if "fit-staging" in p.name or "fit-commit" in p.name]
    finally:
        z.kill()
        z.wait()
    # killed before the commit point: the old fit; after it: the new one (finished by read_fit)
    assert seen[0] == 1 and seen[-1] == 2 and seen == sorted(seen)
    assert recover_fit(out) == "clean"
