"""Rebuild the reference hair masks of the annotated photos from their annotation files.

An annotation (``<photo>.annotation.json``) holds what a person placed by eye on the
full-resolution photo: ``include`` / ``exclude`` polygons (photo pixels; the hair lies inside
the first and outside the second: the boundaries with the face, the neck and the clothing are
traced along them, the outer outline may run loosely through the backdrop) and a keying rule
for the hair's outer outline against the backdrop, which the polygons leave to it:

* ``"background_model"``: the backdrop's CIELAB colour fitted as a quadratic in (x, y) on
  hand-chosen backdrop boxes; a pixel is not backdrop when its CIEDE76 distance from the model
  exceeds ``tau`` (a smooth studio backdrop);
* ``"dark"``: a pixel is hair-dark when L* < ``max_lightness`` and chroma < ``max_chroma``, or
  L* < ``dark_lightness`` (black hair on a bright backdrop with lettering: the lettering is
  excluded by polygons);
* ``"warm"``: a pixel is hair when a* >= ``min_a`` or L* < ``dark_lightness`` (light-brown hair
  against a blue-grey curtain, whose a* is below 0 and L* above 20).

The reference is (inside the polygons) & (keyed), its specks under 30 px removed and holes
under 40 px filled.  Run from the repository root::

    python tests/data/photo_hair_annotations/make_reference.py

It rewrites ``<photo>_hair_reference.png`` (hair = 255) beside each annotation.
"""

import json
import sys
from pathlib import Path

import cv2
import numpy as np
from skimage import color

HERE = Path(__file__).resolve().parent
PHOTOS = HERE.parents[2] / "samples" / "photos"


def photo_path(name: str) -> Path:
    """The annotated photo: beside the annotation (photos copied for it), else a bundled sample."""
    return HERE / name if (HERE / name).is_file() else PHOTOS / name


def reference(annotation: dict, rgb: np.ndarray) -> np.ndarray:
    h, w = rgb.shape[:2]
    poly = np.zeros((h, w), np.uint8)
    for p in annotation["include"]:
        cv2.fillPoly(poly, [np.array(p, np.int32)], 1)
    for p in annotation.get("exclude", []):
        cv2.fillPoly(poly, [np.array(p, np.int32)], 0)
    lab = color.rgb2lab(rgb / 255.0)
    lab = np.dstack([cv2.GaussianBlur(lab[..., i], (0, 0), 0.7) for i in range(3)])
    key = annotation["keying"]
    if key["kind"] == "background_model":
        box = np.zeros((h, w), bool)
        for x0, y0, x1, y1 in key["background_boxes"]:
            box[y0:y1, x0:x1] = True
        yy, xx = np.mgrid[0:h, 0:w] / max(h, w)
        a = np.stack([np.ones_like(xx), xx, yy, xx * xx, xx * yy, yy * yy], -1)
        coef, *_ = np.linalg.lstsq(a[box], lab[box], rcond=None)
        keyed = np.linalg.norm(lab - a @ coef, axis=2) > key["tau"]
    elif key["kind"] == "dark":
        chroma = np.hypot(lab[..., 1], lab[..., 2])
        keyed = (((lab[..., 0] < key["max_lightness"]) & (chroma < key["max_chroma"]))
                 | (lab[..., 0] < key["dark_lightness"]))
    elif key["kind"] == "warm":
        keyed = (lab[..., 1] >= key["min_a"]) | (lab[..., 0] < key["dark_lightness"])
    else:
        raise ValueError(f"unknown keying {key['kind']!r}")
    ref = (poly > 0) & keyed
    n, comp, st, _ = cv2.connectedComponentsWithStats(ref.astype(np.uint8), connectivity=8)
    keep = np.zeros(n, bool)
    keep[1:] = st[1:, cv2.CC_STAT_AREA] >= 30
    ref = keep[comp]
    n, comp, st, _ = cv2.connectedComponentsWithStats((~ref).astype(np.uint8), connectivity=4)
    fill = np.zeros(n, bool)
    fill[1:] = st[1:, cv2.CC_STAT_AREA] < 40
    return ref | fill[comp]


def main() -> int:
    for path in sorted(HERE.glob("*.annotation.json")):
        ann = json.loads(path.read_text())
        rgb = cv2.cvtColor(cv2.imread(str(photo_path(ann["image"]))), cv2.COLOR_BGR2RGB)
        out = HERE / (Path(ann["image"]).stem + "_hair_reference.png")
        cv2.imwrite(str(out), reference(ann, rgb).astype(np.uint8) * 255)
        print(out.name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
