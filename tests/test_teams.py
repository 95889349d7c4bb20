"""Several defenders against one attacker: the joint engine against tests/teams_oracle.py.

Every known answer comes from the explicit oracle (written from docs/SEMANTICS.md
alone) or, for one defender, from the package's single-defender engine, which
tests/test_synthesis.py checks against tests/oracle.py.
"""

from __future__ import annotations

import itertools
import random
from dataclasses import replace

import numpy as np
import pytest
from oracle import grid_arena
from teams_cases import random_team
from teams_oracle import TeamRules, solve_defenders

from reachavoid import GridArena, Scenario, load_spec
from reachavoid.common.errors import VerificationError
from reachavoid.grid.solve.synthesis import synthesize
from reachavoid.teams import synthesize_team
from reachavoid.teams.check.verify import check_symbolic, check_team
from reachavoid.teams.control.play import joint_play
from reachavoid.teams.solve.defenders import TeamStrategy


def _mask(res, n: int, k: int) -> np.ndarray:
    s = np.array(list(itertools.product(range(n), repeat=k + 1)))
    return res.contains(s[:, 0], s[:, 1:]).reshape((n,) * (k + 1))


def _realizable(w: np.ndarray, a0, d0s) -> bool:
    return all(any(w[(a, *ds)] for ds in itertools.product(*d0s)) for a in a0)


def _cases(seed: int, count: int):
    rng = random.Random(seed)
    for it in range(count):
        k = 3 if it % 3 == 0 else 2
        yield random_team(rng, k, 5 if k == 3 else 8)


@pytest.mark.parametrize("seed", range(4))
def test_joint_winning_sets_equal_the_oracle(seed: int) -> None:
    """30 random scenarios per seed (120 in all; 2 and 3 defenders, every option, obstacles)."""
    seen = set()
    for sc, arena, rules in _cases(seed, 30):
        k = len(sc.defenders)
        want = solve_defenders(arena, rules, k)
        res = synthesize_team(sc)
        got = _mask(res, arena.n, k)
        assert (got == want).all(), (sc, int(got.sum()), int(want.sum()))
        assert res.winning_count() == int(want.sum())
        idx = {name: i for i, name in enumerate(grid_arena(sc.arena.rows, sc.arena.cols, sc.arena.obstacles)[1])}
        a0 = [idx[x] for x in sc.attacker]
        d0 = [[idx[x] for x in ds] for ds in sc.defenders]
        assert res.realizable == _realizable(want, a0, d0)
        for a, w in res.witness.items():
            assert (w is not None) == any(want[(a, *ds)] for ds in itertools.product(*d0))
        seen.add((k, *(sc.semantics()[o] for o in ("objective", "capture", "defender_moves", "stay", "neighbours"))))
    assert len(seen) >= 12  # the seeds cover many option combinations


def test_both_cpre_forms_agree() -> None:
    rng = random.Random(11)
    done = 0
    while done < 15:
        sc, arena, rules = random_team(rng, 2, 8)
        if sc.defender_moves != "free" or sc.capture != "same-cell":
            continue
        a = synthesize_team(sc, form="relational")
        b = synthesize_team(sc, form="slots")
        assert (_mask(a, arena.n, 2) == _mask(b, arena.n, 2)).all()
        done += 1


def test_one_defender_equals_the_single_engine() -> None:
    rng = random.Random(5)
    for _ in range(12):
        sc, arena, _ = random_team(rng, 1, 12)
        single = synthesize(replace(sc, defenders=None, defender=sc.defenders[0]))
        team = synthesize_team(sc)
        assert (_mask(team, arena.n, 1) == single.winning_mask()).all()
        assert team.realizable == single.realizable


def test_checks_pass_and_catch_a_wrong_winning_set() -> None:
    caught = 0
    for sc, _arena, _rules in _cases(21, 12):
        res = synthesize_team(sc, engine="bdd")
        assert check_team(res).method == "explicit"
        check_symbolic(res)
        live = res.winning & ~res.game.captured
        if live == res.game.bdd.false:
            continue
        # drop one uncaptured winning state: the explicit check must refute the claim
        pick = next(res.game.enc.aut.pick_iter(live, care_vars=list(res.game.players)))
        one = res.game.bdd.true
        for p in res.game.players:
            one &= res.game.enc.cell(p, int(res.game.enc.cell_of_slot[pick[p]]))
        bad = replace(res, winning=res.winning & ~one, strategy=TeamStrategy(res.game, res.strategy.layers))
        with pytest.raises(VerificationError):
            check_team(bad)
        with pytest.raises(VerificationError):
            check_symbolic(replace(bad, iterates=(*res.iterates[:-1], bad.winning)))
        caught += 1
    assert caught >= 8


