"""The project format's JSON Schema: one source of truth for its structure and limits (issue 14).

``photohair/io/schemas/project.schema.json`` (shipped in the package, copied to
``docs/project.schema.json``) describes format version 2: every key, type and range, including
each stroke kind's ``params`` (``$defs/KIND_params``; :func:`params_problems`, :func:`param_defaults`).  The loader
validates a parsed file with :mod:`jsonschema` (:func:`schema_problems`) and turns each error
into photohair's own message with its JSON path (``$.settings.guides: must be an integer >= 3
and <= 100000, got 0``); the in-memory dataclasses and the build read their ranges from the same
file (:func:`limits`), so what the validator accepts the build can do.

photohair's own keywords (``x-`` prefixed, ignored by other validators): ``x-finite`` (a number
that is finite as a float: no 1e999), ``x-vector: n`` (a list of n finite numbers, within
``minimum``/``maximum`` when given, never booleans), ``x-expected`` / ``x-message`` /
``x-messages`` / ``x-required-message`` / ``x-unknown-message`` (wording of the messages).  The
cross-field rules (one hairline, unique ids, weights of clicked landmarks) are checked in code
by :mod:`photohair.io.project_file`.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np

__all__ = ["SCHEMA_RESOURCE", "project_schema", "schema_problems", "limits", "show",
           "params_problems", "param_defaults", "is_number", "is_finite"]

#: The schema file inside the package.
SCHEMA_RESOURCE = "schemas/project.schema.json"


def show(value: Any) -> str:
    """Short JSON-ish rendering of a bad value for a message."""
    try:
        text = json.dumps(value, allow_nan=True, default=repr)
    except (TypeError, ValueError, RecursionError):
        try:
            text = repr(value)
        except Exception:  # e.g. an int too long to print
            text = f"<{type(value).__name__}>"
    return text if len(text) <= 60 else text[:57] + "..."


def is_number(value: Any) -> bool:
    """A real number, Python's or numpy's, that is not a boolean."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_))


def is_finite(value: Any) -> bool:
    """A real number (not a bool) that is finite as a float (huge JSON integers are not)."""
    if not is_number(value):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


@lru_cache(maxsize=1)
def project_schema() -> dict:
    """The project file's JSON Schema (a dict; do not modify it)."""
    text = resources.files("photohair.io").joinpath(SCHEMA_RESOURCE).read_text("utf-8")
    return json.loads(text)


def _node(pointer: str) -> dict:
    """The schema node at a dotted path such as ``settings.guides`` (``$ref`` followed)."""
    node = project_schema()
    for part in pointer.split("."):
        node = node["additionalProperties"] if part == "*" else node["properties"][part]
        if "$ref" in node:
            node = _resolve(node["$ref"])
    return node


def _resolve(ref: str) -> dict:
    node = project_schema()
    for part in ref.lstrip("#/").split("/"):
        node = node[part]
    return node


def limits(pointer: str) -> tuple:
    """``(low, high, low_open)`` of the number at ``pointer`` (e.g. ``"settings.guides"``, or
    ``"$defs.parting_params.angle_deg"`` for a stroke parameter).

    ``low`` is ``minimum`` or ``exclusiveMinimum`` (then ``low_open`` is True); ``high`` is
    ``maximum`` (None when unbounded).
    """
    if pointer.startswith("$defs."):
        _, name, key = pointer.split(".")
        node = project_schema()["$defs"][name]["properties"][key]
    else:
        node = _node(pointer)
    if "exclusiveMinimum" in node:
        return node["exclusiveMinimum"], node.get("maximum"), True
    return node.get("minimum"), node.get("maximum"), False


# --------------------------------------------------------------------------------------------
# the validator


def _x_finite(validator, value, instance, schema):
    from jsonschema import ValidationError
    if value and is_number(instance) and not is_finite(instance):
        yield ValidationError("not finite", validator="x-finite")


def _x_vector(validator, n, instance, schema):
    from jsonschema import ValidationError
    if instance is None and schema.get("x-nullable"):
        return
    ok = isinstance(instance, list) and len(instance) == n and all(is_finite(c)
                                                                   for c in instance)
    if ok and ("minimum" in schema or "maximum" in schema):
        lo, hi = schema.get("minimum", -math.inf), schema.get("maximum", math.inf)
        ok = all(lo <= float(c) <= hi for c in instance)
    if not ok:
        yield ValidationError("bad vector", validator="x-vector")


