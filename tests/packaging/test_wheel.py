"""The package as a user installs it: a wheel built from this tree, installed (not editable) into
a fresh venv, runs ``photohair demo`` from an unrelated folder with its bundled data.

The fresh venv gets the wheel with ``--no-deps``; the dependencies are borrowed from the test
environment through a ``.pth`` line (their site-packages only, so no editable photohair leaks in),
which keeps the test offline and fast.  The wheel's declared requirements are checked against
what is borrowed, so a missing dependency still fails.  So are the numba kernels this checkout
has compiled (its ``__pycache__/*.nbi, *.nbc``): numba keys its cache on the source file's bytes,
which the installed copy shares, so the demo loads them instead of compiling every kernel again
(a minute and a half of the suite); a kernel not compiled yet is compiled by the demo, as on a
user's first run.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.slow


def _clean_env() -> dict:
    """The environment without PYTHONPATH (a source tree on it would pass for an install)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.setdefault("PYOPENGL_PLATFORM", "egl")
    return env


def _borrow_compiled_kernels(tree: Path, installed: Path) -> int:
    """Copy the numba cache files of ``tree``'s modules next to their installed copies (only
    where the installed source is byte-identical, as numba itself checks); how many."""
    n = 0
    for f in tree.rglob("__pycache__/*.nb[ic]"):
        module = f.parent.parent / (f.name.split(".", 1)[0] + ".py")
        rel = module.relative_to(tree)
        if not module.is_file() or not (installed / rel).is_file() or \
                module.read_bytes() != (installed / rel).read_bytes():
            continue
        dest = installed / rel.parent / "__pycache__" / f.name
        dest.parent.mkdir(exist_ok=True)
        shutil.copy2(f, dest)
        n += 1
    return n


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    # build from a copy of what a source distribution holds, so that the build's egg-info and
    # build/ folders never land in the checkout
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "photohair", src / "photohair",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out),
                        str(src)], capture_output=True, text=True, timeout=300, env=_clean_env())
    if r.returncode != 0:
        if "Could not find a version that satisfies" in r.stderr or "connection" in r.stderr.lower():
            pytest.skip(f"cannot fetch the build backend to build a wheel: {r.stderr[-300:]}")
        raise AssertionError(f"pip wheel failed:\n{r.stdout}\n{r.stderr}")
    (whl,) = out.glob("photohair-*.whl")
    return whl


def test_wheel_ships_the_samples_licence_and_metadata(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        meta = z.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    for need in ["photohair/samples/photo_long_wavy.project.json",
                 "photohair/samples/heads/makehuman/makehuman_head_m.obj",
                 "photohair/samples/heads/makehuman/landmarks.json",
                 "photohair/samples/heads/makehuman/SOURCES.md",
                 "photohair/samples/photos/flickr_acani_08.jpg",
                 "photohair/samples/photos/SOURCES.md"]:
        assert need in names, f"{need} missing from the wheel"
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert "License-Expression: MIT" in meta
    assert "Classifier: Programming Language :: Python :: 3.11" in meta
    assert "Project-URL: " not in meta  # none until the project has a real public home (no invented URLs)
    assert "Provides-Extra: alembic" in meta
    # compatible ranges, not exact pins (photohair must share an environment with bpy: numpy < 2)
    reqs = [l.split(":", 1)[1].strip() for l in meta.splitlines() if l.startswith("Requires-Dist:")
            and "extra ==" not in l]
    assert reqs and not [r for r in reqs if "==" in r], reqs
    numpy_req = next(r for r in reqs if r.startswith("numpy"))
    from packaging.requirements import Requirement
    assert Requirement(numpy_req).specifier.contains("1.26.4")


def test_installed_wheel_runs_the_demo_from_any_folder(wheel, tmp_path):
    from importlib import metadata

    from packaging.requirements import Requirement

    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)  # no pip of its own: ensurepip is slow
    py = env_dir / "bin" / "python"
    site = Path(subprocess.check_output(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        text=True).strip())
    # install the wheel itself, non-editable, into the fresh venv (pip --python: this pip run by
    # the venv's interpreter, its console script too)
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps",
                    "--no-index", str(wheel)], check=True, timeout=300, env=_clean_env())
    assert not list(site.glob("pip")), "the venv should hold only what the wheel installs"
    (site / "zz_borrowed_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _borrow_compiled_kernels(ROOT / "photohair", site / "photohair")
    # every requirement the wheel declares is met by what is borrowed
    dist = next(d for d in metadata.distributions(path=[str(site)])
                if d.metadata["Name"] == "photohair")
    for req in dist.requires or []:
        r = Requirement(req)
        if r.marker is not None and not r.marker.evaluate({"extra": ""}):
            continue
        have = metadata.version(r.name)
        assert r.specifier.contains(have, prereleases=True), f"{r} not met by {have}"
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = _clean_env()
    probe = subprocess.run(
        [str(py), "-c", "import photohair, photohair.samples as s; print(photohair.__file__); "
                        "print(s.SAMPLES_DIR)"],
        cwd=work, env=env, capture_output=True, text=True, timeout=120)
    assert probe.returncode == 0, probe.stderr
    pkg_file, samples_dir = probe.stdout.split()
    assert Path(pkg_file).is_relative_to(site), f"photohair imported from {pkg_file}, not the wheel"
    assert Path(samples_dir).is_relative_to(site)
    r = subprocess.run([str(env_dir / "bin" / "photohair"), "demo", "-o", "out", "--quiet"], cwd=work,
                       env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"photohair demo failed:\n{r.stdout[-2000:]}\n{r.stderr[-4000:]}"
    report = json.loads((work / "out" / "report.json").read_text())
    assert (work / "out" / "report.html").stat().st_size > 10_000
    assert report["metrics"], report.keys()
