"""The attacker's counterstrategy where the defender loses a general GR(1) game (BDDs).

The complement of the defender's winning set is the dual fixpoint (negate the
formula of :mod:`reachavoid.grid.solve.gr1`, with ``APre(X) = ~CPre(~X)``: some legal
attacker move after which every legal defender reply lands in X)::

    L = mu Z. \\/_j nu Y. /\\_i mu X. (~J^s_j \\/ APre(Z)) /\\ APre(Y) /\\ (J^e_i \\/ APre(X))

(``J^e = TRUE`` when the attacker has no liveness assumption). Its iterates
give the attacker's strategy, with memory ``(z, j, i)``: the level ``z`` of the
outer fixpoint, the defender goal ``j`` the attacker keeps it from, and the
assumption ``i`` it visits next. From ``s`` in ``X^{z,j,i}`` (least iterate ``m``):

1. if ``s`` is in ``J^s_j``: a move forcing the play into ``Z_{z-1}`` (a lower level, new memory);
2. elif ``s`` is in ``J^e_i``: a move forcing it into ``Y^{z,j}``, and ``i`` becomes ``i + 1``;
3. else a move forcing it into the iterate ``m - 1`` of ``X^{z,j,i}``.

The level never grows and drops only in case 1, so eventually the play stays
at one ``(z, j)`` and never meets ``J^s_j``; the iterate drops until case 2, so
every assumption is met infinitely often, or the defender has no legal reply
(``APre(FALSE)``). Either way the defender loses.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from reachavoid.common.bddops import evaluate, gc_paused
from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["CounterIterates", "GR1Counter", "counter_fixpoint"]


@dataclass(frozen=True, eq=False)
class CounterIterates:
    """``zs[z]`` (``zs[0] = FALSE``), ``ys[z][j]`` for ``z >= 1``, ``xs[z][j][i]`` (iterates, from ``X_1``)."""

    zs: tuple
    ys: tuple
    xs: tuple
    env_goals: tuple


def _apre(spec: GR1Spec, cpre: Callable[[Any], Any]) -> Callable[[Any], Any]:
    typed = spec.typed
    return lambda x: typed & ~cpre(typed & ~x)


def _inner(start: Callable, y: Any, goal: Any, apre: Callable) -> tuple:
    """``mu X. start /\\ APre(Y) /\\ (goal \\/ APre(X))``: its iterates ``X_1, X_2, ...``."""
    bdd = y.bdd
    base = start & apre(y)
    x = bdd.false
    out: list = []
    while True:
        nxt = base & (goal | apre(x))
        if nxt == x:
            return tuple(out)
        out.append(nxt)
        x = nxt


def _level(spec: GR1Spec, z: Any, goal_s: Any, env: tuple, apre: Callable) -> tuple[Any, tuple]:
    """``nu Y. /\\_i mu X. ...`` for one defender goal at one outer level: Y and the X iterates."""
    typed = spec.typed
    start = ~goal_s | apre(z)
    y = typed
    while True:
        xs = tuple(_inner(start, y, g, apre) for g in env)
        nxt = typed
        for it in xs:
            nxt &= it[-1] if it else typed.bdd.false
        if nxt == y:
            return y, xs
        y = nxt


def counter_fixpoint(spec: GR1Spec, cpre: Callable[[Any], Any] | None = None) -> CounterIterates:
    """The dual fixpoint of the module docstring, with every level's iterates."""
    from reachavoid.grid.solve.gr1 import cpre_of

    apre = _apre(spec, cpre_of(spec) if cpre is None else cpre)
    bdd = spec.encoding.bdd
    env = tuple(spec.typed & g for g in spec.env_goals) or (spec.typed,)
    zs: list = [bdd.false]
    ys: list = [()]
    xs: list = [()]
    with gc_paused(bdd):
        while True:
            level = [_level(spec, zs[-1], g, env, apre) for g in spec.sys_goals]
            nxt = zs[-1]
            for y, _ in level:
                nxt |= y
            if nxt == zs[-1]:
                return CounterIterates(tuple(zs), tuple(ys), tuple(xs), env)
            zs.append(nxt)
            ys.append(tuple(y for y, _ in level))
            xs.append(tuple(x for _, x in level))


def _cols(spec: GR1Spec, a, d, k) -> dict:
    from reachavoid.grid.solve.game import state_columns

    return state_columns(spec, a, d, k)


