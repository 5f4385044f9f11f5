"""Figure (issues 3 and 11, in the spirit of the paper's Figure 4): strokes, their half-helical
boxes and inflection points, and the strand the shape model solved (side view, over the stroke in
light grey, and a 3/4 view that shows the helices' hidden depth).

Writes docs/img/sketch_to_strand.png.  Run: ``PYTHONPATH=. python benchmarks/sketch_figure.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

from photohair.sketch import infer_strand

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.sketch.conftest import hand_jitter  # noqa: E402  (the tests' hand-jitter model)

OUT = Path(__file__).resolve().parents[1] / "docs" / "img" / "sketch_to_strand.png"
PANEL_W, PANEL_H, MARGIN = 330, 610, 24


def strokes() -> list[tuple[str, np.ndarray]]:
    y = np.linspace(0, -0.35, 700)
    out = [("straight", hand_jitter(np.column_stack([-0.04 * (-y / 0.35) ** 2, y]), 7e-4, 1))]
    out.append(("wavy", hand_jitter(np.column_stack([0.012 * np.sin(-y / 0.35 * 3 * np.pi), y]),
                                    5e-4, 2)))
    t = np.linspace(0, 10 * np.pi, 1500)
    out.append(("curly", hand_jitter(np.column_stack([0.012 * np.sin(t), -0.009 * t]), 5e-4, 3)))
    t = np.linspace(0, 24 * np.pi, 3000)
    out.append(("kinky", hand_jitter(np.column_stack([0.005 * np.sin(t), -0.0028 * t]), 3e-4, 4)))
    y = np.linspace(0, -0.3, 1500)
    amp = 0.012 * np.clip((-y / 0.3 - 0.6) / 0.15, 0, 1)
    out.append(("curls at the tip", hand_jitter(np.column_stack([amp * np.sin(-y / 0.004), y]),
                                                4e-4, 5)))
    s = np.linspace(0, 0.25, 300)
    a = np.linspace(0, 0.7 * np.pi, 150)[1:]
    hook = np.column_stack([0.025 - 0.025 * np.cos(a), -0.25 - 0.025 * np.sin(a)])
    out.append(("tip hook", hand_jitter(np.vstack([np.column_stack([0 * s, -s]), hook]), 5e-4, 6)))
    t = np.linspace(0, 6 * np.pi, 900)
    out.append(("big curls, drawn short",
                hand_jitter(np.column_stack([0.05 * (np.cos(t) - 1), -0.12 / (6 * np.pi) * t]),
                            5e-4, 7)))
    return out


def _to_px(pts, box, x0, y0, w, h):
    (umin, vmin), (umax, vmax) = box
    scale = min(w / max(umax - umin, 1e-9), h / max(vmax - vmin, 1e-9))
    cx = x0 + w / 2 - scale * (umin + umax) / 2
    cy = y0 + h / 2 + scale * (vmin + vmax) / 2
    p = np.asarray(pts)
    return np.column_stack([cx + scale * p[..., 0].ravel(), cy - scale * p[..., 1].ravel()]
                           ).reshape(p.shape[:-1] + (2,)), scale


def panel(name: str, pts: np.ndarray) -> np.ndarray:
    img = np.full((PANEL_H, PANEL_W, 3), 255, np.uint8)
    inf = infer_strand(pts)
    rep, par = inf.report, inf.params
    strand = inf.dense_points_m
    side = strand[:, [2, 1]]
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    three_q = np.column_stack([strand[:, 2] * c + strand[:, 0] * s, strand[:, 1]])
    # a shared scale for the stroke and its strand (same metres)
    allp = np.vstack([pts, side, three_q + [0.0, 0.0]])
    box = (allp.min(axis=0), allp.max(axis=0))
    cw = (PANEL_W - 4 * MARGIN) / 3
    top, h = 40, PANEL_H - 150
    cols = [MARGIN, 2 * MARGIN + cw, 3 * MARGIN + 2 * cw]
    # stroke, boxes, inflection points
    for corners in rep.box_corners_m:
        q, _ = _to_px(corners, box, cols[0], top, cw, h)
        cv2.polylines(img, [np.round(q * 16).astype(np.int32)], True, (90, 200, 90), 1,
                      cv2.LINE_AA, shift=4)
    q, _ = _to_px(pts, box, cols[0], top, cw, h)
    cv2.polylines(img, [np.round(q * 16).astype(np.int32)], False, (40, 40, 40), 1, cv2.LINE_AA,
                  shift=4)
    q, _ = _to_px(rep.inflection_points_m, box, cols[0], top, cw, h)
    for x, y in q:
        cv2.circle(img, (int(round(x)), int(round(y))), 3, (40, 40, 220), -1, cv2.LINE_AA)
    # inferred strand: side view and 3/4 view
    q, _ = _to_px(pts, box, cols[1], top, cw, h)  # the stroke under the side view
    cv2.polylines(img, [np.round(q * 16).astype(np.int32)], False, (200, 200, 200), 3,
                  cv2.LINE_AA, shift=4)
    for col, curve, colour in ((1, side, (200, 90, 30)), (2, three_q, (150, 110, 60))):
        q, _ = _to_px(curve, box, cols[col], top, cw, h)
        cv2.polylines(img, [np.round(q * 16).astype(np.int32)], False, colour, 2, cv2.LINE_AA,
                      shift=4)
    font = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(img, name, (MARGIN, 24), font, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    for i, label in enumerate(("stroke", "side", "3/4")):
        cv2.putText(img, label, (int(cols[i]), top + h + 18), font, 0.4, (90, 90, 90), 1,
                    cv2.LINE_AA)
    lines = [f"L {par.length_m * 100:.1f} cm   k0 {par.curvature_per_m:.0f} /m   e {par.ellipticity:.2f}",
             f"E {par.young_modulus_pa / 1e9:.1f} GPa (x{rep.stiffness_factor:.1f})",
             f"{'straight' if rep.straight else rep.curvature_source}   N {rep.elements}",
             f"side error {rep.shape_error * 100:.2f} % of L",
             f"const-k0 residual {rep.parametric_residual:.2f}"]
    for i, text in enumerate(lines):
        cv2.putText(img, text, (MARGIN // 2, top + h + 42 + 18 * i), font, 0.4, (0, 0, 0), 1,
                    cv2.LINE_AA)
    return img


def main() -> None:
    panels = [panel(n, p) for n, p in strokes()]
    img = np.hstack(panels)
    for i in range(1, len(panels)):
        img[:, i * PANEL_W] = 180
    OUT.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(OUT), img)
    print(OUT)


if __name__ == "__main__":
    main()