@pytest.mark.slow
def test_pincer_two_defenders_stop_what_neither_stops_alone() -> None:
    sc = load_spec("specs/pincer.py")
    arena, names = grid_arena(sc.arena.rows, sc.arena.cols)
    idx = {x: i for i, x in enumerate(names)}
    rules = TeamRules(target=idx[sc.target], neighbours=sc.neighbours, stay=sc.stay, capture=sc.capture,
                      objective=sc.objective, defender_moves=sc.defender_moves)
    a = idx[sc.attacker[0]]
    d1, d2 = (idx[ds[0]] for ds in sc.defenders)
    alone = solve_defenders(arena, rules, 1)
    together = solve_defenders(arena, rules, 2)
    assert not alone[a, d1] and not alone[a, d2] and together[a, d1, d2]
    res = synthesize_team(sc)
    assert res.realizable
    for ds in ((d1,), (d2,)):
        one = synthesize_team(sc.with_options(defenders=tuple(names[x] for x in ds)))
        assert not one.realizable
    play = joint_play(res)
    assert play.outcome == "captured"


@pytest.mark.slow
def test_no_pincers_under_reach_avoid_with_stay() -> None:
    """SEMANTICS.md, Teams: with stay and free moves, k defenders win iff one of them wins alone."""
    rng = random.Random(8)
    for _ in range(25):
        rows, cols = rng.randint(2, 4), rng.randint(2, 4)
        names = [f"P{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
        obstacles = [x for x in names if rng.random() < 0.2]
        arena, onames = grid_arena(rows, cols, obstacles)
        if arena.n < 2:
            continue
        rules = TeamRules(target=rng.randrange(arena.n), neighbours=rng.choice((4, 8)), stay=True,
                          capture=rng.choice(("same-cell", "swap")), objective="reach-avoid")
        w1 = solve_defenders(arena, rules, 1)
        w2 = solve_defenders(arena, rules, 2)
        assert (w2 == (w1[:, :, None] | w1[:, None, :])).all()


def test_three_defenders_on_a_grid_match_the_oracle() -> None:
    sc = Scenario(arena=GridArena(2, 3), target="P23", attacker="P11", defenders=("P13", "P21", "P22"),
                  objective="capture", defender_moves="game", capture="swap", stay=True, neighbours=8)
    arena, names = grid_arena(2, 3)
    rules = TeamRules(target=names.index("P23"), neighbours=8, stay=True, capture="swap",
                      objective="capture", defender_moves="game")
    res = synthesize_team(sc)
    assert (_mask(res, arena.n, 3) == solve_defenders(arena, rules, 3)).all()
    assert check_team(res).counter_checked


def test_non_grid_partitions_match_the_oracle() -> None:
    """Brick partitions (T-junctions, numbered cells instead of grid slots), two defenders."""
    from scenarios import random_bricks

    rng = random.Random(13)
    done = 0
    while done < 6:
        sc, arena, names = random_bricks(rng)
        if arena.n > 9:
            continue
        idx = {x: i for i, x in enumerate(names)}
        sc2 = replace(sc, defender=None, defenders=(sc.defender, tuple(rng.sample(names, 1))))
        rules = TeamRules(target=idx[sc.target], neighbours=sc.neighbours, stay=sc.stay, game_stay=sc.game_stay,
                          capture=sc.capture, objective=sc.objective, defender_moves=sc.defender_moves)
        res = synthesize_team(sc2)
        s = np.array(list(itertools.product(range(arena.n), repeat=3)))
        got = np.zeros((arena.n,) * 3, dtype=bool)
        order = [idx[x] for x in res.team.abstraction.partition.names]  # package index -> oracle index
        inside = res.contains(s[:, 0], s[:, 1:])
        for (a, d1, d2), w in zip(s, inside):
            got[order[a], order[d1], order[d2]] = w
        assert (got == solve_defenders(arena, rules, 2)).all(), sc2
        done += 1
