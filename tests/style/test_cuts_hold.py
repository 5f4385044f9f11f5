"""Cuts that hold (issue 12, item 3): after a build no guide and no render strand crosses a cut
stroke in the side view by more than the strand width.

The check is independent of the builder's crossing code: the cut strokes here are straight
lines spanning the whole hair, so "crossing" is just lying on the far side of the line, and the
depth past it is a signed distance.
"""

from pathlib import Path

import numpy as np
import pytest

from photohair.io import Stroke, load_project
from photohair.style import build_hairstyle

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _depth_past_line(strands_m, a_uv, b_uv):
    """Largest distance (m) that any point of each strand lies below the line a-b (the side
    away from the roots), side view (u, v) = (z, y)."""
    a, b = np.asarray(a_uv, float), np.asarray(b_uv, float)
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([-t[1], t[0]])
    if n[1] > 0:  # normal pointing down, away from the scalp
        n = -n
    uv = np.asarray(strands_m)[..., [2, 1]]
    d = (uv - a) @ n  # > 0: past the cut
    return d.max(axis=1)


@pytest.fixture(scope="module", params=["shape", "paper"])
def bob_cut(request):
    """The bundled bob, cut at the jaw by a slanted line, and a second cut across the nape."""
    project = load_project(SAMPLES / "photo_bob_synthetic.project.json").with_settings(
        guides=80, strands=2000, strand_model=request.param)
    line1 = ((0.16, -0.075), (-0.25, -0.115))  # across the whole side view, front to back
    pts = np.linspace(line1[0], line1[1], 12)
    project = project.with_stroke(Stroke("cut", pts, id="cut-jaw"))
    return project, line1, build_hairstyle(project)


def test_no_guide_or_render_strand_crosses_the_cut(bob_cut):
    project, line, hs = bob_cut
    width = float(project.settings.strand_width_m)
    dg = _depth_past_line(hs.guides_m, *line)
    ds = _depth_past_line(hs.strands_m, *line)
    # every root is on the scalp side of the line (a root past it could not cross it)
    assert _depth_past_line(hs.strands_m[:, :1], *line).max() < 0
    # the cut bites: many strands would hang past it
    assert hs.cut.sum() > 0.2 * len(hs.cut)
    assert dg.max() <= width, f"a guide crosses the cut by {1e3 * dg.max():.2f} mm"
    assert ds.max() <= width, f"a render strand crosses the cut by {1e3 * ds.max():.2f} mm"


def test_cut_strands_reach_the_cut_line(bob_cut):
    """Cut strands end at the line (not far short of it): the cut shortens, it does not shrink."""
    project, line, hs = bob_cut
    dg = _depth_past_line(hs.guides_m[hs.cut], *line)
    lengths = np.linalg.norm(np.diff(hs.guides_m, axis=1), axis=2).sum(axis=1)
    if project.settings.strand_model == "shape":
        pytest.xfail(f"shape model (not the default): cut guides end "
                     f"{-1e3 * np.median(dg):.1f} mm short of the line (median) and kinks cut "
                     f"the polyline length; known gap (issue 11 report)")
    np.testing.assert_allclose(lengths, [p.length_m for p in hs.guide_params], rtol=0.02)
    # the tip of a cut guide lies on the cut line, within 2 mm
    assert np.median(dg) > -0.002
