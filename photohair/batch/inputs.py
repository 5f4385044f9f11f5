"""The projects of a batch: files, folders and globs expanded to project files, named (issue 15).

An input is a project file, a folder (every ``*.project.json`` below it, recursively, hidden
folders skipped) or a glob pattern (``shots/*/hair.project.json``, ``**`` allowed).  The result is
sorted and without duplicates (the same file reached twice is one project).  Each project gets a
unique name, the folder of its outputs: the file name without ``.project.json`` and, where two
projects share a file name, as many parent folder names as make it unique
(``alice-hair``, ``bob-hair``).
"""

from __future__ import annotations

import glob
import os
import re
from pathlib import Path

from photohair.errors import BatchError

__all__ = ["PROJECT_SUFFIX", "expand_inputs", "project_names"]

#: File name ending of a project file, searched for in folders.
PROJECT_SUFFIX = ".project.json"
_GLOB_CHARS = re.compile(r"[*?\[]")


def _in_folder(folder: Path, exclude: Path | None) -> list[Path]:
    found = []
    for dirpath, dirs, files in os.walk(folder):
        d = Path(dirpath)
        dirs[:] = sorted(x for x in dirs if not x.startswith(".")
                         and (exclude is None or (d / x).resolve() != exclude))
        found += [d / f for f in sorted(files) if f.endswith(PROJECT_SUFFIX)]
    return found


def expand_inputs(inputs, *, exclude: str | os.PathLike | None = None) -> list[Path]:
    """Project files of a batch's inputs, resolved, sorted, each once.

    Parameters
    ----------
    inputs : str, path or sequence of them
        Project files, folders (searched recursively for ``*.project.json``) or glob patterns.
    exclude : path-like, optional
        A folder never searched (the batch's own output folder).

    Raises
    ------
    BatchError
        An input that is neither an existing file or folder nor a pattern matching a file, a
        folder holding no project file, or no input at all; the message names the input.
    """
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    inputs = [str(i) for i in inputs]
    if not inputs:
        raise BatchError("no input given: name project files, folders or glob patterns")
    ex = Path(exclude).resolve() if exclude is not None else None
    found: list[Path] = []
    for raw in inputs:
        p = Path(raw).expanduser()
        if p.is_file():
            found.append(p)
        elif p.is_dir():
            here = _in_folder(p, ex)
            if not here:
                raise BatchError(f"input {raw}: the folder holds no project file "
                                 f"(*{PROJECT_SUFFIX})")
            found += here
        elif _GLOB_CHARS.search(raw):
            matches = sorted(Path(m) for m in glob.glob(os.path.expanduser(raw), recursive=True))
            files = [m for m in matches if m.is_file()]
            for m in matches:
                if m.is_dir():
                    files += _in_folder(m, ex)
            if not files:
                raise BatchError(f"input {raw}: the pattern matches no project file")
            found += files
        else:
            raise BatchError(f"input {raw}: no such file or folder")
    out, seen = [], set()
    for f in found:
        r = f.resolve()
        if ex is not None and (r == ex or ex in r.parents):
            continue
        if r not in seen:
            seen.add(r)
            out.append(r)
    if not out:
        raise BatchError("the inputs name no project outside the output folder")
    return sorted(out)


def _stem(path: Path) -> str:
    name = path.name
    for suffix in (PROJECT_SUFFIX, ".json"):
        if name.endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)]
    return name


def _safe(name: str) -> str:
    name = re.sub(r"[^A-Za-z0-9._+-]+", "_", name).strip("._") or "project"
    return name[:120]


def project_names(paths) -> list[str]:
    """A unique, file-system-safe output folder name for each project path (same order).

    The name is the file name without ``.project.json``; where names clash, parent folder
    names are prepended (``a-hair``, ``b-hair``) until they differ, then a counter is added.
    """
    paths = [Path(p) for p in paths]
    depth = [0] * len(paths)

    def name(i: int) -> str:
        parts = [_stem(paths[i])]
        parents = paths[i].parent.parts[::-1]
        parts = list(reversed(parents[: depth[i]])) + parts
        return _safe("-".join(parts))

    for _ in range(64):
        names = [name(i) for i in range(len(paths))]
        clash = {n for n in names if names.count(n) > 1}
        if not clash:
            break
        for i, n in enumerate(names):
            if n in clash and depth[i] < len(paths[i].parent.parts):
                depth[i] += 1
    names = [name(i) for i in range(len(paths))]
    used: dict[str, int] = {}
    out = []
    for n in names:
        k = used.get(n.lower(), 0)
        used[n.lower()] = k + 1
        out.append(n if k == 0 else f"{n}-{k + 1}")
    return out
