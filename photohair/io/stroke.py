"""The strokes of a project: one :class:`Stroke` per thing the user drew (issue 4 part 7, issue 16).

A stroke is a kind (paper Section 3: hairline, example strand, volume, cut; the paper's future
work, issue 16: parting, root direction, ponytail tie, braid), the view it was drawn in (the
side view or the top view), its points in that view's plane metres, and its kind's parameters,
checked against the format's JSON Schema (``$defs/KIND_params``;
:func:`photohair.io.schema.params_problems`) so that a stroke in memory and a stroke in a file
accept the same values.  :mod:`photohair.io.project` gathers strokes into a project.

View planes (docs/conventions.md): side view ``(u, v) = (z, y)``; top view ``(u, v) = (x, -z)``.
"""

from __future__ import annotations

import dataclasses
import uuid
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from photohair.errors import StrokeError
from photohair.io.checks import _BAD, _Problems, _points_array, _raise_if, _show, _string
from photohair.io.schema import param_defaults, params_problems

__all__ = ["STROKE_KINDS", "V1_STROKE_KINDS", "VIEWS", "SINGLE_KINDS", "Stroke",
           "new_stroke_id"]

#: The kinds of stroke a project holds.
STROKE_KINDS = ("hairline", "strand", "volume", "cut", "parting", "direction", "tie", "braid")
#: The kinds format version 1 knew (a version-1 file holds only these).
V1_STROKE_KINDS = ("hairline", "strand", "volume", "cut")
#: Kinds of which a project holds at most one.
SINGLE_KINDS = _SINGLE_KINDS = ("hairline", "volume")
#: The fixed sketch views: the side view, ``(u, v) = (z, y)``, and the top view,
#: ``(u, v) = (x, -z)`` (seen from above, x to the right, the face toward the bottom; see
#: docs/conventions.md and :mod:`photohair.head.views`).
VIEWS = ("side", "top")
#: The views each kind may be drawn in (the others: the side view only).
_KIND_VIEWS = {"parting": VIEWS, "direction": VIEWS, "tie": VIEWS}


def new_stroke_id() -> str:
    """A fresh stroke id: 8 lowercase hex digits from a random UUID."""
    return uuid.uuid4().hex[:8]


def _freeze_param(value):
    """A JSON parameter value made immutable: lists become tuples (of tuples), numbers floats."""
    if isinstance(value, (list, tuple, np.ndarray)):
        return tuple(_freeze_param(v) for v in (value.tolist() if isinstance(value, np.ndarray)
                                                 else value))
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
            value, (bool, np.bool_)):
        return float(value)
    return value


def _thaw_param(value):
    """The JSON form of a frozen parameter value (tuples become lists)."""
    if isinstance(value, tuple):
        return [_thaw_param(v) for v in value]
    return value


def _check_stroke_fields(kind, points, raw_points, id_, view, params, path, problems):
    if kind not in STROKE_KINDS:
        problems.append((f"{path}.kind", f"unknown stroke kind {_show(kind)}; expected one of "
                                         + ", ".join(f'"{k}"' for k in STROKE_KINDS)))
        kind = _BAD
    views = _KIND_VIEWS.get(kind, ("side",))
    if view not in views:
        problems.append((f"{path}.view", f"a {_show(kind)} stroke is drawn on the "
                                         + " or ".join(f'"{v}"' for v in views)
                                         + f" view, got {_show(view)}"))
    pts = _points_array(points, f"{path}.points", problems, min_points=1 if kind == "tie" else 2)
    if kind == "tie" and pts is not _BAD and len(pts) != 1:
        problems.append((f"{path}.points", f"a tie is one point (its centre), got {len(pts)}"))
        pts = _BAD
    raw = None if raw_points is None else _points_array(raw_points, f"{path}.raw_points", problems)
    sid = _string(id_, f"{path}.id", problems, "a non-empty string id, e.g. \"a1b2c3d4\"")
    out_params = _BAD
    if kind is not _BAD:
        given = {} if params is None else params
        if isinstance(given, Mapping):  # JSON values (numpy arrays and numbers too)
            given = {k: _thaw_param(_freeze_param(v)) for k, v in given.items()}
        found = params_problems(kind, given, f"{path}.params")
        problems += found
        if not found:
            out_params = MappingProxyType({k: _freeze_param(v) for k, v in
                                           {**param_defaults(kind), **given}.items()})
    return kind, pts, raw, sid, out_params