def _first(spec: GR1Spec, sets, a, d, k) -> np.ndarray:
    from reachavoid.grid.solve.gr1 import _first as first

    return first(spec, sets, a, d, k)


@dataclass(frozen=True, eq=False)
class GR1Counter:
    """The attacker's strategy of the module docstring; memory ``(z, j, i)`` per play."""

    spec: GR1Spec
    it: CounterIterates

    @cached_property
    def _bad(self) -> dict:
        return {}

    def _blocked(self, target: Any) -> Any:
        """``B(s, a') = \\E d', k'. SysEff /\\ ~T'``: some legal reply escapes ``target``."""
        key = int(target)
        if key not in self._bad:
            aut, spec = self.spec.aut, self.spec
            self._bad[key] = aut.exist(aut.varlist["sys'"], aut.action["sys"] & ~spec.prime(target))
        return self._bad[key]

    def initial(self, a, d, k) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The memory ``(z, j, 0)`` of a state (``z = -1`` outside the attacker's winning set)."""
        a, d, k = (np.asarray(x) for x in (a, d, k))
        zs = self.it.zs
        z = _first(self.spec, zs[1:], a, d, k) + 1
        z = np.where(z < len(zs), z, -1)
        j = np.zeros(len(a), dtype=np.int64)
        for zv in sorted(set(z[z > 0].tolist())):
            sel = np.nonzero(z == zv)[0]
            j[sel] = _first(self.spec, self.it.ys[zv], a[sel], d[sel], k[sel])
        return z, j, np.zeros(len(a), dtype=np.int64)

    def _case(self, a, d, k, z: int, j: int, i: int) -> tuple[np.ndarray, list]:
        """Per state: the case (1, 2, 3) and the target sets in an indexable list."""
        bdd = self.spec.encoding.bdd
        cols = _cols(self.spec, a, d, k)
        in_goal = evaluate(bdd, self.spec.sys_goals[j], cols)
        in_env = evaluate(bdd, self.it.env_goals[i], cols)
        xs = self.it.xs[z][j][i]
        m = _first(self.spec, xs, a, d, k)  # 0-based: X_{m+1}
        case = np.where(in_goal, 1, np.where(in_env, 2, 3))
        sets = [self.it.zs[z - 1], self.it.ys[z][j], bdd.false, *xs]
        which = np.where(case == 1, 0, np.where(case == 2, 1, 2 + m))  # X_m is sets[2 + m] (X_0 = FALSE)
        return case, [sets, which]

    def respond(self, a, d, k, z: int, j: int, i: int) -> tuple[np.ndarray, np.ndarray]:
        """The attacker's move ``a'`` (-1: none) and the case, for states with memory ``(z, j, i)``."""
        from reachavoid.grid.solve.game import candidates

        spec, enc = self.spec, self.spec.encoding
        case, (sets, which) = self._case(a, d, k, z, j, i)
        cand = candidates(spec.abstraction)[a]
        out = np.full(len(a), -1, dtype=np.int64)
        for c in range(cand.shape[1]):
            an = cand[:, c].astype(np.int64)
            todo = np.nonzero((out < 0) & (an >= 0))[0]
            if todo.size == 0:
                continue
            cols = _cols(spec, a[todo], d[todo], k[todo])
            cols.update(enc.columns("a", an[todo], primed=True))
            ok = evaluate(enc.bdd, spec.aut.action["env"], cols)
            for w in sorted(set(which[todo].tolist())):
                sel = (which[todo] == w) & ok
                if sel.any():
                    sub = {v: col[sel] for v, col in cols.items()}
                    ok[sel] = ~evaluate(enc.bdd, self._blocked(sets[w]), sub)
            out[todo[ok]] = an[todo[ok]]
        return out, case

    def memory(self, case: np.ndarray, z: int, j: int, i: int, an, dn, kn) -> tuple:
        """The memory after a move of ``case`` into the state ``(an, dn, kn)``."""
        n_env = len(self.it.env_goals)
        z2, j2, _ = self.initial(an, dn, kn)
        zz = np.where(case == 1, z2, z)
        jj = np.where(case == 1, j2, j)
        ii = np.where(case == 2, (i + 1) % n_env, i)
        return zz, jj, ii
