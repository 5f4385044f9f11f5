"""Command line: every step in batch, a thin layer over the library (``photohair --help``).

Commands: ``build`` (project -> guides, render strands, exports, summary), ``render``
(offscreen pictures of a built project), ``report`` (the photo validation report), ``propose``
(strokes proposed from the photo), ``fit`` (a project fitted to its photo), ``gui`` (the
desktop app), ``demo`` (the README's main job: the full pipeline on the bundled photo sample)
and ``batch`` (many projects on warm workers or a Dask cluster, :mod:`photohair.batch`).
Errors of the package's own types are printed as one clear line and exit with status 2.

Progress goes to stderr: a live tqdm bar on a terminal, one log line per stage otherwise (a log
file gets no ``\\r`` frames); a command shows its stages on one bar.  ``-q`` / ``--quiet`` keeps
only warnings and errors, ``-v`` / ``--verbose`` adds debug messages (``logging``, logger
``photohair``); ``--version`` prints the version.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

from photohair import __version__
from photohair.cli_options import (add_formats, add_overrides, add_verbosity, check_formats,
                                   overrides_of)
from photohair.errors import PhotohairError
from photohair.samples import SAMPLES_DIR

log = logging.getLogger("photohair")

DEMO_PROJECT = "photo_long_wavy.project.json"


class Progress:
    """A command's progress on one bar: ``progress(stage, fraction)``, fraction 0..1.

    On a terminal a live tqdm bar (stderr); otherwise one log line per stage, so that a log file
    gets readable lines instead of ``\\r`` frames; nothing with ``quiet``.  The bar never goes
    back: a fraction below the last one only changes the stage name.
    """

    def __init__(self, quiet: bool = False, stream=None, live: bool | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = bool(quiet)
        tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.live = (tty if live is None else bool(live)) and not self.quiet
        self.stage = None
        self.fraction = 0.0
        self.t0 = time.perf_counter()
        self.bar = None
        if self.live:
            from tqdm import tqdm

            self.bar = tqdm(total=1000, file=self.stream, leave=True, dynamic_ncols=True,
                            bar_format="{desc:<28.28} {percentage:3.0f}%|{bar}| {elapsed}")

    def __call__(self, stage: str, fraction: float) -> None:
        f = max(self.fraction, min(1.0, max(0.0, float(fraction))))
        if self.bar is not None:
            self.bar.set_description_str(stage, refresh=False)
            self.bar.update(int(round(1000 * f)) - self.bar.n)
            if f >= 1.0:
                self.close()
        elif not self.quiet and stage != self.stage:
            log.info("[%3.0f%%] %s (%.1f s)", 100 * f, stage, time.perf_counter() - self.t0)
        self.stage, self.fraction = stage, f

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _quiet(args) -> bool:
    return bool(getattr(args, "quiet", False))


def _say(args, text: str) -> None:
    """A result line (what was written) on stdout, unless --quiet."""
    if not _quiet(args):
        print(text)


def _with_overrides(project, args):
    """The project with the --guides / --strands / --seed options applied (not saved)."""
    changes = overrides_of(args)
    return project.with_settings(**changes) if changes else project


def setup_logging(args) -> None:
    """The ``photohair`` logger's level from -q / -v, one handler on stderr."""
    level = (logging.WARNING if _quiet(args) else
             logging.DEBUG if getattr(args, "verbose", 0) else logging.INFO)
    log.setLevel(level)
    if not any(getattr(h, "_photohair", False) for h in log.handlers):
        h = logging.StreamHandler(sys.stderr)
        h.setFormatter(logging.Formatter("%(message)s"))
        h._photohair = True
        log.addHandler(h)
    for h in log.handlers:
        if getattr(h, "_photohair", False):
            h.stream = sys.stderr  # the stream of now (tests swap sys.stderr)


