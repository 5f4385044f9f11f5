"""The HTML page of the validation report (issue 6, part 7): one self-contained page (every image
a base64 data URI, a few lines of inline JS for the blend slider), each number tagged with a
``data-metric`` / ``data-param`` / ``data-setting`` / ``data-timing`` / ``data-registration``
attribute whose key is the JSON's."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from photohair.validate.compare import METRIC_DEFINITIONS, Comparison
from photohair.validate.report_images import (BOTH_RGB, PHOTO_ONLY_RGB, RENDER_ONLY_RGB, _data_uri, _draw_curves,
                                              _hue_wheel, _on_grey, mask_difference_image, orientation_image,
                                              outline_agreement_image, OUTLINE_RGB)

__all__ = ["report_html", "page_images"]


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


def page_images(cmp: Comparison, render) -> dict:
    """The report page's pictures, encoded as data URIs (the costly part of the page at a
    camera-sized photo's working size: made once per report)."""
    prgb = cmp.photo_rgb
    return {
        "photo": _data_uri(_draw_curves(prgb, cmp.traced_px, (255, 40, 40)), "jpeg"),
        "plain_photo": _data_uri(prgb, "jpeg"),
        "render": _data_uri(_draw_curves(_on_grey(render.rgba), cmp.projected_px,
                                         (20, 160, 255), 1), "jpeg"),
        "composite": _data_uri(cmp.render_rgb, "jpeg"),
        "difference": _data_uri(mask_difference_image(prgb, cmp.photo_mask, cmp.render_mask),
                                "png"),
        "photo_orientation": _data_uri(orientation_image(cmp.photo_angle_rad, cmp.photo_coherence,
                                                         cmp.photo_mask), "png"),
        "render_orientation": _data_uri(orientation_image(cmp.render_angle_rad,
                                                          cmp.render_coherence, cmp.render_mask),
                                        "png"),
        "wheel": _data_uri(_hue_wheel(), "png"),
        "outline": _data_uri(outline_agreement_image(prgb, cmp.photo_mask, cmp.render_mask,
                                                     tolerance_px=cmp.boundary.tolerance_px, scale=1), "png"),
    }


def report_html(data: dict, cmp: Comparison, images: dict) -> str:
    """The page of a report: ``data`` is the report's JSON, ``cmp`` its comparison, ``images``
    its pictures (:func:`page_images`)."""
    photo_uri, plain_photo_uri = images["photo"], images["plain_photo"]
    render_uri, comp_uri, diff_uri = images["render"], images["composite"], images["difference"]
    o_p, o_r, wheel = images["photo_orientation"], images["render_orientation"], images["wheel"]
    outline_uri, tol = images["outline"], cmp.boundary.tolerance_px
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
    okey = "".join(f'<span style="background:rgb{OUTLINE_RGB[k]}"></span>{t}' for k, t in (
        ("photo_matched", "photo's, matched"), ("photo_missed", "photo's, missed"),
        ("render_matched", "render's, matched"), ("render_missed", "render's, missed")))
    parts.append(_fig(outline_uri, f"Outlines of the closed silhouettes (boundary F): matched where the other "
                      f"outline lies within {tol:g} px. <span class=key>{okey}</span>", "outline agreement"))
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
