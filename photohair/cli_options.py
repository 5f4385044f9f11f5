"""The command line's shared option blocks: what ``photohair`` and ``photohair batch`` both take.

``-q`` / ``-v`` (:func:`add_verbosity`), the per-project overrides ``--guides``, ``--strands``,
``--seed`` (:func:`add_overrides`, read back by :func:`overrides_of`) and the export formats a
build writes when ``--formats`` is not given (:data:`DEFAULT_FORMATS`, the default of
:func:`photohair.batch.run` too).  Kept apart from :mod:`photohair.cli` so that
:mod:`photohair.batch.cli` uses the same blocks without importing the command line it is part
of, and light (no numpy, no photohair.io) so that ``--help`` stays fast.
"""

from __future__ import annotations

import argparse

__all__ = ["EXPORT_FORMATS", "DEFAULT_FORMATS", "OVERRIDES", "add_verbosity", "add_overrides",
           "overrides_of"]

#: Formats ``build --formats`` accepts; DEFAULT_FORMATS are written when it is not given.
EXPORT_FORMATS = ("usdc", "usda", "abc", "hair", "ply", "obj")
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


def overrides_of(args) -> dict:
    """The --guides / --strands / --seed options given, as settings."""
    return {k: getattr(args, k) for k in OVERRIDES if getattr(args, k, None) is not None}
