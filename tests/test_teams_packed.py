"""The explicit (bit-packed) joint engine and its rank check, against tests/teams_oracle.py and the BDD engine.

Known answers come from the explicit oracle (written from docs/SEMANTICS.md
alone); the BDD engine gives the iterate counts to compare. The rank check is
fed the engine's certificates (it must accept them) and tampered ones (it must
refute each).
"""

from __future__ import annotations

import itertools
import random
from dataclasses import replace

import numpy as np
import pytest
from teams_cases import random_team
from teams_oracle import TeamRules, solve_defenders

from reachavoid.common.errors import VerificationError
from reachavoid.teams import synthesize_team
from reachavoid.teams.check.rankcheck import check_team_ranks
from reachavoid.teams.check.verify import check_team
from reachavoid.teams.solve.engine import team_engine


def _mask(res, n: int, k: int) -> np.ndarray:
    s = np.array(list(itertools.product(range(n), repeat=k + 1)))
    return res.contains(s[:, 0], s[:, 1:]).reshape((n,) * (k + 1))


def _free_cases(seed: int, count: int):
    rng = random.Random(seed)
    done = 0
    while done < count:
        k = 3 if done % 3 == 0 else 2
        sc, arena, rules = random_team(rng, k, 5 if k == 3 else 8)
        if sc.defender_moves == "free" and sc.capture == "same-cell":
            done += 1
            yield sc, arena, rules


@pytest.mark.parametrize("seed", range(2))
def test_explicit_engine_equals_the_oracle_and_the_bdd_engine(seed: int) -> None:
    """20 random free-defender scenarios per seed (obstacles, every objective, 2 and 3 defenders)."""
    seen = set()
    for sc, arena, rules in _free_cases(seed, 20):
        k = len(sc.defenders)
        want = solve_defenders(arena, rules, k)
        e = synthesize_team(sc, engine="explicit")
        b = synthesize_team(sc, engine="bdd")
        assert e.engine.startswith("explicit") and team_engine(e.team) == "explicit"
        assert (_mask(e, arena.n, k) == want).all(), sc
        assert e.winning_count() == b.winning_count() == int(want.sum())
        assert (e.iterations, e.realizable) == (b.iterations, b.realizable)
        assert check_team(e).method == "explicit"  # the strategy and counterstrategy, move by move
        assert check_team_ranks(e).method == "rank"
        seen.add((k, sc.objective, sc.stay, sc.neighbours))
    assert len(seen) >= 6


def test_explicit_engine_on_non_grid_partitions() -> None:
    """Brick partitions: moves are gathers, not shifts."""
    from scenarios import random_bricks

    rng = random.Random(17)
    done = 0
    while done < 6:
        sc, arena, names = random_bricks(rng)
        if arena.n > 9:
            continue
        sc2 = replace(sc, defender=None, defenders=(sc.defender, tuple(rng.sample(names, 1))),
                      defender_moves="free", capture="same-cell")
        idx = {x: i for i, x in enumerate(names)}
        rules = TeamRules(target=idx[sc.target], neighbours=sc.neighbours, stay=sc.stay, capture="same-cell",
                          objective=sc.objective, defender_moves="free")
        res = synthesize_team(sc2, engine="explicit")
        order = [idx[x] for x in res.team.abstraction.partition.names]
        got = _mask(res, arena.n, 2)[np.ix_(np.argsort(order), np.argsort(order), np.argsort(order))]
        assert (got == solve_defenders(arena, rules, 2)).all(), sc2
        check_team_ranks(res)
        done += 1


def _tampered(res):
    """Certificates one wrong entry away from the engine's (each must be refuted)."""
    level, top = res.level, int(np.iinfo(res.level.dtype).max)
    pos = res.game.pos
    cells = res.team.abstraction.partition.size
    for s in itertools.product(range(cells), repeat=res.team.k + 1):
        p = tuple(int(pos[x]) for x in s)
        captured = any(x == s[0] for x in s[1:])
        if level[p] == top or (level[p] == 0 and captured):
            continue
        for value in (top, 0) if level[p] > 1 or captured else (top,):
            bad = level.copy()
            bad[p] = value
            yield replace(res, level=bad)
        return


def test_rank_check_refutes_tampered_certificates() -> None:
    refuted = 0
    for sc, _arena, _rules in _free_cases(5, 12):
        res = synthesize_team(sc, engine="explicit")
        for bad in _tampered(res):
            with pytest.raises(VerificationError):
                check_team_ranks(bad)
            refuted += 1
        if res.witness:
            a0 = next(iter(res.witness))
            flipped = {**res.witness, a0: None if res.witness[a0] is not None else (0,) * res.team.k}
            with pytest.raises(VerificationError):
                check_team_ranks(replace(res, witness=flipped))
    assert refuted >= 10


def test_the_bdd_engine_is_used_where_the_explicit_one_does_not_apply() -> None:
    rng = random.Random(3)
    kinds = set()
    for _ in range(30):
        sc, _arena, _rules = random_team(rng, 2, 6)
        res = synthesize_team(sc)
        free = sc.defender_moves == "free" and sc.capture == "same-cell"
        assert res.engine.startswith("explicit") == free
        kinds.add(free)
    assert kinds == {True, False}


def test_the_explicit_engine_refuses_what_it_does_not_solve() -> None:
    from reachavoid import GridArena, Scenario

    sc = Scenario(arena=GridArena(3, 3), target="P33", attacker="P11", defenders=("P31", "P13"),
                  defender_moves="free", capture="swap")
    with pytest.raises(ValueError, match="same-cell"):
        synthesize_team(sc, engine="explicit")
    with pytest.raises(ValueError, match="CPre form"):
        synthesize_team(sc.with_options(capture="same-cell"), form="slots", engine="explicit")
    assert synthesize_team(sc).engine.startswith("fixpoint")
