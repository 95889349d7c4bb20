"""``reachavoid export``: every format, read back by test-side code, solved by gr1py (and slugs where found).

Each random small scenario (tests/scenarios.py, options cycled so that every
objective, defender moves, capture and stay value occurs) is exported in all
four formats; tests/exchange_readers.py turns each text into a gr1c spec, and
gr1py's verdict and winning pairs must equal reachavoid's own synthesis. The
TuLiP module is also solved by TuLiP itself (omega). Where slugs and its
compiler are found (``$SLUGS`` or ``slugs`` on PATH), slugs' verdict is compared
as well; otherwise those tests are skipped, saying so.
"""

from __future__ import annotations

import dataclasses
import itertools
import random
import subprocess
import sys
from pathlib import Path

import pytest
from exchange_readers import (
    gr1c_from_grspec,
    gr1c_from_slugs,
    gr1c_from_spectra,
    slugs_compile,
    slugs_realizable,
    slugs_tools,
    solve_gr1c,
    tulip_module,
    winning_pairs,
)
from scenarios import random_grid, some_slow

from reachavoid import GridArena, Scenario
from reachavoid.grid.model.partition import build_partition
from reachavoid.grid.solve.exchange import FORMATS, export_text
from reachavoid.grid.solve.exchange.slugs import interleave_compiled
from reachavoid.grid.solve.synthesis import synthesize
from reachavoid.specfile import load_spec

ROOT = Path(__file__).resolve().parent.parent
COMBOS = [dict(objective=o, defender_moves=m, capture=c, stay=s)
          for s, c, m, o in itertools.product((True, False), ("same-cell", "swap"), ("free", "game"),
                                              ("reach-avoid", "paper", "capture"))]
#: Indices o + 3m + 6c + 12s of 8 combinations in which every value of every option occurs:
#: these run in the fast suite, the rest only in the slow one.
FAST = [0, 1 + 3 + 6 + 12, 2 + 6, 3 + 12, 1 + 12, 2 + 3 + 6, 6 + 12, 1 + 3]
ORDER = FAST + [i for i in range(2 * len(COMBOS)) if i not in FAST]
READERS = {"gr1c": lambda t: t, "slugs": gr1c_from_slugs, "spectra": gr1c_from_spectra,
           "tulip": lambda t: gr1c_from_grspec(tulip_module(t))}


def _scenario(index: int) -> Scenario:
    rng = random.Random(7000 + index)
    while True:
        sc, _, _ = random_grid(rng, max_side=4)
        if len(_names(sc)) <= 8:
            break
    kw = COMBOS[index % len(COMBOS)]
    return sc.with_options(**kw, game_stay=kw["stay"] and rng.random() < 0.5, neighbours=rng.choice((4, 8)))


def _names(sc: Scenario) -> tuple[str, ...]:
    return build_partition(sc).names


def _ours(sc: Scenario) -> tuple[bool, set[tuple[int, int]]]:
    res = synthesize(sc)
    mask = res.winning_mask()
    return res.realizable, {(int(a), int(d)) for a, d in zip(*mask.nonzero())}


@pytest.mark.parametrize("index", some_slow(ORDER, len(FAST)))
def test_every_format_agrees_with_synth(index: int) -> None:
    sc = _scenario(index)
    realizable, winning = _ours(sc)
    n = len(_names(sc))
    for fmt in FORMATS:
        text = export_text(sc, fmt)
        theirs, win = solve_gr1c(READERS[fmt](text))
        assert theirs == realizable, (fmt, sc)
        assert winning_pairs(win, n, sc.capture == "swap") == winning, (fmt, sc)


@pytest.mark.parametrize("index", FAST[:3])
def test_tulip_module_solved_by_tulip(index: int, capsys) -> None:
    from tulip import synth

    sc = _scenario(index)
    spec = tulip_module(export_text(sc, "tulip"))
    assert (spec.moore, spec.plus_one, spec.qinit) == (False, False, "\\A \\E")
    machine = synth.synthesize(spec, solver="omega")
    capsys.readouterr()
    assert (machine is not None) == _ours(sc)[0]


