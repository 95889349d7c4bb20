"""The story of an unrealizable scenario: the nearest realizable reading and the counterstrategy
automaton, both against the explicit oracle (tests/oracle.py)."""

from __future__ import annotations

import itertools
import random

import pytest
from oracle import grid_arena, moves, solve
from scenarios import random_grid

from reachavoid import load_spec
from reachavoid.grid.control.counter_automaton import enumerate_counter_automaton
from reachavoid.grid.solve.nearest import nearest_readings
from reachavoid.grid.solve.synthesis import synthesize

KEYS = ("neighbours", "stay", "game_stay", "capture", "objective", "defender_moves")
VALUES = {"objective": ("reach-avoid", "paper", "capture"), "defender_moves": ("game", "free"),
          "stay": (True, False), "capture": ("same-cell", "swap")}
COST = {"objective": 0, "stay": 1, "capture": 2, "defender_moves": 3}  # docs: the tie order


def _oracle(sc, arena, names, **changes):
    opts = {k: getattr(sc, k) for k in KEYS} | changes
    if opts["stay"] is False:
        opts["game_stay"] = False
    idx = {n: k for k, n in enumerate(names)}
    return solve(arena, idx[sc.target], [idx[n] for n in sc.attacker], [idx[n] for n in sc.defender],
                 **opts)


def _expected(sc, arena, names):
    """Minimal change sets by brute force over all readings, nearest first (module docs)."""
    alts = {k: [v for v in vals if v != getattr(sc, k)] for k, vals in VALUES.items()}
    realizable = []
    for r in range(1, 5):
        for opts in itertools.combinations(VALUES, r):
            for vals in itertools.product(*(alts[k] for k in opts)):
                ch = dict(zip(opts, vals))
                if _oracle(sc, arena, names, **ch).realizable:
                    realizable.append(ch)
    minimal = [c for c in realizable
               if not any(o.items() < c.items() for o in realizable)]

    def key(c):
        return (len(c), sorted((COST[k] for k in c), reverse=True),
                [VALUES[k].index(v) for k, v in sorted(c.items(), key=lambda kv: COST[kv[0]])])

    return sorted(minimal, key=key)


def test_example1_nearest_is_reach_avoid_without_stay() -> None:
    sc = load_spec("specs/example1.py")
    arena, names = grid_arena(3, 3)
    near = nearest_readings(sc)
    expected = _expected(sc, arena, names)
    assert [r.options() for r in near.minimal] == expected
    assert near.nearest is not None and near.nearest.options() == {"objective": "reach-avoid", "stay": False}
    assert near.result is not None and near.result.realizable


@pytest.mark.parametrize("seed", range(4))
def test_random_nearest_against_oracle(seed: int) -> None:
    rng = random.Random(seed)
    while True:
        sc, arena, names = random_grid(rng, max_side=4)
        if not _oracle(sc, arena, names).realizable:
            break
    near = nearest_readings(sc)
    assert [r.options() for r in near.minimal] == _expected(sc, arena, names)


def test_counter_automaton_is_losing_and_complete() -> None:
    """Every state loses (oracle); every legal defender reply is an edge; the attacker's moves are legal."""
    sc = load_spec("specs/example1.py")
    arena, names = grid_arena(3, 3)
    orc = _oracle(sc, arena, names)
    idx = {n: k for k, n in enumerate(names)}
    auto = enumerate_counter_automaton(synthesize(sc))
    assert auto.states[auto.initial[0]][:2] == ("P11", "P31")
    t = idx[sc.target]
    for k, (a, d, won) in enumerate(auto.states):
        ai, di = idx[a], idx[d]
        assert (ai, di) not in orc.winning
        if won:
            continue
        an = idx[auto.moves[k]]
        assert an in (moves(arena, ai, stay=sc.stay) if ai != t else {ai})
        allowed = orc.security[(di, ai)] if sc.defender_moves == "game" and ai != t else \
            moves(arena, di, stay=sc.stay)
        replies = {idx[c] for s, c, _ in auto.edges if s == k}
        assert replies == set(allowed)
        for s, c, dst in auto.edges:
            if s == k:
                assert auto.states[dst][:2] == (names[an], c)
