"""The project file: what the user drew and chose, as versioned JSON (issue 4 part 7, issue 6).

A :class:`Project` holds the strokes drawn on the side view (paper Section 3: the hairline of
Section 3.2, the example strands of Section 3.4, the volume stroke and cut strokes of Section 3.5),
the optional push-back sphere in front of the face (Section 3.5), the build settings and, for photo
projects (paper Section 4, issue 6), the photo block: image path, registration, clicked landmarks
and hair colours.  Everything is a small frozen dataclass; edits are pure functions that return a
new project, so the app's undo stack can keep old ones.

The file format (``"format": "photohair-project"``, ``"version": 1``) is plain JSON, read with
:mod:`json` only: nothing in a project file is ever executed or unpickled.  :func:`load_project`
validates the whole file and reports every problem at once, each with its JSON path
(``$.strokes[2].points[5]: expected [u, v] finite numbers, got ["a", 1]``) in one
:class:`~photohair.errors.ProjectFileError`.  :func:`save_project` is atomic (temporary file in the
same folder, flush, fsync, ``os.replace``).  Paths in the file are relative to the project file.

Coordinates (docs/conventions.md): stroke points are side-view plane metres ``(u, v) = (z, y)``,
+Y up, the face toward +Z; photo positions are OpenCV pixels (x right, y down).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from photohair.errors import ParameterError, ProjectFileError, StrokeError

__all__ = [
    "FORMAT_NAME", "FORMAT_VERSION", "MAX_FILE_BYTES", "STROKE_KINDS",
    "Stroke", "FaceSphere", "Settings", "PhotoBlock", "Project",
    "new_stroke_id", "project_to_dict", "project_from_dict", "save_project", "load_project",
    "missing_files", "autosave_path", "write_autosave", "find_recovery", "discard_autosave",
]

#: Value of the file's ``"format"`` key.
FORMAT_NAME = "photohair-project"
#: Version this photohair writes and the newest it reads.
FORMAT_VERSION = 1
#: Project files larger than this are refused before parsing (bytes).
MAX_FILE_BYTES = 50 * 1024 * 1024
#: The kinds of stroke a project holds.
STROKE_KINDS = ("hairline", "strand", "volume", "cut")
#: Kinds of which a project holds at most one.
_SINGLE_KINDS = ("hairline", "volume")
#: At most this many problems are listed in one error message (the rest are counted).
_MAX_LISTED_PROBLEMS = 40

_Problems = list  # list[tuple[str, str]]: (JSON path, message)
_BAD = object()    # returned by a checker for a value that has a problem (already recorded)


# --------------------------------------------------------------------------------------------
# Leaf checkers: each records (path, message) problems and returns the normalised value or _BAD.
# The dataclasses and the file loader share them, so a value is judged the same way everywhere.
# --------------------------------------------------------------------------------------------

def _show(value: Any) -> str:
    """Short JSON-ish rendering of a bad value for a message."""
    try:
        text = json.dumps(value, allow_nan=True, default=repr)
    except (TypeError, ValueError, RecursionError):
        try:
            text = repr(value)
        except Exception:  # e.g. an int too long to print
            text = f"<{type(value).__name__}>"
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_))


def _is_finite(value: Any) -> bool:
    """A real number (not a bool) that is finite as a float (huge JSON integers are not)."""
    if not _is_number(value):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _finite_float(value: Any, path: str, problems: _Problems, what: str = "a finite number"):
    if not _is_finite(value):
        problems.append((path, f"expected {what}, got {_show(value)}"))
        return _BAD
    return float(value)


def _int_at_least(value: Any, path: str, problems: _Problems, low: int,
                  high: int | None = None):
    if isinstance(value, (np.integer,)):
        value = int(value)
    if not isinstance(value, int) or isinstance(value, bool) or value < low or (
            high is not None and value > high):
        hi = "" if high is None else f" and <= {high}"
        problems.append((path, f"must be an integer >= {low}{hi}, got {_show(value)}"))
        return _BAD
    return value


def _float_range(value: Any, path: str, problems: _Problems, low: float, high: float | None,
                 low_open: bool = False):
    hi = "" if high is None else f" and <= {high:g}"
    lo = f"> {low:g}" if low_open else f">= {low:g}"
    if not _is_finite(value):
        problems.append((path, f"must be a finite number {lo}{hi}, got {_show(value)}"))
        return _BAD
    v = float(value)
    if (v <= low if low_open else v < low) or (high is not None and v > high):
        problems.append((path, f"must be a finite number {lo}{hi}, got {_show(value)}"))
        return _BAD
    return v


def _boolean(value: Any, path: str, problems: _Problems):
    if not isinstance(value, (bool, np.bool_)):
        problems.append((path, f"must be true or false, got {_show(value)}"))
        return _BAD
    return bool(value)


def _string(value: Any, path: str, problems: _Problems, what: str = "a non-empty string"):
    if not isinstance(value, str) or not value:
        problems.append((path, f"expected {what}, got {_show(value)}"))
        return _BAD
    return value


def _vector(value: Any, path: str, problems: _Problems, n: int, what: str,
            low: float | None = None, high: float | None = None):
    """A list of ``n`` finite numbers (optionally within [low, high]) -> tuple of floats."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    ok = isinstance(value, (list, tuple)) and len(value) == n and all(
        _is_finite(c) for c in value)
    if ok and low is not None:
        ok = all(low <= float(c) <= high for c in value)
    if not ok:
        problems.append((path, f"expected {what}, got {_show(value)}"))
        return _BAD
    return tuple(float(c) for c in value)


