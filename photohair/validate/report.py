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

The page is :mod:`photohair.validate.report_page`, its pictures
:mod:`photohair.validate.report_images`; the photo's registration, working copy and colour come
from :mod:`photohair.validate.photo_project` (as ``propose`` and ``fit`` see them).
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from photohair.errors import PhotohairError, ReportError
from photohair.validate.compare import METRIC_DEFINITIONS, Comparison, compare_to_photo, project_strands_px, render_for_photo
from photohair.validate.photo_project import (MAX_WORKING_SIDE_PX, photo_hair_colour, project_registration,
                                              scaled_registration, working_photo)
from photohair.validate.report_images import (BOTH_RGB, PHOTO_ONLY_RGB, RENDER_ONLY_RGB, mask_difference_image,
                                              orientation_image)
from photohair.validate.report_page import page_images, report_html

__all__ = ["ReportResult", "make_report", "write_report", "mask_difference_image", "orientation_image",
           "build_hairstyle", "working_photo", "scaled_registration", "MAX_WORKING_SIDE_PX",
           "PHOTO_ONLY_RGB", "RENDER_ONLY_RGB", "BOTH_RGB"]

#: Longest side (px) of the render the colour calibration measures (the median needs no more).
CALIBRATION_SIDE_PX = 640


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
    reg, reg_info = project_registration(project, head, (orig_h, orig_w))
    if px_scale != 1.0:  # the registration is in the file's pixels; the work is on the copy
        reg = scaled_registration(reg, px_scale)
        reg_info["working_scale"] = px_scale
    timings["registration"] = time.perf_counter() - t
    from photohair.photo.profile import check_profile_view

    rms = reg_info.get("rms_px")
    if rms is None and len(project.photo.landmarks_px) >= 3:  # how well the clicks fit this camera at all
        from photohair.photo import register_landmarks

        rms = register_landmarks(head.landmarks, project.photo.landmarks_px, yaw_rad=reg.yaw_rad,
                                 depths_m=head.landmark_depths_m).rms_px
    profile = check_profile_view(photo, landmark_rms_px=rms, registration=reg, head=head)

    t = stage("mask_colour", 0.15)
    strand_uv = [np.asarray(s.points, np.float64) for s in project.strand_strokes]
    from photohair.head.body import body_for_head
    from photohair.photo.turned import side_view_to_photo

    body = body_for_head(head, project.body)
    strand_px = [side_view_to_photo(s, "strand", reg, head, body) for s in strand_uv]
    try:
        pmask = hair_mask(photo, strand_px)
    except PhotohairError as exc:
        raise ReportError(f"hair mask: {exc}") from exc
    colour = photo_hair_colour(project, photo, pmask)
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
    cmp = compare_to_photo(photo, reg, render, strand_uv, projected, photo_mask=pmask, head=head,
                           body=body)
    timings["compare"] = time.perf_counter() - t

    t = stage("write", 0.9)
    out.mkdir(parents=True, exist_ok=True)
    from photohair.io import project_to_dict
    from photohair.io.project_file import project_digest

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
    html_path, json_path = out / "report.html", out / "report.json"
    images = page_images(cmp, render)  # the page's pictures, encoded once
    timings["write"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t_all
    data["timings_s"] = _jsonable(timings)
    page = report_html(data, cmp, images)  # the page's timings are the JSON's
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
