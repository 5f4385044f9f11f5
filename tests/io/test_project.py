"""Project files: round trips, atomic save, validation with JSON paths, versions, limits, paths."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st

import photohair.io.project_file as project_mod
from photohair.errors import ParameterError, ProjectFileError, StrokeError
from photohair.io import (
    FaceSphere, PhotoBlock, Project, Settings, Stroke, load_project, project_from_dict,
    project_to_dict, save_project,
)
from photohair.io.project_file import (
    autosave_path, discard_autosave, find_recovery, missing_files, write_autosave,
)


def _full_project(folder: Path) -> Project:
    """A project using every field: all stroke kinds, raw points, sphere, settings, photo."""
    (folder / "heads").mkdir(exist_ok=True)
    (folder / "heads" / "head.obj").write_text("v 0 0 0\n")
    (folder / "photos").mkdir(exist_ok=True)
    (folder / "photos" / "side.jpg").write_bytes(b"\xff\xd8")
    t = np.linspace(0.0, 1.0, 17)
    strand = np.stack([0.02 * np.sin(7 * t) - 0.05, 1.72 - 0.25 * t], axis=1)
    return Project(
        head_mesh=str(folder / "heads" / "head.obj"),
        strokes=(
            Stroke("hairline", [[0.08, 1.70], [0.0, 1.78], [-0.09, 1.66]], id="hl000001"),
            Stroke("strand", strand, raw_points=strand + 1e-3, id="st000001"),
            Stroke("strand", strand[:5] * [1.0, 1.0001], id="st000002"),
            Stroke("volume", [[0.1, 1.8], [-0.12, 1.75], [-0.13, 1.5]], id="vo000001"),
            Stroke("cut", [[-0.2, 1.45], [0.1, 1.45]], id="cu000001"),
        ),
        face_sphere=FaceSphere((0.0, 1.62, 0.15), 0.07, enabled=False),
        settings=Settings(guides=123, strands=4567, seed=9, hair_colour=(0.31, 0.2, 0.1),
                          strand_width_m=7.5e-5, clumping=0.25, elements=12),
        photo=PhotoBlock(
            image=str(folder / "photos" / "side.jpg"),
            registration={"scale_px_per_m": 2345.6, "rotation_rad": -0.0321,
                          "translation_px": [512.25, 300.5], "mirror": True},
            landmarks_px={"nose_tip": [100.5, 200.25], "chin": [110.0, 320.0]},
            landmark_weights={"nose_tip": 1.0, "chin": 0.5},
            hair_colour={"shadow": [0.05, 0.03, 0.02], "base": [0.3, 0.2, 0.1],
                         "highlight": [0.6, 0.5, 0.4], "source": "manual"}),
    )


def _write(path: Path, data) -> Path:
    path.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return path


def _minimal_dict() -> dict:
    return {"format": "photohair-project", "version": 1, "head": {"mesh": "head.obj"},
            "strokes": [{"kind": "hairline", "points": [[0.0, 1.7], [0.1, 1.75]], "id": "a"}],
            "face_sphere": None, "settings": {}, "photo": None}


def _problems(excinfo) -> dict:
    """JSON path -> its messages joined by "; "."""
    out: dict = {}
    for path, msg in excinfo.value.problems:
        out[path] = f"{out[path]}; {msg}" if path in out else msg
    return out


# ---------------------------------------------------------------- round trips

def test_save_load_round_trip_is_equal(tmp_path):
    p = _full_project(tmp_path)
    out = save_project(p, tmp_path / "my.project.json")
    q = load_project(out)
    assert q == p
    assert q.strokes[1].raw_points is not None
    np.testing.assert_array_equal(q.strokes[1].raw_points, p.strokes[1].raw_points)
    assert q.photo.registration["mirror"] is True
    assert q.photo.hair_colour["source"] == "manual"
    assert q.settings.hair_colour == (0.31, 0.2, 0.1)


def test_file_has_the_documented_layout(tmp_path):
    p = _full_project(tmp_path)
    save_project(p, tmp_path / "a.project.json")
    d = json.loads((tmp_path / "a.project.json").read_text())
    assert list(d) == ["format", "version", "head", "strokes", "face_sphere", "settings",
                       "photo"]
    assert d["format"] == "photohair-project" and d["version"] == 2
    assert d["head"] == {"mesh": "heads/head.obj"}          # relative to the project file
    assert d["photo"]["image"] == "photos/side.jpg"
    assert d["strokes"][0] == {"kind": "hairline", "view": "side",
                               "points": [[0.08, 1.70], [0.0, 1.78], [-0.09, 1.66]],
                               "id": "hl000001", "params": {}}
    assert "raw_points" not in d["strokes"][2] and "raw_points" in d["strokes"][1]
    assert d["face_sphere"] == {"center_m": [0.0, 1.62, 0.15], "radius_m": 0.07,
                                "enabled": False}
    assert d["settings"]["guides"] == 123


def test_dict_round_trip_without_base_dir_keeps_paths():
    p = Project("rel/head.obj", (Stroke("strand", [[0, 1], [0, 0.9]], id="x"),))
    d = project_to_dict(p)
    json.dumps(d, allow_nan=False)  # JSON-ready
    assert d["head"]["mesh"] == "rel/head.obj"
    assert project_from_dict(d) == p


finite = st.floats(-10.0, 10.0, allow_nan=False)


@hsettings(max_examples=30, deadline=None)
@given(pts=st.lists(st.tuples(finite, finite), min_size=2, max_size=30),
       seed=st.integers(0, 2**31), guides=st.integers(3, 5000))
def test_round_trip_is_exact_for_any_floats(pts, seed, guides):
    p = Project("h.obj", (Stroke("strand", pts, raw_points=pts[::-1], id="s"),),
                settings=Settings(seed=seed, guides=guides))
    q = project_from_dict(json.loads(json.dumps(project_to_dict(p))))
    assert q == p
    np.testing.assert_array_equal(q.strokes[0].points, np.asarray(pts, dtype=float))


def test_relative_paths_resolve_against_the_project_file(tmp_path, monkeypatch):
    sub = tmp_path / "projects" / "deep"
    sub.mkdir(parents=True)
    (tmp_path / "heads").mkdir()
    (tmp_path / "heads" / "h.obj").write_text("v 0 0 0\n")
    d = _minimal_dict()
    d["head"]["mesh"] = "../../heads/h.obj"
    _write(sub / "x.project.json", d)
    monkeypatch.chdir(tmp_path / "projects")  # the working folder must not matter
    p = load_project(sub / "x.project.json")
    assert Path(p.head_mesh) == (tmp_path / "heads" / "h.obj")
    assert missing_files(p) == ()
    # saving elsewhere rewrites the path relative to the new location
    other = tmp_path / "other"
    other.mkdir()
    save_project(p, other / "y.project.json")
    assert json.loads((other / "y.project.json").read_text())["head"]["mesh"] == \
        "../heads/h.obj"
    assert Path(load_project(other / "y.project.json").head_mesh) == \
        tmp_path / "heads" / "h.obj"


def test_missing_mesh_still_loads_and_is_reported_separately(tmp_path):
    d = _minimal_dict()
    d["photo"] = {"image": "gone.jpg"}
    _write(tmp_path / "p.project.json", d)
    p = load_project(tmp_path / "p.project.json")       # opens: the user can fix it
    missing = dict(missing_files(p))
    assert "head mesh file not found" in missing["$.head.mesh"]
    assert str(tmp_path / "head.obj") in missing["$.head.mesh"]
    assert "photo file not found" in missing["$.photo.image"]
    with pytest.raises(ProjectFileError) as e:
        load_project(tmp_path / "p.project.json", require_files=True)
    assert "$.head.mesh" in str(e.value) and "$.photo.image" in str(e.value)
    (tmp_path / "moved").mkdir()
    (tmp_path / "moved" / "head.obj").write_text("v 0 0 0\n")
    fixed = p.with_head_mesh(tmp_path / "moved" / "head.obj").with_photo(None)
    assert missing_files(fixed) == ()


# ---------------------------------------------------------------- atomic save

@pytest.mark.parametrize("target", ["dumps", "fsync", "replace"])
def test_failed_save_leaves_old_file_and_no_temp(tmp_path, monkeypatch, target):
    path = tmp_path / "a.project.json"
    old = _full_project(tmp_path)
    save_project(old, path)
    before = path.read_bytes()
    boom = RuntimeError("disk on fire")

    def fail(*a, **k):
        raise boom
    if target == "dumps":
        monkeypatch.setattr(project_mod.json, "dumps", fail)
    elif target == "fsync":
        monkeypatch.setattr(project_mod.os, "fsync", fail)
    else:
        monkeypatch.setattr(project_mod.os, "replace", fail)
    with pytest.raises(RuntimeError, match="disk on fire"):
        save_project(old.with_settings(guides=7), path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a.project.json", "heads", "photos"]
    assert load_project(path) == old


def test_save_keeps_file_mode(tmp_path):
    path = tmp_path / "a.project.json"
    save_project(Project("h.obj"), path)
    os.chmod(path, 0o640)
    save_project(Project("h2.obj"), path)
    assert (os.stat(path).st_mode & 0o777) == 0o640


# ---------------------------------------------------------------- malformed files

def test_every_problem_is_reported_at_once_with_json_paths(tmp_path):
    d = _minimal_dict()
    d["strokes"] = [
        {"kind": "hairline", "points": [[0, 1], [0.1, 1.1]], "id": "h1"},
        {"kind": "strand", "points": [[0, 1], [0, 0.9]], "id": "s1"},
        {"kind": "strand", "points": [[0, 1], [0, 0.9], [0, 0.8], [0, 0.7], [0, 0.6],
                                      ["a", 1]], "id": "s2"},
        {"kind": "wig", "points": [[0, 1], [0, 0.9]], "id": "b1"},
        {"kind": "strand", "points": [[0, 1]], "id": "s3"},
        {"kind": "hairline", "points": [[0, 1], [0.1, 1.1]], "id": "h2"},
        {"kind": "volume", "points": [[0, 1], [0.1, 1.1]], "id": "v1"},
        {"kind": "volume", "points": [[0, 1], [0.1, 1.1]], "id": "v2"},
        {"kind": "cut", "points": [[0, 1], [0.1, 1.1]], "id": "s1"},
        {"points": [[0, 1], [0.1, 1.1]], "id": "k"},
    ]
    d["settings"] = {"guides": 0, "strands": 2.5, "clumping": 3, "curliness": 1, "wigs": 2}
    d["face_sphere"] = {"center_m": [0, 1], "radius_m": -1}
    path = _write(tmp_path / "bad.project.json", d)
    with pytest.raises(ProjectFileError) as e:
        load_project(path)
    msg, probs = str(e.value), _problems(e)
    assert str(path) in msg
    assert probs["$.strokes[2].points[5]"] == 'expected [u, v] finite numbers, got ["a", 1]'
    assert "unknown stroke kind \"wig\"" in probs["$.strokes[3].kind"]
    assert "at least 2 points, got 1" in probs["$.strokes[4].points"]
    assert "second \"hairline\"" in probs["$.strokes[5].kind"]
    assert "$.strokes[0]" in probs["$.strokes[5].kind"]
    assert "second \"volume\"" in probs["$.strokes[7].kind"]
    assert "duplicate stroke id \"s1\"" in probs["$.strokes[8].id"]
    assert "missing key(s) \"kind\"" in probs["$.strokes[9]"]
    assert probs["$.settings.guides"].startswith("must be an integer >= 3")
    assert probs["$.settings.strands"].startswith("must be an integer >= 1")
    assert "<= 1" in probs["$.settings.clumping"]
    assert "\"curliness\"" in probs["$.settings"] and "\"wigs\"" in probs["$.settings"]
    assert "[x, y, z]" in probs["$.face_sphere.center_m"]
    assert "> 0" in probs["$.face_sphere.radius_m"]
    assert len(e.value.problems) == 13
    for path_, m in e.value.problems:  # every line of the message carries its path
        assert f"{path_}: {m}" in msg


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
def test_nan_and_infinity_literals_are_refused(tmp_path, literal):
    text = json.dumps(_minimal_dict()).replace("1.75", literal)
    with pytest.raises(ProjectFileError, match=literal):
        load_project(_write(tmp_path / "n.project.json", text))


def test_overflowing_number_is_refused_with_path(tmp_path):
    text = json.dumps(_minimal_dict()).replace("1.75", "1e999")
    with pytest.raises(ProjectFileError) as e:
        load_project(_write(tmp_path / "n.project.json", text))
    assert "$.strokes[0].points[1]" in _problems(e)


@pytest.mark.parametrize("mutate, path, words", [
    (lambda d: d.update(format="blender-scene"), "$.format", "photohair-project"),
    (lambda d: d.pop("format"), "$.format", "missing"),
    (lambda d: d.pop("version"), "$.version", "missing"),
    (lambda d: d.update(version="1"), "$.version", "integer"),
    (lambda d: d.update(version=0), "$.version", "integer >= 1"),
    (lambda d: d.pop("head"), "$", "missing key(s) \"head\""),
    (lambda d: d.pop("strokes"), "$", "missing key(s) \"strokes\""),
    (lambda d: d.pop("settings"), "$", "missing key(s) \"settings\""),
    (lambda d: d.update(head={}), "$.head", "missing key \"mesh\""),
    (lambda d: d.update(head={"mesh": 3}), "$.head.mesh", "path string"),
    (lambda d: d.update(strokes={}), "$.strokes", "list"),
    (lambda d: d.update(extra=1), "$", "unknown key(s) \"extra\""),
    (lambda d: d["strokes"][0].pop("id"), "$.strokes[0]", "missing key(s) \"id\""),
    (lambda d: d["strokes"][0].update(raw_points=[[0, 1], [None, 2]]),
     "$.strokes[0].raw_points[1]", "finite numbers, got [null, 2]"),
    (lambda d: d["strokes"][0].update(points="0,1"), "$.strokes[0].points", "list"),
    (lambda d: d["strokes"][0].update(points=[[0, 1, 2], [0, 1]]), "$.strokes[0].points[0]",
     "[u, v]"),
    (lambda d: d["strokes"][0].update(points=[[True, 1], [0, 1]]), "$.strokes[0].points[0]",
     "[u, v]"),
    (lambda d: d.update(settings={"seed": -1}), "$.settings.seed", ">= 0"),
    (lambda d: d.update(settings={"guides": True}), "$.settings.guides", "integer >= 3"),
    (lambda d: d.update(settings={"strand_width_m": 0}), "$.settings.strand_width_m", "> 0"),
    (lambda d: d.update(settings={"hair_colour": [1, 2, 0]}), "$.settings.hair_colour", "0..1"),
    (lambda d: d.update(settings=[]), "$.settings", "object"),
    (lambda d: d.update(face_sphere={"center_m": [0, 1, 2], "radius_m": 1, "enabled": 1}),
     "$.face_sphere.enabled", "true or false"),
    (lambda d: d.update(photo={}), "$.photo", "missing key \"image\""),
    (lambda d: d.update(photo={"image": "p.jpg", "registration": {"scale_px_per_m": 0,
                                                                  "rotation_rad": 0,
                                                                  "translation_px": [0],
                                                                  "mirror": False}}),
     "$.photo.registration.scale_px_per_m", "> 0"),
    (lambda d: d.update(photo={"image": "p.jpg", "registration": {"scale_px_per_m": 1}}),
     "$.photo.registration", "missing key(s) \"rotation_rad\", \"translation_px\", \"mirror\""),
    (lambda d: d.update(photo={"image": "p.jpg", "landmarks_px": {"chin": [1]}}),
     "$.photo.landmarks_px.chin", "[x, y]"),
    (lambda d: d.update(photo={"image": "p.jpg", "landmarks_px": {"chin": [1, 2]},
                               "landmark_weights": {"nose": 1}}),
     "$.photo.landmark_weights.nose", "not in landmarks_px"),
    (lambda d: d.update(photo={"image": "p.jpg", "hair_colour": {
        "shadow": [0, 0, 0], "base": [0, 0, 0], "highlight": [0, 0, 0], "source": "ai"}}),
     "$.photo.hair_colour.source", "\"photo\" or \"manual\""),
    (lambda d: d.update(photo={"image": "p.jpg", "hair_colour": {"base": [0, 0, 0]}}),
     "$.photo.hair_colour", "missing key(s) \"shadow\", \"highlight\""),
])
def test_malformed_case_names_its_json_path(tmp_path, mutate, path, words):
    d = _minimal_dict()
    mutate(d)
    with pytest.raises(ProjectFileError) as e:
        load_project(_write(tmp_path / "m.project.json", d))
    probs = _problems(e)
    assert path in probs, f"{path} not among {list(probs)}"
    assert words in probs[path]


@pytest.mark.parametrize("text, words", [
    ("{not json", "not valid JSON"),
    ("[1, 2]", "expected a JSON object"),
    ("\x00\xff\xfe", "not "),
    ("", "not valid JSON"),
])
def test_not_a_project_at_all(tmp_path, text, words):
    path = tmp_path / "x.project.json"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(ProjectFileError, match=words):
        load_project(path)


def test_future_version_is_refused_clearly(tmp_path):
    d = _minimal_dict()
    d["version"] = 7
    d["strokes"] = "whatever version 7 stores here"
    with pytest.raises(ProjectFileError) as e:
        load_project(_write(tmp_path / "f.project.json", d))
    assert "version 7 is newer than this photohair (reads 2); upgrade photohair" in str(e.value)
    assert len(e.value.problems) == 1   # nothing else is judged by rules it may not follow


def test_huge_file_is_refused_unread(tmp_path, monkeypatch):
    path = tmp_path / "big.project.json"
    d = _minimal_dict()
    d["strokes"][0]["points"] = [[0.0, 1.0]] * 3000
    _write(path, d)
    with pytest.raises(ProjectFileError, match="larger than"):
        load_project(path, max_bytes=10_000)
    read = []
    monkeypatch.setattr(project_mod.json, "loads", lambda *a, **k: read.append(1))
    with pytest.raises(ProjectFileError, match="50 MB"):
        with open(tmp_path / "huge.project.json", "wb") as f:
            f.truncate(project_mod.MAX_FILE_BYTES + 1)   # sparse: cheap to make
        load_project(tmp_path / "huge.project.json")
    assert read == []


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ProjectFileError, match="not found"):
        load_project(tmp_path / "nope.project.json")


def test_many_problems_are_capped_but_counted(tmp_path):
    d = _minimal_dict()
    d["strokes"][0]["points"] = [["x", 0]] * 100
    with pytest.raises(ProjectFileError) as e:
        load_project(_write(tmp_path / "c.project.json", d))
    assert len(e.value.problems) == 100
    assert "and 60 more problems" in str(e.value)


# ---------------------------------------------------------------- dataclasses and edits

def test_dataclasses_validate_their_fields():
    with pytest.raises(StrokeError, match="at least 2 points"):
        Stroke("strand", [[0.0, 1.0]])
    with pytest.raises(StrokeError, match="unknown stroke kind"):
        Stroke("wave", [[0.0, 1.0], [0, 2]])
    with pytest.raises(StrokeError, match=r"Stroke.points\[1\]"):
        Stroke("strand", np.array([[0.0, 1.0], [np.nan, 2]]))
    with pytest.raises(StrokeError, match="shape"):
        Stroke("strand", np.zeros((4, 3)))
    with pytest.raises(ParameterError, match="Settings.guides"):
        Settings(guides=0)
    with pytest.raises(ParameterError, match="FaceSphere.radius_m"):
        FaceSphere((0, 0, 0), 0.0)
    with pytest.raises(ParameterError, match="PhotoBlock.registration"):
        PhotoBlock("p.jpg", registration={"scale_px_per_m": 1})
    with pytest.raises(StrokeError, match="second \"hairline\""):
        Project("h.obj", (Stroke("hairline", [[0, 1], [1, 1]]),
                          Stroke("hairline", [[0, 1], [1, 2]])))


def test_stroke_points_are_read_only_copies():
    src = np.array([[0.0, 1.0], [0.1, 0.9]])
    s = Stroke("strand", src)
    src[0, 0] = 5.0
    assert s.points[0, 0] == 0.0
    with pytest.raises(ValueError):
        s.points[0, 0] = 1.0
    assert s.points.dtype == np.float64 and len(s.id) == 8
    assert Stroke("strand", src).id != Stroke("strand", src).id


def test_pure_edits_return_new_projects():
    hl = Stroke("hairline", [[0.1, 1.7], [-0.1, 1.7]], id="hl")
    s1 = Stroke("strand", [[0.0, 1.7], [0.0, 1.5]], id="s1")
    s2 = Stroke("strand", [[0.05, 1.7], [0.05, 1.4]], id="s2")
    cut = Stroke("cut", [[-0.2, 1.5], [0.2, 1.5]], id="c1")
    p0 = Project("h.obj")
    p = p0.with_stroke(hl).with_stroke(s1).with_stroke(s2).with_stroke(cut)
    assert p0.strokes == () and len(p.strokes) == 4
    assert p.hairline == hl and p.strand_strokes == (s1, s2) and p.cut_strokes == (cut,)
    assert p.volume is None
    # redrawing the hairline replaces it
    hl2 = Stroke("hairline", [[0.1, 1.75], [-0.1, 1.75]], id="hl2")
    p2 = p.with_stroke(hl2)
    assert p2.hairline == hl2 and len(p2.strokes) == 4 and p.hairline == hl
    s1b = Stroke("strand", [[0.0, 1.7], [0.0, 1.3]], id="s1b")
    p3 = p.replace_stroke("s1", s1b)
    assert p3.strand_strokes == (s1b, s2) and p.strand_strokes == (s1, s2)
    assert p.without_stroke("s2").strand_strokes == (s1,)
    with pytest.raises(StrokeError, match="no stroke with id \"zz\""):
        p.without_stroke("zz")
    with pytest.raises(StrokeError, match="already in the project"):
        p.with_stroke(s1)
    p4 = p.with_settings(guides=50, seed=3)
    assert (p4.settings.guides, p4.settings.seed, p.settings.guides) == (50, 3, 200)
    with pytest.raises(ParameterError, match="unknown setting"):
        p.with_settings(curls=2)
    with pytest.raises(ParameterError, match="Settings.guides"):
        p.with_settings(guides=-1)
    p5 = p.with_photo(image="a.jpg").with_photo(landmarks_px={"chin": (1.0, 2.0)})
    assert p5.photo.image == "a.jpg" and p5.photo.landmarks_px == {"chin": (1.0, 2.0)}
    assert p.photo is None and p5.with_photo(None).photo is None


# ---------------------------------------------------------------- autosave

def test_autosave_and_recovery(tmp_path):
    path = tmp_path / "a.project.json"
    assert autosave_path(path) == tmp_path / ".a.project.json.autosave"
    p = _full_project(tmp_path)
    save_project(p, path)
    assert find_recovery(path) is None
    edited = p.with_settings(guides=42)
    auto = write_autosave(edited, path)
    os.utime(auto, ns=(time.time_ns() + 10**9,) * 2)   # newer than the file
    assert find_recovery(path) == auto
    assert load_project(auto) == edited                  # paths resolve from the same folder
    save_project(edited, path)
    os.utime(path, ns=(time.time_ns() + 2 * 10**9,) * 2)
    assert find_recovery(path) is None                   # the file is newer: nothing to recover
    assert discard_autosave(path) and not auto.exists() and not discard_autosave(path)
    # an autosave of a never-saved project is always offered
    new = tmp_path / "new.project.json"
    write_autosave(edited, new)
    assert find_recovery(new) == autosave_path(new)


# ---------------------------------------------------------------- robustness

def test_huge_integers_are_problems_not_crashes(tmp_path):
    d = _minimal_dict()
    d["strokes"][0]["points"][0] = [10**400, 1]
    d["settings"] = {"clumping": 10**400, "guides": 10**40}
    with pytest.raises(ProjectFileError) as e:
        project_from_dict(d)
    probs = _problems(e)
    assert set(probs) == {"$.strokes[0].points[0]", "$.settings.clumping", "$.settings.guides"}
    assert "<= 100000" in probs["$.settings.guides"]
    path = tmp_path / "long.project.json"
    path.write_text(json.dumps(_minimal_dict()).replace("1.75", "1" * 5000))
    with pytest.raises(ProjectFileError):   # Python refuses to parse a 5000-digit integer
        load_project(path)


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True) | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                   max_size=4),
    max_leaves=20)


@hsettings(max_examples=150, deadline=None)
@given(top=st.dictionaries(st.sampled_from(["format", "version", "head", "strokes",
                                            "face_sphere", "settings", "photo", "x"]),
                           json_values, max_size=7),
       valid_header=st.booleans())
def test_any_json_gives_a_project_or_a_project_file_error(top, valid_header):
    if valid_header:
        top = {**top, "format": "photohair-project", "version": 1}
    try:
        p = project_from_dict(top)
    except ProjectFileError as e:
        assert e.problems and all(path.startswith("$") for path, _ in e.problems)
    else:
        assert project_from_dict(project_to_dict(p)) == p


def _all_paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _all_paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _all_paths(v, prefix + (i,))


@hsettings(max_examples=200, deadline=None)
@given(data=st.data())
def test_any_single_corruption_of_a_valid_file_is_caught_or_harmless(tmp_path_factory, data):
    import copy
    folder = tmp_path_factory.mktemp("fz")
    good = project_to_dict(_full_project(folder))
    paths = [p for p in _all_paths(good) if p]
    where = data.draw(st.sampled_from(paths))
    value = data.draw(json_values)
    bad = copy.deepcopy(good)
    node = bad
    for k in where[:-1]:
        node = node[k]
    node[where[-1]] = value
    spot = "$" + "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in where)
    try:
        p = project_from_dict(bad)
    except ProjectFileError as e:
        paths_ = [path for path, _ in e.problems]
        assert all(path.startswith("$") for path in paths_)
        # the error points at the corrupted spot (or its parent / a child of it), except for
        # rules between two places: a second hairline/volume kind, a weight without landmark
        assert any(path.startswith(spot) or spot.startswith(path) or path.endswith(".kind")
                   or ".landmark_weights." in path for path in paths_), (spot, paths_)
    else:   # accepted: it must survive a round trip unchanged
        assert project_from_dict(project_to_dict(p)) == p


def test_pickle_keeps_strokes_read_only():
    import pickle
    p = Project("h.obj", (Stroke("strand", [[0.0, 1.0], [0.0, 0.8]], raw_points=[[0, 1], [0, 0]]),))
    q = pickle.loads(pickle.dumps(p))
    assert q == p and not q.strokes[0].points.flags.writeable
    assert not q.strokes[0].raw_points.flags.writeable


def test_strand_model_setting_is_checked_and_saved(tmp_path):
    from photohair.errors import ParameterError
    from photohair.io import Project, Settings, load_project, save_project
    assert Settings().strand_model == "paper"
    with pytest.raises(ParameterError, match="strand_model"):
        Settings(strand_model="wavy")
    p = Project("head.obj").with_settings(strand_model="shape")
    path = tmp_path / "p.project.json"
    save_project(p, path)
    assert load_project(path).settings.strand_model == "shape"
