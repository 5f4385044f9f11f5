"""Tests of the validation report (photohair.validate.report; issue 6, parts 6-7).

The report is built for the bundled synthetic photo project with a small stand-in hairstyle
builder (the hair of the real builder is tested in tests/style; here what matters is the page
and the JSON), then checked as JSON, as HTML text, and in a real headless Chromium: every image
is present and decodes, the numbers on the page equal report.json, and nothing is fetched from
the network.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

import cv2
import numpy as np
import pytest

from photohair.errors import ReportError
from photohair.io import load_project, save_project
from photohair.photo import register_landmarks
from photohair.validate import METRIC_DEFINITIONS
from photohair.validate.report import make_report, mask_difference_image, orientation_image

from tests.browser import page_dom, screenshot

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "samples" / "photo_bob_synthetic.project.json"


# ---------------------------------------------------------------- a stand-in hairstyle builder
@dataclass(frozen=True)
class _Params:
    length_m: float
    curvature_per_m: float


@dataclass(frozen=True)
class _Example:
    params: _Params
    report: dict
    points_m: np.ndarray


@dataclass(frozen=True, eq=False)
class _Hairstyle:
    strands_m: np.ndarray
    guides_m: np.ndarray
    strand_widths_m: np.ndarray
    colour: object
    examples: tuple
    timings: dict = field(default_factory=dict)


def _resample(p, n):
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    t = np.linspace(0, s[-1], n)
    return np.column_stack([np.interp(t, s, p[:, 0]), np.interp(t, s, p[:, 1])]), float(s[-1])


def fake_build(project, *, head=None, progress=None):
    """Strands that follow each strand stroke, laid beside the head (x = 0.1 m, outside it)."""
    strands, examples = [], []
    for i, st in enumerate(project.strand_strokes):
        uv, length = _resample(np.asarray(st.points, float), 24)
        for dx in np.linspace(-0.004, 0.004, 9):
            strands.append(np.column_stack([np.full(24, 0.1 + dx), uv[:, 1], uv[:, 0] + dx]))
        examples.append(_Example(_Params(length, 1.5 + i), {"segments": i + 1, "fit_rms_m": 1e-3 * (i + 1)},
                                 np.column_stack([np.full(24, 0.1), uv[:, 1], uv[:, 0]])))
    s = np.asarray(strands)
    return _Hairstyle(s, s[::9], np.full(len(s), 1.5e-3), None, tuple(examples), {"solve": 0.01})


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    stages = []
    res = make_report(SAMPLE, out, build=fake_build, progress=lambda s, f: stages.append((s, f)))
    return res, stages


# ---------------------------------------------------------------- JSON and HTML text
def test_report_files_and_json(report):
    res, stages = report
    assert res.html_path.is_file() and res.json_path.is_file()
    data = json.loads(res.json_path.read_text())
    assert data == json.loads(json.dumps(res.data))
    assert set(data["metrics"]) == set(METRIC_DEFINITIONS)
    m = data["metrics"]
    # the stand-in strands are drawn along the traced strokes: chamfer within a few pixels
    assert 0 <= m["chamfer_px"] < 3.0
    assert 0 < m["silhouette_iou"] < 0.5  # thin hair vs a full bob: a poor, but nonzero, overlap
    assert data["registration"]["source"] == "project" and data["registration"]["mirror"] is True
    assert [e["params"]["length_m"] for e in data["examples"]] == pytest.approx(
        [ex.params.length_m for ex in fake_build(load_project(SAMPLE)).examples])
    assert data["settings"]["guides"] == 100
    assert set(data["timings_s"]) >= {"load", "registration", "mask_colour", "build", "render", "compare", "total"}
    assert [s for s, _ in stages][0] == "load" and stages[-1] == ("done", 1.0)
    assert all(b >= a for (_, a), (_, b) in zip(stages, stages[1:]))


def test_report_html_is_self_contained(report):
    res, _ = report
    page = res.html_path.read_text()
    assert "http://" not in page and "https://" not in page
    srcs = [s.split('"')[0] for s in page.split('src="')[1:]]
    assert len(srcs) >= 8 and all(s.startswith("data:image/") for s in srcs)
    assert "<link" not in page
    for k in METRIC_DEFINITIONS:
        assert f'data-metric="{k}"' in page
    assert "rewards blur" in page  # the SSIM caveat
    assert 'type="range"' in page


def test_report_shows_where_the_outlines_miss(report):
    """The outline figure is the comparison's outline-agreement picture, pixel for pixel (PNG)."""
    import base64

    from photohair.validate.report_images import outline_agreement_image

    res, _ = report
    page = res.html_path.read_text()
    fig = page.split('alt="outline agreement"')[0].rsplit('src="', 1)[1].split('"')[0]
    assert fig.startswith("data:image/png;base64,")
    img = cv2.imdecode(np.frombuffer(base64.b64decode(fig.split(",", 1)[1]), np.uint8), cv2.IMREAD_COLOR)
    cmp = res.comparison
    want = outline_agreement_image(cmp.photo_rgb, cmp.photo_mask, cmp.render_mask, scale=1)
    assert np.array_equal(cv2.cvtColor(img, cv2.COLOR_BGR2RGB), want)