def test_stuck_attacker_goes_to_the_sink() -> None:
    # P12 is an obstacle: P11 and P13 are isolated; without stay the attacker is stuck (step 3).
    sc = Scenario(arena=GridArena(1, 3, obstacles=("P12",)), target="P13", attacker="P11",
                  defender="P13", stay=False, objective="paper", defender_moves="free")
    text = export_text(sc, "gr1c")
    assert "ENV: a [0,2];" in text and "a = 2: the sink" in text
    theirs, _ = solve_gr1c(text)
    assert theirs and _ours(sc)[0]


def test_interleave_keeps_formulas_and_orders_msb_first() -> None:
    plain = ("[INPUT]\na@0.0.5\na@1\na@2\n\n[OUTPUT]\nd@0.0.4\nd@1\nd@2\nk\n\n"
             "[ENV_INIT]\n& ! a@0.0.5 a@1\n\n[SYS_LIVENESS]\nk\n")
    out = interleave_compiled(plain)
    decl = [line for line in out.splitlines() if line and not line.startswith("[")][:7]
    assert decl == ["a@2", "d@2", "a@1", "d@1", "a@0.0.5", "d@0.0.4", "k"]
    assert out.split("[ENV_INIT]")[1] == plain.split("[ENV_INIT]")[1]


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "reachavoid.cli", "export", *args], cwd=ROOT,
                          capture_output=True, text=True)


def test_cli_writes_the_file_and_refuses_bad_options(tmp_path: Path) -> None:
    out = tmp_path / "ex1.spc"
    r = _cli("specs/example1.py", "--format", "gr1c", "--out", str(out))
    assert r.returncode == 0 and out.read_text() == export_text(load_spec(ROOT / "specs/example1.py"), "gr1c")
    for bad in (["specs/example1.py", "--format", "smv"], ["specs/example1.py"],
                ["specs/continuous_open.py", "--format", "slugs"]):
        r = _cli(*bad)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("reachavoid: error:")


def test_user_formulas_are_refused_not_dropped() -> None:
    sc = _scenario(0)
    object.__setattr__(sc, "guarantees", ("[]<> defender in {P11}",))
    with pytest.raises(ValueError, match="guarantees="):
        export_text(sc, "slugs")


def _slugs_or_skip() -> tuple[str, Path]:
    tools = slugs_tools()
    if tools is None:
        pytest.skip("slugs not found: set SLUGS=/path/to/slugs (its source tree's tools/ beside it, "
                    "or SLUGS_COMPILER=.../compiler.py)")
    return tools


@pytest.mark.parametrize("index", some_slow(ORDER[:len(COMBOS)], 4))
def test_slugs_agrees_with_synth(index: int, tmp_path: Path) -> None:
    tools = _slugs_or_skip()
    sc = _scenario(index)
    plain = slugs_compile(export_text(sc, "slugs"), tmp_path, tools)
    realizable = _ours(sc)[0]
    assert slugs_realizable(plain, tmp_path, tools) == realizable
    assert slugs_realizable(interleave_compiled(plain), tmp_path, tools) == realizable


@pytest.mark.parametrize("index", some_slow(ORDER[:len(COMBOS)], 2))
def test_slugs_winning_pairs(index: int, tmp_path: Path) -> None:
    # One slugs run per start pair (a0, d0): realizable iff (a0, d0, a0 == d0) is winning.
    tools = _slugs_or_skip()
    sc = _scenario(index)
    _, winning = _ours(sc)
    names = _names(sc)
    every = [(a, d) for a in range(len(names)) for d in range(len(names))]
    pairs = random.Random(index).sample(every, min(12, len(every)))
    for a, d in pairs:
        one = dataclasses.replace(sc, attacker={names[a]}, defender={names[d]})
        got = slugs_realizable(slugs_compile(export_text(one, "slugs"), tmp_path, tools), tmp_path, tools)
        assert got == ((a, d) in winning), (a, d)