def _points_array(value: Any, path: str, problems: _Problems, min_points: int = 2):
    """(n, 2) finite side-view points (a list of [u, v] or an array) -> read-only float64 array."""
    if isinstance(value, np.ndarray):
        arr = value
        if arr.ndim != 2 or arr.shape[1] != 2 or not np.issubdtype(arr.dtype, np.number) \
                or np.issubdtype(arr.dtype, np.complexfloating):
            problems.append((path, f"expected an (n, 2) array of [u, v] metres, got shape "
                                   f"{arr.shape} dtype {arr.dtype}"))
            return _BAD
        arr = np.array(arr, dtype=np.float64)
        bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
        for i in bad[:_MAX_LISTED_PROBLEMS]:
            problems.append((f"{path}[{i}]", f"expected [u, v] finite numbers, got "
                                             f"{_show(arr[i].tolist())}"))
        if len(bad):
            return _BAD
    else:
        if not isinstance(value, (list, tuple)):
            problems.append((path, f"expected a list of [u, v] points in metres, got "
                                   f"{_show(value)}"))
            return _BAD
        ok = True
        for i, p in enumerate(value):
            if not (isinstance(p, (list, tuple)) and len(p) == 2 and all(
                    _is_finite(c) for c in p)):
                problems.append((f"{path}[{i}]", f"expected [u, v] finite numbers, got {_show(p)}"))
                ok = False
        if not ok:
            return _BAD
        arr = np.array(value, dtype=np.float64).reshape(-1, 2)
    if len(arr) < min_points:
        problems.append((path, f"a stroke needs at least {min_points} points, got {len(arr)}"))
        return _BAD
    arr.setflags(write=False)
    return arr


def _raise_if(problems: _Problems, error: type[Exception], intro: str | None = None) -> None:
    """Raise ``error`` listing every problem (path: message), if there are any."""
    if not problems:
        return
    lines = [f"{p}: {m}" if p else m for p, m in problems[:_MAX_LISTED_PROBLEMS]]
    if len(problems) > _MAX_LISTED_PROBLEMS:
        lines.append(f"... and {len(problems) - _MAX_LISTED_PROBLEMS} more problems")
    if intro is None and len(lines) == 1:
        err = error(lines[0])
    else:
        head = intro or f"{len(problems)} problems"
        err = error(head + ":\n  " + "\n  ".join(lines))
    err.problems = tuple(problems)  # machine-readable: ((json_path, message), ...)
    raise err


# --------------------------------------------------------------------------------------------
# Dataclasses
# --------------------------------------------------------------------------------------------

def new_stroke_id() -> str:
    """A fresh stroke id: 8 lowercase hex digits from a random UUID."""
    return uuid.uuid4().hex[:8]


def _check_stroke_fields(kind, points, raw_points, id_, path, problems):
    if kind not in STROKE_KINDS:
        problems.append((f"{path}.kind", f"unknown stroke kind {_show(kind)}; expected one of "
                                         + ", ".join(f'"{k}"' for k in STROKE_KINDS)))
        kind = _BAD
    pts = _points_array(points, f"{path}.points", problems)
    raw = None if raw_points is None else _points_array(raw_points, f"{path}.raw_points", problems)
    sid = _string(id_, f"{path}.id", problems, "a non-empty string id, e.g. \"a1b2c3d4\"")
    return kind, pts, raw, sid


def _arrays_equal(a, b) -> bool:
    if a is None or b is None:
        return a is b
    return a.shape == b.shape and bool(np.array_equal(a, b))


