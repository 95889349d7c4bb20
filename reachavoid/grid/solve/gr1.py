"""The general GR(1) engine over BDDs: several defender goals and attacker liveness assumptions.

The three nested fixpoints of Bloem et al. (2012), "Synthesis of Reactive(1)
designs", sec. 3, with the Mealy predecessor of :mod:`reachavoid.grid.solve.synthesis`
(``CPre(X) = \\A a'. EnvTrans => \\E d'. SysTrans /\\ Safe' /\\ X'``, the attacker's
assumptions and the defender's guarantees of the scenario conjoined to the two
relations by :mod:`reachavoid.grid.solve.spec`)::

    Z = nu Z. /\\_j mu Y. \\/_i nu X. (J^s_j /\\ CPre(Z)) \\/ CPre(Y) \\/ (~J^e_i /\\ CPre(X))

over the typed states, the ``J^s_j`` the defender's goals
(:attr:`reachavoid.grid.solve.spec.GR1Spec.sys_goals`) and the ``J^e_i`` the attacker's
liveness assumptions (none: ``~J^e = FALSE`` and the inner fixpoint is its
``unless`` term). The outer iteration updates ``Z`` goal by goal (as omega's
``solve_streett_game`` does); the iterates of the last pass, which leaves ``Z``
unchanged, are kept: ``Y^j_r`` and ``X^j_{r,i}``, and they give the strategy of
sec. 5 with a goal counter as memory (:class:`GR1Strategy`).

Without the scenario's own safety formulas the predecessor is the dedicated
engine's (:meth:`reachavoid.grid.solve.synthesis._Game.cpre`, per move slot); with them
it is the relational one through the conjoined relations.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reachavoid.common.bddops import evaluate, gc_paused
from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["Iterates", "GR1Strategy", "GR1Result", "fixpoint", "nested", "cpre_of", "initial_verdict"]

Progress = Callable[[str, int, int, float], None]


@dataclass(frozen=True, eq=False)
class Iterates:
    """The fixpoint ``z`` and, for every goal j of the last pass, ``starts[j] = J^s_j /\\ CPre(z)``,
    ``ys[j] = (Y_1, ..., Y_m)`` (nested) and ``xs[j][r][i]`` (``X`` of ``Y_{r+1}`` for assumption i)."""

    z: Any
    starts: tuple
    ys: tuple
    xs: tuple
    iterations: int


def cpre_of(spec: GR1Spec) -> Callable[[Any], Any]:
    """The Mealy controllable predecessor of ``spec`` (see the module docstring)."""
    from reachavoid.grid.solve.game import BddGame

    game = BddGame.of(spec)
    f = spec.formulas
    own_safety = f is not None and (f.env_safe != spec.encoding.bdd.true or f.sys_safe != spec.encoding.bdd.true)
    return game.cpre_relational if own_safety else game.cpre


def _trap(unless: Any, hold: Any, alg: _Algebra, count: list) -> Any:
    """``nu X. unless \\/ (hold /\\ CPre(X))`` (``unless`` itself when ``hold`` is empty)."""
    if alg.same(hold, alg.false):
        return unless
    x = alg.typed
    while True:
        count[0] += 1
        nxt = unless | (hold & alg.cpre(x))
        if alg.same(nxt, x):
            return x
        x = nxt


def _attractor(start: Any, holds: list, alg: _Algebra, count: list) -> tuple[tuple, tuple]:
    """``mu Y. \\/_i nu X. start \\/ CPre(Y) \\/ (hold_i /\\ CPre(X))``: its iterates and their X's."""
    y = alg.false
    ys: list = []
    xs: list = []
    while True:
        count[0] += 1
        unless = start | alg.cpre(y)
        xk = [_trap(unless, h, alg, count) for h in holds]
        nxt = y
        for x in xk:
            nxt = nxt | x
        if alg.same(nxt, y):
            return tuple(ys), tuple(xs)
        ys.append(nxt)
        xs.append(tuple(xk))
        y = nxt


@dataclass(frozen=True, eq=False)
class _Algebra:
    """The sets the fixpoints run on: BDDs, or the explicit engine's packed arrays."""

    typed: Any
    false: Any
    cpre: Callable[[Any], Any]
    same: Callable[[Any, Any], bool]


def nested(alg: _Algebra, goals: list, holds: list, progress: Progress | None = None,
           size: Callable[[Any], int] = len) -> Iterates:
    """The nested fixpoints over ``alg`` (goals ``J^s_j``, holds ``~J^e_i``), with the last pass's iterates.

    A goal whose start set ``J^s_j /\\ CPre(Z)`` is the previous pass's has the
    same attractor, which is then reused instead of recomputed.
    """
    z = alg.typed
    count = [0]
    t0 = time.perf_counter()
    last: dict[int, tuple] = {}  # goal -> (start, ys, xs) of the previous pass
    while True:
        starts, ys, xs = [], [], []
        changed = False
        for j, goal in enumerate(goals):
            start = alg.typed & goal & alg.cpre(z)
            count[0] += 1
            if j in last and alg.same(last[j][0], start):
                yj, xj = last[j][1], last[j][2]
            else:
                yj, xj = _attractor(start, holds, alg, count)
            last[j] = (start, yj, xj)
            new = z & (yj[-1] if yj else alg.false)
            changed = changed or not alg.same(new, z)
            z = new
            starts.append(start)
            ys.append(yj)
            xs.append(xj)
            if progress:
                progress("gr1", count[0], size(z), time.perf_counter() - t0)
        if not changed:
            return Iterates(z, tuple(starts), tuple(ys), tuple(xs), count[0])