@lru_cache(maxsize=1)
def _validator():
    from jsonschema import Draft202012Validator, validators

    kw = dict(Draft202012Validator.VALIDATORS)
    kw["x-finite"] = _x_finite
    kw["x-vector"] = _x_vector
    base_min, base_max = kw["minimum"], kw["maximum"]

    def minimum(v, m, instance, schema):  # a vector's range is x-vector's job
        if "x-vector" not in schema:
            yield from base_min(v, m, instance, schema)

    def maximum(v, m, instance, schema):
        if "x-vector" not in schema:
            yield from base_max(v, m, instance, schema)

    kw["minimum"], kw["maximum"] = minimum, maximum
    # JSON integers are ints, never 2.0 (jsonschema's default) nor booleans
    types = Draft202012Validator.TYPE_CHECKER.redefine(
        "integer", lambda checker, v: isinstance(v, int) and not isinstance(v, bool))
    cls = validators.create(meta_schema=Draft202012Validator.META_SCHEMA, validators=kw,
                            type_checker=types,
                            format_checker=Draft202012Validator.FORMAT_CHECKER,
                            version="photohair-2020-12")
    return cls(project_schema())


def _json_path(parts) -> str:
    out = "$"
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else f".{p}"
    return out


def _range_text(schema: dict, integer: bool) -> str:
    if "exclusiveMinimum" in schema:
        lo = f"> {schema['exclusiveMinimum']:g}"
    elif "minimum" in schema:
        lo = f">= {schema['minimum']}" if integer else f">= {schema['minimum']:g}"
    else:
        lo = ""
    hi = ""
    if "maximum" in schema:
        hi = f"<= {schema['maximum']}" if integer else f"<= {schema['maximum']:g}"
    return " and ".join(t for t in (lo, hi) if t)


def _message(err) -> str:
    """photohair's wording of one jsonschema error (the path is added by the caller)."""
    schema, value, kw = err.schema, err.instance, err.validator
    if kw == "required":
        if "x-required-message" in schema:
            return schema["x-required-message"]
        missing = [k for k in schema.get("required", ()) if isinstance(value, dict)
                   and k not in value]
        return "missing key(s) " + ", ".join(f'"{k}"' for k in missing)
    if kw == "additionalProperties":
        known = list(schema.get("properties", {}))
        extra = [k for k in value if k not in known]
        keys = ", ".join(f'"{k}"' for k in extra)
        if "x-unknown-message" in schema:
            return schema["x-unknown-message"].format(keys=keys, known=", ".join(known))
        return f"unknown key(s) {keys}; known: {', '.join(known)}"
    if kw in schema.get("x-messages", {}):
        count = len(value) if isinstance(value, (list, dict)) else value
        return schema["x-messages"][kw].format(count=count, value=show(value))
    if "x-message" in schema:
        return schema["x-message"].format(value=show(value))
    if kw in ("maxItems", "maxProperties", "maxLength"):
        return f"too long: at most {err.validator_value} allowed, got {len(value)}"
    if "x-expected" in schema:
        return f"expected {schema['x-expected']}, got {show(value)}"
    types = schema.get("type")
    if types == "integer":
        return f"must be an integer {_range_text(schema, True)}, got {show(value)}"
    if types == "number":
        return f"must be a finite number {_range_text(schema, False)}, got {show(value)}"
    if types == "boolean":
        return f"must be true or false, got {show(value)}"
    return f"{err.message}"


def _params_schema(kind: str) -> dict | None:
    """The ``$defs`` entry of a stroke kind's params (``no_params`` for the v1 kinds)."""
    defs = project_schema()["$defs"]
    return defs.get(f"{kind}_params", defs["no_params"])


def param_defaults(kind: str) -> dict:
    """``{name: default}`` of a stroke kind's parameters, from the schema (empty for v1 kinds)."""
    node = _params_schema(kind)
    return {k: v.get("default") for k, v in node.get("properties", {}).items()}


@lru_cache(maxsize=None)
def _params_validator(kind: str):
    root = project_schema()
    return type(_validator())({"$defs": root["$defs"], "$ref": f"#/$defs/{kind}_params"
                               if f"{kind}_params" in root["$defs"] else "#/$defs/no_params"})


def params_problems(kind: str, params: Any, path: str) -> list:
    """Problems of a stroke's ``params`` against its kind's schema, as ``(json_path, message)``
    with paths under ``path`` (e.g. ``Stroke.params``): the dataclass checks what the file
    loader checks, with the same words."""
    seen: dict = {}
    for err in _params_validator(kind).iter_errors(params):
        p = path + _json_path(err.absolute_path)[1:]
        if p not in seen:
            seen[p] = _message(err)
    return list(seen.items())


def schema_problems(data: Any, skip: tuple = ("$.format", "$.version")) -> list:
    """Every problem of a parsed project file against the schema, as ``(json_path, message)``.

    One problem per JSON path (the first jsonschema reports there), in document order; the
    paths in ``skip`` are left to the caller (the format and version get their own messages).
    """
    seen: dict = {}
    for err in _validator().iter_errors(data):
        path = _json_path(err.absolute_path)
        if path in skip or path in seen:
            continue
        seen[path] = _message(err)
    return list(seen.items())
