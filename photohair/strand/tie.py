"""A tie: one node of a strand held inside a ball (the paper's future work, "ponytails").

The paper (Section 6) leaves "hair styles with some ... constraints (ponytails, braids, etc.)"
open.  A ponytail's tie gathers the strands of a scalp region: each guide of that region must
pass through it.  In the static solve this is a bilateral constraint on one node x_a of the
strand, imposed as a penalty in the energy the solver minimises,

    E_tie = k_a / 2 max(0, |x_a - c| - r)^2,

with c the tie's centre and r the radius it holds the node in; the head contact terms keep
acting, so a strand pulled toward a tie on the far side of the head wraps over it.  The force
``k_a max(0, |x_a - c| - r)`` acts on node a only; it enters the kernel's backward moment sweep
like any other node force (``_kernel.strand_energy_grad``), and its stiffness the chain
preconditioner like a contact.

Units: metres, newtons per metre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from photohair.errors import ParameterError

#: The automatic stiffness lets the strand's own load (weight and bending, as estimated for the
#: contact penalty) pull the node this fraction of the radius out of the ball.
TIE_PENETRATION_FRACTION = 0.1


@dataclass(frozen=True)
class Tie:
    """Hold one node of a strand inside a ball.

    Parameters
    ----------
    center_m : (3,) float
        Centre of the ball, world metres.
    radius_m : float
        Radius (m) within which the node is free; beyond it the penalty pulls it back.
    node : int or None
        Which node is held (1 .. elements); None: the tip.
    stiffness_n_m : float or None
        Penalty stiffness (N/m); None picks one per strand so that its own load moves the
        node at most about TIE_PENETRATION_FRACTION * radius out of the ball.
    """

    center_m: np.ndarray
    radius_m: float
    node: int | None = None
    stiffness_n_m: float | None = None

    def __post_init__(self) -> None:
        c = np.asarray(self.center_m, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ParameterError(f"Tie.center_m must be 3 finite numbers, got {self.center_m!r}")
        try:
            r = float(self.radius_m)
        except (TypeError, ValueError):
            r = float("nan")
        if not (math.isfinite(r) and r > 0.0):
            raise ParameterError(f"Tie.radius_m must be a number > 0, got {self.radius_m!r}")
        if self.node is not None and (isinstance(self.node, bool)
                                      or not isinstance(self.node, (int, np.integer))
                                      or self.node < 1):
            raise ParameterError(f"Tie.node must be None (the tip) or an integer >= 1, got "
                                 f"{self.node!r}")
        if self.stiffness_n_m is not None:
            k = float(self.stiffness_n_m)
            if not (math.isfinite(k) and k > 0.0):
                raise ParameterError(f"Tie.stiffness_n_m must be > 0, got {self.stiffness_n_m!r}")
        c.flags.writeable = False
        object.__setattr__(self, "center_m", c)
        object.__setattr__(self, "radius_m", r)


def anchor_rows(ties, count: int, n_el: int, load_n: np.ndarray) -> np.ndarray:
    """(count, 6) kernel rows (node, cx, cy, cz, radius, stiffness) of ``ties`` (None, or a
    sequence of ``count`` entries, each a :class:`Tie` or None); ``load_n`` (count,) the
    strands' load estimate (N) for the automatic stiffness.  Node 0 means no tie."""
    rows = np.zeros((count, 6))
    if ties is None:
        return rows
    ties = list(ties)
    if len(ties) != count:
        raise ParameterError(f"ties must have one entry (Tie or None) per strand: {count}, got "
                             f"{len(ties)}")
    for s, tie in enumerate(ties):
        if tie is None:
            continue
        if not isinstance(tie, Tie):
            raise ParameterError(f"ties[{s}] must be a Tie or None, got {type(tie).__name__}")
        node = n_el if tie.node is None else int(tie.node)
        if node > n_el:
            raise ParameterError(f"ties[{s}].node is {node} but the strand has {n_el} elements "
                                 f"(nodes 1 .. {n_el})")
        k = tie.stiffness_n_m
        if k is None:
            k = float(load_n[s]) / (TIE_PENETRATION_FRACTION * tie.radius_m)
        rows[s] = (node, *tie.center_m, tie.radius_m, k)
    return rows


__all__ = ["Tie", "anchor_rows", "TIE_PENETRATION_FRACTION"]
