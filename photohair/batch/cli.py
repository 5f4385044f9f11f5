"""``photohair batch build|report|fit INPUTS... -o OUT``: a thin layer over :func:`photohair.batch.run`.

Prints one progress line per finished project (done / failed / skipped / remaining, ETA), then
the failures with their messages and where the table and the index are.  Exit status: 0 when
every project is done (or was already up to date), 1 when any failed, 2 when the batch could not
start (bad inputs or options, an unreachable cluster: a photohair error, printed as one line).
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from photohair.cli_options import add_formats, add_overrides, add_verbosity, overrides_of

__all__ = ["add_parser", "cmd_batch"]


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``batch`` command to the CLI's sub-parsers."""
    p = sub.add_parser(
        "batch", help="build, report or fit many projects; one table of results",
        description="Run build, report or fit over many projects (files, folders, globs) on "
                    "warm worker processes or a Dask cluster.  Each project gets OUT/<name>/; "
                    "OUT/batch.csv, OUT/batch.json and OUT/index.html hold the results.  "
                    "Projects whose complete outputs are up to date are skipped (--force "
                    "redoes them).  Exit status 1 when any project failed.")
    p.add_argument("kind", choices=("build", "report", "fit"), help="what to do to each project")
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="project files, folders (searched for *.project.json) or glob patterns")
    p.add_argument("-o", "--output", required=True, help="the batch's output folder")
    p.add_argument("--workers", type=_positive_int, default=None,
                   help="local worker processes (default: the cores)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on this Dask cluster instead (needs photohair[distributed]; inputs "
                        "and -o must be on a file system every worker shares)")
    p.add_argument("--force", action="store_true", help="redo projects that are up to date")
    add_formats(p, of=" of build")
    p.add_argument("--budget", type=float, default=60.0,
                   help="time budget of each project's fit, seconds (default 60)")
    p.add_argument("--max-evaluations", type=_positive_int, default=None, metavar="N",
                   dest="max_evaluations",
                   help="at most N evaluations in each project's fit (default: the budget alone)")
    p.add_argument("--min-converged", type=float, default=0.5, metavar="FRACTION",
                   help="a build fails when fewer of its guides converge (default 0.5)")
    p.add_argument("--no-thumbnails", action="store_true", help="no thumbnail per project")
    add_verbosity(p)  # -q: no progress lines
    add_overrides(p, of=" of every project")
    p.set_defaults(func=cmd_batch)
    return p


def _terminate(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def cmd_batch(args) -> int:
    from photohair.batch.progress import stderr_printer
    from photohair.batch.runner import exit_code, run

    settings = overrides_of(args)
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        rows = run(args.inputs, args.output, kind=args.kind, workers=args.workers,
                   scheduler=args.scheduler, force=args.force,
                   formats=args.formats.split(","),
                   settings=settings, thumbnails=not args.no_thumbnails, budget_s=args.budget,
                   max_evaluations=args.max_evaluations,
                   min_converged=args.min_converged,
                   progress=stderr_printer(getattr(args, "quiet", False)), as_frame=False)
    except KeyboardInterrupt:
        sys.stderr.write("\nphotohair batch: interrupted; finished projects are kept, a re-run "
                         "does the rest\n")
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    out = Path(args.output)
    counts = {s: sum(r.get("status") == s for r in rows) for s in ("ok", "failed", "skipped")}
    failed = [r for r in rows if r.get("status") == "failed"]
    print(f"batch {args.kind}: {len(rows)} projects, {counts['ok']} done, {counts['failed']} "
          f"failed, {counts['skipped']} skipped (up to date)")
    for r in failed:
        print(f"  FAILED {r.get('name')}: {r.get('error')}")
    print(f"results: {out / 'batch.csv'}, {out / 'batch.json'}; index: {out / 'index.html'}")
    return exit_code(rows)
