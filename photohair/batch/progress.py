"""Progress of a batch: done / failed / skipped / remaining, with an ETA (issue 15).

:class:`BatchProgress` counts finished projects and estimates the time left from the projects
that actually ran (skipped ones take no time): ``eta = remaining x elapsed / ran`` once one has
finished, where elapsed counts from the first submitted task, so the workers' start-up and the
parallelism are both in the rate.  :meth:`BatchProgress.line` is the one line the CLI prints.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Callable

__all__ = ["BatchProgress", "format_seconds", "stderr_printer"]


def format_seconds(s: float | None) -> str:
    """``h:mm:ss`` (or ``?`` when unknown)."""
    if s is None or s != s or s < 0:
        return "?"
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


@dataclass
class BatchProgress:
    """Counts of a running batch.

    Attributes
    ----------
    total : int
        Projects in the batch.
    done, failed, skipped : int
        Finished well, finished with an error, skipped as up to date.
    """

    total: int
    done: int = 0
    failed: int = 0
    skipped: int = 0
    t0: float = field(default_factory=time.perf_counter)
    last: dict | None = None

    @property
    def finished(self) -> int:
        return self.done + self.failed + self.skipped

    @property
    def remaining(self) -> int:
        return self.total - self.finished

    @property
    def elapsed_s(self) -> float:
        return time.perf_counter() - self.t0

    def eta_s(self) -> float | None:
        """Seconds until the batch ends, from the rate of the projects that ran; None before
        the first one finished."""
        ran = self.done + self.failed
        if self.remaining == 0:
            return 0.0
        if ran == 0:
            return None
        return self.remaining * self.elapsed_s / ran

    def add(self, row: dict) -> None:
        """Count one finished row (its ``status``: ok, failed or skipped)."""
        status = row.get("status")
        if status == "ok":
            self.done += 1
        elif status == "skipped":
            self.skipped += 1
        else:
            self.failed += 1
        self.last = row

    def line(self) -> str:
        """``[ 5/24] done 4  failed 1  skipped 0  remaining 19  elapsed 0:00:21  ETA 0:01:24``."""
        w = len(str(self.total))
        text = (f"[{self.finished:>{w}d}/{self.total}] done {self.done}  failed {self.failed}  "
                f"skipped {self.skipped}  remaining {self.remaining}  "
                f"elapsed {format_seconds(self.elapsed_s)}  ETA {format_seconds(self.eta_s())}")
        if self.last is not None:
            r = self.last
            tail = f"{r.get('status')}"
            if r.get("status") == "failed":
                tail += f": {str(r.get('error', ''))[:80]}"
            elif r.get("wall_s"):
                tail += f" {r['wall_s']:.1f} s"
            text += f"  | {r.get('name')} {tail}"
        return text


def stderr_printer(quiet: bool = False) -> Callable[[BatchProgress], None]:
    """A progress callback printing :meth:`BatchProgress.line` to stderr, one line per finished
    project (silent with ``quiet``)."""

    def show(p: BatchProgress) -> None:
        if quiet:
            return
        sys.stderr.write(p.line() + "\n")
        sys.stderr.flush()

    return show
