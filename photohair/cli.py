"""Command line: every step in batch, a thin layer over the library (``photohair --help``).

Commands: ``build`` (project -> guides, render strands, exports, summary), ``render``
(offscreen pictures of a built project), ``report`` (the photo validation report), ``gui`` (the
desktop app) and ``demo`` (the README's main job: the full pipeline on the bundled photo sample).
Errors of the package's own types are printed as one clear line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from photohair.errors import PhotohairError
from photohair.samples import SAMPLES_DIR

#: Formats ``build --formats`` accepts; DEFAULT_FORMATS are written when it is not given.
EXPORT_FORMATS = ("usdc", "usda", "abc", "hair", "ply", "obj")
DEFAULT_FORMATS = ("usdc", "hair", "ply", "obj")
DEMO_PROJECT = "photo_long_wavy.project.json"


class _Progress:
    """A one-line text progress bar on stderr (silent with --quiet)."""

    def __init__(self, quiet: bool, width: int = 30):
        self.quiet = quiet
        self.width = width
        self.t0 = time.perf_counter()

    def __call__(self, stage: str, fraction: float) -> None:
        if self.quiet:
            return
        n = int(round(self.width * max(0.0, min(1.0, fraction))))
        bar = "#" * n + "-" * (self.width - n)
        end = "\n" if fraction >= 1.0 else ""
        sys.stderr.write(f"\r[{bar}] {100 * fraction:5.1f}%  {stage:<16s} "
                         f"{time.perf_counter() - self.t0:6.1f}s{end}")
        sys.stderr.flush()


def _say(args, text: str) -> None:
    if not getattr(args, "quiet", False):
        print(text)


def _with_overrides(project, args):
    """The project with the --guides / --strands / --seed options applied (not saved)."""
    changes = {k: getattr(args, k) for k in ("guides", "strands", "seed")
               if getattr(args, k, None) is not None}
    return project.with_settings(**changes) if changes else project


def _add_overrides(p) -> None:
    p.add_argument("--guides", type=int, default=None, help="override the number of guides")
    p.add_argument("--strands", type=int, default=None,
                   help="override the number of render strands")
    p.add_argument("--seed", type=int, default=None, help="override the random seed")


def parse_formats(text: str) -> list[str]:
    """``--formats`` -> a list of export formats, checked before any work.

    Raises
    ------
    OutputError
        An unknown format or an empty list.
    """
    from photohair.errors import OutputError

    formats = []
    for f in str(text).split(","):
        f = f.strip().lower().lstrip(".")
        if not f:
            continue
        if f not in EXPORT_FORMATS:
            raise OutputError(f"--formats: unknown export format {f!r}; choose from "
                              f"{', '.join(EXPORT_FORMATS)}")
        if f not in formats:
            formats.append(f)
    if not formats:
        raise OutputError(f"--formats is empty; give one or more of {', '.join(EXPORT_FORMATS)}")
    return formats


def _overrides_of(args) -> dict:
    return {k: getattr(args, k) for k in ("guides", "strands", "seed")
            if getattr(args, k, None) is not None}


def export_frame(hs, frame: str, up_axis: str, units: str) -> dict:
    """Where ``build`` puts the exported hair, as recorded in summary.json.

    ``frame = "head"``: the frame of the head mesh file the project names (``load_head``
    centres the mesh internally by adding ``centring_translation_m``; the exports subtract it
    again, so the hair sits on the user's own mesh file).  ``"centred"``: photohair's internal,
    centred frame.  Then the up axis and units apply:
    ``p_file = scale * R_up(p_internal + offset_m)``.
    """
    t = [float(v) for v in hs.head.translation_m]
    offset = [0.0 - v for v in t] if frame == "head" else [0.0, 0.0, 0.0]
    return {"name": frame,
            "centring_translation_m": t, "offset_m": offset, "up_axis": up_axis,
            "units": units, "scale_per_m": {"m": 1.0, "cm": 100.0}[units],
            "formula": "p_file = scale_per_m * R_up(p_internal + offset_m); R_up for Z: "
                       "(x, y, z) -> (x, -z, y)"}


def export_hairstyle(hs, out_file, fmt: str, frame: dict) -> tuple:
    """Write one export format of a built hairstyle (strands, guides, widths, per-strand colour)."""
    from photohair.io import export_hair
    from photohair.render.shading import strand_colours_srgb

    import numpy as np

    colours = strand_colours_srgb(len(hs.strands_m), hs.colour)
    guide_colours = np.tile(np.asarray(hs.colour, dtype=np.float64), (len(hs.guides_m), 1))
    return export_hair(out_file(f"hair.{fmt}"), hs.strands_m, guides=hs.guides_m,
                       widths_m=hs.strand_widths_m, colours=colours, guide_colours=guide_colours,
                       offset_m=frame["offset_m"], up_axis=frame["up_axis"],
                       units=frame["units"])


def cmd_build(args) -> int:
    from photohair.io import load_project
    from photohair.io.atomic import atomic_output_dir, check_output_dir, project_digest
    from photohair.style import build_hairstyle

    formats = parse_formats(args.formats)
    if "abc" in formats:
        from photohair.io.alembic import MISSING_EXTRA, alembic_available
        if not alembic_available():
            from photohair.errors import OutputError
            raise OutputError(f"--formats abc: {MISSING_EXTRA}")
    check_output_dir(args.output)
    project = _with_overrides(load_project(args.project), args)
    params = {"formats": formats, "overrides": _overrides_of(args), "frame": args.frame,
              "up_axis": args.up_axis, "units": args.units}
    with atomic_output_dir(args.output, kind="build", project_sha256=project_digest(project),
                           params=params) as out:
        progress = _Progress(args.quiet)
        hs = build_hairstyle(project, progress=progress)
        t = time.perf_counter()
        frame = {"head_mesh": project.head_mesh,
                 **export_frame(hs, args.frame, args.up_axis, args.units)}
        files = []
        for fmt in formats:
            written = export_hairstyle(hs, out.file, fmt, frame)
            files += [str(out.final(Path(p).name)) for p in written]
        summary = hs.summary()
        summary["timings_s"]["export_s"] = time.perf_counter() - t
        summary["project"] = str(Path(args.project).resolve())
        summary["frame"] = frame
        summary["files"] = files
        out.file("summary.json").write_text(json.dumps(summary, indent=1))
    _say(args, f"built {summary['guides']} guides ({summary['guides_converged']} converged, "
               f"{summary['guides_cut']} cut) and {summary['strands']} strands in "
               f"{summary['timings_s']['total_s']:.1f} s")
    for f in files + [str(out.final("summary.json"))]:
        _say(args, f"  wrote {f}")
    return 0


def _render_views(hs, out: Path, size: int, prefix: str = "render") -> list[Path]:
    """Front, side, back and three-quarter pictures of a hairstyle."""
    import numpy as np
    from PIL import Image

    from photohair.render import HairColour, OrbitCamera, render_hair

    views = {"front": 0.0, "side": -np.pi / 2, "back": np.pi, "three_quarter": -np.pi / 4}
    lo, hi = hs.strands_m.reshape(-1, 3).min(0), hs.strands_m.reshape(-1, 3).max(0)
    head_lo, head_hi = hs.head.bounds_m
    lo, hi = np.minimum(lo, head_lo), np.maximum(hi, head_hi)
    target = 0.5 * (lo + hi)
    extent = float(np.max(hi - lo))
    colour = HairColour.from_base(hs.colour)
    paths = []
    for name, az in views.items():
        cam = OrbitCamera(azimuth_rad=az, elevation_rad=0.12, distance_m=2.6 * extent,
                          width_px=size, height_px=size, target_m=tuple(target), yfov_rad=0.45)
        res = render_hair(hs.strands_m, cam, head=hs.head.mesh, widths_m=hs.strand_widths_m,
                          colour=colour, light_dir="key")
        p = out / f"{prefix}_{name}.png"
        Image.fromarray(res.rgba).save(p)
        paths.append(p)
    return paths


def cmd_render(args) -> int:
    from photohair.io import load_project
    from photohair.io.atomic import atomic_output_dir, check_output_dir, project_digest
    from photohair.style import build_hairstyle

    if not 16 <= args.size <= 8192:
        from photohair.errors import OutputError
        raise OutputError(f"--size must be 16..8192 pixels, got {args.size}")
    check_output_dir(args.output)
    project = _with_overrides(load_project(args.project), args)
    with atomic_output_dir(args.output, kind="render", project_sha256=project_digest(project),
                           params={"size": args.size, "overrides": _overrides_of(args)}) as out:
        hs = build_hairstyle(project, progress=_Progress(args.quiet))
        paths = _render_views(hs, out.staging, args.size)
    for p in paths:
        _say(args, f"  wrote {out.final(p.name)}")
    return 0


def cmd_report(args) -> int:
    from photohair.validate.report import make_report

    result = make_report(args.project, args.output, progress=_Progress(args.quiet))
    html = getattr(result, "html_path", Path(args.output) / "report.html")
    print(f"report: {html}")
    return 0


def cmd_gui(args) -> int:
    from photohair.app import main as app_main

    return int(app_main(args.project) or 0)


def cmd_demo(args) -> int:
    project = SAMPLES_DIR / DEMO_PROJECT
    if not project.exists():
        raise SystemExit(f"photohair demo: the bundled sample {project} is missing")
    args.project = str(project)
    return cmd_report(args)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="photohair",
        description="Realistic, physically-based 3D hair from strokes drawn over a side view or "
                    "a photograph (Wither, Bertails & Cani, SMI 2007).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("build", help="solve guides and render strands of a project; export them",
                       description="Build the full head of hair of a project file: scalp, "
                                   "guide strands solved physically, render strands; writes "
                                   "USD, Alembic, cyHair .hair, PLY and OBJ exports in the head "
                                   "mesh file's frame, and summary.json (which records it).")
    p.add_argument("project", help="project file (.project.json)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--formats", default=",".join(DEFAULT_FORMATS),
                   help=f"comma-separated export formats ({', '.join(EXPORT_FORMATS)}; abc needs "
                        f"pip install 'photohair[alembic]')")
    p.add_argument("--frame", choices=("head", "centred"), default="head",
                   help="coordinates of the exports: the head mesh file's own frame (default; "
                        "the hair sits on your mesh) or photohair's centred frame")
    p.add_argument("--up-axis", choices=("Y", "Z"), default="Y", dest="up_axis",
                   help="Y: photohair's axes (default); Z: rotated to Z up, face toward -Y")
    p.add_argument("--units", choices=("m", "cm"), default="m",
                   help="metres (default) or centimetres (Unreal, Maya)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or messages")
    _add_overrides(p)
    p.set_defaults(func=cmd_build)

    p = sub.add_parser("render", help="render a project's hair offscreen from four views",
                       description="Build a project and render it with pyrender offscreen "
                                   "(front, side, back, three-quarter) to PNG with alpha.")
    p.add_argument("project")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--size", type=int, default=1024, help="image size in pixels")
    p.add_argument("--quiet", action="store_true")
    _add_overrides(p)
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("report", help="photo project -> side-by-side validation report",
                       description="Run the full photo pipeline (registration, strokes, colour, "
                                   "build, render from the photo's camera, metrics) and write "
                                   "report.html and report.json.")
    p.add_argument("project")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("gui", help="open the desktop app", description="Open the Dear PyGui app.")
    p.add_argument("project", nargs="?", default=None)
    p.set_defaults(func=cmd_gui)

    p = sub.add_parser("demo", help="the main job on the bundled photo sample",
                       description="Full pipeline on the bundled sample photo project; prints "
                                   "where the report is.")
    p.add_argument("-o", "--output", default="out/demo")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_demo)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except PhotohairError as exc:
        sys.stderr.write(f"\nphotohair {args.command}: error: {exc}\n")
        return 2


if __name__ == "__main__":
    sys.exit(main())
