"""Hypothesis profiles of the fuzz suite: ``fuzz-ci`` (default, under a minute) and ``fuzz-long``.

``PHOTOHAIR_FUZZ=long`` selects the long one for a benchmark run (the fuzz tests apply it per
test, so the rest of the suite keeps its own settings); ``benchmarks/fuzz_escapes.py`` counts
escapes over many more seeds per category.
"""

from hypothesis import HealthCheck, settings

settings.register_profile("fuzz-ci", max_examples=40, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("fuzz-long", max_examples=1000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