def fixpoint(spec: GR1Spec, cpre: Callable[[Any], Any] | None = None, progress: Progress | None = None) -> Iterates:
    """The nested fixpoints of the module docstring over BDDs."""
    bdd = spec.encoding.bdd
    alg = _Algebra(spec.typed, bdd.false, cpre_of(spec) if cpre is None else cpre, lambda x, y: x == y)
    holds = [spec.typed & ~g for g in spec.env_goals] or [bdd.false]
    with gc_paused(bdd):
        return nested(alg, list(spec.sys_goals), holds, progress)


def _cols(spec: GR1Spec, a, d, k, primed: bool = False) -> dict:
    from reachavoid.grid.solve.game import state_columns

    return state_columns(spec, a, d, k, primed)


def _first(spec: GR1Spec, sets, a, d, k) -> np.ndarray:
    """Index of the first set holding each state (len(sets) if none); linear, for short lists."""
    out = np.full(len(a), len(sets), dtype=np.int64)
    for i, u in enumerate(sets):
        todo = out == len(sets)
        if not todo.any():
            break
        hit = evaluate(spec.encoding.bdd, u, _cols(spec, a[todo], d[todo], k[todo]))
        out[np.nonzero(todo)[0][hit]] = i
    return out


def _pick(spec: GR1Spec, sys_eff: Any, q: tuple, sets: list, which: np.ndarray) -> np.ndarray:
    """Per query ``q = (a, d, k, a_new)``, the first preferred legal reply landing in ``sets[which]``.

    -1 where ``which < 0`` or no reply lands there. Candidates in the order of
    :func:`reachavoid.grid.solve.preference.preferred`, as the built-in strategies try them.
    """
    from reachavoid.grid.solve.game import candidates, distinct_cells
    from reachavoid.grid.solve.preference import preferred

    a, d, k, a_new = q
    ab = spec.abstraction
    enc = spec.encoding
    cand = preferred(candidates(ab)[d], ab.partition.centres, a_new, ab.target)
    out = np.full(len(a), -1, dtype=np.int64)
    flags = (False, True) if enc.with_flag else (None,)
    for c in range(cand.shape[1]):
        dn = cand[:, c].astype(np.int64)
        todo = np.nonzero((out < 0) & (dn >= 0) & (which >= 0))[0]
        if todo.size == 0:
            continue
        ok = np.zeros(len(a), dtype=bool)
        for kp in flags:
            cols = _cols(spec, a[todo], d[todo], k[todo])
            cols.update(enc.columns("a", a_new[todo], primed=True))
            cols.update(enc.columns("d", dn[todo], primed=True))
            if kp is not None:
                cols["k'"] = np.full(len(todo), kp)
            legal = todo[evaluate(enc.bdd, sys_eff, cols)]
            for m in distinct_cells(which[legal]):
                sel = legal[which[legal] == m]
                ksel = None if kp is None else np.full(len(sel), kp)
                ok[sel] |= evaluate(enc.bdd, sets[m], _cols(spec, a_new[sel], dn[sel], ksel))
        out[ok] = dn[ok]
    return out


