"""Issue 16's acceptance: the ponytail photo sample's report reaches silhouette IoU >= 0.8.

The bundled ``samples/photo_ponytail_synthetic.project.json`` is traced over the CC0 synthetic
ponytail01 side view with at most 8 strokes plus a tie, and built with the default strand model.
Its report (the real builder, renderer and metrics, as ``photohair report`` runs them) compares
the render with the hair mask seeded by the strokes; the render is also checked against the
photo's exact hair mask (``samples/photos/synthetic_ponytail01_side_hairmask.png``, made by the
rasteriser that drew the photo), an independent reference.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from photohair.io import Settings, load_project
from photohair.validate.report import make_report

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "samples" / "photo_ponytail_synthetic.project.json"
EXACT_MASK = ROOT / "samples" / "photos" / "synthetic_ponytail01_side_hairmask.png"


@pytest.mark.slow
def test_ponytail_sample_report_reaches_iou_0_8(tmp_path):
    project = load_project(SAMPLE)
    assert project.settings.strand_model == Settings().strand_model  # the default model
    ties = [s for s in project.strokes if s.kind == "tie"]
    assert len(ties) == 1 and len(project.strokes) - len(ties) <= 8
    res = make_report(SAMPLE, tmp_path / "report")
    assert res.data["metrics"]["silhouette_iou"] >= 0.8
    exact = np.asarray(Image.open(EXACT_MASK).convert("L")) > 127
    render = np.asarray(res.comparison.render_mask, bool)
    assert render.shape == exact.shape
    assert (render & exact).sum() / (render | exact).sum() >= 0.8
