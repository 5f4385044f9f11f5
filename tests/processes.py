"""The process tree as Linux's ``/proc`` shows it, for the tests of worker processes that must
end with their parent (the app's jobs, the batch pool) or never start (``photohair gui`` without
a display)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

__all__ = ["children", "alive", "assert_gone", "EXIT_DEADLINE_S"]


def _stat_fields(pid: int) -> list[str]:
    """The fields of ``/proc/PID/stat`` after the command name (state, ppid, ...)."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()


def children(pid: int) -> set[int]:
    """The pids whose parent is ``pid`` now (started by any of its threads)."""
    out = set()
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                ppid = int(_stat_fields(int(d))[1])
            except (OSError, IndexError, ValueError):  # ended while we looked
                continue
            if ppid == pid:
                out.add(int(d))
    return out


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, ended but not yet reaped, does not)."""
    try:
        return _stat_fields(pid)[0] != "Z"
    except (OSError, IndexError):
        return False


#: How long processes that must end by themselves (a dead parent's workers, an orphaned app) may
#: take.  Without their watch they never end; with it they end within its poll plus their own
#: exit (an app autosaves first).  The deadline only has to tell "ends" from "never ends" under
#: any load: fixed budgets of 5-10 s failed at load 14.
EXIT_DEADLINE_S = 90.0


def assert_gone(pids, deadline_s: float = EXIT_DEADLINE_S) -> None:
    """Every process in ``pids`` ends by itself within ``deadline_s``; whatever is left is
    killed (nothing left behind, even when the test fails)."""
    t0 = time.monotonic()
    while any(alive(p) for p in pids) and time.monotonic() - t0 < deadline_s:
        time.sleep(0.1)
    left = [p for p in pids if alive(p)]
    for p in left:
        try:
            os.kill(p, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert not left, f"still running {time.monotonic() - t0:.1f} s later: {left}"