@dataclass(frozen=True, eq=False)
class Stroke:
    """One stroke drawn on the side view.

    Parameters
    ----------
    kind : {"hairline", "strand", "volume", "cut"}
        What the stroke means: the scalp's hairline (paper Section 3.2), an example strand drawn
        from its root (Sections 2, 3.4), the hair volume's silhouette (Section 3.5) or a cut line
        (Section 3.5).
    points : (n, 2) float64 array, n >= 2
        The stroke in side-view plane metres, ``(u, v) = (z, y)``; for strands, root first.
        Stored read-only.
    raw_points : (m, 2) float64 array or None
        The stroke as drawn, before it was snapped to the photo (issue 6); None when not snapped.
    id : str
        Stable identifier (the app replaces and deletes strokes by it); a fresh random one
        (:func:`new_stroke_id`) by default.

    Raises
    ------
    StrokeError
        Unknown kind, fewer than 2 points, NaN/inf or a wrongly shaped array.
    """

    kind: str
    points: np.ndarray
    raw_points: np.ndarray | None = None
    id: str = field(default_factory=new_stroke_id)

    def __post_init__(self) -> None:
        problems: _Problems = []
        kind, pts, raw, sid = _check_stroke_fields(self.kind, self.points, self.raw_points,
                                                   self.id, "Stroke", problems)
        _raise_if(problems, StrokeError, "invalid Stroke")
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "raw_points", raw)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Stroke):
            return NotImplemented
        return (self.kind == other.kind and self.id == other.id
                and _arrays_equal(self.points, other.points)
                and _arrays_equal(self.raw_points, other.raw_points))

    __hash__ = None  # holds arrays

    def __reduce__(self):
        # rebuild through __init__ so an unpickled stroke is validated and read-only again
        return (Stroke, (self.kind, self.points, self.raw_points, self.id))

    @property
    def root_m(self) -> np.ndarray:
        """First point ``(u, v)`` (the root, for a strand stroke), metres."""
        return self.points[0]


def _check_sphere_fields(center, radius, enabled, path, problems):
    c = _vector(center, f"{path}.center_m", problems, 3, "[x, y, z] finite numbers (metres)")
    r = _float_range(radius, f"{path}.radius_m", problems, 0.0, None, low_open=True)
    e = _boolean(enabled, f"{path}.enabled", problems)
    return c, r, e


@dataclass(frozen=True)
class FaceSphere:
    """The spherical force field in front of the face that pushes long hair back (Section 3.5).

    Parameters
    ----------
    center_m : tuple of 3 floats
        Centre in world metres (+Y up, face toward +Z).
    radius_m : float
        Radius, metres (> 0).
    enabled : bool
        Whether the build uses it.
    """

    center_m: tuple
    radius_m: float
    enabled: bool = True

    def __post_init__(self) -> None:
        problems: _Problems = []
        c, r, e = _check_sphere_fields(self.center_m, self.radius_m, self.enabled,
                                       "FaceSphere", problems)
        _raise_if(problems, ParameterError, "invalid FaceSphere")
        object.__setattr__(self, "center_m", c)
        object.__setattr__(self, "radius_m", r)
        object.__setattr__(self, "enabled", e)


def _check_colour(value, path, problems):
    if value is None:
        return None
    return _vector(value, path, problems, 3, "null or [r, g, b] sRGB numbers in 0..1", 0.0, 1.0)


#: Strand models (photohair.sketch.infer_strand): the drawn shape held by inverse statics, or
#: the paper's constant-curvature strand fitted to the drawn span.
STRAND_MODELS = ("shape", "paper")


def _one_of(value, path, problems, choices):
    if isinstance(value, str) and value in choices:
        return value
    problems.append((path, f"expected one of {', '.join(map(repr, choices))}, got "
                           f"{_show(value)}"))
    return _BAD


#: Upper limits of the count settings (far above use; they stop a typo from exhausting memory).
MAX_GUIDES = 100_000
MAX_STRANDS = 1_000_000
MAX_ELEMENTS = 1_000

#: Validator of each setting: (value, json_path, problems) -> normalised value or _BAD.
#: Adding a setting = a field in Settings + an entry here.
_SETTING_CHECKS: dict[str, Callable[[Any, str, _Problems], Any]] = {
    "guides": lambda v, p, pr: _int_at_least(v, p, pr, 1, MAX_GUIDES),
    "strands": lambda v, p, pr: _int_at_least(v, p, pr, 0, MAX_STRANDS),
    "seed": lambda v, p, pr: _int_at_least(v, p, pr, 0, 2**63 - 1),
    "hair_colour": _check_colour,
    "strand_width_m": lambda v, p, pr: _float_range(v, p, pr, 0.0, 0.01, low_open=True),
    "clumping": lambda v, p, pr: _float_range(v, p, pr, 0.0, 1.0),
    "variation": lambda v, p, pr: _float_range(v, p, pr, 0.0, 1.0),
    "elements": lambda v, p, pr: _int_at_least(v, p, pr, 1, MAX_ELEMENTS),
    "root_tilt_deg": lambda v, p, pr: _float_range(v, p, pr, 0.0, 80.0),
    "strand_model": lambda v, p, pr: _one_of(v, p, pr, STRAND_MODELS),
}


