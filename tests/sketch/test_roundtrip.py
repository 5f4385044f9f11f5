"""Round trip (issue 3): solve known strands, project them on the side view, add hand jitter,
infer the parameters back and re-simulate.

Asserts the inferred length within 10 %, kappa0 within 20 % (or both straight) and the span of
the re-simulated strand within 5 % of the drawn span.  The truth strands are clamped straight
down with the curl normal in the side-view plane (a curl turning out of the plane is invisible in
a side view).  The error table is written to benchmarks/results/sketch_roundtrip.json.
"""

from __future__ import annotations

import json
import zlib
from pathlib import Path

import numpy as np
import pytest

from photohair.sketch import infer_strand as _infer_strand
from photohair.errors import StrokeError
from photohair.strand import StrandParams, solve_statics
from photohair.strand.params import NATURAL_YOUNG_MODULUS_PA


def infer_strand(*args, **kw):
    """The paper's strand model (span fit): these tests are its reference checks."""
    return _infer_strand(*args, model="paper", **kw)

from tests.sketch.conftest import hand_jitter

RESULTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results" / "sketch_roundtrip.json"
CURVATURE = {"straight": 0.0, "wavy": 15.0, "curly": 50.0, "kinky": 120.0}
SMALL = [("straight", 0.2, 0.0), ("wavy", 0.6, 0.1), ("curly", 0.3, 0.0), ("kinky", 0.3, 0.2),
         ("curly", 0.6, 0.0), ("straight", 0.05, 0.1)]
LENGTHS = {"straight": (0.05, 0.2, 0.6), "wavy": (0.3, 0.6), "curly": (0.15, 0.3, 0.6),
           "kinky": (0.2, 0.3)}
FULL = [(c, L, e) for c, ls in LENGTHS.items() for L in ls for e in (0.0, 0.1, 0.2)]
JITTER_RMS_M = 0.75e-3
TRUTH_ELEMENTS = 60

_cache: dict = {}


#: Root clamp direction and curl normal of the truth strands: straight down (curl toward the
#: face), or horizontal toward the back of the head (curl downward).
ROOTS = {"down": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)), "back": ((0.0, 0.0, -1.0), (0.0, -1.0, 0.0))}
SIDEWAYS = [("straight", 0.2, 0.0), ("straight", 0.6, 0.0), ("curly", 0.3, 0.0),
            ("curly", 0.6, 0.0), ("kinky", 0.3, 0.0), ("kinky", 0.3, 0.2)]


def _truth(cases, root="down"):
    """Solve the truth strands in one batched call; (S, n, 3)."""
    params = [StrandParams(L, CURVATURE[c], e) for c, L, e in cases]
    s = len(params)
    direction, normal = ROOTS[root]
    res = solve_statics(params, np.zeros((s, 3)), np.tile(direction, (s, 1)),
                        np.tile(normal, (s, 1)), elements=TRUTH_ELEMENTS)
    return params, res.points


def run_cases(cases, root="down"):
    """Round trip of each case; a list of dict rows (cached)."""
    todo = [c for c in cases if (c, root) not in _cache]
    if todo:
        params, points = _truth(todo, root)
        for i, (case, p) in enumerate(zip(todo, params)):
            uv = points[i][:, [2, 1]]
            drawn = hand_jitter(uv, JITTER_RMS_M, seed=zlib.crc32(repr(case).encode()))
            row = {"class": case[0], "length_m": case[1], "ellipticity": case[2],
                   "curvature_per_m": p.curvature_per_m, "root": root}
            try:
                inf = infer_strand(drawn)
            except StrokeError as exc:
                row.update(error=str(exc))
                _cache[case, root] = row
                continue
            q, rep = inf.params, inf.report
            span_drawn = float(np.linalg.norm(drawn[-1] - drawn[0]))
            row.update(
                inferred_length_m=q.length_m, length_error=q.length_m / p.length_m - 1.0,
                inferred_curvature_per_m=q.curvature_per_m,
                curvature_error=(q.curvature_per_m / p.curvature_per_m - 1.0
                                 if p.curvature_per_m > 0 else None),
                straight=rep.straight, curvature_source=rep.curvature_source, inferred_ellipticity=q.ellipticity,
                young_modulus_pa=q.young_modulus_pa, density_kg_m3=q.density_kg_m3,
                fit=rep.fit_method, span_drawn_m=span_drawn,
                span_error=rep.span_simulated_m / span_drawn - 1.0, solves=rep.solves,
                total_s=rep.total_s)
            _cache[case, root] = row
    return [_cache[c, root] for c in cases]


def _check(row):
    assert "error" not in row, row
    assert abs(row["length_error"]) <= 0.10, row
    if row["curvature_per_m"] == 0.0 or row["straight"]:
        assert row["curvature_per_m"] == 0.0 and row["straight"], row
    else:
        assert abs(row["curvature_error"]) <= 0.20, row
    assert abs(row["span_error"]) <= 0.05, row
    if row["curvature_source"] == "tip_hook":
        # a hook is explained by the most natural strand: the truth's own stiffness (natural)
        assert 1 / 1.5 < row["young_modulus_pa"] / NATURAL_YOUNG_MODULUS_PA < 1.5, row


def _write(rows, name):
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    data = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    data[name] = {"jitter_rms_m": JITTER_RMS_M, "rows": rows}
    RESULTS.write_text(json.dumps(data, indent=1))


@pytest.mark.parametrize("case", SMALL, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}")
def test_round_trip_small(case):
    row = run_cases([case])[0]
    _check(row)


def test_write_small_table():
    rows = run_cases(SMALL)
    _write(rows, "small")
    assert len(rows) == len(SMALL)


@pytest.mark.parametrize("case", SIDEWAYS, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}")
def test_round_trip_root_toward_the_back(case):
    # The default root direction (the stroke's initial tangent) must find the horizontal clamp.
    _check(run_cases([case], root="back")[0])


def test_write_sideways_table():
    rows = run_cases(SIDEWAYS, root="back")
    _write(rows, "sideways")
    assert len(rows) == len(SIDEWAYS)


@pytest.mark.slow
@pytest.mark.parametrize("case", FULL, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}")
def test_round_trip_full(case):
    _check(run_cases([case])[0])


@pytest.mark.slow
def test_write_full_table():
    rows = run_cases(FULL)
    _write(rows, "full")
    assert len(rows) == len(FULL)


if __name__ == "__main__":  # PYTHONPATH=. python -m tests.sketch.test_roundtrip
    for r in run_cases(FULL):
        print({k: (round(v, 3) if isinstance(v, float) else v) for k, v in r.items()})
