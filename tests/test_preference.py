"""Purposeful safe moves: the strategy's answer stays winning (oracle) and closes in on the attacker."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from oracle import moves, solve
from scenarios import random_grid

from reachavoid import GridArena, Scenario
from reachavoid.grid.solve.synthesis import synthesize

KEYS = ("neighbours", "stay", "game_stay", "capture", "objective", "defender_moves")


@pytest.mark.parametrize("seed", range(10))
def test_answers_are_winning_and_closest(seed: int) -> None:
    """Every answer is a winning move (oracle); under reach-avoid (any winning move is allowed
    by the strategy) it is one of the winning moves closest to the attacker's new cell."""
    rng = random.Random(500 + seed)
    sc, arena, names = random_grid(rng, max_side=5)
    if seed % 2 == 0:
        sc = sc.with_options(objective="reach-avoid")
    idx = {n: k for k, n in enumerate(names)}
    orc = solve(arena, idx[sc.target], [idx[n] for n in sc.attacker], [idx[n] for n in sc.defender],
                **{k: getattr(sc, k) for k in KEYS})
    res = synthesize(sc)
    part = res.spec.abstraction.partition
    to_mine = [part.cell(n) for n in names]
    t = idx[sc.target]
    swap = sc.capture == "swap"
    queries = []
    for a, d in sorted(orc.winning):
        if a == d or (a == t and sc.objective != "paper"):
            continue
        choices = [a] if a == t else sorted(moves(arena, a, neighbours=sc.neighbours, stay=sc.stay))
        queries += [(a, d, an) for an in choices]
    if not queries:
        return
    q = np.array([[to_mine[x] for x in row] for row in queries])
    answers = res.strategy.next_many(q[:, 0], q[:, 1], q[:, 2])
    for (a, d, an), got in zip(queries, answers):
        if sc.defender_moves == "free" or a == t:
            allowed = moves(arena, d, neighbours=sc.neighbours, stay=sc.stay)
        else:
            allowed = orc.security[(d, a)]
        assert got >= 0, (names[a], names[d], names[an])
        dn = names.index(part.names[got])

        def wins(x: int, a: int = a, d: int = d, an: int = an) -> bool:
            return an == x or (swap and an == d and x == a) or (an, x) in orc.winning

        assert dn in allowed and wins(dn), (names[a], names[d], names[an], names[dn])
        if sc.objective == "reach-avoid":
            best = min(math.dist(arena.centres[x], arena.centres[an]) for x in allowed if wins(x))
            assert math.dist(arena.centres[dn], arena.centres[an]) <= best + 1e-9

def _straight_play(res, a: int, d: int, rounds: int = 40) -> list[tuple[int, int]]:
    ab = res.spec.abstraction
    t = ab.target
    dist = {t: 0}
    frontier = [t]
    while frontier:  # BFS distances to the target (the attacker's shortest path)
        nxt = []
        for c in frontier:
            for nb in ab.moves[c]:
                if nb >= 0 and int(nb) not in dist:
                    dist[int(nb)] = dist[c] + 1
                    nxt.append(int(nb))
        frontier = nxt
    play = [(a, d)]
    for _ in range(rounds):
        if a == d or a == t:
            break
        an = min((int(c) for c in ab.moves[a] if c >= 0), key=lambda c: dist.get(c, 10**9))
        d = res.strategy.next(a, d, an)
        a = an
        play.append((a, d))
    return play


def test_no_shuttling_on_12x12() -> None:
    """The 12x12 defender used to shuttle P1_12 <-> P1_11 for 6 rounds; now it captures."""
    sc = Scenario(arena=GridArena(12, 12), target="P2_12", attacker="P1_1", defender="P3_11",
                  objective="reach-avoid", defender_moves="free")
    res = synthesize(sc)
    names = res.spec.abstraction.partition.names
    a0 = names.index("P1_1")
    play = _straight_play(res, a0, res.witness[a0])
    ds = [d for _, d in play]
    back_and_forth = [i for i in range(len(ds) - 2) if ds[i] == ds[i + 2] != ds[i + 1]]
    assert not back_and_forth, [names[d] for d in ds]
    assert play[-1][0] == play[-1][1], "the defender captures the attacker"
    assert bool(np.all(res.contains(np.array([a for a, _ in play]), np.array([d for _, d in play]))))
