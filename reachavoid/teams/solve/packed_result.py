"""The outcome of the explicit joint engine: the same queries as :class:`reachavoid.teams.solve.defenders.TeamResult`.

The winning set, strategy layers, attacker rings and ring targets are
:class:`~reachavoid.teams.solve.rankset.RankSet` views of one level array
(:func:`reachavoid.teams.solve.packed.packed_fixpoint`), so the strategy and
counterstrategy of :mod:`reachavoid.teams.solve.defenders` answer from it unchanged, and
:func:`reachavoid.teams.check.rankcheck.check_team_ranks` checks the level array as
a rank certificate.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from reachavoid.grid.solve.explicit.bits import unpack
from reachavoid.teams.model.team import Team
from reachavoid.teams.solve.defenders import TeamCounter, TeamStrategy
from reachavoid.teams.solve.packed import PackedJoint, build_packed, packed_fixpoint
from reachavoid.teams.solve.rankset import RankSet

__all__ = ["PackedTeamResult", "solve_packed_team"]


@dataclass(frozen=True, eq=False)
class PackedTeamResult:
    """Outcome of the explicit joint engine (the attributes of :class:`~reachavoid.teams.solve.defenders.TeamResult`).

    ``level``: over joint positions, the first iterate holding each winning
    state (reachability) or the ring of each losing state (safety), the dtype's
    maximum for "never" (:func:`~reachavoid.teams.solve.packed.packed_fixpoint`).
    """

    game: PackedJoint
    realizable: bool
    winning: RankSet
    strategy: TeamStrategy
    counter: TeamCounter
    witness: dict[int, tuple[int, ...] | None]
    level: np.ndarray
    iterations: int
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def team(self) -> Team:
        return self.game.team

    @property
    def engine(self) -> str:
        return "explicit (joint, bit-packed)"

    def bdd_nodes(self) -> dict[str, int] | None:
        return None

    def typed(self) -> np.ndarray:
        """Boolean: the joint positions that are states (every robot on a cell)."""
        return unpack(self.game.typed, self.game.size)

    def winning_count(self) -> int:
        """Number of winning joint states (captured ones included)."""
        return self.winning.count(self.typed())

    def contains(self, a, D) -> np.ndarray:
        """Is each joint state winning for the defenders?"""
        return self.winning.contains(a, D)

    def states(self) -> int:
        return int(self.team.abstraction.partition.size) ** (self.team.k + 1)


def _witness(team: Team, g: PackedJoint, win: np.ndarray) -> dict[int, tuple[int, ...] | None]:
    """For each attacker start, the first joint defender start (in the product's order) that wins."""
    starts = [team.initial("defenders", i) for i in range(team.k)]
    out: dict[int, tuple[int, ...] | None] = {}
    for a0 in team.initial("attackers", 0).tolist():
        sub = win[(g.pos[a0],) + np.ix_(*(g.pos[s] for s in starts))]
        hit = np.argwhere(sub)
        out[a0] = None if hit.size == 0 else tuple(int(s[j]) for s, j in zip(starts, hit[0]))
    return out


def _sets(g: PackedJoint, level: np.ndarray, iterations: int) -> tuple[tuple, tuple, tuple]:
    """Strategy layers, attacker rings and ring targets as level ranges (those of the BDD engine)."""
    top = int(np.iinfo(level.dtype).max)

    def rs(lo: int, hi: int) -> RankSet:
        return RankSet(level, g.pos, lo, hi)

    if g.safety:  # levels: 0 off Safe, i for Z_{i-1} \ Z_i, top in W
        rings = tuple(rs(i, i) for i in range(iterations))
        targets = (rs(1, 0),) + tuple(rs(i, top) for i in range(1, iterations))
        return (rs(top, top),), rings, targets
    return tuple(rs(0, i) for i in range(iterations)), (rs(top, top),), (rs(0, top - 1),)


def solve_packed_team(team: Team, progress: Callable | None = None) -> PackedTeamResult:
    """Solve the joint game of a team (one attacker, free defenders, same-cell capture) on packed sets."""
    t0 = time.perf_counter()
    g = build_packed(team)
    t1 = time.perf_counter()
    _, level, iterations = packed_fixpoint(g, progress)
    layers, rings, targets = _sets(g, level, iterations)
    t2 = time.perf_counter()
    top = np.iinfo(level.dtype).max
    win = (level == top) if g.safety else (level != top)
    win &= unpack(g.typed, g.size)
    witness = _witness(team, g, win)
    return PackedTeamResult(
        game=g, realizable=all(w is not None for w in witness.values()), winning=layers[-1],
        strategy=TeamStrategy(g, layers), counter=TeamCounter(g, rings, targets), witness=witness,
        level=level, iterations=iterations,
        timings={"relations": t1 - t0, "solve": t2 - t1, "initial": time.perf_counter() - t2},
    )

