"""Project format version 2 (issue 16): version-1 files migrate on load; the new stroke kinds."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from photohair.errors import ProjectFileError, StrokeError
from photohair.io import (FORMAT_VERSION, Project, Stroke, load_project, project_from_dict,
                          project_to_dict, save_project)
from photohair.io.project_file import migrate_v1
from photohair.io.schema import param_defaults, project_schema

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "photohair" / "samples"
V1 = ROOT / "tests" / "data" / "project_v1"
V1_NAMES = sorted(p.name for p in V1.glob("*.project.json"))


def test_this_photohair_writes_version_2():
    assert FORMAT_VERSION == 2
    assert project_schema()["properties"]["version"]["maximum"] == 2


#: Stroke kinds version 1 had (samples with ties, braids, partings... have no v1 form).
V1_KINDS = {"hairline", "strand", "volume", "cut"}


def _v1_expressible(path: Path) -> bool:
    data = json.loads(path.read_text())
    reg = (data.get("photo") or {}).get("registration") or {}
    return "yaw_rad" not in reg and all(s["kind"] in V1_KINDS and s["params"] == param_defaults(s["kind"])
                                        for s in data["strokes"])


def test_the_v1_fixtures_are_the_bundled_samples():
    # every bundled sample that version 1 can express has its version-1 fixture
    samples = sorted(SAMPLES.glob("*.project.json"))
    assert V1_NAMES == [p.name for p in samples if _v1_expressible(p)]
    assert len(V1_NAMES) >= 4
    # and the others use what only version 2 has (the issue-16 samples: a tie, a braid; issue 12:
    # photo_long_wavy's registration has a yaw)
    assert {p.name for p in samples if not _v1_expressible(p)} >= {
        "braid.project.json", "photo_ponytail_synthetic.project.json", "photo_long_wavy.project.json"}


@pytest.mark.parametrize("name", V1_NAMES)
def test_v1_sample_migrates_to_the_v2_sample(name):
    """Each bundled sample as version 1 wrote it loads as the same project as the version-2
    sample (strokes, ids, points, raw points, settings with root_tilt_deg, photo)."""
    v1 = json.loads((V1 / name).read_text())
    assert v1["version"] == 1
    assert all("view" not in s and "params" not in s for s in v1["strokes"])
    migrated = project_from_dict(v1, base_dir=SAMPLES)
    current = load_project(SAMPLES / name)
    assert migrated == current
    assert all(s.view == "side" and dict(s.params) == param_defaults(s.kind)
               for s in migrated.strokes)
    assert all(s.params.get("tie_id") is None for s in migrated.strand_strokes)
    assert migrated.settings.root_tilt_deg == v1["settings"].get("root_tilt_deg", 0.0)
    assert [s.id for s in migrated.strokes] == [s["id"] for s in v1["strokes"]]


@pytest.mark.parametrize("name", V1_NAMES)
def test_bundled_samples_are_saved_as_v2(name):
    data = json.loads((SAMPLES / name).read_text())
    assert data["version"] == 2
    assert all(s["view"] == "side" and "params" in s for s in data["strokes"])


def test_migrate_v1_is_pure_and_its_output_passes_plain_jsonschema():
    v1 = json.loads((V1 / "short_straight.project.json").read_text())
    before = copy.deepcopy(v1)
    v2 = migrate_v1(v1)
    assert v1 == before  # the input is not modified
    assert v2["version"] == 2
    jsonschema.validate(v2, project_schema())
    assert [s["kind"] for s in v2["strokes"]] == [s["kind"] for s in v1["strokes"]]
    assert all(s["view"] == "side" and s["params"] == {} for s in v2["strokes"])


def test_loading_a_v1_file_and_saving_it_writes_v2(tmp_path):
    src = json.loads((V1 / "curly.project.json").read_text())
    src["head"]["mesh"] = str(SAMPLES / src["head"]["mesh"])
    f = tmp_path / "old.project.json"
    f.write_text(json.dumps(src))
    p = load_project(f)
    save_project(p, f)
    data = json.loads(f.read_text())
    assert data["version"] == 2 and data["strokes"][0]["view"] == "side"
    assert load_project(f) == p


@pytest.mark.parametrize("change, path, words", [
    (lambda s: s.update(kind="parting"), "$.strokes[0].kind", "needs format version 2"),
    (lambda s: s.update(view="top"), "$.strokes[0].view", "key of format version 2"),
    (lambda s: s.update(params={}), "$.strokes[0].params", "key of format version 2"),
])
def test_a_v1_file_with_v2_content_is_refused_with_a_message(change, path, words):
    v1 = json.loads((V1 / "short_straight.project.json").read_text())
    change(v1["strokes"][0])
    with pytest.raises(ProjectFileError) as e:
        project_from_dict(v1)
    assert words in dict(e.value.problems)[path]
    with pytest.raises(ProjectFileError):
        migrate_v1(v1)


def test_a_v1_file_with_a_yaw_is_refused_with_a_message():
    v1 = json.loads((V1 / "photo_bob_synthetic.project.json").read_text())
    v1["photo"]["registration"]["yaw_rad"] = 0.5
    with pytest.raises(ProjectFileError) as e:
        project_from_dict(v1, base_dir=SAMPLES)
    assert "key of format version 2" in dict(e.value.problems)["$.photo.registration.yaw_rad"]


def test_migrate_v1_refuses_other_versions():
    with pytest.raises(ProjectFileError, match="version 1"):
        migrate_v1({"version": 2})
    with pytest.raises(ProjectFileError, match="version 1"):
        migrate_v1({"version": True})


# ------------------------------------------------------------------ the new stroke kinds

def _all_kinds_project() -> Project:
    tie = Stroke("tie", [[-0.09, 0.02]], id="tie1", params={"radius_m": 0.02,
                                                             "region": [[0, 0], [0.1, 0], [0, 0.1]]})
    return Project("h.obj", (
        Stroke("hairline", [[0.08, 0.07], [0.0, 0.1], [-0.09, 0.0]], id="hl"),
        Stroke("parting", [[0.0, 0.08], [0.0, -0.05]], id="pa", view="top",
               params={"angle_deg": 35.0}),
        Stroke("direction", [[0.03, 0.0], [0.05, -0.01]], id="di", view="top"),
        Stroke("direction", [[-0.05, 0.1], [-0.08, 0.05]], id="ds", params={"tilt_deg": 20}),
        tie,
        Stroke("braid", [[-0.09, 0.02], [-0.1, -0.2]], id="br", params={"tie_id": "tie1"}),
        Stroke("braid", [[-0.09, 0.05], [-0.1, -0.2]], id="b2"),
        Stroke("strand", [[-0.09, 0.02], [-0.12, -0.2]], id="tail", params={"tie_id": "tie1"}),
    ))


def test_new_kinds_round_trip_through_a_file(tmp_path):
    p = _all_kinds_project()
    f = save_project(p, tmp_path / "k.project.json")
    data = json.loads(f.read_text())
    jsonschema.validate(data, project_schema())
    by_id = {s["id"]: s for s in data["strokes"]}
    assert by_id["pa"]["view"] == "top"
    assert by_id["pa"]["params"] == {**param_defaults("parting"), "angle_deg": 35.0}
    assert by_id["tie1"]["params"]["region"] == [[0, 0], [0.1, 0], [0, 0.1]]
    assert by_id["b2"]["params"]["tie_id"] is None
    q = load_project(f)
    assert q.strokes == p.strokes
    assert [s.id for s in q.partings] == ["pa"]
    assert [s.id for s in q.direction_strokes] == ["di", "ds"]
    assert [s.id for s in q.ties] == ["tie1"] and len(q.braids) == 2
    assert q.stroke("ds").params["tilt_deg"] == 20.0


def test_defaults_come_from_the_schema():
    s = Stroke("parting", [[0, 0], [0, 1e-2]])
    assert dict(s.params) == param_defaults("parting")
    node = project_schema()["$defs"]["parting_params"]["properties"]["angle_deg"]
    assert s.params["angle_deg"] == node["default"]
    with pytest.raises(TypeError):
        s.params["angle_deg"] = 1.0  # read-only
    assert s.with_params(angle_deg=12).params["angle_deg"] == 12.0
    assert s.with_params(angle_deg=12).id == s.id


@pytest.mark.parametrize("kwargs, words", [
    (dict(kind="parting", points=[[0, 0], [0, 1]], params={"angle_deg": 91}), "angle_deg"),
    (dict(kind="parting", points=[[0, 0], [0, 1]], params={"width": 1}), "unknown parameter"),
    (dict(kind="direction", points=[[0, 0], [0, 1]], params={"tilt_deg": -1}), "tilt_deg"),
    (dict(kind="tie", points=[[0, 0], [0, 1]]), "a tie is one point"),
    (dict(kind="tie", points=[[0, 0]], params={"radius_m": 0}), "radius_m"),
    (dict(kind="tie", points=[[0, 0]], params={"region": [[0, 0], [1, 1]]}), "polygon"),
    (dict(kind="braid", points=[[0, 0], [0, 1]], params={"period_m": -0.1}), "period_m"),
    (dict(kind="braid", points=[[0, 0], [0, 1]], view="top"), "side"),
    (dict(kind="strand", points=[[0, 0], [0, 1]], view="top"), "side"),
    (dict(kind="strand", points=[[0, 0], [0, 1]], params={"x": 1}), "unknown parameter"),
    (dict(kind="cut", points=[[0, 0], [0, 1]], params={"x": 1}), "no parameters"),
    (dict(kind="cut", points=[[0, 0], [0, 1]], view="front"), "view"),
])
def test_bad_new_strokes_name_the_problem_in_memory_and_in_a_file(kwargs, words):
    with pytest.raises(StrokeError, match=words):
        Stroke(**kwargs)
    d = {"format": "photohair-project", "version": 2, "head": {"mesh": "h.obj"},
         "strokes": [{"id": "s", "view": "side", "params": {}, **kwargs}], "settings": {}}
    with pytest.raises(ProjectFileError, match=words):
        project_from_dict(d)


def test_a_braid_or_tail_strand_from_a_missing_tie_is_refused():
    with pytest.raises(StrokeError, match="no tie stroke"):
        Project("h.obj", (Stroke("braid", [[0, 0], [0, -0.2]], params={"tie_id": "gone"}),))
    with pytest.raises(StrokeError, match="the strand starts from tie"):
        Project("h.obj", (Stroke("strand", [[0, 0], [0, -0.2]], params={"tie_id": "gone"}),))
    p = _all_kinds_project()
    d = project_to_dict(p)
    d["strokes"] = [s for s in d["strokes"] if s["kind"] != "tie"]
    with pytest.raises(ProjectFileError) as e:
        project_from_dict(d)
    assert any("tie_id" in path for path, _ in e.value.problems)


def test_stroke_pickles_with_view_and_params():
    import pickle
    s = _all_kinds_project().stroke("tie1")
    t = pickle.loads(pickle.dumps(s))
    assert t == s and t.view == s.view
    assert isinstance(t.params["region"], tuple)
    np.testing.assert_array_equal(t.points, s.points)