def test_mask_difference_colours():
    rgb = np.full((4, 4, 3), 200, np.uint8)
    pm = np.zeros((4, 4), bool)
    rm = np.zeros((4, 4), bool)
    pm[0, :2] = True
    rm[0, 1:3] = True
    img = mask_difference_image(rgb, pm, rm)
    from photohair.validate.report import BOTH_RGB, PHOTO_ONLY_RGB, RENDER_ONLY_RGB
    assert tuple(img[0, 0]) == PHOTO_ONLY_RGB and tuple(img[0, 1]) == BOTH_RGB and tuple(img[0, 2]) == RENDER_ONLY_RGB
    assert tuple(img[3, 3]) == (70, 70, 70)


def test_orientation_image_hue_follows_angle():
    ang = np.array([[0.0, np.pi / 2, np.pi - 1e-3]], np.float32)
    img = orientation_image(ang, np.ones_like(ang), np.ones_like(ang, bool)).astype(int)
    # 0 and ~180 degrees are the same orientation: same (red) colour; 90 degrees is cyan
    assert np.abs(img[0, 0] - img[0, 2]).max() <= 12 and img[0, 0, 0] > 200
    assert img[0, 1, 0] < 60 and img[0, 1, 2] > 200
    assert orientation_image(ang, np.ones_like(ang), np.zeros_like(ang, bool)).max() == 0


# ---------------------------------------------------------------- registration and errors
def test_landmark_registration_when_project_has_none(tmp_path):
    from photohair.head import default_head

    p = load_project(SAMPLE)
    reg = p.photo.registration
    head = default_head()
    from photohair.photo import Registration
    r = Registration.from_dict(reg)
    lms = {k: tuple(np.ravel(r.to_pixels(np.asarray(v)))) for k, v in head.landmarks.items() if k != "ear"}
    shutil.copy(ROOT / "samples" / "photos" / "synthetic_bob01_side.png", tmp_path / "bob.png")
    q = p.with_photo(image=str(tmp_path / "bob.png"), registration=None, landmarks_px=lms)
    save_project(q, tmp_path / "q.project.json")
    res = make_report(tmp_path / "q.project.json", tmp_path / "out", build=fake_build)
    got = res.data["registration"]
    assert got["source"] == "landmarks" and got["rms_px"] < 1e-6
    expect = register_landmarks(head.landmarks, lms).registration
    assert got["scale_px_per_m"] == pytest.approx(expect.scale_px_per_m)
    assert got["scale_px_per_m"] == pytest.approx(r.scale_px_per_m, rel=1e-9)
    assert got["translation_px"] == pytest.approx(list(r.translation_px), abs=1e-6)


def test_errors_name_the_problem(tmp_path):
    p = load_project(SAMPLE)
    save_project(dataclasses.replace(p, photo=None), tmp_path / "nophoto.project.json")
    with pytest.raises(ReportError, match="no photo block"):
        make_report(tmp_path / "nophoto.project.json", tmp_path / "o1", build=fake_build)
    shutil.copy(ROOT / "samples" / "photos" / "synthetic_bob01_side.png", tmp_path / "bob.png")
    save_project(p.with_photo(image=str(tmp_path / "bob.png"), registration=None, landmarks_px={}),
                 tmp_path / "noreg.project.json")
    with pytest.raises(ReportError, match="neither a registration nor 2\\+ clicked landmarks"):
        make_report(tmp_path / "noreg.project.json", tmp_path / "o2", build=fake_build)
    nostrand = dataclasses.replace(p, strokes=tuple(s for s in p.strokes if s.kind != "strand"))
    save_project(nostrand.with_photo(image=str(tmp_path / "bob.png")), tmp_path / "nostrand.project.json")
    with pytest.raises(ReportError, match="no strand stroke"):
        make_report(tmp_path / "nostrand.project.json", tmp_path / "o3", build=fake_build)


# ---------------------------------------------------------------- in a real browser
class _Dom(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.numbers, self.body = [], {}, {}
        self._key = None
        self._text = ""

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a)
        if tag == "body":
            self.body = a
        for attr in ("data-metric", "data-setting", "data-timing"):
            if attr in a:
                self._key, self._text = (attr, a[attr]), ""

    def handle_data(self, data):
        if self._key:
            self._text += data

    def handle_endtag(self, tag):
        if self._key and tag in ("td", "b"):
            self.numbers.setdefault(self._key, []).append(self._text.strip())
            self._key = None