@dataclass(frozen=True)
class Settings:
    """Build settings of a project (the ``"settings"`` block).

    Parameters
    ----------
    guides : int
        Number of physically solved guide strands (1 .. MAX_GUIDES; paper Section 3.3 roots).
    strands : int
        Number of interpolated render strands (0 .. MAX_STRANDS; issue 4 part 6).
    seed : int
        Seed of every random choice (roots, variation), 0 .. 2**63 - 1; same seed, same hair.
    hair_colour : tuple of 3 floats or None
        Manual sRGB colour in 0..1, or None for the photo's / the default colour.
    strand_width_m : float
        Render-strand width (diameter), metres, in (0, 0.01].
    clumping : float
        How much render strands gather toward their guides, 0..1.
    variation : float
        Relative random variation of render strands (length, offset), 0..1.
    elements : int
        Elements per guide strand in the rod model (1 .. MAX_ELEMENTS; Section 2).
    root_tilt_deg : float
        0..80 degrees.  0 clamps every strand along the scalp normal (the paper).  Larger values
        tilt each root's clamp direction toward the examples' drawn direction, interpolated like
        their parameters.  This is the paper's future-work remedy for short hair that would
        otherwise stand up.
    strand_model : str
        ``"shape"`` (default): each example strand holds its drawn shape (inverse statics,
        rest-curvature profiles blended over the guides); ``"paper"``: the paper's strand with
        constant natural curvature and the stiffness fitted to the drawn span.

    Raises
    ------
    ParameterError
        A value out of range or of the wrong type; the message names the setting.

    Notes
    -----
    Adding a setting means adding a field here and its check to ``_SETTING_CHECKS``; files that
    lack it get the default, files with keys this version does not know are refused (they name the
    keys).
    """

    guides: int = 200
    strands: int = 10000
    seed: int = 0
    hair_colour: tuple | None = None
    strand_width_m: float = 6e-5
    clumping: float = 0.0
    variation: float = 0.05
    elements: int = 40
    root_tilt_deg: float = 0.0
    strand_model: str = "shape"

    def __post_init__(self) -> None:
        problems: _Problems = []
        for f in dataclasses.fields(self):
            v = _SETTING_CHECKS[f.name](getattr(self, f.name), f"Settings.{f.name}", problems)
            if v is not _BAD:
                object.__setattr__(self, f.name, v)
        _raise_if(problems, ParameterError, "invalid Settings")


_REGISTRATION_KEYS = ("scale_px_per_m", "rotation_rad", "translation_px", "mirror")
_COLOUR_KEYS = ("shadow", "base", "highlight")


def _check_registration(value, path, problems):
    if value is None:
        return None
    if not isinstance(value, dict):
        problems.append((path, f"expected null or an object with keys "
                               f"{', '.join(_REGISTRATION_KEYS)}, got {_show(value)}"))
        return _BAD
    _unknown_keys(value, _REGISTRATION_KEYS, path, problems)
    out: dict = {}
    _missing_keys(value, _REGISTRATION_KEYS, path, problems)
    if "scale_px_per_m" in value:
        out["scale_px_per_m"] = _float_range(value["scale_px_per_m"], f"{path}.scale_px_per_m",
                                             problems, 0.0, None, low_open=True)
    if "rotation_rad" in value:
        out["rotation_rad"] = _finite_float(value["rotation_rad"], f"{path}.rotation_rad",
                                            problems)
    if "translation_px" in value:
        out["translation_px"] = _vector(value["translation_px"], f"{path}.translation_px",
                                        problems, 2, "[x, y] finite numbers (pixels)")
    if "mirror" in value:
        out["mirror"] = _boolean(value["mirror"], f"{path}.mirror", problems)
    if any(v is _BAD for v in out.values()) or len(out) != len(_REGISTRATION_KEYS):
        return _BAD
    return out


def _check_landmarks(value, path, problems):
    if not isinstance(value, dict):
        problems.append((path, f"expected an object name -> [x, y] pixels, got {_show(value)}"))
        return _BAD
    out = {}
    for name, xy in value.items():
        out[name] = _vector(xy, f"{path}.{name}", problems, 2, "[x, y] finite numbers (pixels)")
    return _BAD if any(v is _BAD for v in out.values()) else out


