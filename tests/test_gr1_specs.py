"""The shipped GR(1) specs (specs/gr1_*.py) against omega's generic solver, and the patrol against gr1py."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gr1py_oracle import solve_gr1py
from oracle import grid_arena
from test_gr1 import _mask_of, _spec

from reachavoid.grid.check.gr1check import check_gr1_explicit, check_gr1_symbolic
from reachavoid.grid.solve.gr1_engine import solve_gr1
from reachavoid.specfile import load_module, load_spec

SPECS = sorted(Path("specs").glob("gr1_*.py"))


@pytest.mark.parametrize("path", [p for p in SPECS if p.stem != "gr1_patrol"], ids=lambda p: p.stem)
def test_shipped_gr1_spec(path: Path) -> None:
    ns = load_module(path)
    sc = load_spec(path)
    res = solve_gr1(_spec(sc))
    omega = solve_gr1(_spec(sc), "omega")
    assert res.realizable == omega.realizable == ns["expected_realizable"]
    assert np.array_equal(_mask_of(res), _mask_of(omega))
    check_gr1_symbolic(res)


def test_two_targets_needs_its_assumption() -> None:
    sc = load_spec("specs/gr1_two_targets.py").with_options(assumptions=())
    assert not solve_gr1(_spec(sc), "omega").realizable
    assert not solve_gr1(_spec(sc)).realizable


def test_forbidden_zone_shrinks_the_winning_set() -> None:
    sc = load_spec("specs/gr1_forbidden.py")
    zone = solve_gr1(_spec(sc))
    free = solve_gr1(_spec(sc.with_options(guarantees=("TRUE",))))
    assert (zone.winning_count(), free.winning_count()) == (424, 690)  # the numbers the spec's docstring gives
    assert zone.winning_count() == solve_gr1(_spec(sc), "omega").winning_count()


@pytest.mark.parametrize("plain", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_patrol_small_matches_gr1py(plain: bool) -> None:
    """At 4x4 the patrol agrees with gr1py; without ``captured |`` it is lost (the docstring's claim)."""
    from gr1_formulas import Extra, extra_for_gr1py

    sc = load_module("specs/gr1_patrol.py")["patrol"](4, plain=plain)
    res = solve_gr1(_spec(sc))
    arena, names = grid_arena(4, 4)
    idx = {n: k for k, n in enumerate(names)}
    posts = frozenset({idx["P12"], idx["P32"]})
    goal = ("in", "d", False, posts) if plain else ("or", ("cap", False), ("in", "d", False, posts))
    extra = extra_for_gr1py(Extra({("guarantees", "liveness"): [goal]}, {}), arena, idx["P22"], "same-cell", 4, True)
    g = solve_gr1py(arena, idx["P22"], [idx["P11"], idx["P44"]], [idx["P12"]], defender_moves="free", extra=extra)
    assert g.realizable == res.realizable == (not plain)
    check_gr1_explicit(res)


@pytest.mark.parametrize("side", [8, 16])
def test_patrol_matches_omega(side: int) -> None:
    """The shipped 64x64 patrol is realizable by the same argument at every even side (the posts are
    next to the target; ``reachavoid synth specs/gr1_patrol.py`` solves and checks it); omega's solver
    confirms the verdict and W at 8x8 and 16x16 (it takes minutes at 64x64)."""
    sc = load_module("specs/gr1_patrol.py")["patrol"](side)
    res = solve_gr1(_spec(sc))
    assert res.realizable
    assert np.array_equal(_mask_of(solve_gr1(_spec(sc), "omega")), _mask_of(res))


@pytest.mark.slow
def test_synth_writes_a_checked_summary(tmp_path: Path) -> None:
    import json
    import subprocess
    import sys

    from test_bad_input_cli import ROOT

    out = tmp_path / "two"
    run = subprocess.run([sys.executable, "-m", "reachavoid.cli", "synth", "specs/gr1_two_targets.py", "--out",
                          str(out)], capture_output=True, text=True, cwd=ROOT, env={"PYTHONPATH": str(ROOT),
                                                                                   "PATH": "/usr/bin:/bin"},
                         timeout=300)
    assert run.returncode == 0, run.stderr
    data = json.loads((out / "summary.json").read_text())
    assert data["realizable"] and data["check"]["counter_checked"] and data["check"]["strategy_checked"]
    assert data["check"]["method"] == "symbolic+explicit"
    assert data["winning_count"] == solve_gr1(_spec(load_spec("specs/gr1_two_targets.py")), "omega").winning_count()
    assert (out / "strategy_loop.dot").exists() == (out / "strategy_loop.png").exists()
    assert "REALIZABLE" in run.stdout
