"""The shape model's stiffening of guides that slid off their shapes stays within the range a
strand's Young modulus may take (StrandParams: at most 1e13 Pa), so a build never fails on it."""

from dataclasses import dataclass

import numpy as np

from photohair.strand.params import LIMITS, StrandParams
from photohair.style.shape_model import stiffen_until_held


@dataclass(frozen=True)
class _Result:
    points: np.ndarray


def test_stiffening_stops_at_the_stiffest_modulus():
    top = LIMITS["young_modulus_pa"][1]
    n = 6
    params = [StrandParams(length_m=0.3, young_modulus_pa=e, rest_curvature=tuple([(0.0, 0.0, 0.0)] * n))
              for e in (0.5 * top, top, 1e9)]
    targets = np.zeros((3, n + 1, 3))
    far = _Result(np.ones((3, n + 1, 3)))  # every guide 1.7 m off its shape: never held
    calls = []

    def resolve(idx, stiffer):  # a stiffer guide comes nearer its shape
        calls.append((list(idx), [p.young_modulus_pa for p in stiffer]))
        off = np.array([min(0.9, 1e9 / p.young_modulus_pa) for p in stiffer])
        return _Result(np.broadcast_to(off[:, None, None], (len(idx), n + 1, 3)).copy())

    out, _ = stiffen_until_held(params, np.zeros((3, n, 3)), far, targets, resolve)
    moduli = [p.young_modulus_pa for p in out]
    assert max(moduli) <= top
    assert moduli[0] == top and moduli[1] == top  # capped at the limit, not beyond
    assert all(1 not in idx for idx, _ in calls)  # the guide already at the limit is not solved again
    assert moduli[2] == 1e9 * 4.0 ** len(calls)  # the others stiffen as before
