"""The general GR(1) engine's strategies and checks: the checks pass on the engine's results and
refute broken ones; the counterstrategy's set is the complement; the explicit engine agrees."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scenarios import some_slow
from test_gr1 import _mask_of, _spec, random_case

from reachavoid.common.errors import SpecError, VerificationError
from reachavoid.grid.check.gr1check import check_gr1_explicit, check_gr1_symbolic
from reachavoid.grid.check.gr1check_counter import check_counter_explicit, check_counter_symbolic
from reachavoid.grid.solve.explicit.gr1 import has_safety_formulas
from reachavoid.grid.solve.gr1 import GR1Strategy
from reachavoid.grid.solve.gr1_engine import solve_gr1
from reachavoid.grid.solve.gr1counter import GR1Counter, counter_fixpoint

SEEDS = some_slow(range(120), 10)


@pytest.mark.parametrize("seed", SEEDS)
def test_checks_pass_and_counterstrategy_is_the_complement(seed: int) -> None:
    sc, *_ = random_case(seed)
    res = solve_gr1(_spec(sc))
    check_gr1_symbolic(res)
    check_gr1_explicit(res)
    counter = GR1Counter(res.spec, counter_fixpoint(res.spec))
    assert counter.it.zs[-1] == res.spec.typed & ~res.winning
    check_counter_symbolic(res, counter)
    check_counter_explicit(res, counter)


@pytest.mark.parametrize("seed", SEEDS)
def test_explicit_engine_agrees(seed: int) -> None:
    sc, *_ = random_case(seed)
    spec = _spec(sc)
    if has_safety_formulas(spec):
        with pytest.raises(SpecError, match="no safety formula relating two states"):
            solve_gr1(spec, "explicit")
        return
    ex, bdd = solve_gr1(spec, "explicit"), solve_gr1(_spec(sc))
    assert np.array_equal(_mask_of(ex), _mask_of(bdd)) and ex.realizable == bdd.realizable
    check_gr1_explicit(ex)


def _case_with_losing_states(goals: int):
    for seed in range(200):
        sc, *_ = random_case(seed)
        res = solve_gr1(_spec(sc))
        lose = res.spec.typed & ~res.winning
        if lose != res.spec.encoding.bdd.false and res.winning != res.spec.encoding.bdd.false \
                and len(res.spec.sys_goals) >= goals:
            return res
    raise AssertionError("no such case")


def test_a_larger_claimed_winning_set_is_refuted() -> None:
    res = _case_with_losing_states(1)
    bigger = replace(res, winning=res.spec.typed)
    with pytest.raises(VerificationError):
        check_gr1_symbolic(bigger)
    with pytest.raises(VerificationError):
        check_gr1_explicit(bigger)


def test_a_strategy_that_never_moves_on_is_refuted() -> None:
    """With two goals, a counter stuck at 0 misses goal 1 on some cycle."""
    from reachavoid import GridArena, Scenario

    sc = Scenario(arena=GridArena(3, 3), target="P22", attacker="P11", defender="P21", defender_moves="free",
                  guarantees=("[]<> (captured | defender = P21)", "[]<> (captured | defender = P23)"))
    res = solve_gr1(_spec(sc))
    assert res.realizable and res.strategy.goals == 2
    check_gr1_explicit(res)

    class Stuck(GR1Strategy):
        def step_many(self, a, d, a_new, goal, k=None):
            dn, _ = super().step_many(a, d, a_new, goal, k)
            return dn, np.zeros_like(dn)

    with pytest.raises(VerificationError):
        check_gr1_explicit(replace(res, strategy=Stuck(res.spec, res.strategy.sys_eff, res.strategy.it)))


def test_a_counterstrategy_that_claims_too_much_is_refuted() -> None:
    res = _case_with_losing_states(1)
    counter = GR1Counter(res.spec, counter_fixpoint(res.spec))
    smaller = replace(res, winning=res.spec.encoding.bdd.false)  # everything claimed losing
    with pytest.raises(VerificationError):
        check_counter_symbolic(smaller, counter)
    with pytest.raises(VerificationError):
        check_counter_explicit(smaller, counter)


def test_polygon_arena_and_onehot_encoding() -> None:
    """Formulas name polygon cells as well as grid cells; the one-hot encoding gives the same game."""
    from reachavoid import Arena, Scenario

    polys = {"A": [(0, 0), (1, 0), (1, 1), (0, 1)], "B": [(1, 0), (2, 0), (2, 1), (1, 1)],
             "C": [(0, 1), (1, 1), (1, 2), (0, 2)], "D": [(1, 1), (2, 1), (2, 2), (1, 2)]}
    sc = Scenario(arena=Arena.from_polygons(polys), target="D", attacker="A", defender="B", defender_moves="free",
                  guarantees=("[]<> (captured | defender in {B, C})",), assumptions=("[]<> attacker != C",))
    results = [solve_gr1(_spec(s), e) for s in (sc, sc.with_options(encoding="onehot"))
               for e in ("fixpoint", "explicit", "omega")]
    assert len({(r.realizable, r.winning_count()) for r in results}) == 1
    check_gr1_explicit(results[0])
