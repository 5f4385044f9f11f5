"""Remembered inferences: :func:`photohair.sketch.infer_strand` keyed on everything it reads.

A full update infers every example stroke again (Section 2, the costliest part of a build after
the guides' solve).  Between two updates of the app, or two evaluations of the photo fit, most
strokes have not changed; an :class:`InferenceMemo` stands in for ``infer_strand`` (same
signature, the ``infer=`` argument of :func:`photohair.style.build_hairstyle`) and returns the
earlier inference when the stroke's points *and* every other input are the same: the root, the
clamp direction, the strand model, the element count and each obstacle (type, hull offsets,
ramp, penalty stiffness, sphere, and a digest of every value of the distance grid).  So a slider, a cut
or a guide count reuses the examples, while a changed stroke, a moved hull layer (a volume
stroke that changes the example's offset) or another root tilt infers again.  The shape
model's readings (:func:`photohair.sketch.plan_strand`) are remembered the same way.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections import OrderedDict
from typing import Callable

import numpy as np

from photohair.strand.obstacles import frozen

__all__ = ["InferenceMemo", "obstacle_key"]


def _bytes(a) -> bytes:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes()


def _grid_fingerprint(values: np.ndarray) -> str:
    """A digest of a distance grid: its shape and every value (SHA-1 over the bytes, about
    20 ms for the bundled head's 6 M nodes, once per frozen grid: :meth:`InferenceMemo._digest`).
    A sample of the nodes would miss a grid changed between them (one obstacle moved, one hull
    reshaped) and hand back an inference made against the old one."""
    a = np.ascontiguousarray(values, dtype=np.float64)
    h = hashlib.sha1(repr(a.shape).encode())
    h.update(a.data)
    return h.hexdigest()


def obstacle_key(o, grid_digest: Callable = _grid_fingerprint) -> tuple:
    """What makes an obstacle, for :class:`InferenceMemo` (exact numbers, no rounding):
    its type, every field (hull offsets, ramp, penalty stiffness, sphere, grid placement, the
    hull's envelope, field by field) and ``grid_digest(values)`` of a distance grid."""
    key: tuple = (type(o).__name__,)
    names = ([f.name for f in dataclasses.fields(o)] if dataclasses.is_dataclass(o) else
             ["offset_m", "ramp", "stiffness_n_m", "center_m", "radius_m", "origin",
              "spacing_m"])
    for a in names:
        if a != "values" and hasattr(o, a):
            v = getattr(o, a)
            key += (a, None if v is None else obstacle_key(v, grid_digest)
                    if dataclasses.is_dataclass(v) else _bytes(v))  # (a hull's envelope)
    values = getattr(o, "values", None)
    if values is not None:
        key += (grid_digest(values),)
    return key


class InferenceMemo:
    """``infer_strand`` remembered by its inputs (at most ``maxsize`` inferences, the least
    recently used dropped first).

    Parameters
    ----------
    infer : callable, optional
        The inference to remember (default :func:`photohair.sketch.infer_strand`).
    maxsize : int
        How many inferences to keep.

    Attributes
    ----------
    hits, misses : int
        Calls answered from the memo, and calls that inferred.
    """

    def __init__(self, infer: Callable | None = None, maxsize: int = 64):
        if infer is None:
            from photohair.sketch import infer_strand as infer
        self._infer = infer
        self.maxsize = int(maxsize)
        self._memo: OrderedDict = OrderedDict()
        self._grids: dict = {}  # id(grid) -> (grid, digest): a frozen grid is digested once
        self.hits = 0
        self.misses = 0

    def _digest(self, values: np.ndarray) -> str:
        """:func:`_grid_fingerprint`, computed once per frozen grid object (the head's, and
        every :class:`~photohair.strand.SignedDistanceObstacle`'s: it holds a read-only copy of
        a grid that can change); a grid that can still be written (another obstacle type's)
        is digested at each call."""
        if not frozen(values):
            return _grid_fingerprint(values)
        held = self._grids.get(id(values))
        if held is None or held[0] is not values:
            if len(self._grids) >= 2:
                self._grids.clear()
            held = self._grids[id(values)] = (values, _grid_fingerprint(values))
        return held[1]

    def key(self, points, *, root_direction=None, root_m=None, obstacles=(), elements=None,
            model="shape") -> tuple:
        """The memo key of one call (what the inference reads)."""
        return (_bytes(points), np.shape(points),
                None if root_m is None else _bytes(root_m),
                None if root_direction is None else _bytes(root_direction),
                None if elements is None else int(elements), str(model),
                tuple(obstacle_key(o, self._digest) for o in obstacles))

    def _remembered(self, key, make):
        if key in self._memo:
            self.hits += 1
            self._memo.move_to_end(key)
            return self._memo[key]
        self.misses += 1
        out = make()
        self._memo[key] = out
        while len(self._memo) > self.maxsize:
            self._memo.popitem(last=False)
        return out

    def __call__(self, points, *, root_direction=None, root_m=None, obstacles=(),
                 elements=None, model="shape", plan=None):
        """``infer(...)``, remembered (``plan``, made from the same inputs, is not a key)."""
        key = self.key(points, root_direction=root_direction, root_m=root_m,
                       obstacles=obstacles, elements=elements, model=model)
        kw = {} if plan is None else {"plan": plan}
        return self._remembered(key, lambda: self._infer(
            points, root_direction=root_direction, root_m=root_m, obstacles=obstacles,
            elements=elements, model=model, **kw))

    def plan(self, points, *, root_direction=None, root_m=None, obstacles=()):
        """:func:`photohair.sketch.plan_strand`, remembered."""
        from photohair.sketch import plan_strand

        key = ("plan",) + self.key(points, root_direction=root_direction, root_m=root_m,
                                   obstacles=obstacles)
        return self._remembered(key, lambda: plan_strand(
            points, root_direction=root_direction, root_m=root_m, obstacles=obstacles))

    def clear(self) -> None:
        """Forget every inference."""
        self._memo.clear()
        self._grids.clear()
