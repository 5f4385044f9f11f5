"""The results of a batch: ``batch.csv``, ``batch.json`` and the HTML index (issue 15).

One row per project (see :func:`photohair.batch.tasks.execute`): name, status (``ok``,
``failed``, ``skipped`` = up to date from an earlier run), the error message, timings, guide
convergence and, for reports, the image metrics.  ``batch.json`` adds the batch's own facts
(kind, workers, scheduler, counts, wall time).  ``index.html`` is one self-contained page (a few
lines of inline JS, no network) with a thumbnail per project linking its report or summary, and
every column sortable by a click on its header (numbers as numbers; empty cells last) or by the
address (``index.html#sort=silhouette_iou:desc``, a link that opens sorted).  All three
are written atomically, after each finished project and at the end.
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
from pathlib import Path
from urllib.parse import quote

from photohair.batch.tasks import REPORT_METRICS

__all__ = ["COLUMNS", "INTEGER_COLUMNS", "write_tables", "write_index", "ordered_columns",
           "data_frame"]

#: The table's first columns, in this order (other keys follow, sorted).
COLUMNS = ("name", "kind", "status", "error", "error_type", "warning", "wall_s", "guides",
           "guides_converged", "guides_stable", "guides_cut", "strands", "build_s", "solve_s",
           "export_s", "report_s", *REPORT_METRICS, "silhouette_iou_before",
           "boundary_f_score_before", "orientation_deg_before", "fit_s", "fit_evaluations", "fit_stopped", "fitted_project", "previous_status", "project", "output",
           "main_file", "thumbnail", "worker")
#: Columns of whole numbers (counts of guides and strands, fit evaluations).
INTEGER_COLUMNS = ("guides", "guides_converged", "guides_stable", "guides_cut", "strands",
                   "fit_evaluations")
#: Columns of real numbers besides the seconds (every ``*_s`` column): the image metrics.
_FLOAT_COLUMNS = (*REPORT_METRICS, "silhouette_iou_before", "boundary_f_score_before",
                  "orientation_deg_before")
#: Columns of the HTML index (label, key, number format).
#: The error message stands next to the status, so that a failed row says why within the first
#: screen width (the metrics columns run far to the right).
_INDEX_COLUMNS = (("status", "status", None), ("error", "error", None),
                  ("seconds", "wall_s", ".1f"),
                  ("guides", "guides", "d"), ("converged", "guides_converged", "d"),
                  ("stable", "guides_stable", "d"), ("strands", "strands", "d"),
                  ("IoU before fit", "silhouette_iou_before", ".3f"),
                  ("IoU", "silhouette_iou", ".3f"), ("boundary F", "boundary_f_score", ".3f"),
                  ("orientation before fit", "orientation_deg_before", ".1f"),
                  ("orientation (deg)", "orientation_deg", ".1f"),
                  ("colour dE", "colour_ciede2000", ".2f"), ("chamfer (px)", "chamfer_px", ".1f"),
                  ("SSIM", "ssim", ".3f"), ("fit evaluations", "fit_evaluations", "d"),
                  ("fit stopped", "fit_stopped", None))


def _atomic_text(path: Path, text: str) -> None:
    from photohair.io.atomic import atomic_write_bytes

    atomic_write_bytes(path, text.encode("utf-8"))


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


def ordered_columns(rows) -> list[str]:
    """The table's columns: :data:`COLUMNS` first, then any other key of the rows, sorted."""
    keys = set()
    for r in rows:
        keys.update(r)
    return [c for c in COLUMNS if c in keys] + sorted(keys - set(COLUMNS) - {"traceback"})


def data_frame(rows):
    """The table as a pandas DataFrame: one row per project, the columns of ``batch.csv``.

    Counts (:data:`INTEGER_COLUMNS`) are pandas' nullable ``Int64`` and seconds and metrics
    ``float64``, whatever a project lacked (a failed one has no guides: ``<NA>``, no metrics:
    NaN); text columns are what pandas makes of strings.  Needs pandas.
    """
    import pandas as pd

    cols = ordered_columns(rows)
    frame = pd.DataFrame([{k: r.get(k) for k in cols} for r in rows], columns=cols)
    for c in cols:
        if c in INTEGER_COLUMNS:
            frame[c] = frame[c].astype("Int64")
        elif c in _FLOAT_COLUMNS or c.endswith("_s"):
            frame[c] = pd.to_numeric(frame[c], errors="coerce").astype("float64")
    return frame


def write_tables(out: Path, rows: list[dict], meta: dict) -> tuple[Path, Path]:
    """Write ``out/batch.csv`` and ``out/batch.json``; returns their paths."""
    out = Path(out)
    cols = ordered_columns(rows)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
    csv_path, json_path = out / "batch.csv", out / "batch.json"
    _atomic_text(csv_path, buf.getvalue())
    data = {"format": "photohair-batch", "version": 1, **meta, "columns": cols,
            "projects": [_clean(r) for r in rows]}
    _atomic_text(json_path, json.dumps(data, indent=1, allow_nan=False, default=str))
    return csv_path, json_path


