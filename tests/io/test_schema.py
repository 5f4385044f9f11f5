"""The project format's JSON Schema is the one source of its limits (issue 14 item 10)."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from photohair.errors import ParameterError, ProjectFileError
from photohair.io import Settings, load_project, project_to_dict
from photohair.io.schema import limits, project_schema, schema_problems

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "samples"


def test_schema_is_shipped_in_the_package_and_docs_and_is_valid():
    schema = project_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    docs = json.loads((ROOT / "docs" / "project.schema.json").read_text())
    assert docs == schema
    from importlib import resources
    assert resources.files("photohair.io").joinpath("schemas/project.schema.json").is_file()
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert "io/schemas/*.json" in pyproject  # package data: a wheel carries it


@pytest.mark.parametrize("name", sorted(p.name for p in SAMPLES.glob("*.project.json")))
def test_every_sample_passes_plain_jsonschema(name):
    data = json.loads((SAMPLES / name).read_text())
    # photohair's x- keywords are extensions: a standard validator accepts the samples too
    jsonschema.validate(data, project_schema())
    assert schema_problems(data) == []
    assert project_to_dict(load_project(SAMPLES / name), SAMPLES)["settings"] == {
        **{k: v.get("default") for k, v in
           project_schema()["properties"]["settings"]["properties"].items()},
        **data["settings"]}


def test_in_memory_settings_use_the_schema_limits():
    for name in ("guides", "strands", "elements", "seed"):
        lo, hi, _ = limits(f"settings.{name}")
        Settings(**{name: lo})
        Settings(**{name: hi})
        with pytest.raises(ParameterError, match=f"Settings.{name}"):
            Settings(**{name: lo - 1})
        with pytest.raises(ParameterError, match=f"Settings.{name}"):
            Settings(**{name: hi + 1})
    assert limits("settings.guides")[0] == 3  # the scalp needs 3 roots


def _sample_dict():
    return json.loads((SAMPLES / "short_straight.project.json").read_text())


@pytest.mark.parametrize("where, value, path", [
    (("settings", "seed"), 2 ** 63, "$.settings.seed"),
    (("settings", "guides"), 1, "$.settings.guides"),
    (("settings", "guides"), 2, "$.settings.guides"),
    (("settings", "strands"), 0, "$.settings.strands"),
    (("settings", "elements"), 1, "$.settings.elements"),
    (("settings", "guides"), 2.0, "$.settings.guides"),
    (("face_sphere",), {"center_m": [0, 1.6, 0.1], "radius_m": 1e300}, "$.face_sphere.radius_m"),
    (("face_sphere",), {"center_m": [0, 1.6, 0.1], "radius_m": 1e6}, "$.face_sphere.radius_m"),
    (("face_sphere",), {"center_m": [0, 1e300, 0.1], "radius_m": 0.1}, "$.face_sphere.center_m"),
])
def test_values_the_build_cannot_do_are_refused_by_the_validator(tmp_path, where, value, path):
    d = _sample_dict()
    node = d
    for k in where[:-1]:
        node = node[k]
    node[where[-1]] = value
    f = tmp_path / "p.project.json"
    f.write_text(json.dumps(d))
    with pytest.raises(ProjectFileError) as e:
        load_project(f)
    assert path in dict(e.value.problems), e.value.problems


def test_huge_seed_within_the_schema_builds(tmp_path):
    # seed * 100003 overflowed int64 for seeds above ~9.2e13 (issue 14 item 10)
    from photohair.style import build_hairstyle
    project = load_project(SAMPLES / "short_straight.project.json").with_settings(
        guides=6, strands=10, seed=limits("settings.seed")[1])
    hs = build_hairstyle(project)
    assert hs.guides_m.shape[0] == 6 and len(hs.strands_m) == 10


def test_thousands_of_digits_get_a_plain_message(tmp_path):
    text = (SAMPLES / "short_straight.project.json").read_text()
    d = json.loads(text)
    f = tmp_path / "p.project.json"
    f.write_text(json.dumps(d).replace(f'"guides": {d["settings"]["guides"]}',
                                       '"guides": ' + "7" * 5000))
    with pytest.raises(ProjectFileError, match="more than 4300 digits"):
        load_project(f)
    f.write_text(json.dumps(d).replace(f'"guides": {d["settings"]["guides"]}',
                                       '"guides": ' + "7" * 4000))
    with pytest.raises(ProjectFileError, match=r"\$.settings.guides: must be an integer"):
        load_project(f)
