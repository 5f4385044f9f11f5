"""Colour calibration (issue 12, item 5): the render's median hair colour, under the report's
lighting, is the photo's."""

from pathlib import Path

import cv2
import numpy as np
import pytest
from skimage.color import deltaE_ciede2000

from photohair.io import load_project
from photohair.photo import Registration, extract_hair_colour, load_photo
from photohair.style import build_hairstyle
from photohair.validate.calibrate import calibrate_colour
from photohair.validate.compare import render_for_photo
from photohair.validate.metrics import _median_lab, colour_difference_ciede2000

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


@pytest.fixture(scope="module")
def bob():
    p = load_project(SAMPLES / "photo_bob_synthetic.project.json").with_settings(guides=30, strands=1200)
    photo = load_photo(SAMPLES / "photos" / "synthetic_bob01_side.png")
    truth = cv2.imread(str(SAMPLES / "photos" / "synthetic_bob01_side_hairmask.png"), 0) > 127
    return p, photo, truth, build_hairstyle(p), Registration.from_dict(p.photo.registration)


@pytest.mark.parametrize("start", ["photo", "far"])
def test_calibrated_render_median_matches_the_photo(bob, start):
    p, photo, truth, hs, reg = bob
    colour = extract_hair_colour(photo, truth)
    if start == "far":  # a start far from the photo: bright blond
        from photohair.render import HairColour
        colour = HairColour.from_base((0.85, 0.7, 0.45))
    target = _median_lab(photo.rgb, truth)
    cal = calibrate_colour(lambda c: render_for_photo(hs, hs.head, reg, 512, 512, colour=c), target, colour)
    r = cal.render
    de = colour_difference_ciede2000(photo.rgb, truth, r.rgba[..., :3], r.hair_mask)
    assert de <= 3.0
    assert de == pytest.approx(cal.ciede2000_steps[-1], abs=1e-6)
    assert cal.ciede2000_steps[-1] < cal.ciede2000_steps[0]
    # the measured median is the independent skimage CIEDE2000 of the two medians
    assert deltaE_ciede2000(_median_lab(r.rgba[..., :3], r.hair_mask), target) == pytest.approx(de, abs=1e-6)
