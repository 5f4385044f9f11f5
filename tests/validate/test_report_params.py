"""The report's parameter section is short; raw samples sit behind a collapsible element, and
the report's stages (the build's included) advance on one bar (issue 13 item 8)."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest

from photohair.validate.report import make_report
from tests.validate.test_report import SAMPLE, _Example, fake_build


def _build_with_samples(project, *, head=None, progress=None):
    """fake_build, with an inference report holding 200 sample points like the real one, and
    progress reported from 0 to 1 as a real build does."""
    for f in (0.0, 0.3, 0.7, 1.0):
        if progress is not None:
            progress("solve guides" if f < 1 else "done", f)
    hs = fake_build(project, head=head)
    rng = np.random.default_rng(0)
    ex = tuple(_Example(e.params, {**e.report, "fit_method": "span", "straight": False,
                                   "samples_m": rng.random((200, 2)).tolist(),
                                   "segment_spans_m": rng.random(12).tolist()}, e.points_m)
               for e in hs.examples)
    return replace(hs, examples=ex)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    stages = []
    res = make_report(SAMPLE, out, build=_build_with_samples,
                      progress=lambda s, f: stages.append((s, f)))
    return res, stages


def test_parameter_section_is_short_with_raw_samples_collapsed(report):
    res, _ = report
    page = res.html_path.read_text()
    section = page[page.index("<h2>Inferred strand parameters"):page.index("<h2>Settings")]
    visible = re.sub(r"<details.*?</details>", "", section, flags=re.S)
    hidden = re.findall(r"<details class=raw>(.*?)</details>", section, flags=re.S)
    n_examples = len(json.loads(res.json_path.read_text())["examples"])
    assert len(hidden) == n_examples
    rows_visible = visible.count("<tr>")
    assert 0 < rows_visible <= 12 * n_examples, rows_visible
    # the physical parameters and the scalar findings stay visible
    for key in ("params.length_m", "params.curvature_per_m", "report.fit_method",
                "report.segments"):
        assert f'data-param="0.{key}"' in visible
    # the 200 samples (cut to 50 rows on the page) are only behind the <summary>
    assert "report.samples_m" not in visible and "report.samples_m[49]" in hidden[0]
    assert "<summary>" in section and "report.json" in section
    data = json.loads(res.json_path.read_text())
    assert len(data["examples"][0]["report"]["samples_m"]) == 200


def test_report_stages_advance_on_one_bar(report):
    _, stages = report
    fractions = [f for _, f in stages]
    assert fractions == sorted(fractions), stages          # never restarts at 0 %
    build = [f for s, f in stages if s.startswith("build: ")]
    assert build and 0.25 <= min(build) and max(build) <= 0.7
    assert stages[-1] == ("done", 1.0)