def _fraction(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in 0..1, got {text!r}")
    return v


def _project_command(sub, name: str, func, *, help: str, description: str,
                     output_help: str, output_required: bool = True):
    """A command on one project file: ``photohair NAME PROJECT -o OUTPUT [-q] [-v]``; the
    caller adds the command's own options to the parser returned."""
    p = sub.add_parser(name, help=help, description=description)
    p.add_argument("project", help="project file (.project.json)")
    p.add_argument("-o", "--output", required=output_required, default=None, help=output_help)
    add_verbosity(p)
    p.set_defaults(func=func)
    return p


def _add_mask(p) -> None:
    p.add_argument("--mask", default=None, help="the photo's hair mask (PNG, hair white) if known")


def parse_formats(text: str) -> list[str]:
    """``--formats`` (comma-separated) -> a list of export formats, checked before any work
    (:func:`photohair.cli_options.check_formats`).

    Raises
    ------
    OutputError
        An unknown format, an empty list, or abc without its extra.
    """
    return list(check_formats(str(text).split(",")))


def cmd_build(args) -> int:
    from photohair.io import load_project
    from photohair.io.atomic import atomic_output_dir, check_output_dir
    from photohair.io.project_file import project_digest
    from photohair.io.build import write_build

    formats = parse_formats(args.formats)
    check_output_dir(args.output)
    project = _with_overrides(load_project(args.project), args)
    params = {"formats": formats, "overrides": overrides_of(args), "frame": args.frame,
              "up_axis": args.up_axis, "units": args.units}
    with atomic_output_dir(args.output, kind="build", project_sha256=project_digest(project),
                           params=params) as out:
        built = write_build(project, out, formats=formats, project_path=args.project,
                            min_converged=args.min_converged, progress=Progress(_quiet(args)),
                            frame=args.frame, up_axis=args.up_axis, units=args.units)
    summary, files = built.summary, [str(f) for f in built.files]
    log.debug("timings (s): %s", ", ".join(f"{k} {v:.2f}" for k, v in summary["timings_s"].items()))
    log.debug("frame: %s", summary["frame"])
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


def cmd_render(args) -> int:
    from photohair.io import load_project
    from photohair.io.atomic import atomic_output_dir, check_output_dir
    from photohair.io.project_file import project_digest
    from photohair.style import build_hairstyle

    from photohair.render.camera import MAX_IMAGE_SIDE_PX
    if not 16 <= args.size <= MAX_IMAGE_SIDE_PX:
        from photohair.errors import OutputError
        raise OutputError(f"--size must be 16..{MAX_IMAGE_SIDE_PX} pixels, got {args.size}")
    from photohair.render.views import parse_camera, render_views

    views = parse_camera(args.camera)
    check_output_dir(args.output)
    project = _with_overrides(load_project(args.project), args)
    if any(spec[0] == "photo" for _, spec in views) and (
            project.photo is None or project.photo.registration is None):
        from photohair.errors import OutputError
        raise OutputError("--camera photo: the project has no registered photo (register it "
                          "in the app, or use side / orbit:AZ,EL)")
    params = {"size": args.size, "overrides": overrides_of(args), "camera": args.camera,
              "mask": not args.no_mask}
    with atomic_output_dir(args.output, kind="render", project_sha256=project_digest(project),
                           params=params) as out:
        progress = Progress(_quiet(args))
        hs = build_hairstyle(project, progress=lambda s, f: progress(f"build: {s}", 0.8 * f))
        progress("render", 0.8)
        paths = render_views(hs, out.staging, args.size, views, project=project,
                             mask=not args.no_mask)
        progress("done", 1.0)
    for p in paths:
        _say(args, f"  wrote {out.final(p.name)}")
    return 0


def cmd_report(args) -> int:
    from photohair.validate.report import make_report

    result = make_report(args.project, args.output, progress=Progress(_quiet(args)))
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


def _not_the_project(out: Path, project_path: str, why: str) -> None:
    """Refuse an output file that is the project given (``why`` says what the command does)."""
    from photohair.errors import OutputError

    if out.resolve() == Path(project_path).resolve():
        raise OutputError(f"-o {out}: {why}; give another file name")


def cmd_propose(args) -> int:
    from photohair.io import save_project
    from photohair.validate.photo_project import propose_project

    out = Path(args.output) if args.output else _beside(args.project, ".proposed.project.json")
    _not_the_project(out, args.project, "propose writes a new project")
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
    _not_the_project(out, args.project, "the fit never overwrites the project it fits")
    if not out.parent.is_dir():
        raise OutputError(f"-o {out}: folder {out.parent} does not exist")
    if not args.budget > 0:
        raise OutputError(f"--budget must be a positive number of seconds, got {args.budget}")
    if args.max_evaluations is not None and args.max_evaluations < 1:
        raise OutputError(f"--max-evaluations must be at least 1, got {args.max_evaluations}")
    project = load_project(args.project, require_files=True)
    traced = None if args.traced is None else load_project(args.traced, require_files=True)
    bar = Progress(_quiet(args))
    res = fit_project(project, mask=_mask_arg(args.mask), budget_s=args.budget,
                      max_evaluations=args.max_evaluations, progress=lambda f, msg: bar(msg[:16], f),
                      traced=traced)
    paths = write_fit(res, args.project, out, source_path=args.project)
    b, a = res.before, res.after
    if traced is not None:
        c = res.before["candidates"]
        _say(args, f"start: {res.start} (objective: given {c['given']['objective']:.3f}, traced "
                   f"{c['traced']['objective']:.3f})")
    _say(args, f"fit ({res.stopped}, {res.evaluations} evaluations, {res.elapsed_s:.0f} s): IoU "
               f"{b['silhouette_iou']:.3f} -> {a['silhouette_iou']:.3f}, boundary F (2 px) "
               f"{b['boundary_f_score']:.2f} -> {a['boundary_f_score']:.2f}, orientation "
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
    parser.add_argument("--version", action="version", version=f"photohair {__version__}")
    add_verbosity(parser, suppress=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = _project_command(
        sub, "build", cmd_build, help="solve guides and render strands of a project; export them",
        description="Build the full head of hair of a project file: scalp, guide strands solved "
                    "physically, render strands; writes USD, Alembic, cyHair .hair, PLY and OBJ "
                    "exports in the head mesh file's frame, and summary.json (which records it).",
        output_help="output folder")
    add_formats(p)
    p.add_argument("--frame", choices=("head", "centred"), default="head",
                   help="coordinates of the exports: the head mesh file's own frame (default; "
                        "the hair sits on your mesh) or photohair's centred frame")
    p.add_argument("--up-axis", choices=("Y", "Z"), default="Y", dest="up_axis",
                   help="Y: photohair's axes (default); Z: rotated to Z up, face toward -Y")
    p.add_argument("--units", choices=("m", "cm"), default="m",
                   help="metres (default) or centimetres (Unreal, Maya)")
    p.add_argument("--min-converged", type=_fraction, default=0.5, metavar="FRACTION",
                   help="fail (exit 3) when fewer guides than this fraction converge "
                        "(default 0.5; any unconverged guide is a warning)")
    add_overrides(p)

    p = _project_command(
        sub, "render", cmd_render, help="render a project's hair offscreen (RGBA, mask, depth)",
        description="Build a project and render it with pyrender offscreen to PNG with alpha, "
                    "with the hair mask and depth beside each image (NAME_mask.png: 255 = hair; "
                    "NAME_depth.png: 16-bit, 0.1 mm from the camera plane, 0 = empty). Without "
                    "--camera: front, side, back and three-quarter views.",
        output_help="output folder")
    p.add_argument("--size", type=int, default=1024, help="image size in pixels (16..8192)")
    p.add_argument("--camera", default=None,
                   help="side (orthographic side view), orbit:AZ,EL (degrees; several joined "
                        "with ';') or photo (the registered photo camera, at the photo's size)")
    p.add_argument("--no-mask", action="store_true", dest="no_mask",
                   help="write only the images, no mask and depth")
    add_overrides(p)

    _project_command(
        sub, "report", cmd_report, help="photo project -> side-by-side validation report",
        description="Run the full photo pipeline (registration, strokes, colour, build, render "
                    "from the photo's camera, metrics) and write report.html and report.json.",
        output_help="output folder")

    p = _project_command(
        sub, "propose", cmd_propose,
        help="photo project -> volume, cut and hairline strokes proposed from the photo",
        description="Propose strokes from the registered photo's hair mask: the volume stroke "
                    "along its outline, cut strokes where the hair ends, a hairline where the "
                    "photo shows one, the face sphere from the head's landmarks. Writes a new "
                    "project (NAME.proposed.project.json by default).",
        output_help="the new project file", output_required=False)
    _add_mask(p)

    p = _project_command(
        sub, "fit", cmd_fit, help="photo project -> a project fitted to the photo",
        description="Refine the volume, cut lines, example lengths and face sphere toward the "
                    "photo (silhouette IoU + orientation, the strokes as the prior) within a "
                    "time budget; writes FITTED.project.json, FITTED.fit.json and FITTED.fit.png "
                    "(before | after).  The project given is not changed.",
        output_help="the fitted project file")
    p.add_argument("--budget", type=float, default=60.0, help="time budget in seconds (default 60)")
    p.add_argument("--max-evaluations", type=int, default=None,
                   help="stop the search after this many evaluations (the same work on any machine)")
    p.add_argument("--traced", default=None, metavar="PROJECT",
                   help="your own project before `propose` (same photo): scored as a second start, the "
                        "fit starts from the better one, so it never ends below what you traced")
    _add_mask(p)

    p = sub.add_parser("gui", help="open the desktop app", description="Open the Dear PyGui app.")
    p.add_argument("project", nargs="?", default=None)
    p.set_defaults(func=cmd_gui)

    p = sub.add_parser("demo", help="the main job on the bundled photo sample",
                       description="Full pipeline on the bundled sample photo project; prints "
                                   "where the report is.")
    p.add_argument("-o", "--output", default="out/demo")
    add_verbosity(p)
    p.set_defaults(func=cmd_demo)

    from photohair.batch.cli import add_parser as add_batch_parser

    add_batch_parser(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    setup_logging(args)
    try:
        return args.func(args)
    except PhotohairError as exc:
        sys.stderr.write(f"\nphotohair {args.command}: error: {exc}\n")
        return 2


if __name__ == "__main__":
    sys.exit(main())
