"""The general GR(1) engine against omega's generic solver and gr1py, on random extra formulas.

The formulas are drawn and written by ``tests/gr1_formulas.py`` twice: in the
scenario syntax (parsed by reachavoid) and in gr1c's (solved by gr1py, with the
game itself emitted by ``tests/gr1py_oracle.py``).
"""

from __future__ import annotations

import random

import numpy as np
import pytest
from gr1_formulas import extra_for_gr1py, random_extra, scenario_fields
from gr1py_oracle import solve_gr1py
from scenarios import random_grid, some_slow

from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.grid.model.games import build_games
from reachavoid.grid.solve.gr1 import GR1Result
from reachavoid.grid.solve.gr1_engine import solve_gr1
from reachavoid.grid.solve.spec import build_spec

N_RANDOM = 300


def _spec(sc):
    ab = build_abstraction(sc)
    return build_spec(ab, build_games(ab) if sc.defender_moves == "game" else None)


def random_case(seed: int):
    """A small random grid (at most 9 cells) with random formulas; the scenario and the gr1py inputs."""
    rng = random.Random(seed)
    while True:
        sc, arena, names = random_grid(rng, max_side=3)
        if len(names) >= 2:
            break
    extra = random_extra(rng, len(names))
    sc = sc.with_options(**scenario_fields(extra, names))
    return sc, arena, names, extra


def _mask_of(res: GR1Result) -> np.ndarray:
    n = res.spec.abstraction.partition.size
    a, d = np.divmod(np.arange(n * n), n)
    return res.contains(a, d).reshape(n, n)


def _gr1py(sc, arena, names, extra):
    idx = {n: k for k, n in enumerate(names)}
    kw = {k: getattr(sc, k) for k in ("neighbours", "stay", "game_stay", "capture", "objective", "defender_moves")}
    ex = extra_for_gr1py(extra, arena, idx[sc.target], sc.capture, sc.neighbours, sc.stay)
    return solve_gr1py(arena, idx[sc.target], [idx[n] for n in sc.attacker], [idx[n] for n in sc.defender],
                       extra=ex, **kw)


@pytest.mark.parametrize("seed", some_slow(range(N_RANDOM), 20))
def test_random_formulas_match_omega_and_gr1py(seed: int) -> None:
    sc, arena, names, extra = random_case(seed)
    res = solve_gr1(_spec(sc), "fixpoint")
    mask = _mask_of(res)
    omega = solve_gr1(_spec(sc), "omega")
    assert np.array_equal(_mask_of(omega), mask), sc
    assert omega.realizable == res.realizable
    g = _gr1py(sc, arena, names, extra)
    part = res.spec.abstraction.partition
    perm = [part.cell(x) for x in names]
    theirs = np.zeros_like(mask)
    for a, d in g.winning:
        theirs[perm[a], perm[d]] = True
    assert np.array_equal(theirs, mask), (sc, g.spec)
    assert g.realizable == res.realizable, (sc, g.spec)
