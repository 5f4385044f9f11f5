"""Build the bundled photo projects ``samples/photo_*.project.json`` from strokes traced by eye.

Each project is traced over one photo of ``samples/photos/``: the registration comes from
clicked landmarks (``register_landmarks`` against the MakeHuman head's side-view landmarks) or,
for the synthetic side view, from the rasteriser's exact camera; the hairline, 2-4 strand
strokes (root first) and a volume stroke along the silhouette are traced in photo pixels,
snapped with ``snap_stroke`` (strand strokes to the hair flow, the others to the nearest edge),
converted to side-view metres and stored with their raw (unsnapped) points.

Run from the repository root: ``python samples/photo_projects/make_photo_projects.py``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from photohair.errors import StrokeError
from photohair.head import default_head, scalp_from_hairline
from photohair.head.body import BodyPose, body_for_head
from photohair.io import FaceSphere, PhotoBlock, Project, Stroke, save_project
from photohair.photo import Registration, load_photo, register_head_landmarks, snap_stroke

SAMPLES = Path(__file__).resolve().parents[1]
HEAD_MESH = SAMPLES / "heads" / "makehuman" / "makehuman_head_m.obj"


def side_view_registration(world_min, pixels_per_metre: float, res: int) -> Registration:
    """Exact camera of a synthetic side view (tests/data/synthetic_side_views/SOURCES.md: face on
    the left, so mirrored), from its ``_meta.json`` numbers, onto the bundled head."""
    a, b = world_min
    p = float(pixels_per_metre)
    ty, tz = -0.719265, -0.064455  # translation of the centred head (landmarks.json)
    return Registration(p, 0.0, (-p * (a - tz) - 0.5, res - 0.5 - (-ty - b) * p), True)


def _bob_registration() -> Registration:
    """Exact camera of tests/data/synthetic_side_views/bob01_side_meta.json."""
    return side_view_registration((-0.1980405, 0.5794), 1729.4901719694233, 512)


def _ponytail_registration() -> Registration:
    """Exact camera of tests/data/synthetic_side_views/ponytail01_side_meta.json."""
    return side_view_registration((-0.2256645, 0.460084), 1258.4088501534914, 512)


TRACES = {
    "photo_bob_synthetic": {
        "photo": "synthetic_bob01_side.png",
        "registration": _bob_registration,
        "landmarks_px": {},
        "hairline": [(92, 152), (130, 172), (170, 215), (200, 270), (225, 330), (270, 370), (330, 392)],
        "strand": [
            [(215, 52), (150, 80), (100, 130), (70, 200), (55, 270), (50, 320)],
            [(265, 70), (250, 150), (235, 240), (225, 320), (215, 385)],
            [(315, 70), (340, 160), (352, 260), (350, 350), (345, 405)],
            [(360, 80), (425, 130), (455, 210), (462, 290), (430, 370), (390, 418)],
        ],
        "volume": [(55, 150), (120, 72), (230, 28), (350, 38), (440, 92), (472, 165), (476, 280), (445, 375),
                   (392, 424)],
        "settings": {"guides": 100, "strands": 3000},
    },
    "photo_ponytail_synthetic": {
        "photo": "synthetic_ponytail01_side.png",
        "registration": _ponytail_registration,
        "landmarks_px": {},
        "hairline": [(104, 80), (128, 113), (158, 148), (192, 172), (238, 180), (266, 206), (286, 236),
                     (300, 258)],
        # one scalp stroke (the hair's kind between the scalp and the tie), combed back to it
        "strand": [[(200, 30), (260, 38), (315, 66), (345, 96)]],
        # the tie where the hair gathers at the back of the head, and its tail's front, middle
        # and back edges
        "tie": {"px": (352, 102), "radius_m": 0.012},
        "tail": [
            [(348, 112), (344, 200), (346, 300), (356, 400), (368, 470)],
            [(360, 108), (388, 200), (396, 300), (388, 400), (380, 455)],
            [(372, 100), (410, 160), (432, 240), (433, 320), (416, 400), (396, 440)],
        ],
        "settings": {"guides": 100, "strands": 3000, "strand_model": "shape"},
    },
    "photo_long_wavy": {
        "photo": "flickr_acani_08.jpg",
        "registration": None,
        # clicked on the photo (the head is turned 3/4: the registration fits its yaw)
        "landmarks_px": {"nose_tip": (388, 290), "chin": (342, 396), "forehead": (365, 212), "top": (292, 40),
                         # both pupils show: they give the yaw
                         "eye_near": (315, 223), "eye_far": (399.5, 226.5)},
        "hairline": [(352, 118), (300, 138), (262, 185), (242, 255), (240, 330), (236, 385)],
        "strand": [
            [(240, 40), (205, 100), (180, 170), (160, 250), (140, 330), (115, 420), (95, 500), (80, 580)],
            [(190, 90), (150, 170), (125, 260), (100, 350), (75, 440), (60, 530)],
            # the side hair in front of the ear, falling behind the cheek (the hair seen past
            # the face in this 3/4 photo has no place in a side view and is not traced)
            [(280, 110), (250, 175), (235, 245), (225, 325), (215, 405)],
            # the front: combed back from the hairline over the top (her side parting)
            [(345, 125), (325, 85), (295, 55), (255, 40), (215, 50)],
        ],
        "face_sphere": ((0.0, -0.03, 0.14), 0.08),
        # she looks over her shoulder: her body is turned 60 deg from her face (nearly in
        # profile to the camera, her back a little toward it), set by eye against the sweater
        "body": {"yaw_deg": 60.0, "offset_m": (0.025, 0.0, 0.022)},
        "volume": [(330, 8), (260, 15), (200, 45), (150, 100), (115, 170), (95, 250), (72, 330), (50, 400),
                   (30, 480), (20, 560), (25, 640)],
        "settings": {"guides": 200, "strands": 8000, "root_tilt_deg": 30.0},
    },
}


def _root_on_scalp(head, scalp, uv: np.ndarray, name: str) -> np.ndarray:
    """Move a stroke's root toward the head centre (2 mm steps) until it lies over the scalp.

    A root traced on the hair's outer surface lies outside the head's side-view outline (the
    hair has volume); the user would drag it inward onto the scalp, which this does.
    """
    from photohair.style import locate_root

    centre = np.array([0.0, 0.02])
    direction = (centre - uv[0]) / np.linalg.norm(centre - uv[0])
    for k in range(40):
        cand = uv.copy()
        cand[0] = uv[0] + 0.002 * k * direction
        try:
            locate_root(head, scalp, cand)
        except StrokeError:
            continue
        if k:
            print(f"{name}: strand root moved {2 * k} mm inward onto the scalp")
        return cand
    raise StrokeError(f"{name}: could not find the scalp within 8 cm of the strand root {uv[0]}")


def traced_strokes(trace: dict, photo, reg: Registration, head, name: str, body=None) -> tuple:
    """The strokes of a trace (photo pixels: ``hairline``, ``strand`` list, optional ``volume``),
    snapped to the photo, in side-view metres (a turned head's by the rules of
    :mod:`photohair.photo.turned`, over the ``body``), strand roots moved onto the scalp."""
    from photohair.photo.turned import stroke_to_side_view

    strokes = []
    scalp = None
    for kind in ("hairline", "strand", "volume"):
        if kind not in trace:
            continue
        items = trace[kind] if kind == "strand" else [trace[kind]]
        for raw in items:
            raw = np.asarray(raw, np.float64)
            snapped = stroke_to_side_view(snap_stroke(photo, raw, kind, mode="quality"), kind, reg, head, body)
            if kind == "hairline":
                scalp = scalp_from_hairline(head, snapped)
            if kind == "strand":
                snapped = _root_on_scalp(head, scalp, snapped, name)
            strokes.append(Stroke(kind, snapped, raw_points=stroke_to_side_view(raw, kind, reg, head, body)))
    return tuple(strokes)


def build(name: str, trace: dict) -> Path:
    """Register, snap and save one traced project; returns the project path."""
    head = default_head()
    photo_path = SAMPLES / "photos" / trace["photo"]
    photo = load_photo(photo_path)
    if trace["registration"] is not None:
        reg = trace["registration"]()
    else:
        fit = register_head_landmarks(head, trace["landmarks_px"])
        reg = fit.registration
        print(f"{name}: landmark fit yaw {math.degrees(fit.registration.yaw_rad):.1f} deg, rms {fit.rms_px:.1f} px, residuals "
              + ", ".join(f"{k} {v:.1f}" for k, v in fit.residuals_px.items()))
    pose = BodyPose(**trace["body"]) if "body" in trace else None
    strokes = list(traced_strokes(trace, photo, reg, head, name, body_for_head(head, pose)))
    tie = trace.get("tie")
    if tie is not None:  # a ponytail: the tie (issue 16) and its tail strokes
        tie_stroke = Stroke("tie", reg.to_side_view(np.array([tie["px"]], np.float64)), id="tie1",
                            params={"radius_m": tie["radius_m"]})
        strokes.append(tie_stroke)
        for raw in trace["tail"]:
            raw = np.asarray(raw, np.float64)
            snapped = reg.to_side_view(snap_stroke(photo, raw, "strand", mode="quality"))
            strokes.append(Stroke("strand", snapped, raw_points=reg.to_side_view(raw),
                                  params={"tie_id": tie_stroke.id}))
    block = PhotoBlock(str(photo_path), registration=reg.to_dict(),
                       landmarks_px={k: tuple(v) for k, v in trace["landmarks_px"].items()})
    sphere = trace.get("face_sphere")
    sphere = FaceSphere(sphere[0], sphere[1], True) if sphere else None
    project = Project(str(HEAD_MESH), strokes, photo=block, face_sphere=sphere,
                      body=pose).with_settings(**trace["settings"])
    out = SAMPLES / f"{name}.project.json"
    save_project(project, out)
    return out


def main() -> None:
    for name, trace in TRACES.items():
        print("wrote", build(name, trace))


if __name__ == "__main__":
    main()
