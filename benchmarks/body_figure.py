"""Figure: long hair resting on the body under the head (docs/head.md section 6).

Builds a sketch sample (default ``long_wavy``, shape model) with the body and without it and
renders both from the side, the back and three-quarters behind, the body drawn as it hides the
hair.  Writes docs/img/body_<name>.png (top row with the body, bottom row without) and prints how
far the guides' nodes are from the body.
Run: python benchmarks/body_figure.py [name]
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

from photohair.head.body import BodyPose, body_for_head
from photohair.io import load_project
from photohair.render import render_hair
from photohair.render.camera import OrbitCamera
from photohair.style import build_hairstyle

ROOT = Path(__file__).resolve().parents[1]
VIEWS = (("side", -90.0), ("back", 180.0), ("three_quarter_back", -135.0))


def views(hs, body) -> np.ndarray:
    tiles = []
    for _, az in VIEWS:
        cam = OrbitCamera(np.radians(az), np.radians(10.0), 1.5, 480, 600, target_m=(0.0, -0.13, 0.0))
        r = render_hair(hs.strands_m, cam, head=hs.head.mesh, widths_m=hs.strand_widths_m,
                        body=None if body is None else body.mesh(), light_dir="key")
        tiles.append(cv2.cvtColor(r.rgba[..., :3], cv2.COLOR_RGB2BGR))
    return np.hstack(tiles)


def main(name: str = "long_wavy") -> Path:
    project = load_project(ROOT / "samples" / f"{name}.project.json")
    with_body = build_hairstyle(project)
    without = build_hairstyle(project.with_body(BodyPose(enabled=False)))
    body = with_body.body
    d = body.signed_distance(with_body.guides_m)
    d_free = body.signed_distance(without.guides_m)
    print(f"{name}: guides' nodes inside the body with it {np.mean(d < -0.002):.1%} (nearest {d.min() * 1e3:.1f} mm off it),"
          f" without it {np.mean(d_free < -0.002):.1%} (deepest {-d_free.min() * 1e3:.1f} mm in); converged "
          f"{with_body.guide_converged.mean():.0%}, stable {with_body.guide_stable.mean():.0%}")
    shown = body_for_head(without.head, BodyPose())  # the body drawn in both rows, where it would be
    img = np.vstack([views(with_body, body), views(without, shown)])
    out = ROOT / "docs" / "img" / f"body_{name}.png"
    cv2.imwrite(str(out), img)
    return out


if __name__ == "__main__":
    print("wrote", main(*sys.argv[1:]))