@pytest.mark.browser
def test_report_in_headless_chromium(report, tmp_path):
    res, _ = report
    url = res.html_path.resolve().as_uri()
    dom = page_dom(url, tmp_path / "chromium-profile", _Dom())
    assert dom.body.get("data-ready") == "1", "the page's load handler did not run"
    assert len(dom.imgs) >= 8
    for img in dom.imgs:
        assert img.get("data-decoded") == "1" and int(img.get("data-natural-width", 0)) > 0, img.get("alt")
    data = res.data
    for (attr, key), texts in dom.numbers.items():
        if attr == "data-metric":
            ref = (data["metrics"][key] if key in data["metrics"]
                   else data["chamfer_per_stroke_px"][int(key.split(".")[1])])
        elif attr == "data-setting":
            ref = data["settings"][key]
        else:
            ref = data["timings_s"][key]
        for t in texts:
            if ref is None:
                assert t == "n/a"
            elif isinstance(ref, bool):
                assert t == str(ref).lower()
            elif isinstance(ref, (int, float)):
                assert float(t) == pytest.approx(ref, rel=1e-3, abs=1e-12), (key, t, ref)
            elif isinstance(ref, list):
                assert [float(x) for x in t.split(",")] == pytest.approx(ref, rel=1e-3)
    assert {k for (a, k) in dom.numbers if a == "data-metric"} >= set(METRIC_DEFINITIONS)
    assert {k for (a, k) in dom.numbers if a == "data-setting"} == set(data["settings"])


@pytest.mark.browser
def test_report_screenshot_shows_the_page(report, tmp_path):
    res, _ = report
    img = screenshot(res.html_path.resolve().as_uri(), tmp_path / "chromium-profile", 1400,
                     1800).astype(float)
    # the photo (first figure) is drawn: the top-left panel area is not blank page background
    assert img[130:560, 20:440].std() > 20


def test_report_with_the_real_builder(tmp_path):
    """The whole pipeline (photohair.style.build_hairstyle) with reduced settings: the render lies
    on the photo (the hair masks overlap) and every metric is a finite number."""
    pytest.importorskip("photohair.style")
    res = make_report(SAMPLE, tmp_path, settings={"guides": 30, "strands": 600})
    m = res.data["metrics"]
    assert all(v is not None and np.isfinite(v) for v in m.values()), m
    assert m["silhouette_iou"] > 0.2
    # the closed silhouettes (what the boundary F compares) overlap too
    from photohair.validate.metrics import closed_silhouette, silhouette_iou
    cmp = res.comparison
    assert silhouette_iou(closed_silhouette(cmp.render_mask), closed_silhouette(cmp.photo_mask)) > 0.2
    assert res.data["hairstyle"] == {"strands": 600, "guides": 30}
    assert len(res.data["examples"]) == len(load_project(SAMPLE).strand_strokes)
    assert all(e["params"]["length_m"] > 0 for e in res.data["examples"])


# ---------------------------------------------------------------- issue 14: big and empty
@pytest.mark.slow
def test_camera_sized_photo_is_reported_on_a_capped_copy(tmp_path, report):
    """A 24 MP photo (6000 px wide) works: the report runs on a 4096 px copy (issue 14 item 7)."""
    import cv2

    from photohair.validate.report import MAX_WORKING_SIDE_PX
    p = load_project(SAMPLE)
    small = cv2.imread(p.photo.image, cv2.IMREAD_UNCHANGED)
    h, w = small.shape[:2]
    k = 6000 / w
    big = cv2.resize(small, (6000, round(h * k)), interpolation=cv2.INTER_CUBIC)
    cv2.imwrite(str(tmp_path / "big.png"), big)
    reg = dict(p.photo.registration)
    c = 0.5 * (k - 1)
    reg["scale_px_per_m"] *= k
    reg["translation_px"] = [reg["translation_px"][0] * k + c, reg["translation_px"][1] * k + c]
    save_project(p.with_photo(image=str(tmp_path / "big.png"), registration=reg),
                 tmp_path / "big.project.json")
    res = make_report(tmp_path / "big.project.json", tmp_path / "out", build=fake_build)
    ph = res.data["photo"]
    assert ph["file_width_px"] == 6000 and max(ph["width_px"], ph["height_px"]) == MAX_WORKING_SIDE_PX
    ref = report[0].data["metrics"]
    m = res.data["metrics"]
    assert m["silhouette_iou"] == pytest.approx(ref["silhouette_iou"], abs=0.03)
    # chamfer is in working pixels: the same in photo-relative terms
    scale = ph["width_px"] / report[0].data["photo"]["width_px"]
    assert m["chamfer_px"] / scale == pytest.approx(ref["chamfer_px"], abs=1.0)


def test_empty_render_is_a_clear_report_error(tmp_path):
    """Registration 0.001 px/m: no hair pixel; a ReportError naming it, no NaN crash (item 8)."""
    p = load_project(SAMPLE)
    reg = dict(p.photo.registration, scale_px_per_m=0.001)
    save_project(p.with_photo(registration=reg), tmp_path / "tiny.project.json")
    with pytest.raises(ReportError, match="registration") as e:
        make_report(tmp_path / "tiny.project.json", tmp_path / "out", build=fake_build)
    assert "covers no pixel" in str(e.value)
    assert not (tmp_path / "out").exists()  # nothing half-written
