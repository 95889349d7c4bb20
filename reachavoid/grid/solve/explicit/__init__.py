"""The explicit engine: the grid game solved over bit-packed numpy state sets, without BDDs.

Where the BDDs of the winning set grow (random obstacles break the regular
structure the BDDs compress), the same fixpoints over packed bit arrays are
faster by one to two orders of magnitude: every iteration is a few shifts and
word-wise ``and``/``or`` over ``N^2`` bits (:mod:`reachavoid.grid.solve.explicit.bits`).
:func:`solve_explicit` returns a :class:`reachavoid.grid.solve.synthesis.SynthesisResult`
(an :class:`~reachavoid.grid.solve.explicit.result.ExplicitResult`) with the same
winning set, strategy layers and attacker rings as the BDD fixpoint engine,
so the same checks, queries and outputs apply.
"""

from __future__ import annotations

import time

import numpy as np

from reachavoid.grid.model.abstraction import Abstraction, build_abstraction
from reachavoid.grid.model.games import build_games
from reachavoid.grid.model.scenario import Scenario
from reachavoid.grid.solve.engine_choice import require_explicit_memory
from reachavoid.grid.solve.explicit.fixpoint import Progress, Solved, solve_model
from reachavoid.grid.solve.explicit.model import build_model
from reachavoid.grid.solve.explicit.result import (
    ExplicitCounter,
    ExplicitResult,
    ExplicitStrategy,
    Ranks,
    bdd_of,
    count_winning,
)
from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["solve_explicit", "verdict"]


def _witness(ab: Abstraction, win: np.ndarray) -> dict[int, int]:
    """For each attacker start, the first defender start from which the defender wins (-1: none)."""
    starts_d = np.array(ab.initial("defender"), dtype=np.int64)
    out = {}
    for a0 in ab.initial("attacker"):
        plane = (starts_d == a0).astype(np.int64) if win.shape[0] == 2 else 0
        ok = win[plane, a0, starts_d]
        out[int(a0)] = int(starts_d[np.argmax(ok)]) if ok.any() else -1
    return out


def solve_explicit(spec: GR1Spec, progress: Progress | None = None,
                   memory_limit: int | None = None) -> ExplicitResult:
    """Solve the game of ``spec`` with the explicit engine (timings ``solve``, ``initial``).

    Refused (:class:`reachavoid.estimate.resources.ResourceLimitError`) when its sets
    would not fit ``memory_limit`` (default: the available memory).
    """
    require_explicit_memory(spec.abstraction, memory_limit)
    t0 = time.perf_counter()
    model = build_model(spec.abstraction, spec.games)
    solved: Solved = solve_model(model, progress)
    safety = spec.scenario.objective == "reach-avoid"
    win = solved.rank < 0 if safety else solved.rank >= 0
    t1 = time.perf_counter()
    witness = _witness(spec.abstraction, win)
    realizable = all(d >= 0 for d in witness.values())
    t2 = time.perf_counter()
    winning = bdd_of(spec, win)
    if safety:
        strategy = ExplicitStrategy(spec, Ranks(None, win), 1, winning)
        attacker = ExplicitCounter(spec, Ranks(solved.rank), solved.iterations, True, winning)
    else:
        strategy = ExplicitStrategy(spec, Ranks(solved.rank), solved.iterations, winning)
        attacker = ExplicitCounter(spec, Ranks(None, ~win), 1, False, winning)
    return ExplicitResult(
        spec=spec, engine="explicit", realizable=realizable, winning=winning, strategy=strategy,
        counter=None if realizable else attacker, witness=witness, iterations=solved.iterations,
        timings={"solve": t1 - t0, "initial": t2 - t1, "winning_bdd": time.perf_counter() - t2},
        attacker=attacker, win=win,
    )


def verdict(scenario: Scenario, memory_limit: int | None = None) -> tuple[bool, int]:
    """``(realizable, winning pairs)`` of a scenario by the explicit fixpoint alone.

    No specification, no BDD and no strategy object are built: what a search
    over many readings of one scenario needs (:mod:`reachavoid.grid.solve.nearest`).
    """
    ab = build_abstraction(scenario)
    require_explicit_memory(ab, memory_limit)
    games = build_games(ab, keep_values=False) if scenario.defender_moves == "game" else None
    solved = solve_model(build_model(ab, games))
    win = solved.rank < 0 if scenario.objective == "reach-avoid" else solved.rank >= 0
    realizable = all(d >= 0 for d in _witness(ab, win).values())
    return realizable, count_winning(win)
