"""Whole-or-absent output folders and atomic single files (issue 14).

A build, a render or a report writes several files into one folder (``-o``).  A run that is
killed half-way must leave either the old complete folder or the new complete one, never a mix,
and two runs must not write the same folder at once.  :func:`atomic_output_dir` does both:

1. it takes an exclusive lock on ``-o`` (a lock file ``.NAME.photohair.lock`` beside it; a second
   writer gets :class:`~photohair.errors.OutputLockedError` at once, before any work);
2. it removes what killed runs left beside ``-o`` (staging and old folders);
3. it yields an :class:`AtomicOutput` whose :attr:`~AtomicOutput.staging` folder (next to ``-o``,
   on the same file system) receives every file;
4. on success it fsyncs every file, writes the completion marker
   ``.photohair-complete.json`` (kind, photohair version, project digest, parameters, each file's
   size and SHA-256) and swaps the folder into place in one step (Linux ``renameat2`` with
   ``RENAME_EXCHANGE``; elsewhere two renames, with the marker telling a reader which is whole);
5. on an exception it deletes the staging folder: ``-o`` is left as it was.

:func:`read_marker` and :func:`is_complete` answer "are complete outputs of this project, with
these parameters, present?" (what ``photohair batch`` needs to resume; a project's digest is
:func:`photohair.io.project_file.project_digest`).  :func:`check_output_dir`
validates a ``-o`` path up front (an existing file, a read-only parent, a folder with somebody
else's files) so that a command fails before it starts work.  :func:`atomic_write_bytes` is the
one-file counterpart (the project saves use it through :mod:`photohair.io.safe_save`).

Example (:func:`~photohair.io.project_file.project_digest` names the project)::

    with atomic_output_dir("out/build", kind="build", project_sha256=project_digest(project),
                           params={"formats": ["usdc"]}) as out:
        export_hair(out.staging / "hair.usdc", ...)
    assert is_complete("out/build", kind="build")
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import fcntl
import hashlib
import json
import os
import re
import shutil
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping

from photohair.errors import OutputError, OutputLockedError

__all__ = [
    "MARKER_NAME", "OUTPUT_NAME_PATTERNS", "AtomicOutput", "atomic_output_dir", "check_output_dir",
    "output_lock", "read_marker", "is_complete", "clean_stale",
    "atomic_write_bytes", "fsync_tree",
]

#: Name of the completion marker written last inside a finished output folder.
MARKER_NAME = ".photohair-complete.json"
_MARKER_FORMAT = "photohair-output"
_MARKER_VERSION = 1

#: Files photohair writes into an output folder: an existing folder holding only these (or a
#: marker) may be replaced; anything else is the user's and makes :func:`check_output_dir` refuse.
OUTPUT_NAME_PATTERNS = (
    r"summary\.json", r"hair(\.guides)?\.(usda|usdc|usd|hair|ply|obj)", r"render_[a-z_]+\.png",
    r"report\.(html|json)", re.escape(MARKER_NAME), r"\..*\.tmp.*",
)
_OWN_NAME = re.compile("|".join(f"(?:{p})" for p in OUTPUT_NAME_PATTERNS))

_STAGE_TAG = ".photohair-stage-"
_OLD_TAG = ".photohair-old-"
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


# --------------------------------------------------------------------------------------------
# small helpers


def _version() -> str:
    import photohair

    return str(getattr(photohair, "__version__", "unknown"))


def _fsync_path(path: Path, directory: bool = False) -> None:
    flags = os.O_RDONLY | (os.O_DIRECTORY if directory else 0)
    try:
        fd = os.open(path, flags)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:  # some file systems refuse fsync on directories
        pass
    finally:
        os.close(fd)


def fsync_tree(root: str | os.PathLike) -> None:
    """fsync every file and folder under ``root`` (and ``root`` itself)."""
    root = Path(root)
    for dirpath, _dirs, files in os.walk(root):
        for name in files:
            _fsync_path(Path(dirpath) / name)
        _fsync_path(Path(dirpath), directory=True)


def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *, mode: int = 0o644) -> Path:
    """Write ``data`` to ``path`` through a fsynced temp file beside it and one rename.

    The temp file is ``.NAME.XXXX.tmp`` in the same folder; it is removed on any failure, so a
    crash leaves the old file or the new one (and at worst a stale temp that
    a later save removes).  ``path`` must be the final, symlink-resolved target.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    _fsync_path(path.parent, directory=True)
    return path


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    rc = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EXDEV):
        return False
    raise OSError(err, os.strerror(err), str(a))


