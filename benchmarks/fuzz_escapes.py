"""Benchmark: escapes of the fuzz categories, over many seeds (issue 14's closing table).

Runs the hostile cases of ``tests/fuzz/cases.py`` (project JSON mutations, random strokes,
random solver parameters, random photos) for a number of seeds each and counts the *escapes*:
an exception that is not one of photohair's own errors, a NaN, a ``converged`` flag that is
wrong, a value the validator accepts but the build cannot do.  The photohair it judges is the one
on ``sys.path``, so the same cases measure any checkout::

    PYTHONPATH=. python benchmarks/fuzz_escapes.py                      # this tree
    PYTHONPATH=/path/to/old/checkout python benchmarks/fuzz_escapes.py --label before

Prints a table and writes ``benchmarks/results/fuzz_escapes.json`` (one entry per label, with
the first escapes of each category as examples).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import platform
import re
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results" / "fuzz_escapes.json"
DEFAULT_COUNTS = {"project JSON mutations": 600, "random strokes": 120,
                  "solver parameters": 400, "photos (corrupt, huge, odd modes)": 300}


def _cases():
    spec = importlib.util.spec_from_file_location("fuzz_cases", ROOT / "tests" / "fuzz" / "cases.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--label", default="after")
    ap.add_argument("--scale", type=float, default=1.0, help="multiply the case counts")
    args = ap.parse_args(argv)
    cases = _cases()
    import photohair
    rows = []
    for name, (make, check) in cases.CATEGORIES.items():
        n = max(1, int(DEFAULT_COUNTS[name] * args.scale))
        escapes, examples = 0, {}
        t0 = time.perf_counter()
        for seed in range(n):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    case = make(np.random.default_rng(seed))
                    why = check(case)
                except Exception as exc:  # noqa: BLE001 - the judge itself must not stop us
                    why = f"{type(exc).__name__} in the harness: {exc}"[:200]
            if why is not None:
                escapes += 1
                kind = re.sub(r"[-+0-9.e]+", "#", why.split(":")[0])[:60]
                examples.setdefault(kind, {"seed": seed, "what": why, "count": 0})
                examples[kind]["count"] += 1
        rows.append({"category": name, "cases": n, "escapes": escapes,
                     "seconds": time.perf_counter() - t0,
                     "examples": sorted(examples.values(), key=lambda e: -e["count"])[:8]})
        print(f"{name:38s} {n:6d} cases {escapes:5d} escapes  {rows[-1]['seconds']:6.1f} s",
              flush=True)
    out = {"benchmark": "fuzz_escapes", "label": args.label,
           "photohair": str(Path(photohair.__file__).resolve().parent),
           "machine": platform.machine(), "python": platform.python_version(), "rows": rows}
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    data = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    data[args.label] = out
    RESULTS.write_text(json.dumps(data, indent=1, default=str))
    return out


if __name__ == "__main__":
    main()
    sys.exit(0)