def _check_weights(value, landmarks, path, problems):
    if not isinstance(value, dict):
        problems.append((path, f"expected an object name -> weight >= 0, got {_show(value)}"))
        return _BAD
    out = {}
    for name, w in value.items():
        out[name] = _float_range(w, f"{path}.{name}", problems, 0.0, None)
        if isinstance(landmarks, dict) and name not in landmarks:
            problems.append((f"{path}.{name}", f"weight for \"{name}\", which is not in "
                                               f"landmarks_px"))
            out[name] = _BAD
    return _BAD if any(v is _BAD for v in out.values()) else out


def _check_hair_colour_block(value, path, problems):
    if value is None:
        return None
    if not isinstance(value, dict):
        problems.append((path, f"expected null or an object with keys shadow, base, highlight, "
                               f"source, got {_show(value)}"))
        return _BAD
    _unknown_keys(value, _COLOUR_KEYS + ("source",), path, problems)
    out: dict = {}
    _missing_keys(value, _COLOUR_KEYS, path, problems)
    for key in _COLOUR_KEYS:
        if key not in value:
            out[key] = _BAD
        else:
            out[key] = _vector(value[key], f"{path}.{key}", problems, 3,
                               "[r, g, b] sRGB numbers in 0..1", 0.0, 1.0)
    src = value.get("source", "photo")
    if src not in ("photo", "manual"):
        problems.append((f"{path}.source", f"expected \"photo\" or \"manual\", got {_show(src)}"))
        src = _BAD
    out["source"] = src
    return _BAD if any(v is _BAD for v in out.values()) else out


def _check_photo_fields(image, registration, landmarks, weights, colour, path, problems):
    img = _string(image, f"{path}.image", problems, "a non-empty path string")
    reg = _check_registration(registration, f"{path}.registration", problems)
    lm = _check_landmarks(landmarks, f"{path}.landmarks_px", problems)
    w = _check_weights(weights, landmarks, f"{path}.landmark_weights", problems)
    hc = _check_hair_colour_block(colour, f"{path}.hair_colour", problems)
    return img, reg, lm, w, hc


@dataclass(frozen=True)
class PhotoBlock:
    """The photo a project is traced over (paper Section 4, issue 6).

    Parameters
    ----------
    image : str
        Path of the photograph (absolute in memory once loaded; relative to the project file in
        the file).
    registration : dict or None
        The similarity side-view metres -> photo pixels of docs/conventions.md:
        ``{"scale_px_per_m": float > 0, "rotation_rad": float, "translation_px": (x, y),
        "mirror": bool}``; None while not registered.
    landmarks_px : dict
        Clicked landmarks, name -> ``(x, y)`` pixels (OpenCV: x right, y down).
    landmark_weights : dict
        Optional per-landmark weights, name -> float >= 0 (names must be in ``landmarks_px``).
    hair_colour : dict or None
        ``{"shadow", "base", "highlight": (r, g, b) sRGB 0..1, "source": "photo" | "manual"}``.

    Notes
    -----
    The dicts are validated copies with tuples of floats; treat them as read-only and make a new
    block (``dataclasses.replace`` or :meth:`Project.with_photo`) to change them.
    """

    image: str
    registration: dict | None = None
    landmarks_px: dict = field(default_factory=dict)
    landmark_weights: dict = field(default_factory=dict)
    hair_colour: dict | None = None

    def __post_init__(self) -> None:
        problems: _Problems = []
        image = os.fspath(self.image) if isinstance(self.image, os.PathLike) else self.image
        img, reg, lm, w, hc = _check_photo_fields(
            image, self.registration, self.landmarks_px, self.landmark_weights,
            self.hair_colour, "PhotoBlock", problems)
        _raise_if(problems, ParameterError, "invalid PhotoBlock")
        for name, v in zip(("image", "registration", "landmarks_px", "landmark_weights",
                            "hair_colour"), (img, reg, lm, w, hc)):
            object.__setattr__(self, name, v)


def _check_project_strokes(strokes, path, problems) -> None:
    """Cross-stroke rules: at most one hairline and one volume stroke, unique ids."""
    first_of: dict[str, int] = {}
    ids: dict[str, int] = {}
    for i, s in enumerate(strokes):
        kind = s.kind if isinstance(s, Stroke) else s.get("kind") if isinstance(s, dict) else None
        sid = s.id if isinstance(s, Stroke) else s.get("id") if isinstance(s, dict) else None
        if kind in _SINGLE_KINDS:
            if kind in first_of:
                problems.append((f"{path}[{i}].kind",
                                 f"a second \"{kind}\" stroke (the first is {path}"
                                 f"[{first_of[kind]}]); a project holds at most one"))
            else:
                first_of[kind] = i
        if isinstance(sid, str):
            if sid in ids:
                problems.append((f"{path}[{i}].id", f"duplicate stroke id \"{sid}\" (also "
                                                    f"{path}[{ids[sid]}])"))
            else:
                ids[sid] = i


