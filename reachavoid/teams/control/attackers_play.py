"""Several attackers in play: a joint play from given starts under a reply and an attacker policy."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachavoid.teams.control.play import graph_distance
from reachavoid.teams.model.team import Team
from reachavoid.teams.solve.attackers import (
    resolve,
)


@dataclass(frozen=True)
class MultiPlay:
    """Per round: attacker statuses (cell, or -1 once out) and defender cells; the final tally."""

    attackers: np.ndarray  # (T, m), -1 once out
    defenders: np.ndarray  # (T, k)
    scored: int
    captured: int
    policy: str


def multi_play(team: Team, starts: tuple[tuple[int, ...], tuple[int, ...]], reply, policy: str,
               rounds: int = 40) -> MultiPlay:
    """Attackers walk greedily toward the target; ``reply(a, d, a_new)`` gives the defenders' moves."""
    ab = team.abstraction
    n, t = ab.partition.size, ab.target
    swap = team.scenario.capture == "swap"
    dist = graph_distance(ab.moves, t)
    a0, d0 = (np.array(x, dtype=np.int64) for x in starts)
    a = resolve(n, t, a0[None], d0[None], a0[None] if swap else None, d0[None] if swap else None)[0]
    d = d0.copy()
    hist_a, hist_d = [np.where(a < n, a, -1)], [d.copy()]
    for _ in range(rounds):
        if (a >= n).all():
            break
        a_new = a.copy()
        for i in np.nonzero(a < n)[0]:
            cand = ab.moves[a[i]][ab.moves[a[i]] >= 0]
            a_new[i] = cand[np.argmin(dist[cand])]
        d_new = np.array(reply(a, d, a_new), dtype=np.int64)
        was = a < n  # drawn in the cell where it was captured or scored, then -1
        a = resolve(n, t, a_new[None], d_new[None], a[None] if swap else None, d[None] if swap else None)[0]
        d = d_new
        hist_a.append(np.where(was, a_new, -1))
        hist_d.append(d.copy())
    return MultiPlay(np.array(hist_a), np.array(hist_d), int((a == n + 1).sum()), int((a == n).sum()), policy)
