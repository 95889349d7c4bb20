"""Shared test set-up: tests/ on the path (the oracles), hypothesis profiles, and BDD
managers freed per test.

Property tests draw from fixed seeds (the ``ci`` profile, ``derandomize``), so that
``make test`` is deterministic. ``make fuzz`` selects the ``fuzz`` profile with
``HYPOTHESIS_PROFILE=fuzz``: fresh draws on every run (scripts/fuzz.py), and the
failing examples it finds become regression tests (tests/fuzz_regressions.json).

dd.cudd reports nodes still referenced when a manager is collected before its
functions; collecting garbage after every test keeps such a report on the test
that caused it.
"""

import gc
import os
import sys

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("fuzz", derandomize=False, database=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

sys.path.insert(0, os.path.dirname(__file__))
os.chdir(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(autouse=True)
def _collect():
    yield
    gc.collect()