# --------------------------------------------------------------------------------------------
# checking -o


def check_output_dir(path: str | os.PathLike, *, allow_foreign: bool = False) -> Path:
    """Validate an output folder before any work; returns it resolved (symlinks followed).

    Raises
    ------
    OutputError
        ``path`` is an existing file (or not a folder), its parent folder cannot be created or is
        not writable, or it is an existing folder holding files photohair did not write (they
        would be lost when the new outputs replace the folder) and ``allow_foreign`` is False.
    """
    raw = Path(path).expanduser()
    if str(path).strip() == "":
        raise OutputError("the output folder (-o) is empty; give a folder name")
    out = raw.resolve()
    if out.exists() and not out.is_dir():
        raise OutputError(f"-o {raw}: exists and is not a folder; choose a folder name")
    if out == Path(out.anchor):
        raise OutputError(f"-o {raw}: cannot replace the root of the file system")
    parent = out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"-o {raw}: cannot create its parent folder {parent}: "
                          f"{exc.strerror or exc}") from None
    if not parent.is_dir():
        raise OutputError(f"-o {raw}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"-o {raw}: the folder {parent} is not writable (photohair writes the "
                          f"outputs beside -o first and then moves them into place)")
    if out.is_dir() and not allow_foreign and not (out / MARKER_NAME).is_file():
        foreign = sorted(p.name for p in out.iterdir() if not _OWN_NAME.fullmatch(p.name))
        if foreign:
            more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
            raise OutputError(
                f"-o {raw}: the folder holds files photohair did not write "
                f"({', '.join(repr(f) for f in foreign[:3])}{more}); the outputs replace the "
                f"whole folder, so choose a new or empty folder")
    return out


# --------------------------------------------------------------------------------------------
# the lock


def _lock_path(out: Path) -> Path:
    return out.parent / f".{out.name}.photohair.lock"


@contextmanager
def output_lock(path: str | os.PathLike) -> Iterator[Path]:
    """Hold an exclusive, non-blocking lock on the output folder ``path`` (resolved).

    The lock is ``flock`` on ``.NAME.photohair.lock`` beside the folder; the kernel releases it
    when the process dies, so a killed run never leaves the folder locked.

    Raises
    ------
    OutputLockedError
        Another process holds the lock (it is writing the same folder now).
    """
    out = Path(path).resolve()
    lock = _lock_path(out)
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise OutputError(f"cannot create the lock file {lock}: {exc.strerror or exc}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputLockedError(
                f"-o {out}: another photohair process is writing this folder now; wait for it "
                f"or choose another output folder") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield out
    finally:
        os.close(fd)  # closing releases the flock


def clean_stale(path: str | os.PathLike) -> list[Path]:
    """Remove staging/old folders that killed runs left beside ``path``; call under the lock."""
    out = Path(path).resolve()
    removed = []
    if not out.parent.is_dir():
        return removed
    for tag in (_STAGE_TAG, _OLD_TAG):
        for p in out.parent.glob(f".{glob_escape(out.name)}{tag}*"):
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


def glob_escape(name: str) -> str:
    """``name`` with glob wildcards escaped."""
    return re.sub(r"([*?\[])", r"[\1]", name)


# --------------------------------------------------------------------------------------------
# the folder


@dataclass
class AtomicOutput:
    """An output folder being written: put files in :attr:`staging`, never in :attr:`path`.

    Attributes
    ----------
    path : Path
        The final folder (``-o``, resolved).
    staging : Path
        The temporary folder beside it that becomes ``path`` on success.
    kind : str
        What is written (``"build"``, ``"render"``, ``"report"``...), stored in the marker.
    meta : dict
        Extra JSON-able facts stored in the marker (``project_sha256``, ``params``, ``ok``...);
        callers may add to it before the ``with`` block ends.
    """

    path: Path
    staging: Path
    kind: str
    meta: dict = field(default_factory=dict)

    def file(self, name: str) -> Path:
        """Where to write ``name`` now (inside the staging folder)."""
        return self.staging / name

    def final(self, name: str) -> Path:
        """Where ``name`` will be once the folder is complete."""
        return self.path / name


def _write_marker(out: AtomicOutput) -> dict:
    files = {}
    for p in sorted(out.staging.rglob("*")):
        if p.is_file() and p.name != MARKER_NAME:
            rel = p.relative_to(out.staging).as_posix()
            files[rel] = {"bytes": p.stat().st_size, "sha256": _sha256_file(p)}
    marker = {"format": _MARKER_FORMAT, "version": _MARKER_VERSION, "kind": out.kind,
              "photohair_version": _version(),
              "completed_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              **out.meta, "files": files}
    data = json.dumps(marker, indent=1, sort_keys=True, allow_nan=False, default=str).encode()
    with open(out.staging / MARKER_NAME, "wb") as f:
        f.write(data)
    return marker


def _swap_in(staging: Path, out: Path) -> None:
    if not out.exists():
        os.rename(staging, out)
        return
    if _exchange(staging, out):  # staging now holds the old folder
        shutil.rmtree(staging, ignore_errors=True)
        return
    old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}{_OLD_TAG}"))
    os.rmdir(old)
    os.rename(out, old)
    os.rename(staging, out)
    shutil.rmtree(old, ignore_errors=True)


@contextmanager
def atomic_output_dir(path: str | os.PathLike, *, kind: str,
                      project_sha256: str | None = None, params: Mapping | None = None,
                      allow_foreign: bool = False) -> Iterator[AtomicOutput]:
    """Write an output folder whole or not at all, holding an exclusive lock on it.

    Parameters
    ----------
    path : path-like
        The output folder (``-o``); created with its parents; symlinks are followed.
    kind : str
        What the folder holds (``"build"``, ``"render"``, ``"report"``), stored in the marker.
    project_sha256 : str, optional
        :func:`photohair.io.project_file.project_digest` of the project the outputs come from
        (for resuming).
    params : mapping, optional
        The options that shaped the outputs (formats, overrides, size...), stored in the marker.
    allow_foreign : bool
        Replace a folder even when it holds files photohair did not write.

    Yields
    ------
    AtomicOutput
        Write into ``.staging``; add facts to ``.meta``.

    Raises
    ------
    OutputError, OutputLockedError
        ``-o`` is unusable (see :func:`check_output_dir`) or another process writes it now; both
        are raised on entry, before the caller's work.
    """
    out_path = check_output_dir(path, allow_foreign=allow_foreign)
    with output_lock(out_path) as out_path:
        clean_stale(out_path)
        try:
            staging = Path(tempfile.mkdtemp(dir=out_path.parent,
                                            prefix=f".{out_path.name}{_STAGE_TAG}"))
        except OSError as exc:
            raise OutputError(f"-o {out_path}: cannot create a folder beside it: "
                              f"{exc.strerror or exc}") from None
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(staging, 0o777 & ~umask)
        meta: dict[str, Any] = {}
        if project_sha256 is not None:
            meta["project_sha256"] = project_sha256
        if params is not None:
            meta["params"] = dict(params)
        out = AtomicOutput(out_path, staging, kind, meta)
        try:
            yield out
            _write_marker(out)
            fsync_tree(staging)
            _swap_in(staging, out_path)
            _fsync_path(out_path.parent, directory=True)
        finally:
            if staging.exists():
                shutil.rmtree(staging, ignore_errors=True)


# --------------------------------------------------------------------------------------------
# reading


def read_marker(path: str | os.PathLike) -> dict | None:
    """The completion marker of an output folder, or None when absent or unreadable."""
    p = Path(path) / MARKER_NAME
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("format") != _MARKER_FORMAT:
        return None
    return data


def is_complete(path: str | os.PathLike, *, kind: str | None = None,
                project_sha256: str | None = None, params: Mapping | None = None,
                version: str | None = None, verify: str = "size") -> bool:
    """True when ``path`` holds complete outputs matching what is asked.

    Parameters
    ----------
    kind, project_sha256, params, version : optional
        When given, must equal the marker's (``version`` is the photohair version; pass
        ``photohair.__version__`` to treat outputs of another release as stale).
    verify : {"none", "size", "sha256"}
        How far to check the listed files: not at all, present with their size, or hashed.
    """
    m = read_marker(path)
    if m is None:
        return False
    if kind is not None and m.get("kind") != kind:
        return False
    if project_sha256 is not None and m.get("project_sha256") != project_sha256:
        return False
    if params is not None and m.get("params") != json.loads(json.dumps(dict(params),
                                                                       default=str)):
        return False
    if version is not None and m.get("photohair_version") != version:
        return False
    if verify == "none":
        return True
    root = Path(path)
    for rel, info in (m.get("files") or {}).items():
        f = root / rel
        try:
            if f.stat().st_size != info.get("bytes"):
                return False
        except OSError:
            return False
        if verify == "sha256" and _sha256_file(f) != info.get("sha256"):
            return False
    return True
