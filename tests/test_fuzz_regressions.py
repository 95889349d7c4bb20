"""The failing examples that ``make fuzz`` found, replayed in every run of the suite.

scripts/fuzz.py writes tests/fuzz_regressions.json: for each property test
(``file::test``) the keyword arguments of the examples that failed. Each is run
here through the test's own body (``hypothesis.inner_test``), so a fixed bug stays
fixed.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import pytest

SAVED = Path(__file__).parent / "fuzz_regressions.json"
CASES = [(key, args) for key, found in json.loads(SAVED.read_text()).items() for args in found] \
    if SAVED.exists() else []


@pytest.mark.parametrize(("key", "args"), CASES, ids=[f"{k.split('::')[1]}({a})" for k, a in CASES])
def test_saved_example(key: str, args: str) -> None:
    path, name = key.split("::")
    module = importlib.import_module(Path(path).stem)
    test = getattr(module, name)
    test.hypothesis.inner_test(**eval(f"dict({args})"))  # the saved text is the example's repr


def test_saved_examples_name_property_tests() -> None:
    for key, _ in CASES:
        path, name = key.split("::")
        assert hasattr(getattr(importlib.import_module(Path(path).stem), name), "hypothesis"), key
