"""Differential properties over random scenarios, drawn by hypothesis.

The seeded tests elsewhere pin their cases; these draw the scenario's seed, so that
``make fuzz`` (fresh draws, scripts/fuzz.py) explores new scenarios while
``make test`` replays a few fixed ones (the ``ci`` profile is derandomized).
Every known answer comes from an independent solver: the explicit oracle
(tests/oracle.py, written from docs/SEMANTICS.md) and the analytic escape of the
continuous game (tests/continuous_oracle.py).
"""

from __future__ import annotations

import os
import random

import numpy as np
from continuous_cases import random_rectangle
from continuous_oracle import attacker_surely_wins
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from oracle import solve
from scenarios import CAPTURES, DEFENDER_MOVES, OBJECTIVES, random_bricks, random_grid

from reachavoid.continuous.solve.result import solve_continuous
from reachavoid.grid.check.verify import check
from reachavoid.grid.solve.explicit import solve_explicit
from reachavoid.grid.solve.synthesis import synthesize

FUZZ = os.environ.get("HYPOTHESIS_PROFILE") == "fuzz"
SETTINGS = settings(max_examples=60 if FUZZ else 3, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])
SEEDS = st.integers(0, 2**32 - 1)


def _grid_case(seed: int):
    rng = random.Random(seed)
    sc, arena, names = random_bricks(rng) if rng.random() < 0.25 else random_grid(rng, max_side=7)
    stay = rng.random() < 0.5
    sc = sc.with_options(objective=rng.choice(OBJECTIVES), capture=rng.choice(CAPTURES),
                         defender_moves=rng.choice(DEFENDER_MOVES), stay=stay,
                         game_stay=stay and sc.game_stay, neighbours=rng.choice((4, 8)))
    return sc, arena, names


@SETTINGS
@given(seed=SEEDS)
def test_both_engines_equal_the_oracle(seed: int) -> None:
    sc, arena, names = _grid_case(seed)
    res = synthesize(sc, engine="fixpoint")
    ex = solve_explicit(res.spec)
    assert ex.winning == res.winning and ex.realizable == res.realizable, sc
    idx = {n: i for i, n in enumerate(names)}
    want = solve(arena, idx[sc.target], [idx[x] for x in sc.attacker], [idx[x] for x in sc.defender],
                 neighbours=sc.neighbours, stay=sc.stay, game_stay=sc.game_stay, capture=sc.capture,
                 objective=sc.objective, defender_moves=sc.defender_moves)
    part = res.spec.abstraction.partition
    got = {(part.names[i], part.names[j]) for i, j in zip(*np.nonzero(res.winning_mask()))}
    assert got == {(names[i], names[j]) for i, j in want.winning}, sc
    assert res.realizable == want.realizable, sc
    for r in (res, ex):
        report = check(r)
        assert report.strategy_checked and report.counter_checked, sc


@SETTINGS
@given(seed=SEEDS)
def test_no_certified_continuous_win_where_the_straight_run_escapes(seed: int) -> None:
    rng = np.random.default_rng(seed)
    case = random_rectangle(rng, 22)
    res = solve_continuous(case.scenario)
    xa = rng.uniform((0, 0), (case.w, case.h), (400, 2))
    xd = rng.uniform((0, 0), (case.w, case.h), (400, 2))
    win = res.defender_wins(xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
    escape = attacker_surely_wins(xa, xd, case.target, case.rho, case.r, case.va, case.vd)
    assert not (win & escape).any(), case.scenario
