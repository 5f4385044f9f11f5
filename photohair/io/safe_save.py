"""Saves that respect what the target is (issue 14): one atomic text write for project files.

:func:`atomic_write_text` follows a symlink to its target (the link stays a link), refuses a
folder, device, FIFO or socket, keeps an existing file's mode, removes ``.NAME.*.tmp`` files a
killed save left (older than STALE_TEMP_AGE_S), and writes through
:func:`photohair.io.atomic.atomic_write_bytes` (temp file beside the target, fsync, one rename,
fsync of the folder): a crash leaves the old file or the new one.  :func:`file_fingerprint` is
what the app compares before a save to notice changes made by someone else.
"""

from __future__ import annotations

import hashlib
import os
import stat
import time
from pathlib import Path

from photohair.errors import ProjectFileError
from photohair.io.atomic import atomic_write_bytes

__all__ = ["STALE_TEMP_AGE_S", "resolve_save_target", "clean_stale_temps", "atomic_write_text",
           "file_fingerprint"]

#: Temporary files of a save older than this (seconds) were left by a killed save: removed.
STALE_TEMP_AGE_S = 30.0


def resolve_save_target(path: str | os.PathLike) -> Path:
    """The file a save to ``path`` must replace: symlinks followed; non-regular files refused.

    Raises
    ------
    ProjectFileError
        The target (after symlinks) is a folder, a device, a FIFO, a socket or another
        non-regular file, or its folder does not exist.
    """
    path = Path(path)
    real = Path(os.path.realpath(path))
    try:
        st = os.stat(real)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise ProjectFileError(f"cannot save {path}: {exc.strerror or exc}") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        what = ("a folder" if stat.S_ISDIR(st.st_mode) else "a device" if
                stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a regular file")
        via = f" (the symlink {path} points to {real})" if real != path.absolute() else ""
        raise ProjectFileError(f"cannot save {path}{via}: it is {what}; choose a file name")
    if not real.parent.is_dir():
        raise ProjectFileError(f"cannot save {path}: folder {real.parent} does not exist")
    return real


def clean_stale_temps(path: str | os.PathLike, max_age_s: float = STALE_TEMP_AGE_S) -> list:
    """Remove ``.NAME.*.tmp`` files beside ``path`` older than ``max_age_s`` (killed saves)."""
    path = Path(path)
    removed = []
    now = time.time()
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    prefix = f".{path.name}."
    for e in entries:
        if e.name.startswith(prefix) and e.name.endswith(".tmp"):
            try:
                if e.is_file(follow_symlinks=False) and now - e.stat().st_mtime > max_age_s:
                    os.unlink(e.path)
                    removed.append(Path(e.path))
            except OSError:
                pass
    return removed


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically, respecting what the target is (see the
    module docstring); returns the file written (``path`` with symlinks resolved)."""
    target = resolve_save_target(path)
    try:
        mode = os.stat(target).st_mode & 0o777
    except FileNotFoundError:
        mode = 0o644
    clean_stale_temps(target)
    return atomic_write_bytes(target, text.encode("utf-8"), mode=mode)


def file_fingerprint(path: str | os.PathLike) -> tuple | None:
    """``(mtime_ns, size, sha256)`` of a file, or None when it does not exist.

    The app records it when it opens or saves a project and compares before the next save, so
    that changes made to the file by someone else are never silently overwritten.
    """
    try:
        with open(path, "rb") as f:
            st = os.fstat(f.fileno())
            digest = hashlib.sha256(f.read()).hexdigest()
    except FileNotFoundError:
        return None
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size, digest)
