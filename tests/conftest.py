"""Shared test set-up: tests/ on the path (the oracles), and BDD managers freed per test.

dd.cudd reports nodes still referenced when a manager is collected before its
functions; collecting garbage after every test keeps such a report on the test
that caused it.
"""

import gc
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))
os.chdir(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(autouse=True)
def _collect():
    yield
    gc.collect()
