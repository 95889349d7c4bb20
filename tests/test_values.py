"""Guaranteed times of the grid game (reachavoid/values.py) against the oracle's own round counts.

The oracle (tests/oracle.py, written from docs/SEMANTICS.md alone) builds the game graph;
here its naive fixpoints are iterated one round at a time, and the round at which a state
joins the defender's attractor (reachability) or leaves the safe set (reach-avoid, the
attacker's time) is the exact value the tool must report.
"""

from __future__ import annotations

import math
import random

import oracle
import pytest
from scenarios import random_grid, some_slow

from reachavoid.synthesis import synthesize
from reachavoid.values import grid_values


def _cpre(graph, x: set, s) -> bool:
    kind = graph.kind[s]
    if kind == oracle._ATTACKER_STUCK:
        return True
    if kind == oracle._MOVE:
        return all(any(t == oracle.CAPTURED or t in x for t in succ) for succ in graph.branches[s])
    if kind == oracle._ABSORBING_ON_TARGET:
        return s in x
    return False


def _round_counts(graph, objective: str) -> dict:
    """state -> the round at which the winner's claim is settled (reach-avoid: the attacker's
    arrival; otherwise the defender's capture); states the other side wins are absent."""
    safe = {s for s in graph.states if s not in graph.on_target}
    if objective == "reach-avoid":
        times = {s: 0 for s in graph.states if s not in safe}
        z, j = set(safe), 0
        while True:
            j += 1
            new = {s for s in z if _cpre(graph, z, s)}
            times.update({s: j for s in z - new})
            if new == z:
                return times
            z = new
    y: set = set()
    times, j = {}, 0
    while True:
        j += 1
        new = {s for s in graph.states if (objective == "paper" or s in safe) and _cpre(graph, y, s)}
        times.update({s: j for s in new - y})
        if new == y:
            return times
        y = new


@pytest.mark.parametrize("seed", some_slow(range(24), 8))
@pytest.mark.parametrize("engine", ["fixpoint", "explicit"])
def test_grid_times_are_the_oracles_round_counts(seed: int, engine: str) -> None:
    sc, arena, onames = random_grid(random.Random(7000 + seed), max_side=4)
    res = synthesize(sc, engine=engine)
    val = grid_values(res)
    idx = [onames.index(n) for n in val.names]  # tool cell -> oracle cell
    opts = {k: getattr(sc, k) for k in ("neighbours", "stay", "game_stay", "capture", "objective", "defender_moves")}
    graph = oracle._build_graph(arena, onames.index(sc.target), **opts)
    times = _round_counts(graph, sc.objective)
    safety = sc.objective == "reach-avoid"
    n = len(val.names)
    for a in range(n):
        for d in range(n):
            who, t = val.at(a, d)
            if a == d:  # captured: the defender's, at once
                assert (who, t) == ("defender", math.inf if safety else 0.0)
                continue
            s = (idx[a], idx[d])
            if safety:
                want = ("attacker", float(times[s])) if s in times else ("defender", math.inf)
            else:
                want = ("defender", float(times[s])) if s in times else ("attacker", math.inf)
            assert (who, t) == want, (seed, engine, sc.objective, val.names[a], val.names[d])