@dataclass(frozen=True)
class Project:
    """What the user drew and chose; loaded and saved by :mod:`photohair.io`.

    Parameters
    ----------
    head_mesh : str
        Path of the head mesh (absolute once loaded; written relative to the project file).
    strokes : tuple of Stroke
        In drawing order; at most one hairline and one volume stroke; ids unique.
    face_sphere : FaceSphere or None
        The push-back sphere in front of the face, or None.
    settings : Settings
        Build settings.
    photo : PhotoBlock or None
        The photo block of a photo project, or None for a plain sketch.

    Raises
    ------
    StrokeError
        Two hairline (or volume) strokes, duplicate ids, or a non-Stroke in ``strokes``.
    """

    head_mesh: str
    strokes: tuple = ()
    face_sphere: FaceSphere | None = None
    settings: Settings = field(default_factory=Settings)
    photo: PhotoBlock | None = None

    def __post_init__(self) -> None:
        if isinstance(self.head_mesh, os.PathLike):
            object.__setattr__(self, "head_mesh", os.fspath(self.head_mesh))
        if not isinstance(self.head_mesh, str) or not self.head_mesh:
            raise ParameterError(f"Project.head_mesh must be a non-empty path string, got "
                                 f"{self.head_mesh!r}")
        strokes = tuple(self.strokes)
        for i, s in enumerate(strokes):
            if not isinstance(s, Stroke):
                raise StrokeError(f"Project.strokes[{i}] must be a Stroke, got "
                                  f"{type(s).__name__}")
        if not isinstance(self.settings, Settings):
            raise ParameterError(f"Project.settings must be a Settings, got "
                                 f"{type(self.settings).__name__}")
        if self.face_sphere is not None and not isinstance(self.face_sphere, FaceSphere):
            raise ParameterError("Project.face_sphere must be a FaceSphere or None")
        if self.photo is not None and not isinstance(self.photo, PhotoBlock):
            raise ParameterError("Project.photo must be a PhotoBlock or None")
        problems: _Problems = []
        _check_project_strokes(strokes, "Project.strokes", problems)
        _raise_if(problems, StrokeError, "invalid Project")
        object.__setattr__(self, "strokes", strokes)

    # --- accessors ------------------------------------------------------------------------
    def _of_kind(self, kind: str) -> tuple:
        return tuple(s for s in self.strokes if s.kind == kind)

    @property
    def hairline(self) -> Stroke | None:
        """The hairline stroke (Section 3.2), or None."""
        found = self._of_kind("hairline")
        return found[0] if found else None

    @property
    def volume(self) -> Stroke | None:
        """The volume stroke (Section 3.5), or None."""
        found = self._of_kind("volume")
        return found[0] if found else None

    @property
    def strand_strokes(self) -> tuple:
        """The example strand strokes (Section 3.4), in drawing order."""
        return self._of_kind("strand")

    @property
    def cut_strokes(self) -> tuple:
        """The cut strokes (Section 3.5), in drawing order."""
        return self._of_kind("cut")

    def stroke(self, stroke_id: str) -> Stroke:
        """The stroke with this id; StrokeError if there is none."""
        for s in self.strokes:
            if s.id == stroke_id:
                return s
        raise StrokeError(f"no stroke with id \"{stroke_id}\" in the project")

    # --- pure edits -----------------------------------------------------------------------
    def with_stroke(self, stroke: Stroke) -> "Project":
        """A copy with ``stroke`` appended.

        A hairline or volume stroke replaces the existing one of its kind (a project holds at
        most one; redrawing it is how the user changes it, paper Section 3.2).  A stroke whose id
        is already in the project is an error (use :meth:`replace_stroke`).
        """
        if not isinstance(stroke, Stroke):
            raise StrokeError(f"with_stroke expects a Stroke, got {type(stroke).__name__}")
        if any(s.id == stroke.id for s in self.strokes):
            raise StrokeError(f"a stroke with id \"{stroke.id}\" is already in the project; "
                              f"use replace_stroke to change it")
        kept = self.strokes
        if stroke.kind in _SINGLE_KINDS:
            kept = tuple(s for s in kept if s.kind != stroke.kind)
        return dataclasses.replace(self, strokes=kept + (stroke,))

    def without_stroke(self, stroke_id: str) -> "Project":
        """A copy without the stroke of this id; StrokeError if there is none."""
        self.stroke(stroke_id)
        return dataclasses.replace(self, strokes=tuple(s for s in self.strokes
                                                       if s.id != stroke_id))

    def replace_stroke(self, stroke_id: str, stroke: Stroke) -> "Project":
        """A copy with the stroke of this id replaced by ``stroke`` (same place in the order)."""
        self.stroke(stroke_id)
        if not isinstance(stroke, Stroke):
            raise StrokeError(f"replace_stroke expects a Stroke, got {type(stroke).__name__}")
        return dataclasses.replace(self, strokes=tuple(stroke if s.id == stroke_id else s
                                                       for s in self.strokes))

    def with_settings(self, **changes: Any) -> "Project":
        """A copy with some settings changed, e.g. ``with_settings(guides=300, seed=2)``."""
        names = {f.name for f in dataclasses.fields(Settings)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ParameterError(f"unknown setting(s) {', '.join(unknown)}; known: "
                                 f"{', '.join(sorted(names))}")
        return dataclasses.replace(self, settings=dataclasses.replace(self.settings, **changes))

    def with_photo(self, photo: PhotoBlock | None = None, **changes: Any) -> "Project":
        """A copy with a new photo block.

        ``with_photo(PhotoBlock(...))`` sets it, ``with_photo(None)`` removes it, and keyword
        changes edit fields of the current block (``with_photo(registration={...})``), or of
        ``photo`` when both are given.
        """
        if photo is not None and not isinstance(photo, PhotoBlock):
            raise ParameterError(f"with_photo expects a PhotoBlock or None, got "
                                 f"{type(photo).__name__}")
        if changes:
            base = photo if photo is not None else self.photo
            if base is None:
                if "image" not in changes:
                    raise ParameterError("the project has no photo block; give image=... to "
                                         "create one")
                photo = PhotoBlock(**changes)
            else:
                photo = dataclasses.replace(base, **changes)
        return dataclasses.replace(self, photo=photo)

    def with_face_sphere(self, face_sphere: FaceSphere | None) -> "Project":
        """A copy with this push-back sphere (None removes it)."""
        return dataclasses.replace(self, face_sphere=face_sphere)

    def with_head_mesh(self, head_mesh: str | os.PathLike) -> "Project":
        """A copy pointing at another head mesh (e.g. after the user located a moved file)."""
        return dataclasses.replace(self, head_mesh=os.fspath(head_mesh))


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
    """The JSON-ready dict of a project (file format version 1).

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
        d = {"kind": st.kind, "points": st.points.tolist()}
        if st.raw_points is not None:
            d["raw_points"] = st.raw_points.tolist()
        d["id"] = st.id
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
    return {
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


def _unknown_keys(obj: dict, known, path: str, problems: _Problems) -> None:
    extra = [k for k in obj if k not in known]
    if extra:
        problems.append((path, "unknown key(s) " + ", ".join(f'"{k}"' for k in extra)
                         + "; known: " + ", ".join(known)))


def _missing_keys(obj: dict, required, path: str, problems: _Problems) -> list:
    missing = [k for k in required if k not in obj]
    if missing:
        problems.append((path, "missing key(s) " + ", ".join(f'"{k}"' for k in missing)))
    return missing


def _need_object(value, path, problems, what):
    if not isinstance(value, dict):
        problems.append((path, f"expected {what}, got {_show(value)}"))
        return False
    return True


_TOP_KEYS = ("format", "version", "head", "strokes", "face_sphere", "settings", "photo")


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
    """
    problems: _Problems = []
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
    _unknown_keys(data, _TOP_KEYS, "$", problems)
    _missing_keys(data, ("head", "strokes", "settings"), "$", problems)

    # head
    head_mesh = _BAD
    if "head" in data and _need_object(data["head"], "$.head", problems,
                                       "an object {\"mesh\": PATH}"):
        head = data["head"]
        _unknown_keys(head, ("mesh",), "$.head", problems)
        if "mesh" not in head:
            problems.append(("$.head", "missing key \"mesh\" (path of the head mesh)"))
        else:
            head_mesh = _string(head["mesh"], "$.head.mesh", problems, "a non-empty path string")

    # strokes
    strokes = []
    raw_strokes = data.get("strokes", [])
    if not isinstance(raw_strokes, list):
        problems.append(("$.strokes", f"expected a list of strokes, got {_show(raw_strokes)}"))
        raw_strokes = []
    for i, s in enumerate(raw_strokes):
        path = f"$.strokes[{i}]"
        if not _need_object(s, path, problems, "a stroke object {\"kind\", \"points\", \"id\"}"):
            continue
        _unknown_keys(s, ("kind", "points", "raw_points", "id"), path, problems)
        if _missing_keys(s, ("kind", "points", "id"), path, problems):
            continue
        n_before = len(problems)
        kind, pts, raw, sid = _check_stroke_fields(s["kind"], s["points"], s.get("raw_points"),
                                                   s["id"], path, problems)
        if len(problems) == n_before:
            strokes.append(Stroke(kind, pts, raw, sid))
    _check_project_strokes(raw_strokes, "$.strokes", problems)

    # face sphere
    face_sphere = None
    fs = data.get("face_sphere")
    if fs is not None and _need_object(fs, "$.face_sphere", problems,
                                       "null or {\"center_m\", \"radius_m\", \"enabled\"}"):
        _unknown_keys(fs, ("center_m", "radius_m", "enabled"), "$.face_sphere", problems)
        _missing_keys(fs, ("center_m", "radius_m"), "$.face_sphere", problems)
        if "center_m" in fs and "radius_m" in fs:
            c, r, e = _check_sphere_fields(fs["center_m"], fs["radius_m"], fs.get("enabled", True),
                                           "$.face_sphere", problems)
            face_sphere = _BAD if _BAD in (c, r, e) else FaceSphere(c, r, e)

    # settings
    settings = _BAD
    st = data.get("settings", {})
    if _need_object(st, "$.settings", problems, "an object of settings"):
        names = [f.name for f in dataclasses.fields(Settings)]
        unknown = [k for k in st if k not in names]
        if unknown:
            problems.append(("$.settings", "unknown setting(s) "
                             + ", ".join(f'"{k}"' for k in unknown)
                             + " (this photohair knows " + ", ".join(names) + ")"))
        values = {}
        for k in names:
            if k in st:
                values[k] = _SETTING_CHECKS[k](st[k], f"$.settings.{k}", problems)
        if not unknown and _BAD not in values.values():
            settings = Settings(**values)

    # photo
    photo = None
    ph = data.get("photo")
    if ph is not None and _need_object(ph, "$.photo", problems,
                                       "null or an object {\"image\", \"registration\", ...}"):
        keys = ("image", "registration", "landmarks_px", "landmark_weights", "hair_colour")
        _unknown_keys(ph, keys, "$.photo", problems)
        if "image" not in ph:
            problems.append(("$.photo", "missing key \"image\" (path of the photograph)"))
        else:
            img, reg, lm, w, hc = _check_photo_fields(
                ph["image"], ph.get("registration"), ph.get("landmarks_px", {}),
                ph.get("landmark_weights", {}), ph.get("hair_colour"), "$.photo", problems)
            if _BAD not in (img, reg, lm, w, hc):
                photo = PhotoBlock(_path_in(img, base_dir), reg, lm, w, hc)

    _raise_if(problems, ProjectFileError, f"{len(problems)} problem(s) in the project")
    return Project(head_mesh=_path_in(head_mesh, base_dir), strokes=tuple(strokes),
                   face_sphere=face_sphere, settings=settings, photo=photo)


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


def _atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: temp file beside it, flush, fsync, os.replace."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        mode = os.stat(path).st_mode & 0o777
    except FileNotFoundError:
        mode = 0o644
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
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
    try:  # make the rename itself durable (POSIX; not possible on Windows)
        dfd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dfd)
    except OSError:
        pass
    finally:
        os.close(dfd)


def save_project(project: Project, path: str | os.PathLike) -> Path:
    """Save a project as JSON, atomically, with paths relative to the project file.

    Parameters
    ----------
    project : Project
    path : path
        Destination, conventionally ``NAME.project.json``; its folder must exist.

    Returns
    -------
    pathlib.Path
        The path written.

    Notes
    -----
    The JSON is written to a temporary file in the same folder, flushed and fsynced, then
    renamed over ``path`` with :func:`os.replace`; a failure at any point leaves the old file as
    it was and removes the temporary file.
    """
    if not isinstance(project, Project):
        raise ParameterError(f"save_project expects a Project, got {type(project).__name__}")
    path = Path(path)
    if not path.parent.is_dir():
        raise ProjectFileError(f"cannot save {path}: folder {path.parent} does not exist")
    data = project_to_dict(project, base_dir=path.parent.absolute())
    _atomic_write_text(path, _format_json(data))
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
    except ValueError as e:  # NaN / Infinity literals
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
    _atomic_write_text(target, _format_json(data))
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
