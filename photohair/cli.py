"""Command line: every step in batch, a thin layer over the library (``photohair --help``).

Commands: ``build`` (project -> guides, render strands, exports, summary), ``render``
(offscreen pictures of a built project), ``report`` (the photo validation report), ``propose``
(strokes proposed from the photo), ``fit`` (a project fitted to its photo), ``gui`` (the
desktop app), ``demo`` (the README's main job: the full pipeline on the bundled photo sample)
and ``batch`` (many projects on warm workers or a Dask cluster, :mod:`photohair.batch`).
Errors of the package's own types are printed as one clear line and exit with status 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from photohair.errors import PhotohairError

#: Formats ``build --formats`` accepts; DEFAULT_FORMATS are written when it is not given.
EXPORT_FORMATS = ("usdc", "usda", "hair", "ply", "obj")
DEFAULT_FORMATS = ("usdc", "hair", "ply", "obj")
SAMPLES_DIR = Path(__file__).resolve().parents[1] / "samples"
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


def _fraction(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in 0..1, got {text!r}")
    return v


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


def cmd_build(args) -> int:
    from photohair.io import load_project
    from photohair.io.atomic import atomic_output_dir, check_output_dir, project_digest
    from photohair.io.build import write_build

    formats = parse_formats(args.formats)
    check_output_dir(args.output)
    project = _with_overrides(load_project(args.project), args)
    params = {"formats": formats, "overrides": _overrides_of(args)}
    with atomic_output_dir(args.output, kind="build", project_sha256=project_digest(project),
                           params=params) as out:
        built = write_build(project, out, formats=formats, project_path=args.project,
                            min_converged=args.min_converged, progress=_Progress(args.quiet))
    summary, files = built.summary, [str(f) for f in built.files]
    _say(args, f"built {summary['guides']} guides ({summary['guides_converged']} converged, "
               f"{summary['guides_cut']} cut) and {summary['strands']} strands in "
               f"{summary['timings_s']['total_s']:.1f} s")
    for f in files + [str(out.final("summary.json"))]:
        _say(args, f"  wrote {f}")
    if built.problem:  # loud even with --quiet: the outputs are not what was asked for
        sys.stderr.write(f"photohair build: {'warning' if built.ok else 'error'}: "
                         f"{built.problem}\n")
    return 0 if built.ok else EXIT_NOT_CONVERGED


#: Exit status of a build whose guides mostly did not converge (outputs written, ok = false).
EXIT_NOT_CONVERGED = 3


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

    from photohair.render.camera import MAX_IMAGE_SIDE_PX
    if not 16 <= args.size <= MAX_IMAGE_SIDE_PX:
        from photohair.errors import OutputError
        raise OutputError(f"--size must be 16..{MAX_IMAGE_SIDE_PX} pixels, got {args.size}")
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


def _mask_arg(path):
    if path is None:
        return None
    import cv2

    from photohair.errors import PhotoError

    m = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if m is None:
        raise PhotoError(f"--mask {path}: not a readable image")
    return m > 127


def _beside(project_path: str, suffix: str) -> Path:
    p = Path(project_path)
    stem = p.name[: -len(".project.json")] if p.name.endswith(".project.json") else p.stem
    return p.with_name(stem + suffix)


def cmd_propose(args) -> int:
    from photohair.errors import OutputError
    from photohair.io import save_project
    from photohair.validate.photo_project import propose_project

    out = Path(args.output) if args.output else _beside(args.project, ".proposed.project.json")
    if out.resolve() == Path(args.project).resolve():
        raise OutputError(f"-o {out}: propose writes a new project; give another file name")
    new, proposal = propose_project(args.project, mask=_mask_arg(args.mask))
    save_project(new, out)
    for note in proposal.notes:
        _say(args, f"  {note}")
    _say(args, f"wrote {out}")
    return 0


def cmd_fit(args) -> int:
    from photohair.errors import OutputError
    from photohair.io import load_project
    from photohair.validate.fit import fit_project, write_fit

    out = Path(args.output)
    if out.resolve() == Path(args.project).resolve():
        raise OutputError(f"-o {out}: the fit never overwrites the project it fits; give another file name")
    if not out.parent.is_dir():
        raise OutputError(f"-o {out}: folder {out.parent} does not exist")
    if not args.budget > 0:
        raise OutputError(f"--budget must be a positive number of seconds, got {args.budget}")
    project = load_project(args.project, require_files=True)
    bar = _Progress(args.quiet)
    res = fit_project(project, mask=_mask_arg(args.mask), budget_s=args.budget,
                      progress=lambda f, msg: bar(msg[:16], f))
    paths = write_fit(res, args.project, out, source_path=args.project)
    b, a = res.before, res.after
    _say(args, f"fit ({res.stopped}, {res.evaluations} evaluations, {res.elapsed_s:.0f} s): IoU "
               f"{b['silhouette_iou']:.3f} -> {a['silhouette_iou']:.3f}, orientation "
               f"{b['orientation_deg']:.1f} -> {a['orientation_deg']:.1f} deg")
    for p in paths.values():
        _say(args, f"  wrote {p}")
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
                                   "USD, cyHair .hair, PLY and OBJ exports and summary.json.")
    p.add_argument("project", help="project file (.project.json)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--formats", default=",".join(DEFAULT_FORMATS),
                   help=f"comma-separated export formats ({', '.join(EXPORT_FORMATS)})")
    p.add_argument("--quiet", action="store_true", help="no progress bar or messages")
    p.add_argument("--min-converged", type=_fraction, default=0.5, metavar="FRACTION",
                   help="fail (exit 3) when fewer guides than this fraction converge "
                        "(default 0.5; any unconverged guide is a warning)")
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

    p = sub.add_parser("propose", help="photo project -> volume, cut and hairline strokes proposed from the photo",
                       description="Propose strokes from the registered photo's hair mask: the volume "
                                   "stroke along its outline, cut strokes where the hair ends, a hairline "
                                   "where the photo shows one, the face sphere from the head's landmarks. "
                                   "Writes a new project (NAME.proposed.project.json by default).")
    p.add_argument("project")
    p.add_argument("-o", "--output", default=None, help="the new project file")
    p.add_argument("--mask", default=None, help="the photo's hair mask (PNG, hair white) if known")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_propose)

    p = sub.add_parser("fit", help="photo project -> a project fitted to the photo",
                       description="Refine the volume, cut lines, example lengths and face sphere toward "
                                   "the photo (silhouette IoU + orientation, the strokes as the prior) "
                                   "within a time budget; writes FITTED.project.json, FITTED.fit.json and "
                                   "FITTED.fit.png (before | after).  The project given is not changed.")
    p.add_argument("project")
    p.add_argument("-o", "--output", required=True, help="the fitted project file")
    p.add_argument("--budget", type=float, default=60.0, help="time budget in seconds (default 60)")
    p.add_argument("--mask", default=None, help="the photo's hair mask (PNG, hair white) if known")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser("gui", help="open the desktop app", description="Open the Dear PyGui app.")
    p.add_argument("project", nargs="?", default=None)
    p.set_defaults(func=cmd_gui)

    p = sub.add_parser("demo", help="the main job on the bundled photo sample",
                       description="Full pipeline on the bundled sample photo project; prints "
                                   "where the report is.")
    p.add_argument("-o", "--output", default="out/demo")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_demo)

    from photohair.batch.cli import add_parser as add_batch_parser

    add_batch_parser(sub)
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
