"""The command line's shared option blocks: what ``photohair`` and ``photohair batch`` both take.

``-q`` / ``-v`` (:func:`add_verbosity`), the per-project overrides ``--guides``, ``--strands``,
``--seed`` (:func:`add_overrides`, read back by :func:`overrides_of`), the export formats a
build may write (``--formats``, :func:`add_formats`: :data:`EXPORT_FORMATS`, checked by :func:`check_formats` for ``photohair
build`` and :func:`photohair.batch.run` alike) and those it writes when ``--formats`` is not
given (:data:`DEFAULT_FORMATS`, the default of :func:`photohair.batch.run` too).  Kept apart
from :mod:`photohair.cli` so that :mod:`photohair.batch.cli` uses the same blocks without
importing the command line it is part of, and light (no numpy, no photohair.io; the Alembic
extra is looked for only when ``abc`` is asked for) so that ``--help`` stays fast.
"""

from __future__ import annotations

import argparse

__all__ = ["EXPORT_FORMATS", "DEFAULT_FORMATS", "OVERRIDES", "add_verbosity", "add_overrides",
           "overrides_of", "add_formats", "check_formats"]

#: Formats ``photohair build --formats`` and ``photohair batch build --formats`` accept (the
#: extensions :func:`photohair.io.export_hair` writes); DEFAULT_FORMATS are written when it is
#: not given.
EXPORT_FORMATS = ("usdc", "usda", "usd", "abc", "hair", "ply", "obj")
DEFAULT_FORMATS = ("usdc", "hair", "ply", "obj")
#: The project settings the command line may override, with what each is.
OVERRIDES = {"guides": "the number of guides", "strands": "the number of render strands",
             "seed": "the random seed"}


def add_verbosity(p, suppress: bool = True) -> None:
    """-q / -v on the main parser and on each command (``photohair -q build`` and
    ``photohair build -q`` both work: a command's own default never hides the main one)."""
    d = argparse.SUPPRESS if suppress else None
    p.add_argument("-q", "--quiet", action="store_true", default=d if suppress else False,
                   help="only warnings and errors: no progress, no messages")
    p.add_argument("-v", "--verbose", action="count", default=d if suppress else 0,
                   help="more messages (debug); repeatable")


def add_overrides(p, of: str = "") -> None:
    """``--guides``, ``--strands``, ``--seed``: override the project's settings (``of`` ends
    the help text, e.g. " of every project")."""
    for name, what in OVERRIDES.items():
        p.add_argument(f"--{name}", type=int, default=None, help=f"override {what}{of}")


def add_formats(p, of: str = "") -> None:
    """``--formats``: the export formats of a build (``of`` ends the help text)."""
    p.add_argument("--formats", default=",".join(DEFAULT_FORMATS),
                   help=f"comma-separated export formats{of} ({', '.join(EXPORT_FORMATS)}; "
                        f"abc needs pip install 'photohair[alembic]')")


def overrides_of(args) -> dict:
    """The --guides / --strands / --seed options given, as settings."""
    return {k: getattr(args, k) for k in OVERRIDES if getattr(args, k, None) is not None}


def check_formats(formats, error: type | None = None) -> tuple:
    """Export formats as given (``"USDC"``, ``".ply"``, blanks) -> a tuple of known formats,
    each once, in the order given; checked before any work, by ``photohair build`` and
    :func:`photohair.batch.run` alike.

    Parameters
    ----------
    formats : iterable of str
    error : exception type, optional
        What to raise (default :class:`photohair.errors.OutputError`).

    Raises
    ------
    error
        An unknown format, an empty list, or ``abc`` without the optional Alembic extra.
    """
    if error is None:
        from photohair.errors import OutputError as error
    out = []
    for f in formats:
        f = str(f).strip().lower().lstrip(".")
        if not f:
            continue
        if f not in EXPORT_FORMATS:
            raise error(f"--formats: unknown export format {f!r}; choose from "
                        f"{', '.join(EXPORT_FORMATS)}")
        if f not in out:
            out.append(f)
    if not out:
        raise error(f"--formats is empty; give one or more of {', '.join(EXPORT_FORMATS)}")
    if "abc" in out:
        from photohair.io.alembic import MISSING_EXTRA, alembic_available
        if not alembic_available():
            raise error(f"--formats abc: {MISSING_EXTRA}")
    return tuple(out)