def _arrays_equal(a, b) -> bool:
    if a is None or b is None:
        return a is b
    return a.shape == b.shape and bool(np.array_equal(a, b))


@dataclass(frozen=True, eq=False)
class Stroke:
    """One stroke drawn on a sketch view.

    Parameters
    ----------
    kind : str, one of STROKE_KINDS
        What the stroke means: the scalp's hairline (paper Section 3.2), an example strand drawn
        from its root (Sections 2, 3.4), the hair volume's silhouette (Section 3.5), a cut line
        (Section 3.5); and the paper's future work (issue 16): a ``"parting"`` drawn on the
        scalp, a ``"direction"`` stroke (the drawn direction of the hair leaving the scalp),
        a ponytail ``"tie"`` (one point) and a ``"braid"``.
    points : (n, 2) float64 array, n >= 2 (n == 1 for a tie)
        The stroke in the view's plane metres: side view ``(u, v) = (z, y)``, top view
        ``(u, v) = (x, -z)``; for strands and braids, root first.  Stored read-only.
    raw_points : (m, 2) float64 array or None
        The stroke as drawn, before it was snapped to the photo (issue 6); None when not snapped.
    id : str
        Stable identifier (the app replaces and deletes strokes by it); a fresh random one
        (:func:`new_stroke_id`) by default.
    view : {"side", "top"}
        The sketch view it was drawn in; hairline, strand, volume, cut and braid strokes are
        side-view strokes.
    params : mapping
        The kind's parameters (``$defs/KIND_params`` of the schema: a parting's ``angle_deg``,
        ``falloff_m`` and ``gap_m``, a direction stroke's ``tilt_deg``, a tie's ``radius_m``,
        ``depth_m`` and ``region``, a braid's ``tie_id``, ``period_m`` and ``width_m``, a
        strand's ``tie_id``: the tie whose tail it is an example of, or None); the
        defaults fill what is not given; stored as a read-only mapping (lists as tuples).

    Raises
    ------
    StrokeError
        Unknown kind, a view the kind is not drawn in, too few points, NaN/inf, a wrongly
        shaped array, or a parameter out of range or unknown.
    """

    kind: str
    points: np.ndarray
    raw_points: np.ndarray | None = None
    id: str = field(default_factory=new_stroke_id)
    view: str = "side"
    params: Mapping = field(default_factory=dict)

    def __post_init__(self) -> None:
        problems: _Problems = []
        kind, pts, raw, sid, params = _check_stroke_fields(
            self.kind, self.points, self.raw_points, self.id, self.view, self.params, "Stroke",
            problems)
        _raise_if(problems, StrokeError, "invalid Stroke")
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "raw_points", raw)
        object.__setattr__(self, "params", params)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Stroke):
            return NotImplemented
        return (self.kind == other.kind and self.id == other.id and self.view == other.view
                and dict(self.params) == dict(other.params)
                and _arrays_equal(self.points, other.points)
                and _arrays_equal(self.raw_points, other.raw_points))

    __hash__ = None  # holds arrays

    def __reduce__(self):
        # rebuild through __init__ so an unpickled stroke is validated and read-only again
        return (Stroke, (self.kind, self.points, self.raw_points, self.id, self.view,
                         dict(self.params)))

    @property
    def root_m(self) -> np.ndarray:
        """First point ``(u, v)`` (the root, for a strand stroke), metres."""
        return self.points[0]

    def params_json(self) -> dict:
        """The parameters as plain JSON values (tuples as lists)."""
        return {k: _thaw_param(v) for k, v in self.params.items()}

    def with_params(self, **changes: Any) -> "Stroke":
        """A copy (same id) with some parameters changed, e.g. ``with_params(angle_deg=40)``."""
        return dataclasses.replace(self, params={**self.params_json(), **changes})
