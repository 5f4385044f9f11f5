"""The process tree as Linux's ``/proc`` shows it, for the tests of worker processes that must
end with their parent (the app's jobs, the batch pool) or never start (``photohair gui`` without
a display)."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["children", "alive"]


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
