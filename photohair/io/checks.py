"""Leaf checkers of the project format, shared by the dataclasses and the file loader.

Each checker records ``(json_path, message)`` problems and returns the normalised value, or
``BAD`` for a value with a problem (already recorded), so that a value is judged the same way in
memory (``Settings(guides=0)``) and in a file (``$.settings.guides``).  The ranges come from the
JSON Schema (:mod:`photohair.io.schema`); :func:`raise_if` turns the problems into one error.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from photohair.io.schema import is_finite as _is_finite, limits, show as _show

__all__ = ["Problems", "BAD", "MAX_LISTED_PROBLEMS", "raise_if"]

#: At most this many problems are listed in one error message (the rest are counted).
MAX_LISTED_PROBLEMS = _MAX_LISTED_PROBLEMS = 40

Problems = _Problems = list  # list[tuple[str, str]]: (JSON path, message)
BAD = _BAD = object()    # returned by a checker for a value that has a problem (already recorded)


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
    lo, hi, n_max = _point_limits()
    if len(arr) > n_max:
        problems.append((path, f"too long: at most {n_max} points allowed, got {len(arr)}"))
        return _BAD
    far = np.flatnonzero(~((arr >= lo) & (arr <= hi)).all(axis=1))
    for i in far[:_MAX_LISTED_PROBLEMS]:
        problems.append((f"{path}[{i}]", f"expected [u, v] finite numbers within {hi:g} m of "
                                         f"the origin, got {_show(arr[i].tolist())}"))
    if len(far):
        return _BAD
    arr.setflags(write=False)
    return arr


def _point_limits() -> tuple:
    """(low, high, max_points) of a stroke's points, from the schema."""
    from photohair.io.schema import project_schema
    d = project_schema()["$defs"]["points"]
    return d["items"]["minimum"], d["items"]["maximum"], d["maxItems"]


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



_REGISTRATION_KEYS = ("scale_px_per_m", "rotation_rad", "translation_px", "mirror")
#: ``yaw_rad`` may be absent: a file from before the yaw is a profile (0).
_REGISTRATION_OPTIONAL = ("yaw_rad",)
_COLOUR_KEYS = ("shadow", "base", "highlight")


def _optional_object(value, path, problems, known, required):
    """An object that may be null: None for null, BAD for anything but an object (recorded),
    else the object, with its unknown and missing keys recorded."""
    if value is None:
        return None
    if not isinstance(value, dict):
        problems.append((path, f"expected null or an object with keys {', '.join(known)}, got "
                               f"{_show(value)}"))
        return _BAD
    _unknown_keys(value, known, path, problems)
    _missing_keys(value, required, path, problems)
    return value


def _check_registration(value, path, problems):
    value = _optional_object(value, path, problems, _REGISTRATION_KEYS + _REGISTRATION_OPTIONAL, _REGISTRATION_KEYS)
    if value is None or value is _BAD:
        return value
    out: dict = {}
    if "scale_px_per_m" in value:
        out["scale_px_per_m"] = _float_range(value["scale_px_per_m"], f"{path}.scale_px_per_m",
                                             problems, *limits("photo.registration.scale_px_per_m"))
    if "rotation_rad" in value:
        out["rotation_rad"] = _float_range(value["rotation_rad"], f"{path}.rotation_rad",
                                           problems, *limits("photo.registration.rotation_rad"))
    if "translation_px" in value:
        out["translation_px"] = _vector(value["translation_px"], f"{path}.translation_px",
                                        problems, 2, "[x, y] finite numbers (pixels)",
                                        *limits("photo.registration.translation_px")[:2])
    if "mirror" in value:
        out["mirror"] = _boolean(value["mirror"], f"{path}.mirror", problems)
    if "yaw_rad" in value:
        out["yaw_rad"] = _float_range(value["yaw_rad"], f"{path}.yaw_rad", problems,
                                      *limits("photo.registration.yaw_rad"))
    if any(v is _BAD for v in out.values()) or len(out) != len(_REGISTRATION_KEYS) + ("yaw_rad" in value):
        return _BAD
    return out


def _check_landmarks(value, path, problems):
    if not isinstance(value, dict):
        problems.append((path, f"expected an object name -> [x, y] pixels, got {_show(value)}"))
        return _BAD
    out = {}
    for name, xy in value.items():
        out[name] = _vector(xy, f"{path}.{name}", problems, 2, "[x, y] finite numbers (pixels)",
                            *limits("photo.landmarks_px.*")[:2])
    return _BAD if any(v is _BAD for v in out.values()) else out


def _check_weights(value, landmarks, path, problems):
    if not isinstance(value, dict):
        problems.append((path, f"expected an object name -> weight >= 0, got {_show(value)}"))
        return _BAD
    out = {}
    for name, w in value.items():
        out[name] = _float_range(w, f"{path}.{name}", problems,
                                 *limits("photo.landmark_weights.*"))
        if isinstance(landmarks, dict) and name not in landmarks:
            problems.append((f"{path}.{name}", f"weight for \"{name}\", which is not in "
                                               f"landmarks_px"))
            out[name] = _BAD
    return _BAD if any(v is _BAD for v in out.values()) else out


def _check_hair_colour_block(value, path, problems):
    value = _optional_object(value, path, problems, _COLOUR_KEYS + ("source",), _COLOUR_KEYS)
    if value is None or value is _BAD:
        return value
    out: dict = {}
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

