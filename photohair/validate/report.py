"""The side-by-side validation report of a photo project (paper Section 4; issue 6, parts 6-7).

:func:`make_report` runs the whole photo pipeline for a project file: load the project and its
photo, take the registration from the project (or fit it to the clicked landmarks), segment the
hair seeded by the traced strand strokes, take the hair colour from the photo (k-means in CIELAB,
unless the project holds a manual colour), build the head of hair
(:func:`photohair.style.build_hairstyle`), render it from the registered camera at the photo's
resolution, compare it with the photo (:func:`photohair.validate.compare.compare_to_photo`), and
write ``report.html`` (one self-contained page: every image is a base64 data URI, a few lines of
inline JS for the blend slider, no network) and ``report.json`` (every number, the inferred
strand parameters of each example stroke, the project settings and the timings).  Every number
on the page carries a ``data-metric`` / ``data-param`` / ``data-setting`` / ``data-timing``
attribute whose key is the JSON's, so a test can check one against the other.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import cv2
import numpy as np

from photohair.errors import PhotohairError, ReportError
from photohair.validate.compare import (METRIC_DEFINITIONS, Comparison, compare_to_photo, project_strands_px,
                                        render_for_photo)

__all__ = ["ReportResult", "make_report", "write_report", "mask_difference_image", "orientation_image",
           "build_hairstyle", "working_photo", "scaled_registration", "MAX_WORKING_SIDE_PX"]

#: Longest side (px) of the render the colour calibration measures (the median needs no more).
CALIBRATION_SIDE_PX = 640

#: Colours of the mask-difference picture (sRGB 0..255): photo only, render only, both.
PHOTO_ONLY_RGB = (235, 110, 20)
RENDER_ONLY_RGB = (30, 120, 240)
BOTH_RGB = (250, 250, 250)


@dataclass(frozen=True, eq=False)
class ReportResult:
    """What :func:`make_report` wrote.

    Attributes
    ----------
    html_path, json_path : Path
        ``out_dir/report.html`` and ``out_dir/report.json``.
    comparison : Comparison
        The numbers and images.
    data : dict
        The JSON content.
    timings_s : dict
        Seconds per stage (``load``, ``registration``, ``mask_colour``, ``build``, ``render``,
        ``compare``, ``write``, ``total``).
    """

    html_path: Path
    json_path: Path
    comparison: Comparison
    data: dict
    timings_s: dict


def build_hairstyle(project, *, head=None, progress=None):
    """The full head of hair of a project: :func:`photohair.style.build_hairstyle` (imported lazily)."""
    from photohair.style import build_hairstyle as _build

    return _build(project, head=head, progress=progress)


# --------------------------------------------------------------------------------------------
# pictures


def mask_difference_image(photo_rgb, photo_mask, render_mask) -> np.ndarray:
    """Photo-only, render-only and common hair pixels in three colours over the dimmed photo.

    Returns
    -------
    (H, W, 3) uint8
        ``PHOTO_ONLY_RGB`` where only the photo has hair, ``RENDER_ONLY_RGB`` where only the
        render has, ``BOTH_RGB`` where both do; elsewhere the photo at 35 % brightness.
    """
    pm, rm = np.asarray(photo_mask, bool), np.asarray(render_mask, bool)
    out = (np.asarray(photo_rgb, np.float32) * 0.35).astype(np.uint8)
    out[pm & ~rm] = PHOTO_ONLY_RGB
    out[rm & ~pm] = RENDER_ONLY_RGB
    out[pm & rm] = BOTH_RGB
    return out


def orientation_image(angle_rad, coherence, mask) -> np.ndarray:
    """Orientation map: hue = strand angle (0..180 degrees), value = coherence, black outside mask.

    Returns
    -------
    (H, W, 3) uint8 sRGB
    """
    a = np.nan_to_num(np.asarray(angle_rad, np.float32)) % np.pi
    m = np.asarray(mask, bool)
    hsv = np.zeros(a.shape + (3,), np.uint8)
    hsv[..., 0] = np.round(a / np.pi * 179).astype(np.uint8)
    hsv[..., 1] = 230
    hsv[..., 2] = np.where(m, np.round(80 + 175 * np.clip(np.asarray(coherence, np.float32), 0, 1)), 0).astype(np.uint8)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)


def _hue_wheel(size_px: int = 96) -> np.ndarray:
    y, x = np.mgrid[0:size_px, 0:size_px] - (size_px - 1) / 2
    ang = np.mod(np.arctan2(y, x), np.pi)  # y down, as the fields
    r = np.hypot(x, y)
    img = orientation_image(ang, np.ones_like(ang), (r < size_px / 2) & (r > size_px / 5))
    img[(r >= size_px / 2) | (r <= size_px / 5)] = 255
    return img


def _draw_curves(rgb, curves, colour, thickness=2) -> np.ndarray:
    out = np.ascontiguousarray(rgb).copy()
    for c in curves:
        p = np.round(np.asarray(c) * 16).astype(np.int32)
        cv2.polylines(out, [p], False, colour, thickness, cv2.LINE_AA, shift=4)
    return out


def _data_uri(rgb, fmt: str = "png", quality: int = 90) -> str:
    bgr = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR)
    if fmt == "jpeg":
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
        mime = "image/jpeg"
    else:
        ok, buf = cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, 6])
        mime = "image/png"
    if not ok:  # pragma: no cover - OpenCV encoders do not fail on uint8 RGB
        raise ReportError(f"could not encode a {fmt} image of shape {np.shape(rgb)}")
    return f"data:{mime};base64," + base64.b64encode(buf.tobytes()).decode("ascii")


def _on_grey(rgba) -> np.ndarray:
    a = rgba[..., 3:4].astype(np.float32) / 255.0
    return np.round(rgba[..., :3] * a + 232.0 * (1 - a)).astype(np.uint8)


# --------------------------------------------------------------------------------------------
# JSON helpers


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer, int)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if x is None or isinstance(x, str):
        return x
    if hasattr(x, "to_dict"):
        return _jsonable(x.to_dict())
    if hasattr(x, "__dataclass_fields__"):
        return _jsonable({k: getattr(x, k) for k in x.__dataclass_fields__})
    return str(x)


def _fmt(v, digits: int = 4) -> str:
    """The one formatting of numbers on the page (the test parses it back)."""
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return html.escape(str(v))


def _example_params(hairstyle) -> list:
    out = []
    for i, ex in enumerate(getattr(hairstyle, "examples", ()) or ()):
        params = getattr(ex, "params", None)
        rep = getattr(ex, "report", None)
        rep = rep.to_dict() if hasattr(rep, "to_dict") else rep
        out.append({"index": i, "params": _jsonable(params) if params is not None else None,
                    "report": _jsonable(rep) if rep is not None else None})
    return out


def _example_strands(hairstyle):
    exs = getattr(hairstyle, "examples", ()) or ()
    pts = [getattr(e, "points_m", None) for e in exs]
    if pts and all(p is not None for p in pts):
        return pts
    return None


def _param_rows(ex: dict) -> tuple:
    """An example's parameters split for the page: (short, raw) lists of (key, value) rows.

    ``short``: the physical parameters and the scalar findings of the inference (numbers,
    strings, flags, small vectors); ``raw``: whatever comes from a longer list (sample points,
    per-segment values), shown behind a collapsible element.
    """
    short, raw = [], []
    for part in ("params", "report"):
        value = ex.get(part)
        if not isinstance(value, dict):
            short.append((part, value))
            continue
        for k, v in value.items():
            rows = _flatten(f"{part}.{k}", v)
            small = (not isinstance(v, (list, dict))
                     or (isinstance(v, list) and len(rows) == 1 and rows[0][0] == f"{part}.{k}"))
            (short if small else raw).extend(rows)
    return short, raw


def _param_row(index, key_, v) -> str:
    val = ", ".join(_fmt(x) for x in v) if isinstance(v, list) else _fmt(v)
    return (f'<tr><td>{html.escape(key_)}</td><td class=num data-param="{index}.'
            f'{html.escape(key_)}">{val}</td></tr>')


def _flatten(prefix: str, d) -> list:
    rows = []
    if isinstance(d, dict):
        for k, v in d.items():
            rows += _flatten(f"{prefix}.{k}" if prefix else str(k), v)
    elif isinstance(d, list) and d and all(isinstance(v, (int, float)) or v is None for v in d) and len(d) <= 4:
        rows.append((prefix, d))
    elif isinstance(d, list):
        for i, v in enumerate(d[:50]):
            rows += _flatten(f"{prefix}[{i}]", v)
    else:
        rows.append((prefix, d))
    return rows


# --------------------------------------------------------------------------------------------
# the pipeline


#: The report works on a copy of the photo at most this many pixels on a side (the largest the
#: registered camera renders); a 24 MP camera photo is downscaled, its registration with it.
MAX_WORKING_SIDE_PX = 4096


def working_photo(photo, max_side_px: int = MAX_WORKING_SIDE_PX):
    """``(photo, scale)``: the photo itself (scale 1) or a copy downscaled (INTER_AREA) so
    that its longer side is ``max_side_px``; ``scale`` = new pixels per file pixel."""
    from photohair.photo.load import Photo

    h, w = photo.rgb.shape[:2]
    if max(h, w) <= max_side_px:
        return photo, 1.0
    f = max_side_px / max(h, w)
    nw, nh = max(1, round(w * f)), max(1, round(h * f))
    rgb = cv2.resize(photo.rgb, (nw, nh), interpolation=cv2.INTER_AREA)
    alpha = None if photo.alpha is None else cv2.resize(photo.alpha, (nw, nh),
                                                         interpolation=cv2.INTER_AREA)
    return Photo(rgb, alpha, photo.path, photo.bit_depth), nw / w


def scaled_registration(reg, f: float):
    """The registration onto the photo resized by ``f`` (pixel centres: x' = f x + (f - 1) / 2)."""
    from photohair.photo import Registration

    tx, ty = reg.translation_px
    c = 0.5 * (f - 1.0)
    return Registration(reg.scale_px_per_m * f, reg.rotation_rad, (tx * f + c, ty * f + c),
                        reg.mirror)


def _registration(project, head, photo_hw):
    from photohair.photo import Registration, register_landmarks

    blk = project.photo
    if blk.registration is not None:
        return Registration.from_dict(blk.registration), {"source": "project"}
    if len(blk.landmarks_px) >= 2:
        fit = register_landmarks(head.landmarks, blk.landmarks_px, weights=blk.landmark_weights or None)
        return fit.registration, {"source": "landmarks", "rms_px": fit.rms_px,
                                  "residuals_px": dict(fit.residuals_px) if isinstance(fit.residuals_px, Mapping)
                                  else _jsonable(fit.residuals_px)}
    raise ReportError(f"the project's photo {blk.image} has neither a registration nor 2+ clicked landmarks; "
                      "register the photo (drag/scale it or click landmarks) before making a report")


def _colour(project, photo, mask):
    from photohair.photo import HairColour, extract_hair_colour

    blk = project.photo
    if blk.hair_colour is not None and blk.hair_colour.get("source") == "manual":
        return HairColour.from_dict(blk.hair_colour)
    return extract_hair_colour(photo, mask)


def make_report(project_path, out_dir, *, progress: Callable[[str, float], Any] | None = None,
                settings: Mapping | None = None, build: Callable | None = None) -> ReportResult:
    """Build, render and compare a photo project, and write ``report.html`` + ``report.json``.

    ``out_dir`` is written whole or not at all (:func:`photohair.io.atomic.atomic_output_dir`):
    the files go to a folder beside it that replaces it once complete, under an exclusive lock,
    so a failed or killed report leaves the previous one as it was.

    Parameters
    ----------
    project_path : path-like
        A project file (``*.project.json``) with a ``photo`` block and strand strokes.
    out_dir : path-like
        Folder for ``report.html`` and ``report.json`` (created).
    progress : callable(stage: str, fraction: float), optional
        Called at the start of each stage, fraction in 0..1.
    settings : mapping, optional
        Setting overrides applied to the project (e.g. ``{"guides": 40, "strands": 2000}``).
    build : callable(project, *, head, progress) -> Hairstyle, optional
        The hairstyle builder; :func:`photohair.style.build_hairstyle` by default.

    Returns
    -------
    ReportResult

    Raises
    ------
    ReportError
        No photo, no registration/landmarks, no strand stroke, or a stage failed (the message
        names the stage and the cause).
    ProjectFileError
        The project file is malformed or its mesh/photo is missing.
    OutputError
        ``out_dir`` is unusable (an existing file, a read-only parent, somebody else's files) or
        another process writes it now; raised before any work.
    """
    import dataclasses

    from photohair.io.atomic import atomic_output_dir

    with atomic_output_dir(out_dir, kind="report",
                           params={"settings": dict(settings or {})}) as out:
        res = write_report(project_path, out.staging, progress=progress, settings=settings,
                           build=build)
        out.meta["project_sha256"] = res.data.get("project_sha256")
    return dataclasses.replace(res, html_path=out.final(res.html_path.name),
                               json_path=out.final(res.json_path.name))


def write_report(project_path, out_dir, *, progress=None, settings=None,
                 build=None) -> ReportResult:
    """:func:`make_report` writing straight into ``out_dir``, a folder the caller makes whole
    (:func:`make_report`'s staging folder, or a batch task's, issue 15); same parameters."""
    from photohair.style.hairstyle import load_project_head
    from photohair.io import load_project
    from photohair.photo import hair_mask, load_photo

    t_all = time.perf_counter()
    timings: dict[str, float] = {}
    report_progress = progress or (lambda stage, f: None)
    out = Path(out_dir)
    project_path = Path(project_path)

    def stage(name, frac):
        report_progress(name, frac)
        return time.perf_counter()

    t = stage("load", 0.0)
    project = load_project(project_path, require_files=True)
    if settings:
        project = project.with_settings(**dict(settings))
    if project.photo is None:
        raise ReportError(f"{project_path}: the project has no photo block; a report compares a render with a photo")
    if not project.strand_strokes:
        raise ReportError(f"{project_path}: the project has no strand stroke to build hair from and compare with")
    photo = load_photo(project.photo.image)
    orig_h, orig_w = photo.rgb.shape[:2]
    photo, px_scale = working_photo(photo)
    head = load_project_head(project)  # cached: a batch worker reads each head once
    h, w = photo.rgb.shape[:2]
    timings["load"] = time.perf_counter() - t

    t = stage("registration", 0.1)
    reg, reg_info = _registration(project, head, (orig_h, orig_w))
    if px_scale != 1.0:  # the registration is in the file's pixels; the work is on the copy
        reg = scaled_registration(reg, px_scale)
        reg_info["working_scale"] = px_scale
    timings["registration"] = time.perf_counter() - t
    from photohair.photo.profile import check_profile_view

    rms = reg_info.get("rms_px")
    if rms is None and len(project.photo.landmarks_px) >= 3:  # how well the clicks fit a side view at all
        from photohair.photo import register_landmarks

        rms = register_landmarks(head.landmarks, project.photo.landmarks_px).rms_px
    profile = check_profile_view(photo, landmark_rms_px=rms, registration=reg, head=head)

    t = stage("mask_colour", 0.15)
    strand_uv = [np.asarray(s.points, np.float64) for s in project.strand_strokes]
    strand_px = [np.asarray(reg.to_pixels(s), np.float64).reshape(-1, 2) for s in strand_uv]
    try:
        pmask = hair_mask(photo, strand_px)
    except PhotohairError as exc:
        raise ReportError(f"hair mask: {exc}") from exc
    colour = _colour(project, photo, pmask)
    timings["mask_colour"] = time.perf_counter() - t

    t = stage("build", 0.25)
    builder = build or build_hairstyle
    try:
        hairstyle = builder(project, head=head,
                            progress=lambda s, f: report_progress(f"build: {s}", 0.25 + 0.45 * f))
    except PhotohairError as exc:
        if getattr(exc, "point_uv", None) is None:
            raise
        from photohair.validate.photo_project import photo_px_error
        raise type(exc)(photo_px_error(exc, reg)) from exc
    except ImportError as exc:
        raise ReportError(f"cannot build the hair: photohair.style is not available ({exc})") from exc
    timings["build"] = time.perf_counter() - t

    t = stage("render", 0.7)
    kw = {} if getattr(hairstyle, "strand_widths_m", None) is not None else {"widths_m": project.settings.strand_width_m}
    render = None
    calibration = None
    render_colour = colour  # the photo's colours, then calibrated for the render
    if pmask.any():
        # the render's hair, under this lighting, gets the photo's median hair colour; the median
        # needs no full resolution, so large photos are calibrated on a render of at most
        # CALIBRATION_SIDE_PX
        from photohair.validate.calibrate import calibrate_colour
        from photohair.validate.metrics import _median_lab

        f = min(1.0, CALIBRATION_SIDE_PX / max(w, h))
        reg_c, wc, hc = ((reg, w, h) if f >= 1.0 else
                         (reg.scaled_about(f, (-0.5, -0.5)), max(1, round(w * f)), max(1, round(h * f))))
        calibration = calibrate_colour(lambda c: render_for_photo(hairstyle, head, reg_c, wc, hc, colour=c, **kw),
                                       _median_lab(photo.rgb, pmask), colour)
        if calibration.render.hair_mask is not None and calibration.render.hair_mask.any():
            render_colour = calibration.colour
            if f >= 1.0:
                render = calibration.render
        else:
            calibration = None
    if render is None:
        render = render_for_photo(hairstyle, head, reg, w, h, colour=render_colour, **kw)
    if render.hair_mask is not None and not render.hair_mask.any():
        raise ReportError(
            f"the hair rendered from the photo's camera covers no pixel of the {w} x {h} photo "
            f"(registration {reg.scale_px_per_m:.4g} px/m, translation "
            f"({reg.translation_px[0]:.0f}, {reg.translation_px[1]:.0f}) px): the head is outside "
            f"the photo or too small in it; fix the registration (drag/scale it or click "
            f"landmarks)")
    timings["render"] = time.perf_counter() - t

    t = stage("compare", 0.8)
    ex = _example_strands(hairstyle)
    projected = project_strands_px(ex if ex is not None else np.asarray(hairstyle.guides_m), reg, w, h)
    cmp = compare_to_photo(photo, reg, render, strand_uv, projected, photo_mask=pmask)
    timings["compare"] = time.perf_counter() - t

    t = stage("write", 0.9)
    out.mkdir(parents=True, exist_ok=True)
    from photohair.io import project_to_dict
    from photohair.io.atomic import project_digest

    pdict = project_to_dict(project, base_dir=project_path.parent)
    data = {
        "format": "photohair-report",
        "version": 1,
        "project": str(project_path),
        "project_sha256": project_digest(project),
        "photo": {"image": str(project.photo.image), "width_px": w, "height_px": h,
                  "file_width_px": orig_w, "file_height_px": orig_h, "working_scale": px_scale},
        "registration": {**reg.to_dict(), **_jsonable(reg_info)},
        "metrics": cmp.metrics(),
        "warnings": [profile.message] if profile.far_from_profile else [],
        "profile_view": profile.to_dict(),
        "metric_definitions": {k: {"name": n, "definition": d, "range": r}
                               for k, (n, d, r) in METRIC_DEFINITIONS.items()},
        "boundary_tolerance_px": cmp.boundary.tolerance_px,
        "chamfer_per_stroke_px": list(cmp.chamfer_per_stroke_px),
        "colour": {"photo": _jsonable(colour.to_dict()) if hasattr(colour, "to_dict") else _jsonable(colour),
                   "photo_median_srgb": _jsonable(cmp.photo_median_srgb),
                   "render_median_srgb": _jsonable(cmp.render_median_srgb),
                   "calibration": None if calibration is None else _jsonable(calibration.to_dict())},
        "mask_pixels": {"photo": int(cmp.photo_mask.sum()), "render": int(cmp.render_mask.sum()),
                        "both": int((cmp.photo_mask & cmp.render_mask).sum())},
        "examples": _example_params(hairstyle),
        "settings": _jsonable(pdict.get("settings", {})),
        "hairstyle": {"strands": int(np.shape(getattr(hairstyle, "strands_m", np.zeros((0,))))[0]),
                      "guides": int(np.shape(hairstyle.guides_m)[0])},
        "hairstyle_timings_s": _jsonable(dict(getattr(hairstyle, "timings", {}) or {})),
        "render_timings_s": _jsonable(dict(render.timings_s)),
        "timings_s": {},
    }
    timings["write"] = time.perf_counter() - t  # refined below, after the page is written
    html_path, json_path = out / "report.html", out / "report.json"
    t_w = time.perf_counter()
    timings["total"] = time.perf_counter() - t_all
    data["timings_s"] = _jsonable(timings)
    page = _html(data, cmp, render, colour)
    timings["write"] += time.perf_counter() - t_w
    timings["total"] = time.perf_counter() - t_all
    data["timings_s"] = _jsonable(timings)
    page = _html(data, cmp, render, colour)  # again, so that the page's timings equal the JSON's
    _atomic_write(html_path, page)
    _atomic_write(json_path, json.dumps(data, indent=1, allow_nan=False))
    report_progress("done", 1.0)
    return ReportResult(html_path, json_path, cmp, data, timings)


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise ReportError(f"cannot write {path}: {exc}") from exc


# --------------------------------------------------------------------------------------------
# the page

_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:20px;background:#fafafa;color:#222}
h1{font-size:22px;margin:0 0 4px} h2{font-size:17px;margin:22px 0 8px;border-bottom:1px solid #ccc}
.row{display:flex;gap:12px;flex-wrap:wrap;align-items:flex-start}
figure{margin:0;background:#fff;border:1px solid #ddd;padding:6px}
figure img{display:block;max-width:420px;max-height:560px;width:auto;height:auto}
figcaption{font-size:13px;color:#444;margin-top:4px;max-width:420px}
.stack{position:relative;display:inline-block}
.stack img.top{position:absolute;left:0;top:0;width:100%;height:100%;max-width:none;max-height:none}
table{border-collapse:collapse;font-size:13px;background:#fff}
td,th{border:1px solid #ddd;padding:3px 8px;text-align:left;vertical-align:top}
td.num{text-align:right;font-variant-numeric:tabular-nums;font-weight:600}
.sw{display:inline-block;width:56px;height:40px;border:1px solid #888;margin-right:4px}
.key span{display:inline-block;width:12px;height:12px;border:1px solid #666;margin:0 4px 0 12px;vertical-align:middle}
.note{font-size:13px;color:#555;max-width:900px}
.warn{margin:10px 0;padding:8px 12px;background:#fff4d6;border:1px solid #e0a800;max-width:900px;font-size:14px}
"""

_JS = """
function setBlend(v){document.getElementById('ovl-top').style.opacity=v/100;
 document.getElementById('blend-val').textContent=v+'% render';}
window.addEventListener('load',function(){
 var imgs=document.getElementsByTagName('img');
 for(var i=0;i<imgs.length;i++){imgs[i].setAttribute('data-natural-width',imgs[i].naturalWidth);
  imgs[i].setAttribute('data-decoded',imgs[i].complete&&imgs[i].naturalWidth>0?'1':'0');}
 document.body.setAttribute('data-ready','1');});
"""


def _fig(uri, caption, alt, extra=""):
    return (f'<figure><img src="{uri}" alt="{html.escape(alt)}"{extra}>'
            f'<figcaption>{caption}</figcaption></figure>')


def _rgb_css(c) -> str:
    c = np.clip(np.nan_to_num(np.asarray(c, np.float64), nan=0.0), 0, 1)
    return "rgb({},{},{})".format(*[int(round(v * 255)) for v in c])


def _html(data: dict, cmp: Comparison, render, colour) -> str:
    prgb = cmp.photo_rgb
    traced = _draw_curves(prgb, cmp.traced_px, (255, 40, 40))
    photo_uri = _data_uri(traced, "jpeg")
    plain_photo_uri = _data_uri(prgb, "jpeg")
    render_uri = _data_uri(_draw_curves(_on_grey(render.rgba), cmp.projected_px, (20, 160, 255), 1), "jpeg")
    comp_uri = _data_uri(cmp.render_rgb, "jpeg")
    diff_uri = _data_uri(mask_difference_image(prgb, cmp.photo_mask, cmp.render_mask), "png")
    o_p = _data_uri(orientation_image(cmp.photo_angle_rad, cmp.photo_coherence, cmp.photo_mask), "png")
    o_r = _data_uri(orientation_image(cmp.render_angle_rad, cmp.render_coherence, cmp.render_mask), "png")
    wheel = _data_uri(_hue_wheel(), "png")
    m = data["metrics"]
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f"<title>photohair report: {html.escape(Path(data['project']).name)}</title>",
             f"<style>{_CSS}</style><script>{_JS}</script></head><body>",
             f"<h1>photohair validation report</h1><div class=note>project <code>{html.escape(data['project'])}</code>"
             f" &middot; photo <code>{html.escape(data['photo']['image'])}</code> "
             f"({data['photo']['width_px']}x{data['photo']['height_px']} px) &middot; "
             f'IoU <b data-metric="silhouette_iou">{_fmt(m["silhouette_iou"])}</b>, orientation '
             f'<b data-metric="orientation_deg">{_fmt(m["orientation_deg"])}</b> deg, colour &Delta;E '
             f'<b data-metric="colour_ciede2000">{_fmt(m["colour_ciede2000"])}</b></div>']

    for w in data.get("warnings", []):
        parts.append(f'<div class=warn data-warning="profile">&#9888; {html.escape(w)}</div>')
    parts.append("<h2>Photo, render, overlay</h2><div class=row>")
    parts.append(_fig(photo_uri, "Photo with the traced strand strokes (red).", "photo"))
    parts.append(_fig(render_uri, "Render from the registered camera (head in skin colour, projected example "
                      "strands in blue).", "render"))
    parts.append('<figure><div class=stack><img id="ovl-bottom" src="' + plain_photo_uri + '" alt="overlay photo">'
                 '<img id="ovl-top" class=top src="' + comp_uri + '" alt="overlay render" style="opacity:0.5">'
                 '</div><figcaption>Overlay: the render composited on the photo. Blend '
                 '<input type="range" id="blend" min="0" max="100" value="50" oninput="setBlend(this.value)"> '
                 '<span id="blend-val">50% render</span></figcaption></figure></div>')

    parts.append("<h2>Hair masks and orientation</h2><div class=row>")
    key = (f'<span class=key><span style="background:rgb{PHOTO_ONLY_RGB}"></span>photo only'
           f'<span style="background:rgb{RENDER_ONLY_RGB}"></span>render only'
           f'<span style="background:rgb{BOTH_RGB}"></span>both</span>')
    parts.append(_fig(diff_uri, "Mask difference: " + key, "mask difference"))
    parts.append(_fig(o_p, "Photo orientation (structure tensor), hue = strand angle, brightness = confidence, "
                      "inside the photo hair mask.", "photo orientation"))
    parts.append(_fig(o_r, "Render orientation (same estimator) inside the render hair mask.", "render orientation"))
    parts.append(_fig(wheel, "Hue key: the colour of each strand direction.", "orientation key"))
    parts.append("</div>")

    parts.append("<h2>Colour</h2><table><tr><th></th><th>shadow</th><th>base</th><th>highlight</th><th>median</th></tr>")
    pc = data["colour"]["photo"] or {}
    cells = "".join(f'<td><span class=sw style="background:{_rgb_css(pc.get(k, (0, 0, 0)))}"></span></td>'
                    for k in ("shadow", "base", "highlight"))
    parts.append(f"<tr><th>photo ({html.escape(str(pc.get('source', '')))})</th>{cells}"
                 f'<td><span class=sw style="background:{_rgb_css(cmp.photo_median_srgb)}"></span></td></tr>')
    cal = data["colour"].get("calibration")
    cal_txt = ("rendered with the photo colours above, calibrated so that the render's median under this "
               "lighting is the photo's: linear gain " + ", ".join(f"{g:.2f}" for g in cal["gain_linear"])
               + "; CIEDE2000 " + " &rarr; ".join(f"{d:.2f}" for d in cal["ciede2000_steps"])
               if cal else "rendered with the photo colours above")
    parts.append(f'<tr><th>render</th><td colspan=3>{cal_txt}</td>'
                 f'<td><span class=sw style="background:{_rgb_css(cmp.render_median_srgb)}"></span></td></tr></table>')

    parts.append("<h2>Metrics</h2><table><tr><th>metric</th><th>value</th><th>definition</th><th>range</th></tr>")
    for k, (name, definition, rng) in METRIC_DEFINITIONS.items():
        unit = " px" if k == "chamfer_px" else " deg" if k == "orientation_deg" else ""
        extra = f" (tolerance {data['boundary_tolerance_px']:g} px)" if k.startswith("boundary") else ""
        parts.append(f'<tr><td>{html.escape(name)}</td><td class=num data-metric="{k}">{_fmt(m[k])}</td>'
                     f"<td>{html.escape(definition)}{extra}</td><td>{html.escape(rng)}{unit and ''}</td></tr>")
    parts.append("</table><p class=note>SSIM is shown for reference only: on hair it rewards blur (a blurred "
                 "copy scores higher than a crisp copy shifted by two pixels), so do not read a high SSIM as "
                 "a good match. IoU, boundary F, orientation and chamfer say more. The hair masks are "
                 f"photo {data['mask_pixels']['photo']} px, render {data['mask_pixels']['render']} px, both "
                 f"{data['mask_pixels']['both']} px.</p>")
    if data["chamfer_per_stroke_px"]:
        parts.append("<table><tr><th>traced stroke</th><th>chamfer to its strand (px)</th></tr>")
        for i, c in enumerate(data["chamfer_per_stroke_px"]):
            parts.append(f'<tr><td>{i}</td><td class=num data-metric="chamfer_per_stroke_px.{i}">{_fmt(c)}</td></tr>')
        parts.append("</table>")

    parts.append("<h2>Inferred strand parameters (per example stroke)</h2>")
    if data["examples"]:
        for ex in data["examples"]:
            short, raw = _param_rows(ex)
            parts.append(f"<h3 style='font-size:14px'>example {ex['index']}</h3><table>")
            parts += [_param_row(ex["index"], k, v) for k, v in short]
            parts.append("</table>")
            if raw:
                parts.append(f"<details class=raw><summary>raw samples and intermediate values "
                             f"({len(raw)} rows; all of them are in report.json)</summary><table>")
                parts += [_param_row(ex["index"], k, v) for k, v in raw]
                parts.append("</table></details>")
    else:
        parts.append("<p class=note>The hairstyle reported no per-example parameters.</p>")

    parts.append("<h2>Settings, registration, timings</h2><div class=row><table><tr><th>setting</th><th>value</th></tr>")
    for k, v in data["settings"].items():
        val = ", ".join(_fmt(x) for x in v) if isinstance(v, list) else _fmt(v)
        parts.append(f'<tr><td>{html.escape(k)}</td><td class=num data-setting="{html.escape(k)}">{val}</td></tr>')
    parts.append("</table><table><tr><th>registration</th><th>value</th></tr>")
    for k, v in _flatten("", data["registration"]):
        val = ", ".join(_fmt(x) for x in v) if isinstance(v, list) else _fmt(v)
        parts.append(f'<tr><td>{html.escape(k)}</td><td class=num data-registration="{html.escape(k)}">{val}</td></tr>')
    parts.append("</table><table><tr><th>stage</th><th>seconds</th></tr>")
    for k, v in data["timings_s"].items():
        parts.append(f'<tr><td>{html.escape(k)}</td><td class=num data-timing="{html.escape(k)}">{_fmt(v)}</td></tr>')
    parts.append(f"</table></div><p class=note>Hairstyle: {data['hairstyle']['guides']} guides, "
                 f"{data['hairstyle']['strands']} render strands. All numbers are also in report.json.</p>")
    parts.append("</body></html>")
    return "\n".join(parts)
