"""Several attackers against several defenders: the exact value by value iteration.

Semantics (docs/SEMANTICS.md, "Several attackers"): every attacker is a cell,
``OUT`` (captured) or ``SCORED``; active attackers move first, all at once, then
the defenders move knowing those moves; an attacker is captured when a
defender ends the round in its cell (or swaps with it, ``capture="swap"``), and
an uncaptured attacker that ends a round on the target scores. The defenders
minimise the number of attackers that score.

The value is the least fixpoint of ``V_{n+1}(s) = max_{a'} min_{d'} V_n(next(s, a', d'))``
from ``V_0(s) = number scored in s``: an integer array over all states. For
same-cell capture the operator is applied one robot at a time (a min over each
defender's moves, then a max over each attacker's moves), because the next
state then depends on the cells after the move only. Swap capture also depends
on the cells before it, so it takes the slower product over joint moves.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from reachavoid.common.errors import SizeLimitError, SpecError
from reachavoid.teams.model.team import Team

__all__ = ["AttackersValue", "solve_attackers", "validate_attackers", "EXACT_LIMIT", "resolve"]

#: Largest joint state space the exact solver builds.
EXACT_LIMIT = 30_000_000
#: Largest (states x joint attacker moves x joint defender moves) for swap capture.
SWAP_LIMIT = 20_000_000


def validate_attackers(team: Team) -> None:
    """The options the game of several attackers is defined for (SpecError otherwise)."""
    sc = team.scenario
    if sc.objective != "reach-avoid":
        raise SpecError(f"{sc.objective!r}: several attackers are scored under 'reach-avoid' only "
                        "(an attacker on the target uncaptured scores)", field="objective")
    if sc.defender_moves != "free":
        raise SpecError("'game': the matrix games pair one defender with one attacker; several "
                        "attackers need defender_moves='free'", field="defender_moves")
    ab = team.abstraction
    if not sc.stay and ((ab.moves >= 0).sum(axis=1) == 0).any():
        isolated = ab.partition.names[int(np.argmin((ab.moves >= 0).sum(axis=1)))]
        raise SpecError(f"cell {isolated} has no neighbour; with several attackers and stay=False "
                        "every cell needs one (or use stay=True)", field="stay")


def _filled(moves: np.ndarray) -> np.ndarray:
    """Move table with padding replaced by the first move (a duplicate leaves min and max unchanged)."""
    return np.where(moves >= 0, moves, moves[:, :1]).astype(np.int64)


def resolve(n: int, t: int, a_new: np.ndarray, d_new: np.ndarray, a_old=None, d_old=None) -> np.ndarray:
    """Statuses after a round: ``OUT = n`` if captured, ``SCORED = n + 1`` on the target, else the cell.

    ``a_new`` is ``(M, m)`` (statuses >= n stay), ``d_new`` ``(M, k)``; pass the
    cells before the move for swap capture.
    """
    active = a_new < n
    caught = (a_new[:, :, None] == d_new[:, None, :]).any(axis=2)
    if a_old is not None:
        caught |= ((a_new[:, :, None] == d_old[:, None, :]) & (d_new[:, None, :] == a_old[:, :, None])).any(axis=2)
    out = np.where(active & caught, n, a_new)
    return np.where(active & ~caught & (a_new == t), n + 1, out)


@dataclass(frozen=True, eq=False)
class AttackersValue:
    """The exact value of the game of ``m`` attackers against ``k`` defenders.

    Attributes
    ----------
    value
        ``value[s1, ..., sm, d1, ..., dk]``: the number of attackers that score
        under optimal play from that (resolved) state.
    start_value
        The scenario's value: the worst attacker start, the best defender start.
    starts
        The start (attacker cells, defender cells) achieving it.
    """

    team: Team
    value: np.ndarray
    start_value: int
    starts: tuple[tuple[int, ...], tuple[int, ...]]
    iterations: int
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.team.abstraction.partition.size

    def index(self, a: np.ndarray, d: np.ndarray) -> np.ndarray:
        return np.ravel_multi_index(tuple(a.T) + tuple(d.T), self.value.shape)

    def start_state(self, a0, d0) -> tuple[np.ndarray, np.ndarray]:
        """The resolved state at the start: attackers on a defender are out, on the target scored."""
        a0, d0 = np.atleast_2d(a0), np.atleast_2d(d0)
        swap = self.team.scenario.capture == "swap"
        return resolve(self.n, self.team.abstraction.target, a0, d0, a0 if swap else None,
                       d0 if swap else None), d0

    def reply(self, a, d, a_new) -> tuple[int, ...]:
        """The defenders' optimal joint reply: the legal d' minimising the value of the next state."""
        ab = self.team.abstraction
        a, d, a_new = (np.asarray(x, dtype=np.int64) for x in (a, d, a_new))
        cands = [ab.moves[x][ab.moves[x] >= 0] for x in d]
        combos = np.array(list(itertools.product(*cands)), dtype=np.int64)
        swap = self.team.scenario.capture == "swap"
        rep = np.repeat(a_new[None], len(combos), axis=0)
        nxt = resolve(self.n, ab.target, rep, combos, np.repeat(a[None], len(combos), 0) if swap else None,
                      np.repeat(d[None], len(combos), 0) if swap else None)
        vals = self.value.reshape(-1)[self.index(nxt, combos)]
        return tuple(int(x) for x in combos[int(np.argmin(vals))])


def _bellman_sequential(v: np.ndarray, res_idx: np.ndarray, att_moves: np.ndarray,
                        def_moves: np.ndarray, m: int, k: int) -> np.ndarray:
    """``max_{a'} min_{d'} V(resolve(a', d'))`` one robot at a time (same-cell capture)."""
    r = v.reshape(-1)[res_idx]
    for j in range(k):
        ax = m + j
        r = np.take(r, def_moves, axis=ax).min(axis=ax + 1)
    for i in range(m):
        r = np.take(r, att_moves, axis=i).max(axis=i + 1)
    return r


def _bellman_joint(v: np.ndarray, team: Team, m: int, k: int) -> np.ndarray:
    """The same operator over joint moves (any capture rule), vectorised over states."""
    ab = team.abstraction
    n = ab.partition.size
    idx = np.indices(v.shape).reshape(m + k, -1).T
    a, d = idx[:, :m], idx[:, m:]
    am = np.concatenate([_filled(ab.moves), np.repeat(np.array([[n], [n + 1]]), ab.moves.shape[1], 1)])
    dm = _filled(ab.moves)
    best = np.full(len(idx), -1, dtype=v.dtype)
    flat = v.reshape(-1)
    for ca in itertools.product(range(am.shape[1]), repeat=m):
        a_new = np.stack([am[a[:, i], ca[i]] for i in range(m)], axis=1)
        worst = np.full(len(idx), np.iinfo(v.dtype).max, dtype=v.dtype)
        for cd in itertools.product(range(dm.shape[1]), repeat=k):
            d_new = np.stack([dm[d[:, j], cd[j]] for j in range(k)], axis=1)
            nxt = resolve(n, ab.target, a_new, d_new, a, d)
            worst = np.minimum(worst, flat[np.ravel_multi_index(tuple(nxt.T) + tuple(d_new.T), v.shape)])
        best = np.maximum(best, worst)
    return best.reshape(v.shape)


def _resolved_index(shape: tuple[int, ...], n: int, t: int, m: int) -> np.ndarray:
    idx = np.indices(shape).reshape(len(shape), -1).T
    st = resolve(n, t, idx[:, :m], idx[:, m:])
    return np.ravel_multi_index(tuple(st.T) + tuple(idx[:, m:].T), shape).reshape(shape)


def solve_attackers(team: Team) -> AttackersValue:
    """The exact value (and the data for the defenders' optimal strategy) of a team scenario."""
    validate_attackers(team)
    t0 = time.perf_counter()
    ab = team.abstraction
    n, m, k = ab.partition.size, team.m, team.k
    shape = (n + 2,) * m + (n,) * k
    size = int(np.prod(shape, dtype=np.float64))
    if size > EXACT_LIMIT:
        raise SizeLimitError(f"{size} joint states: the exact value is computed up to {EXACT_LIMIT}; "
                             "use the assignment bound (reachavoid.teams.solve.assignment)")
    swap = team.scenario.capture == "swap"
    per_move = ab.moves.shape[1] ** (m + k)
    if swap and size * per_move > SWAP_LIMIT:
        raise SizeLimitError(f"swap capture: {size} states x {per_move} joint moves exceeds {SWAP_LIMIT}")
    idx = np.indices(shape, dtype=np.int64)
    v = sum((idx[i] == n + 1).astype(np.int8) for i in range(m))
    v = np.asarray(v, dtype=np.int8)
    del idx
    res_idx = None if swap else _resolved_index(shape, n, ab.target, m)
    att_moves = np.concatenate([_filled(ab.moves), np.repeat(np.array([[n], [n + 1]]), ab.moves.shape[1], 1)])
    iters = 0
    while True:
        iters += 1
        if res_idx is not None:
            nv = _bellman_sequential(v, res_idx, att_moves, _filled(ab.moves), m, k)
        else:
            nv = _bellman_joint(v, team, m, k)
        nv = np.maximum(nv, v)  # V_n is non-decreasing; this only restates it
        if (nv == v).all():
            break
        v = nv
    out = AttackersValue(team, v, 0, ((), ()), iters)
    best, starts = _start_value(out)
    return AttackersValue(team, v, best, starts, iters, {"solve": time.perf_counter() - t0})


def _start_value(sol: AttackersValue) -> tuple[int, tuple[tuple[int, ...], tuple[int, ...]]]:
    """``max over attacker starts, min over defender starts`` of the value of the resolved start."""
    team = sol.team
    a_sets = [team.initial("attackers", i).tolist() for i in range(team.m)]
    d_sets = [team.initial("defenders", j).tolist() for j in range(team.k)]
    worst = -1
    arg: tuple[tuple[int, ...], tuple[int, ...]] = ((), ())
    for a0 in itertools.product(*a_sets):
        d_all = np.array(list(itertools.product(*d_sets)), dtype=np.int64)
        a_all = np.repeat(np.array([a0]), len(d_all), axis=0)
        st, d0 = sol.start_state(a_all, d_all)
        vals = sol.value.reshape(-1)[sol.index(st, d0)]
        j = int(np.argmin(vals))
        if int(vals[j]) > worst:
            worst, arg = int(vals[j]), (tuple(a0), tuple(int(x) for x in d_all[j]))
    return worst, arg
