"""Write the braided sketch sample samples/braid.project.json (issue 16).

What an artist draws on the side view of the bundled head for a single braid down the back: the
hairline (as the other sketch samples), one strand stroke on the crown combed back (the hair's
kind: stiffness and curl between the scalp and the tie), a tie at the back of the head, and
a braid stroke from the tie down the back.  Side-view coordinates (u, v) = (z, y) in metres of
the centred MakeHuman head.  Run: python docs/scripts/make_updo_samples.py
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from make_sketch_samples import HAIRLINE, HEAD, SAMPLES, _drawn  # noqa: E402

from photohair.io import Project, Stroke, save_project  # noqa: E402


def braid() -> Project:
    tie = Stroke("tie", [[-0.118, 0.0]], id="back", params={"radius_m": 0.014})
    strokes = [
        Stroke("hairline", _drawn(HAIRLINE, 60, seed=1)),
        Stroke("strand", _drawn([(0.0, 0.126), (-0.03, 0.13), (-0.07, 0.11), (-0.1, 0.06),
                                 (-0.11, 0.0)], seed=2)),
        tie,
        Stroke("braid", _drawn([(-0.118, 0.0), (-0.125, -0.07), (-0.122, -0.15),
                                (-0.113, -0.23), (-0.105, -0.3)], seed=3),
               params={"tie_id": tie.id, "period_m": 0.035, "width_m": 0.035}),
    ]
    return Project(str(Path(HEAD).resolve()), tuple(strokes)).with_settings(guides=120, strands=6000,
                                                        strand_model="shape")


def main() -> None:
    out = SAMPLES.resolve() / "braid.project.json"  # samples/ is a link: the mesh path
    # is written relative to the real folder
    save_project(braid(), out)
    print("wrote", out)


if __name__ == "__main__":
    main()
