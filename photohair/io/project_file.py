"""Project files: versioned JSON, validated against the format's JSON Schema, saved safely.

The file format (``"format": "photohair-project"``, ``"version": 2``) is plain JSON, read with
:mod:`json` only: nothing in a project file is ever executed or unpickled.  Its structure and
limits are the JSON Schema ``photohair/io/schemas/project.schema.json`` (also in ``docs/``).
:func:`load_project` validates the whole file with :mod:`jsonschema` plus the cross-field rules
(one hairline, one volume stroke, unique ids, weights of clicked landmarks) and reports every
problem at once, each with its JSON path (``$.strokes[2].points[5]: expected [u, v] finite
numbers, got ["a", 1]``) in one :class:`~photohair.errors.ProjectFileError`.

Version 1 files (the side view's four stroke kinds, no ``view`` or ``params`` in a stroke) are
migrated on load by :func:`migrate_v1` (every stroke is a side-view stroke without parameters;
the settings, ``root_tilt_deg`` included, are kept), so they load as the same project and are
saved as version 2.  A version-1 file that uses what only version 2 has is refused with a
message that says so.

:func:`save_project` respects what the target is: a symlink is followed and its target replaced
(the link stays), a device, folder or other non-regular file is refused, the file's mode is kept,
and the write is atomic (temporary file in the target's folder, flush, fsync, ``os.replace``,
fsync of the folder; :mod:`photohair.io.safe_save`); temporary files that killed saves left
behind are removed.  Paths in the file are relative to the project file.
:func:`write_autosave` writes the app's side file the same way.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from photohair.errors import PhotohairError, ProjectFileError
from photohair.head.body import BodyPose
from photohair.io.checks import _raise_if, _show
from photohair.io.project import (FORMAT_NAME, FORMAT_VERSION, MAX_FILE_BYTES, FaceSphere,
                                  PhotoBlock, Project, Settings, Stroke, V1_STROKE_KINDS,
                                  _check_project_strokes)
from photohair.io.safe_save import (STALE_TEMP_AGE_S, atomic_write_text, clean_stale_temps,
                                    file_fingerprint, resolve_save_target)
from photohair.io.schema import schema_problems

__all__ = [
    "project_to_dict", "project_from_dict", "project_digest", "migrate_v1", "save_project",
    "load_project", "missing_files",
    "autosave_path", "write_autosave", "find_recovery", "discard_autosave", "file_fingerprint",
    "STALE_TEMP_AGE_S", "clean_stale_temps", "resolve_save_target",
]

# --------------------------------------------------------------------------------------------
# dict <-> Project
# --------------------------------------------------------------------------------------------

def _path_out(p: str, base_dir: str | os.PathLike | None) -> str:
    """A path as written to a file: relative to base_dir when possible, with forward slashes."""
    if base_dir is None:
        return p
    base = os.path.abspath(base_dir)
    full = os.path.abspath(p)  # an in-memory relative path is relative to the working folder
    try:
        rel = os.path.relpath(full, base)
    except ValueError:  # another drive on Windows
        return full
    return rel.replace(os.sep, "/")


def _path_in(p: str, base_dir: str | os.PathLike | None) -> str:
    if base_dir is None or os.path.isabs(p):
        return p
    return os.path.normpath(os.path.join(os.path.abspath(base_dir), p))


def project_to_dict(project: Project, base_dir: str | os.PathLike | None = None) -> dict:
    """The JSON-ready dict of a project (file format version 2).

    Parameters
    ----------
    project : Project
    base_dir : path or None
        Folder the paths are written relative to (the project file's folder); None keeps them
        as they are (in-memory use: undo stack).  Relative paths in memory are taken relative
        to the current working folder, like any Python path.

    Returns
    -------
    dict
        Plain lists, floats, strings and bools only; ``json.dumps`` accepts it.
    """
    s = project.settings
    settings = {}
    for f in dataclasses.fields(Settings):
        v = getattr(s, f.name)
        settings[f.name] = list(v) if isinstance(v, tuple) else v
    strokes = []
    for st in project.strokes:
        d = {"kind": st.kind, "view": st.view, "points": st.points.tolist()}
        if st.raw_points is not None:
            d["raw_points"] = st.raw_points.tolist()
        d["id"] = st.id
        d["params"] = st.params_json()
        strokes.append(d)
    fs = project.face_sphere
    photo = None
    if project.photo is not None:
        ph = project.photo
        reg = None
        if ph.registration is not None:
            reg = {k: (list(v) if isinstance(v, tuple) else v) for k, v in
                   ph.registration.items()}
        hc = None
        if ph.hair_colour is not None:
            hc = {k: (list(v) if isinstance(v, tuple) else v) for k, v in ph.hair_colour.items()}
        photo = {"image": _path_out(ph.image, base_dir), "registration": reg,
                 "landmarks_px": {k: list(v) for k, v in ph.landmarks_px.items()},
                 "landmark_weights": dict(ph.landmark_weights), "hair_colour": hc}
    doc = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "head": {"mesh": _path_out(project.head_mesh, base_dir)},
        "strokes": strokes,
        "face_sphere": None if fs is None else {"center_m": list(fs.center_m),
                                                "radius_m": fs.radius_m,
                                                "enabled": fs.enabled},
        "settings": settings,
        "photo": photo,
    }
    if project.body is not None:  # only a pose the user set (older files stay byte-identical)
        doc["body"] = project.body.to_dict()
    return doc


def project_digest(project) -> str:
    """SHA-256 of a project's canonical JSON (paths absolute): the same project, the same digest.

    Accepts a :class:`~photohair.io.Project` or an already-built project dict.  The output
    folders record it (:func:`photohair.io.atomic.atomic_output_dir`) so that a batch knows
    whether they are up to date.
    """
    data = project if isinstance(project, Mapping) else project_to_dict(project)
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def project_from_dict(data: Any, base_dir: str | os.PathLike | None = None) -> Project:
    """Validate a parsed project file (or :func:`project_to_dict` output) and build the Project.

    Parameters
    ----------
    data : dict
        The parsed JSON.
    base_dir : path or None
        Folder relative paths are resolved against (the project file's folder); None keeps them.

    Returns
    -------
    Project

    Raises
    ------
    ProjectFileError
        Listing every problem with its JSON path (``.problems`` holds ``(path, message)``
        pairs); a newer ``version`` is refused on its own.

    Notes
    -----
    A version-1 document is migrated first (:func:`migrate_v1`); ``data`` itself is not
    changed.
    """
    problems: list = []
    if not isinstance(data, dict):
        _raise_if([("$", f"expected a JSON object (a photohair project), got {_show(data)}")],
                  ProjectFileError)
    fmt = data.get("format")
    if fmt != FORMAT_NAME:
        problems.append(("$.format", f"expected \"{FORMAT_NAME}\", got {_show(fmt)}"
                                     + (" (missing)" if "format" not in data else "")
                                     + "; this is not a photohair project file"))
    version = data.get("version")
    if "version" not in data:
        problems.append(("$.version", f"missing key \"version\" (this photohair writes "
                                      f"{FORMAT_VERSION})"))
    elif not isinstance(version, int) or isinstance(version, bool) or version < 1:
        problems.append(("$.version", f"must be an integer >= 1, got {_show(version)}"))
    elif version > FORMAT_VERSION and fmt == FORMAT_NAME:
        _raise_if([("$.version", f"version {version} is newer than this photohair (reads "
                                 f"{FORMAT_VERSION}); upgrade photohair")], ProjectFileError)
    if fmt != FORMAT_NAME and not ("head" in data and "strokes" in data):
        _raise_if(problems, ProjectFileError, "not a photohair project")
    if version == 1 and not isinstance(version, bool):
        data, v1_problems = _migrate(data)
        problems += v1_problems

    seen = {path for path, _ in problems}  # one message a place: the migration's first
    problems += [pm for pm in schema_problems(data) if pm[0] not in seen]
    strokes = data.get("strokes")
    if isinstance(strokes, list):
        _check_project_strokes(strokes, "$.strokes", problems)
    photo = data.get("photo")
    if isinstance(photo, dict) and isinstance(photo.get("landmark_weights"), dict):
        marks = photo.get("landmarks_px")
        for name in photo["landmark_weights"]:
            if isinstance(marks, dict) and name not in marks:
                problems.append((f"$.photo.landmark_weights.{name}",
                                 f"weight for \"{name}\", which is not in landmarks_px"))
    _raise_if(problems, ProjectFileError, f"{len(problems)} problem(s) in the project")
    try:
        return _build(data, base_dir)
    except PhotohairError as exc:  # a rule the schema cannot say; still names the field
        _raise_if([("$", str(exc))], ProjectFileError)


def _migrate(data: dict) -> tuple:
    """``(version-2 document, problems)`` of a version-1 document (a shallow copy; strokes new)."""
    problems = []
    out = dict(data)
    strokes = data.get("strokes")
    if isinstance(strokes, list):
        new = []
        for i, s in enumerate(strokes):
            if not isinstance(s, dict):
                new.append(s)  # the schema names the problem
                continue
            for key in ("view", "params"):
                if key in s:
                    problems.append((f"$.strokes[{i}].{key}",
                                     f"\"{key}\" is a key of format version 2, in a version 1 "
                                     f"file; write \"version\": 2 if the file is meant as one"))
            kind = s.get("kind")
            if isinstance(kind, str) and kind not in V1_STROKE_KINDS and kind in (
                    "parting", "direction", "tie", "braid"):
                problems.append((f"$.strokes[{i}].kind",
                                 f"stroke kind \"{kind}\" needs format version 2 (this file "
                                 f"says version 1)"))
            s = dict(s)
            s.setdefault("view", "side")
            s.setdefault("params", {})
            new.append(s)
        out["strokes"] = new
    photo = data.get("photo")
    reg = photo.get("registration") if isinstance(photo, dict) else None
    if isinstance(reg, dict) and "yaw_rad" in reg:
        problems.append(("$.photo.registration.yaw_rad", "\"yaw_rad\" (a three-quarter photo's head yaw) is a key "
                         "of format version 2, in a version 1 file; write \"version\": 2 if the file is meant as one"))
    out["version"] = 2
    return out, problems


def migrate_v1(data: dict) -> dict:
    """The version-2 document of a version-1 project document.

    Version 2 added the top sketch view and the stroke kinds of issue 16 (parting, direction,
    tie, braid), each with its ``params``.  A version-1 stroke becomes a side-view stroke with no
    parameters; everything else (settings, ``root_tilt_deg`` included, face sphere, photo) is
    unchanged.  ``data`` is not modified.

    Raises
    ------
    ProjectFileError
        ``data`` is not a version-1 document, or uses what only version 2 has.
    """
    version = data.get("version") if isinstance(data, dict) else data
    if not isinstance(data, dict) or version != 1 or isinstance(version, bool):
        _raise_if([("$.version", f"expected a version 1 project document, got version "
                                 f"{_show(version)}")], ProjectFileError)
    out, problems = _migrate(data)
    _raise_if(problems, ProjectFileError, f"{len(problems)} problem(s) in the version 1 project")
    return out


def _build(data: dict, base_dir) -> Project:
    """The Project of a document that passed the schema (the dataclasses check it again)."""
    strokes = tuple(Stroke(s["kind"], s["points"], s.get("raw_points"), s["id"],
                           s.get("view", "side"), s.get("params", {}))
                    for s in data["strokes"])
    fs = data.get("face_sphere")
    face_sphere = None if fs is None else FaceSphere(fs["center_m"], fs["radius_m"],
                                                     fs.get("enabled", True))
    settings = Settings(**data["settings"])
    photo = None
    ph = data.get("photo")
    if ph is not None:
        photo = PhotoBlock(_path_in(ph["image"], base_dir), ph.get("registration"),
                           ph.get("landmarks_px", {}), ph.get("landmark_weights", {}),
                           ph.get("hair_colour"))
    body = data.get("body")
    body = None if body is None else BodyPose(**body)
    return Project(head_mesh=_path_in(data["head"]["mesh"], base_dir), strokes=strokes,
                   face_sphere=face_sphere, settings=settings, photo=photo, body=body)


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------

def _format_json(data: dict) -> str:
    """Indented JSON with each [u, v] point on one line (readable, diff-friendly)."""
    def enc(v, indent):
        pad = "  " * indent
        if isinstance(v, dict):
            if not v:
                return "{}"
            items = [f"{pad}  {json.dumps(k)}: {enc(x, indent + 1)}" for k, x in v.items()]
            return "{\n" + ",\n".join(items) + "\n" + pad + "}"
        if isinstance(v, list):
            if not v:
                return "[]"
            if all(type(x) is float for x in v):  # a point: float repr is JSON's own format
                if not all(math.isfinite(x) for x in v):
                    raise ValueError(f"cannot write a non-finite number in {v}")
                return "[" + ", ".join(map(float.__repr__, v)) + "]"
            if all(not isinstance(x, (dict, list)) for x in v):
                return json.dumps(v, allow_nan=False)
            items = [f"{pad}  {enc(x, indent + 1)}" for x in v]
            return "[\n" + ",\n".join(items) + "\n" + pad + "]"
        return json.dumps(v, allow_nan=False)
    return enc(data, 0) + "\n"


def save_project(project: Project, path: str | os.PathLike) -> Path:
    """Save a project as JSON, atomically, with paths relative to the project file.

    Parameters
    ----------
    project : Project
    path : path
        Destination, conventionally ``NAME.project.json``; its folder must exist.  A symlink is
        followed (its target is replaced, the link stays); a folder, device or other
        non-regular file is refused.

    Returns
    -------
    pathlib.Path
        The path given.

    Notes
    -----
    The JSON is written to a temporary file in the target's folder, flushed and fsynced, then
    renamed over the target with :func:`os.replace`; a failure at any point leaves the old file
    as it was and removes the temporary file.  Temporary files older than STALE_TEMP_AGE_S
    (left by a killed save) are removed first.
    """
    if not isinstance(project, Project):
        from photohair.errors import ParameterError
        raise ParameterError(f"save_project expects a Project, got {type(project).__name__}")
    path = Path(path)
    target = resolve_save_target(path)
    data = project_to_dict(project, base_dir=target.parent)
    atomic_write_text(target, _format_json(data))
    return path


def _reject_constant(name: str):
    raise ValueError(f"{name} is not allowed (numbers must be finite)")


def _read_json_file(path: Path, max_bytes: int) -> Any:
    try:
        size = os.stat(path).st_size
    except FileNotFoundError:
        raise ProjectFileError(f"project file not found: {path}") from None
    except OSError as e:
        raise ProjectFileError(f"cannot read project file {path}: {e}") from None
    if size > max_bytes:
        raise ProjectFileError(f"{path}: {size / 2**20:.1f} MB is larger than the "
                               f"{max_bytes / 2**20:.0f} MB a project file may be; is this "
                               f"really a photohair project?")
    try:
        with open(path, "rb") as f:
            raw = f.read(max_bytes + 1)
    except OSError as e:
        raise ProjectFileError(f"cannot read project file {path}: {e}") from None
    if len(raw) > max_bytes:
        raise ProjectFileError(f"{path}: larger than the {max_bytes / 2**20:.0f} MB a project "
                               f"file may be")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ProjectFileError(f"{path}: not UTF-8 text (byte {e.start}); is this really a "
                               f"photohair project?") from None
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as e:
        raise ProjectFileError(f"{path}: not valid JSON: {e.msg} at line {e.lineno} column "
                               f"{e.colno}") from None
    except ValueError as e:  # NaN / Infinity literals, integers of thousands of digits
        if "integer string conversion" in str(e):
            raise ProjectFileError(f"{path}: a number has more than 4300 digits; no setting is "
                                   f"that large") from None
        raise ProjectFileError(f"{path}: {e}") from None
    except RecursionError:
        raise ProjectFileError(f"{path}: JSON nested too deeply") from None


def load_project(path: str | os.PathLike, *, max_bytes: int = MAX_FILE_BYTES,
                 require_files: bool = False) -> Project:
    """Load and validate a project file.

    Parameters
    ----------
    path : path
        The ``.project.json`` file.
    max_bytes : int
        Files larger than this are refused unread (default 50 MB).
    require_files : bool
        When True, a missing head mesh or photo is an error too; by default it is not, so a
        project whose mesh moved can still be opened and fixed (see :func:`missing_files`).

    Returns
    -------
    Project
        With ``head_mesh`` and ``photo.image`` resolved to absolute paths.

    Raises
    ------
    ProjectFileError
        Unreadable, too large, not JSON, NaN/Infinity, a newer version, or any problem in the
        content; all content problems are listed together, each with its JSON path.
    """
    path = Path(path)
    data = _read_json_file(path, max_bytes)
    try:
        project = project_from_dict(data, base_dir=path.parent.absolute())
    except ProjectFileError as e:
        err = ProjectFileError(f"{path}: {e}")
        err.problems = getattr(e, "problems", ())
        raise err from None
    if require_files:
        missing = missing_files(project)
        if missing:
            _raise_if([(p, m) for p, m in missing], ProjectFileError,
                      f"{path}: files not found")
    return project


def missing_files(project: Project) -> tuple:
    """The files a project refers to that do not exist.

    Returns
    -------
    tuple of (json_path, message)
        E.g. ``("$.head.mesh", "file not found: /abs/heads/head.obj")``; empty when all exist.
        The app shows these and lets the user point at the moved file
        (:meth:`Project.with_head_mesh`, :meth:`Project.with_photo`).
    """
    out = []
    if not os.path.isfile(project.head_mesh):
        out.append(("$.head.mesh", f"head mesh file not found: {project.head_mesh}"))
    if project.photo is not None and not os.path.isfile(project.photo.image):
        out.append(("$.photo.image", f"photo file not found: {project.photo.image}"))
    return tuple(out)


def autosave_path(path: str | os.PathLike) -> Path:
    """The autosave side file of a project file: ``dir/.NAME.autosave`` beside it."""
    path = Path(path)
    return path.with_name(f".{path.name}.autosave")


def write_autosave(project: Project, path: str | os.PathLike) -> Path:
    """Write the autosave of the project that lives (or will live) at ``path``, atomically.

    Paths are written relative to ``path``'s folder, like :func:`save_project`, so the
    autosave can be loaded with :func:`load_project` in place of the project file.
    """
    target = autosave_path(path)
    if not target.parent.is_dir():
        raise ProjectFileError(f"cannot autosave: folder {target.parent} does not exist")
    data = project_to_dict(project, base_dir=target.parent.absolute())
    atomic_write_text(target, _format_json(data))
    return target


def find_recovery(path: str | os.PathLike) -> Path | None:
    """The autosave of ``path`` if it is newer than the project file (or the file is gone).

    The app offers to recover from it at start-up; load it with :func:`load_project`.
    """
    auto = autosave_path(path)
    try:
        auto_mtime = os.stat(auto).st_mtime_ns
    except FileNotFoundError:
        return None
    try:
        file_mtime = os.stat(path).st_mtime_ns
    except FileNotFoundError:
        return auto
    return auto if auto_mtime > file_mtime else None


def discard_autosave(path: str | os.PathLike) -> bool:
    """Delete the autosave of ``path`` (after a save or a refused recovery); True if one existed."""
    try:
        os.unlink(autosave_path(path))
        return True
    except FileNotFoundError:
        return False
