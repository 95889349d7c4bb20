"""The assignment bound for many attackers: 1v1 and 2v1 outcome tables, combined by a matching.

Every table comes from the joint symbolic engine (:func:`reachavoid.teams.solve.engine.solve_team`)
under ``reach-avoid``: one 1v1 solve gives the outcome of every (attacker, defender)
pair of starts, one 2v1 solve every (attacker, pair of defenders). Units are single
defenders that beat an attacker 1v1 and pairs that beat it together (pincers).
A maximum set of disjoint units, each assigned to a different attacker, is found
by a maximum bipartite matching (networkx, Hopcroft-Karp) on single units and by
a 0-1 program (scipy's ``milp``) once pairs are allowed.

Guarantee (docs/SEMANTICS.md, "Several attackers"): if every unit plays its
winning strategy against its own attacker only, no assigned attacker ever
scores, whatever the other robots do. So at most ``m - covered`` attackers score:
``bound >= exact value``.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from reachavoid.common.errors import SpecError
from reachavoid.teams.model.team import Team
from reachavoid.teams.solve.attackers import validate_attackers
from reachavoid.teams.solve.defenders import TeamResult
from reachavoid.teams.solve.engine import solve_team

__all__ = ["Assignment", "assign", "unit_team"]


@dataclass(frozen=True, eq=False)
class Assignment:
    """Outcome tables, the chosen units and the bound.

    Attributes
    ----------
    beats
        ``beats[i, j]``: defender j alone stops attacker i from the starts.
    pincers
        ``(j1, j2, i)``: defenders j1 < j2 together stop attacker i though neither does alone.
    units
        The assignment: ``(defenders, attacker)`` pairs, disjoint defenders, distinct attackers.
    bound
        At most this many attackers score (``m - len(units)``).
    bound_1v1
        The same bound from single units only (the classic matching).
    """

    team: Team
    starts_a: tuple[int, ...]
    starts_d: tuple[int, ...]
    beats: np.ndarray
    pincers: tuple[tuple[int, int, int], ...]
    units: tuple[tuple[tuple[int, ...], int], ...]
    bound: int
    bound_1v1: int
    solo: TeamResult
    pair: TeamResult | None
    timings: dict[str, float] = field(default_factory=dict)

    def reply(self, a, d, a_new) -> tuple[int, ...]:
        """Every defender's move: units follow their strategy against their attacker, the rest stay put
        (or take their first move when staying is not allowed)."""
        ab = self.team.abstraction
        n = ab.partition.size
        out = [int(ab.moves[x][0]) if not self.team.scenario.stay else int(x) for x in d]
        for dfd, i in self.units:
            if a[i] >= n:  # that attacker is out: nothing to guard
                continue
            strat = (self.solo if len(dfd) == 1 else self.pair).strategy  # type: ignore[union-attr]
            move = strat.next(int(a[i]), tuple(int(d[j]) for j in dfd), int(a_new[i]))
            for j, x in zip(dfd, move):
                out[j] = x
        return tuple(out)


def unit_team(team: Team, k: int) -> Team:
    """The k-defender, one-attacker team on the same arena and options, under reach-avoid."""
    base = team.base.with_options(objective="reach-avoid")
    return Team(base, attackers=(team.attackers[0],), defenders=(team.defenders[0],) * k)


def _single_starts(team: Team) -> tuple[tuple[int, ...], tuple[int, ...]]:
    for who in ("attackers", "defenders"):
        for i, cells in enumerate(getattr(team, who)):
            if len(cells) != 1:
                raise SpecError("the assignment bound needs one start cell per robot", field=f"{who}[{i}]")
    a = tuple(int(team.initial("attackers", i)[0]) for i in range(team.m))
    d = tuple(int(team.initial("defenders", j)[0]) for j in range(team.k))
    return a, d


def _match(m: int, k: int, beats: np.ndarray, pincers) -> tuple[tuple[tuple[int, ...], int], ...]:
    """A maximum set of disjoint units, each on a distinct attacker."""
    if not pincers:
        import networkx as nx

        g = nx.Graph()
        g.add_nodes_from((("a", i) for i in range(m)), bipartite=0)
        g.add_nodes_from((("d", j) for j in range(k)), bipartite=1)
        g.add_edges_from((("a", i), ("d", j)) for i, j in zip(*np.nonzero(beats)))
        mate = nx.bipartite.hopcroft_karp_matching(g, top_nodes=[("a", i) for i in range(m)])
        return tuple(sorted(((int(mate[("a", i)][1]),), i) for i in range(m) if ("a", i) in mate))
    from scipy.optimize import Bounds, LinearConstraint, milp

    units = [((int(j),), int(i)) for i, j in zip(*np.nonzero(beats))] + [((j1, j2), i) for j1, j2, i in pincers]
    rows = np.zeros((m + k, len(units)))
    for u, (dfd, i) in enumerate(units):
        rows[i, u] = 1
        for j in dfd:
            rows[m + j, u] = 1
    res = milp(-np.ones(len(units)), constraints=LinearConstraint(rows, 0, 1),
               integrality=np.ones(len(units)), bounds=Bounds(0, 1))
    if not res.success:
        raise RuntimeError(f"the assignment program failed: {res.message}")
    return tuple(sorted(units[u] for u in np.nonzero(res.x > 0.5)[0]))


def assign(team: Team, pincers: bool = True) -> Assignment:
    """Tables from one 1v1 and (with ``pincers``) one 2v1 symbolic solve, then the matching."""
    validate_attackers(team)
    sa, sd = _single_starts(team)
    times: dict[str, float] = {}
    t = time.perf_counter()
    solo = solve_team(unit_team(team, 1))
    times["solve_1v1"] = time.perf_counter() - t
    m, k = team.m, team.k
    a = np.repeat(np.array(sa), k)
    d = np.tile(np.array(sd), m)[:, None]
    beats = solo.contains(a, d).reshape(m, k)
    pair = None
    found: list[tuple[int, int, int]] = []
    if pincers and k >= 2:
        t = time.perf_counter()
        pair = solve_team(unit_team(team, 2))
        times["solve_2v1"] = time.perf_counter() - t
        combos = [(j1, j2) for j1, j2 in itertools.combinations(range(k), 2)]
        aa = np.repeat(np.array(sa), len(combos))
        dd = np.tile(np.array([[sd[j1], sd[j2]] for j1, j2 in combos]), (m, 1))
        both = pair.contains(aa, dd).reshape(m, len(combos))
        for i in range(m):
            for c, (j1, j2) in enumerate(combos):
                if both[i, c] and not (beats[i, j1] or beats[i, j2]):
                    found.append((int(j1), int(j2), int(i)))
    t = time.perf_counter()
    units = _match(m, k, beats, found)
    single = units if not found else _match(m, k, beats, [])
    times["matching"] = time.perf_counter() - t
    return Assignment(team, sa, sd, beats, tuple(found), units, m - len(units), m - len(single), solo, pair, times)