@dataclass(frozen=True, eq=False)
class GR1Strategy:
    """The defender's strategy of Bloem et al. (2012), sec. 5, with a goal counter ``j`` as memory.

    From a state ``s`` with counter ``j`` (``s`` in ``Y^j``, initially ``s`` in ``Z``, ``j = 0``),
    after the attacker's move ``a'``:

    1. if ``s`` is in ``J^s_j /\\ CPre(Z)``: a reply into ``Z``, and the counter becomes ``j + 1 mod n``;
    2. else, with ``r`` the least index with ``s`` in ``Y^j_r``: a reply into ``Y^j_{r-1}`` if one exists;
    3. else a reply into ``X^j_{r,i}`` for the least ``i`` with ``s`` in it (then ``s`` is in ``~J^e_i``).

    The rank ``(r, i)`` never grows while the counter stays, and it can stay
    constant only in case 3, on ``~J^e_i``: so either every goal is visited
    infinitely often or the attacker breaks its liveness assumption i.
    """

    spec: GR1Spec
    sys_eff: Any
    it: Iterates

    @property
    def goals(self) -> int:
        return len(self.it.starts)

    def step_many(self, a, d, a_new, goal, k=None) -> tuple[np.ndarray, np.ndarray]:
        """``(d', counter')`` per query; ``d' = -1`` where the state is outside ``Y^j`` or the move illegal."""
        from reachavoid.grid.solve.game import rank_of

        spec, it = self.spec, self.it
        a, d, a_new, goal = (np.asarray(x, dtype=np.int64) for x in (a, d, a_new, goal))
        k = (a == d) if k is None else np.asarray(k, dtype=bool)
        out = np.full(len(a), -1, dtype=np.int64)
        nxt = goal.copy()
        for j in range(self.goals):
            idx = np.nonzero(goal == j)[0]
            if idx.size == 0:
                continue
            q = (a[idx], d[idx], k[idx], a_new[idx])
            start = evaluate(spec.encoding.bdd, it.starts[j], _cols(spec, *q[:3]))
            ys = it.ys[j]
            r = rank_of(spec, ys, *q[:3]) if ys else np.zeros(len(idx), dtype=np.int64)
            sets = [it.z, *ys]  # case 1: Z; case 2: Y_{r-1} = sets[r] (r >= 1)
            which = np.where(start, 0, np.where((r >= 1) & (r < len(ys)), r, -1))
            got = _pick(spec, self.sys_eff, q, sets, which)
            rest = np.nonzero((got < 0) & ~start & (r < len(ys)))[0]
            if rest.size:
                got[rest] = self._case3(j, tuple(x[rest] for x in q), r[rest])
            out[idx] = got
            nxt[idx] = np.where(start & (got >= 0), (j + 1) % self.goals, j)
        return out, nxt

    def _case3(self, j: int, q: tuple, r: np.ndarray) -> np.ndarray:
        """Case 3: a reply into ``X^j_{r,i}``, ``i`` the least with the state in it."""
        got = np.full(len(r), -1, dtype=np.int64)
        for rv in sorted(set(r.tolist())):
            sel = np.nonzero(r == rv)[0]
            xs = self.it.xs[j][rv]
            sub = tuple(x[sel] for x in q)
            i = _first(self.spec, xs, *sub[:3])
            which = np.where(i < len(xs), rv * 0 + i, -1)
            got[sel] = _pick(self.spec, self.sys_eff, sub, list(xs), which)
        return got

    def step(self, a: int, d: int, a_new: int, goal: int, k: bool | None = None) -> tuple[int, int]:
        """One move: ``(d', counter')`` (raises where the strategy has none)."""
        dn, g = self.step_many([a], [d], [a_new], [goal], None if k is None else [k])
        if dn[0] < 0:
            names = self.spec.abstraction.partition.names
            raise KeyError(f"the strategy has no move at attacker {names[a]} -> {names[a_new]}, "
                           f"defender {names[d]}, goal {goal}")
        return int(dn[0]), int(g[0])


@dataclass(frozen=True, eq=False)
class GR1Result:
    """Outcome of the general engine (BDD or explicit), for a spec with several goals or assumptions.

    ``witness`` maps every attacker start that satisfies the initial
    assumptions (``starts``) to a defender start satisfying the initial
    guarantees from which the defender wins, or -1; ``realizable`` is that every
    such start has one (``\\A \\E``). ``counter`` is the attacker's strategy where
    the defender loses (:mod:`reachavoid.grid.solve.gr1counter`), built on request.
    """

    spec: GR1Spec
    engine: str
    realizable: bool
    winning: Any
    strategy: Any
    witness: dict[int, int]
    starts: tuple[int, ...]
    iterations: int
    timings: dict[str, float] = field(default_factory=dict)
    choice: Any = None

    @property
    def scenario(self):
        return self.spec.scenario

    def contains(self, a, d, k=None) -> np.ndarray:
        a, d = np.asarray(a, dtype=np.int64), np.asarray(d, dtype=np.int64)
        k = (a == d) if k is None else np.asarray(k, dtype=bool)
        return evaluate(self.spec.encoding.bdd, self.winning, _cols(self.spec, a, d, k))

    def winning_count(self) -> int:
        """Winning pairs (a, d) with k = (a == d), counted on the BDD (as the built-in results do)."""
        from reachavoid.grid.solve.result import SynthesisResult

        return SynthesisResult.winning_count(self)  # type: ignore[arg-type]


def initial_verdict(spec: GR1Spec, win: Any) -> tuple[tuple[int, ...], dict[int, int]]:
    """The attacker starts allowed by the initial assumptions, and a winning defender start for each."""
    enc = spec.encoding
    ab = spec.abstraction
    starts_a = np.array(ab.initial("attacker"), dtype=np.int64)
    starts_d = np.array(ab.initial("defender"), dtype=np.int64)
    f = spec.formulas
    if f is not None:
        keep = evaluate(enc.bdd, f.env_init, enc.columns("a", starts_a))
        starts_a = starts_a[keep]
    a = np.repeat(starts_a, len(starts_d))
    d = np.tile(starts_d, len(starts_a))
    ok = evaluate(enc.bdd, win & spec.sys_init, _cols(spec, a, d, a == d)).reshape(len(starts_a), len(starts_d))
    witness = {int(x): (int(starts_d[np.argmax(ok[i])]) if ok[i].any() else -1) for i, x in enumerate(starts_a)}
    return tuple(int(x) for x in starts_a), witness

