"""Joint discrete plays: the defenders' strategy against a greedy attacker, or the attacker's
counterstrategy against chasing defenders (each moves to an allowed cell nearest the attacker).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachavoid.teams.solve.defenders import Moves, TeamResult

__all__ = ["JointPlay", "joint_play", "graph_distance"]


@dataclass(frozen=True)
class JointPlay:
    """Cells per round: ``attacker[t]`` and ``defenders[t][i]``; ``outcome`` is how it ended."""

    attacker: tuple[int, ...]
    defenders: tuple[tuple[int, ...], ...]
    outcome: str  # 'captured', 'on target', 'rounds'
    policy: str  # who played what

    def named(self, names) -> list[list[str]]:
        return [[names[a], *(names[d] for d in ds)] for a, ds in zip(self.attacker, self.defenders)]


def graph_distance(moves: np.ndarray, source: int) -> np.ndarray:
    """Moves from every cell to ``source`` on the move graph (breadth first; a large value if unreachable)."""
    n = moves.shape[0]
    dist = np.full(n, n + 1, dtype=np.int64)
    dist[source] = 0
    frontier = np.array([source])
    step = 0
    while frontier.size:
        step += 1
        # predecessors of the frontier: cells with a move into it (the graph is symmetric)
        nxt = np.unique(moves[frontier].reshape(-1))
        nxt = nxt[(nxt >= 0)]
        nxt = nxt[dist[nxt] > step]
        dist[nxt] = step
        frontier = nxt
    return dist


def _greedy_attacker(mv: Moves, a: int, D) -> int:
    cand = mv.attacker(np.array([a]), np.array([D]))[0]
    cand = cand[cand >= 0]
    dist = graph_distance(mv.ab.moves, mv.t)
    return int(cand[np.argmin(dist[cand])])


def _evader(mv: Moves, a: int, D) -> int:
    """The attacker's move farthest from the nearest defender (ties: nearer the target)."""
    cand = mv.attacker(np.array([a]), np.array([D]))[0]
    cand = cand[cand >= 0]
    near = np.min([graph_distance(mv.ab.moves, int(d))[cand] for d in D], axis=0)
    to_t = graph_distance(mv.ab.moves, mv.t)[cand]
    return int(cand[np.lexsort((to_t, -near))[0]])


def _chasers(mv: Moves, a: int, D, an: int, k: int) -> tuple[int, ...] | None:
    dist = graph_distance(mv.ab.moves, an)
    out = []
    for i in range(k):
        cand = mv.defender(np.array([a]), np.array([D]), i)[0]
        cand = cand[cand >= 0]
        if cand.size == 0:
            return None
        out.append(int(cand[np.argmin(dist[cand])]))
    return tuple(out)


def joint_play(res: TeamResult, rounds: int = 30) -> JointPlay:
    """One play from a start of the scenario.

    If the defenders win, the attacker starting first in ``attackers[0]`` walks
    greedily toward the target and the defenders follow their strategy from the
    witness start. Otherwise the attacker plays its counterstrategy from a
    start no defender start wins, against chasing defenders.
    """
    mv = Moves(res.team)
    k = res.team.k
    evade = False
    if res.realizable:
        a = next(iter(res.witness))
        D = res.witness[a]
        evade = res.team.scenario.objective != "reach-avoid"
        policy = "defenders: synthesized strategy; attacker: " + (
            "evades the nearest defender" if evade else "greedy toward the target")
    else:
        a = next(x for x, w in res.witness.items() if w is None)
        D = tuple(int(res.team.initial("defenders", i)[0]) for i in range(k))
        policy = "attacker: counterstrategy; defenders: chase the attacker"
    assert D is not None
    att, dfd = [a], [tuple(D)]
    outcome = "rounds"
    for _ in range(rounds):
        if mv.captured(np.array([a]), np.array([D]))[0]:
            outcome = "captured"
            break
        if a == mv.t and not mv.paper:
            outcome = "on target"
            break
        if not res.realizable:
            an = res.counter.next(a, D)
        else:
            an = _evader(mv, a, D) if evade else _greedy_attacker(mv, a, D)
        Dn = res.strategy.next(a, D, an) if res.realizable else _chasers(mv, a, D, an, k)
        if Dn is None:
            outcome = "defenders stuck"
            break
        if mv.swapped(np.array([a]), np.array([D]), np.array([an]), np.array([Dn]))[0]:
            att.append(an)
            dfd.append(Dn)
            outcome = "captured"
            break
        a, D = an, Dn
        att.append(a)
        dfd.append(tuple(D))
    else:
        if mv.captured(np.array([a]), np.array([D]))[0]:
            outcome = "captured"
    return JointPlay(tuple(att), tuple(dfd), outcome, policy)
