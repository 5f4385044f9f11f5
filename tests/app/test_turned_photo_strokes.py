"""Strokes drawn over a turned head's photo in the app (issue 12): placed in the side view by
photohair.photo.turned's rules and shown on the canvas where they were drawn on the photo (the
canvas maps the photo through the sagittal plane; a strand lies in its root's plane, an outline
stroke is stretched)."""

import numpy as np
import pytest

from photohair.app.controller import Controller
from photohair.app.state import Mode
from photohair.photo.turned import side_view_to_photo


@pytest.fixture
def turned():
    c = Controller(processes=False)
    assert c.open("samples/photo_bob_synthetic.project.json")
    assert c.photo_yaw(40.0)
    assert np.degrees(c.state.registration.yaw_rad) == pytest.approx(40.0)
    return c


def _draw(c, mode, uv):
    c.set_mode(mode)
    sid = c.add_stroke(np.asarray(uv, float), unsnapped=True)
    assert sid is not None, c.state.errors[-1:]
    return c.state.project.stroke(sid)


def test_strokes_drawn_on_a_turned_photo_lie_on_it_where_they_were_drawn(turned):
    c = turned
    reg, head = c.state.registration, c.head()
    px_per_m = reg.scale_px_per_m
    t = np.linspace(0.0, 1.0, 9)[:, None]
    drawn = {  # canvas metres: a strand from the side of the crown, a cut line under the jaw
        Mode.STRAND: np.hstack([0.045 - 0.03 * t, 0.10 - 0.15 * t]),
        Mode.CUT: np.hstack([0.06 - 0.18 * t, np.full_like(t, -0.07)]),
    }
    for mode, uv in drawn.items():
        kind = mode.value
        stroke = _draw(c, mode, uv)
        want_px = reg.to_pixels(uv)  # where the user drew it on the photo
        # the rule matters at this yaw: read through the sagittal plane, the stroke would lie
        # on the photo several pixels away from where it was drawn
        assert np.abs(side_view_to_photo(uv, kind, reg, head) - want_px).max() > 5.0, kind
        # placed by the rule, it lies on the photo where it was drawn (turned.py's way back)
        got_px = side_view_to_photo(stroke.points, kind, reg, head)
        assert np.abs(got_px - want_px).max() < 1.0, kind
        # and the canvas shows it there
        np.testing.assert_allclose(c.shown_points(stroke), uv, atol=1.0 / px_per_m)
    # a click on the strand's root as shown selects it
    strand = c.state.project.strand_strokes[-1]
    c.set_mode(Mode.STRAND)
    c.select(None)
    assert c.click(drawn[Mode.STRAND][0] + [0.002, 0.0]) and c.state.selected_id == strand.id
    # in profile (yaw 0) a stroke shows at its own points
    assert c.photo_yaw(0.0)
    np.testing.assert_array_equal(c.shown_points(strand), strand.points)