_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:20px;background:#fafafa;color:#222}
h1{font-size:22px;margin:0 0 6px} .note{font-size:13px;color:#555}
table{border-collapse:collapse;font-size:13px;background:#fff;margin-top:10px}
td,th{border:1px solid #ddd;padding:3px 7px;text-align:left;vertical-align:middle}
th{cursor:pointer;background:#f0f0f0;user-select:none;white-space:nowrap}
th.asc::after{content:' \\25B2'} th.desc::after{content:' \\25BC'}
td.num{text-align:right;font-variant-numeric:tabular-nums}
td.err{color:#a00;min-width:20em;max-width:36em;font-size:12px;white-space:pre-line;overflow-wrap:anywhere}
td.err .etype{font-weight:600}
tr.failed{background:#fff1f1} tr.skipped td.status{color:#777}
img.thumb{height:80px;display:block}
"""

_JS = """
function sortBy(th, dir){
 var table=th.closest('table'), body=table.tBodies[0], col=th.cellIndex;
 var asc=dir?dir==='asc':!th.classList.contains('asc');
 Array.prototype.forEach.call(th.parentNode.cells,function(c){c.classList.remove('asc','desc');});
 th.classList.add(asc?'asc':'desc');
 var rows=Array.prototype.slice.call(body.rows);
 rows.sort(function(a,b){
  var x=a.cells[col].getAttribute('data-v'), y=b.cells[col].getAttribute('data-v');
  if(x===''&&y==='')return 0; if(x==='')return 1; if(y==='')return -1;
  var nx=Number(x), ny=Number(y), r;
  if(isFinite(nx)&&isFinite(ny)){r=nx-ny;}else{r=x.localeCompare(y);}
  return asc?r:-r;});
 rows.forEach(function(r){body.appendChild(r);});
 document.body.setAttribute('data-sorted', th.getAttribute('data-key')+(asc?':asc':':desc'));
}
window.addEventListener('load',function(){
 var m=/^#sort=([A-Za-z0-9_]+):(asc|desc)$/.exec(location.hash);
 if(m){var th=document.querySelector('th[data-key="'+m[1]+'"]'); if(th)sortBy(th,m[2]);}
 var imgs=document.getElementsByTagName('img');
 for(var i=0;i<imgs.length;i++){imgs[i].setAttribute('data-decoded',imgs[i].complete&&imgs[i].naturalWidth>0?'1':'0');}
 document.body.setAttribute('data-ready','1');});
"""


def _data_value(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) and math.isfinite(v) else (
            str(v) if isinstance(v, int) else "")
    return str(v)


def _cell(v, fmt) -> str:
    dv = html.escape(_data_value(v), quote=True)
    if v is None or v == "":
        return f'<td data-v="{dv}"></td>'
    if fmt and isinstance(v, (int, float)) and not isinstance(v, bool):
        text = format(int(v), "d") if fmt == "d" else format(float(v), fmt)
        return f'<td class=num data-v="{dv}">{text}</td>'
    return f'<td data-v="{dv}">{html.escape(str(v))}</td>'


def _error_cell(row: dict) -> str:
    """A failed project's message (its lines kept, escaped), after its error type; sorted by
    the message."""
    msg = str(row["error"]).strip()
    kind = row.get("error_type")
    label = f'<span class=etype>{html.escape(str(kind))}</span>: ' if kind else ""
    return (f'<td class=err data-v="{html.escape(msg, quote=True)}">{label}'
            f"{html.escape(msg)}</td>")


def write_index(out: Path, rows: list[dict], meta: dict) -> Path:
    """Write ``out/index.html``: one row per project with its thumbnail and a link to its report
    (or summary), every column sortable; returns its path."""
    out = Path(out)
    counts = meta.get("counts", {})
    used = [c for c in _INDEX_COLUMNS if any(r.get(c[1]) not in (None, "") for r in rows)
            or c[1] in ("status", "wall_s")]
    head = ['<th data-key="name" onclick="sortBy(this)">project</th>', "<th>picture</th>"]
    head += [f'<th data-key="{k}" onclick="sortBy(this)">{html.escape(label)}</th>'
             for label, k, _ in used]
    body = []
    for r in rows:
        name = str(r.get("name", ""))
        folder = quote(name)
        main = r.get("main_file")
        ok_outputs = r.get("status") in ("ok", "skipped") and main
        link = (f'<a href="{folder}/{quote(str(main))}">{html.escape(name)}</a>' if ok_outputs
                else html.escape(name))
        thumb = r.get("thumbnail")
        pic = (f'<a href="{folder}/{quote(str(main))}"><img class=thumb '
               f'src="{folder}/{quote(str(thumb))}" alt="{html.escape(name)}"></a>'
               if ok_outputs and thumb else "")
        cells = [f'<td data-v="{html.escape(name, quote=True)}">{link}</td>', f"<td>{pic}</td>"]
        for _label, k, fmt in used:
            if k == "error" and r.get(k):
                cells.append(_error_cell(r))
                continue
            c = _cell(r.get(k), fmt)
            if k == "status":
                c = c.replace("<td ", "<td class=status ", 1)
            cells.append(c)
        body.append(f'<tr class="{html.escape(str(r.get("status", "")))}">' + "".join(cells)
                    + "</tr>")
    title = f"photohair batch {html.escape(str(meta.get('kind', '')))}"
    summary = (f"{len(rows)} projects: {counts.get('ok', 0)} done, {counts.get('failed', 0)} "
               f"failed, {counts.get('skipped', 0)} skipped (up to date) &middot; "
               f"{html.escape(str(meta.get('executor', '')))} &middot; wall "
               f"{float(meta.get('wall_s') or 0):.1f} s &middot; photohair "
               f"{html.escape(str(meta.get('photohair_version', '')))}")
    page = "\n".join([
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{title}</title><style>{_CSS}</style><script>{_JS}</script></head><body>",
        f"<h1>{title}</h1><div class=note>{summary}. Click a column header to sort; "
        "batch.csv and batch.json hold every number.</div>",
        "<table id=results><thead><tr>" + "".join(head) + "</tr></thead><tbody>",
        *body, "</tbody></table></body></html>"])
    path = out / "index.html"
    _atomic_text(path, page)
    return path
