"""Fuzz suite (issue 14): nothing escapes but photohair's errors; no NaN, no false ``converged``.

Each test draws seeds with hypothesis and runs the matching hostile case of ``cases.py``.  The
``ci`` profile (the default; see conftest.py) keeps the whole suite under a minute.
"""

from __future__ import annotations

import os

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from . import cases
from . import conftest  # noqa: F401  (registers the profiles)

PROFILE = settings.get_profile("fuzz-long" if os.environ.get("PHOTOHAIR_FUZZ") == "long"
                               else "fuzz-ci")
#: The slow categories (a stroke inference solves strands) get a quarter of the examples.
SLOW = settings(PROFILE, max_examples=max(10, PROFILE.max_examples // 4))
seeds = st.integers(0, 2 ** 32 - 1)


@settings(PROFILE)
@given(seed=seeds)
def test_project_json_mutations(seed):
    assert cases.check_project(cases.project_case(np.random.default_rng(seed))) is None


@SLOW
@given(seed=seeds)
def test_random_strokes(seed):
    assert cases.check_stroke(cases.stroke_case(np.random.default_rng(seed))) is None


@settings(PROFILE)
@given(seed=seeds)
def test_random_solver_parameters(seed):
    assert cases.check_solver(cases.solver_case(np.random.default_rng(seed))) is None


@settings(PROFILE)
@given(seed=seeds)
def test_random_photos(seed):
    assert cases.check_photo(cases.photo_case(np.random.default_rng(seed))) is None
