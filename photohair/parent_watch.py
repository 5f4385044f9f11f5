"""Worker processes that end with the process that started them (issues 7, 14 and 15).

The app's job processes (:mod:`photohair.app.jobs`) and the batch's pool workers
(:mod:`photohair.batch.worker`) are children of a process that may die without cleaning up:
killed with SIGKILL, crashed, its terminal closed.  A child would then live on, holding its
memory (and, for a ``multiprocessing`` pool, the resource tracker with it) and, in a batch,
writing outputs nobody collects.  :func:`die_with_parent` starts a daemon thread that compares
the parent pid with the one the child was started by (a dead parent's children are re-parented,
to init or a subreaper) and ends the process as soon as they differ.  The pid is passed in by the
parent rather than read at start, so a parent that died before the thread ran is noticed too.
"""

from __future__ import annotations

import os
import threading
import time

__all__ = ["die_with_parent", "PARENT_POLL_S", "ORPHAN_EXIT_STATUS"]

#: How often a worker checks that its parent is still alive, seconds.
PARENT_POLL_S = 0.5
#: The exit status of a worker that ended because its parent was gone.
ORPHAN_EXIT_STATUS = 1


def _watch(parent_pid: int, poll_s: float, on_orphan, grace_s: float) -> None:
    while os.getppid() == parent_pid:
        time.sleep(poll_s)
    if on_orphan is not None:
        try:
            on_orphan()
        finally:
            time.sleep(grace_s)  # the process leaves by itself meanwhile, or is ended here
    os._exit(ORPHAN_EXIT_STATUS)  # no cleanup to run: the parent that wanted it is gone


def die_with_parent(parent_pid: int | None = None, *, poll_s: float = PARENT_POLL_S,
                    on_orphan=None, grace_s: float = 10.0) -> threading.Thread:
    """End this process within ``poll_s`` seconds of its parent's death; returns the watch thread.

    Parameters
    ----------
    parent_pid : int, optional
        The pid of the process that started this one, as that process knew it (``os.getpid()``
        there, passed to the child); None: this process's parent now.
    poll_s : float
        Seconds between two checks.
    on_orphan : callable, optional
        Called (on the watch thread) when the parent is gone, e.g. to ask the app's frame loop
        to autosave and leave; the process is then ended ``grace_s`` seconds later if it has
        not left by itself.  Without it the process ends at once.
    grace_s : float
        Seconds ``on_orphan``'s process has to leave by itself.
    """
    parent = os.getppid() if parent_pid is None else int(parent_pid)
    thread = threading.Thread(target=_watch, args=(parent, float(poll_s), on_orphan,
                                                   float(grace_s)),
                              daemon=True, name="photohair-parent-watch")
    thread.start()
    return thread
