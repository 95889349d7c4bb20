"""Formulas of ``Scenario(assumptions=..., guarantees=..., regions=...)``: parsing, bad input, meaning."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from test_bad_input_cli import ROOT, _one_line_error

from reachavoid import GridArena, Scenario
from reachavoid.common.errors import SpecError
from reachavoid.grid.model.formulas import holds, parse
from reachavoid.grid.model.partition import build_partition

BASE = dict(arena=GridArena(3, 3), target="P23", attacker="P11", defender="P31")


@pytest.mark.parametrize("side, text, needle", [
    ("guarantees", "[]<> defender in {P11", "expected ',' or '}' at the end"),
    ("guarantees", "[]<> defender = zone", "zone is a region: write 'defender in zone'"),
    ("guarantees", "[] attacker' = P11 & x", "at 'x' (column 22)"),
    ("guarantees", "[]<> attacker' = P11", "attacker' in a liveness formula"),
    ("guarantees", "defender in {P11} []", "unexpected token at '[]' (column 19)"),
    ("guarantees", "!([]<> defender = P11)", "a temporal operator may only stand first"),
    ("guarantees", "", "empty formula"),
    ("guarantees", "defender @ P11", "expected '=', '!=', 'in' after a player at '@'"),
    ("assumptions", "defender = P11", "an initial assumption may name the attacker only"),
    ("assumptions", "[] !(defender' = P11)", "may not name the defender's next cell"),
    ("assumptions", "[] captured'", "may not name the defender's next cell"),
])
def test_bad_formula_names_field_and_token(side: str, text: str, needle: str) -> None:
    with pytest.raises(SpecError) as info:
        Scenario(**BASE, regions={"zone": ("P21",)}, **{side: ("TRUE", text)})
    assert info.value.field == f"{side}[1]"
    assert needle in str(info.value), str(info.value)


def test_bad_regions_and_fields() -> None:
    with pytest.raises(SpecError, match="reserved word"):
        Scenario(**BASE, regions={"captured": ("P11",)})
    with pytest.raises(SpecError, match="tuple of formula strings"):
        Scenario(**BASE, guarantees=3)
    with pytest.raises(SpecError, match="not teams"):
        Scenario(arena=GridArena(3, 3), target="P23", attackers=("P11",), defenders=("P31", "P32"),
                 guarantees=("[]<> defender = P11",))


def test_formulas_keep_their_strings_and_scenarios_hash() -> None:
    sc = Scenario(**BASE, regions={"c": ["P21", "P22"]}, guarantees="[]<> defender in c")
    assert sc.guarantees == ("[]<> defender in c",) and dict(sc.regions) == {"c": ("P21", "P22")}
    assert hash(sc) == hash(Scenario(**BASE, regions={"c": ("P22", "P21")}, guarantees=("[]<> defender in c",)))


def test_meaning_on_arrays() -> None:
    """Operators and atoms evaluated by hand on a few states."""
    part = build_partition(Scenario(**BASE))
    f = parse("[] (attacker' = defender -> !(captured | defender in {P11, P12})) <-> TRUE", {}, "g[0]",
              "guarantees")
    a, d, an = np.array([0, 0, 4]), np.array([4, 0, 1]), np.array([4, 0, 1])
    got = holds(f, part, {("a", False): a, ("d", False): d, ("a", True): an}, {False: a == d})
    # state 0: a' = d = P22, not captured, d = P22 not in {P11, P12}: true; state 1: a' = d, captured: false;
    # state 2: a' = P12 = d, d = P12 in the set: false
    assert got.tolist() == [True, False, False]


def test_unknown_cell_in_a_formula_is_one_line_on_the_cli(tmp_path) -> None:
    spec = tmp_path / "bad_gr1.py"
    spec.write_text('from reachavoid import GridArena, Scenario\nscenario = Scenario(arena=GridArena(3, 3), '
                    'target="P23", attacker="P11", defender="P31", guarantees=("[]<> defender in {P11, P99}",))\n')
    run = subprocess.run([sys.executable, "-m", "reachavoid.cli", "synth", str(spec), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": ""},
                         timeout=120)
    _one_line_error(run, "field 'guarantees[0]': unknown cell 'P99'")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", ["simulate", "matrix"])
def test_commands_for_built_in_objectives_refuse_formulas(command: str, tmp_path) -> None:
    args = [command, "specs/gr1_forbidden.py"] + (["--out", str(tmp_path / "o")] if command == "simulate" else [])
    run = subprocess.run([sys.executable, "-m", "reachavoid.cli", *args], capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT), "PATH": ""}, timeout=120)
    _one_line_error(run, "field 'guarantees': ")
    assert not (tmp_path / "o").exists()
