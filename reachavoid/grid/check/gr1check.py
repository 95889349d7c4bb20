"""Independent checks of the general GR(1) engine's results (docs/SEMANTICS.md, "General GR(1)").

- :func:`check_gr1_explicit` (small arenas): the closed loop of the
  defender's strategy with its goal counter, from every claimed winning state
  with counter 0, against every attacker move the round and the assumptions
  allow, built as an explicit graph. The round comes from the abstraction's
  move arrays and the decision table (:class:`reachavoid.grid.check.verify._Rules`), the
  formulas are evaluated on arrays (:func:`reachavoid.grid.model.formulas.holds`), never
  through the spec's BDDs. Every answer must be legal, safe and keep the
  guarantees' safety formulas; and, per defender goal j, no strongly connected
  component of the loop restricted to the states outside goal j may meet
  every attacker liveness assumption (such a component holds a play that
  keeps the assumptions and misses goal j forever).
- :func:`check_gr1_symbolic` (every size): the engine's iterates satisfy the
  inclusions that make the strategy winning, with a controllable predecessor
  computed here from omega's quantifiers over the spec's relations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from reachavoid.common.errors import VerificationError
from reachavoid.grid.model.formulas import holds
from reachavoid.grid.solve.goals import forms, goal_masks, state_values

__all__ = ["GR1Report", "check_gr1_explicit", "check_gr1_symbolic", "EXPLICIT_LIMIT"]

#: Largest number of closed-loop nodes (states times goals) the explicit check builds.
EXPLICIT_LIMIT = 4_000_000


@dataclass(frozen=True)
class GR1Report:
    """What a check established: ``method``, nodes and edges (explicit) or inclusions (symbolic)."""

    method: str
    nodes: int
    edges: int
    strategy_checked: bool
    counter_checked: bool = False


def _all(forms: list, part: Any, values: dict, captured: dict, m: int) -> np.ndarray:
    ok = np.ones(m, dtype=bool)
    for f in forms:
        ok &= holds(f, part, values, captured)
    return ok


def _fail(spec: Any, what: str, a: int, d: int, j: int) -> VerificationError:
    names = spec.abstraction.partition.names
    return VerificationError(f"{spec.scenario.name}: general GR(1) strategy refuted at attacker {names[a]}, "
                             f"defender {names[d]}, goal counter {j}: {what}")


class _Loop:
    """The closed loop's nodes ``(j, k, a, d)`` as integers, and its edges."""

    def __init__(self, res: Any) -> None:
        from reachavoid.grid.check.verify import _Rules

        self.res, self.spec = res, res.spec
        self.rules = _Rules(res)
        self.n = res.spec.abstraction.partition.size
        self.goals = res.strategy.goals
        self.src: list = []
        self.dst: list = []

    def ids(self, a, d, k, j) -> np.ndarray:
        return ((np.asarray(j) * 2 + np.asarray(k, dtype=np.int64)) * self.n + a) * self.n + d

    def decode(self, ids: np.ndarray) -> tuple:
        rest, d = np.divmod(ids, self.n)
        rest, a = np.divmod(rest, self.n)
        j, k = np.divmod(rest, 2)
        return a, d, k.astype(bool), j

    def expand(self, a, d, k, j) -> np.ndarray:
        """Check every answer from these nodes; returns the successors' ids."""
        spec, rules = self.spec, self.rules
        part = spec.abstraction.partition
        moves = rules.attacker_moves(a, d, k)
        out = []
        for c in range(moves.shape[1]):
            sel = np.nonzero(moves[:, c] >= 0)[0]
            A, D, K, J, AN = a[sel], d[sel], k[sel], j[sel], moves[sel, c]
            vals, cap = state_values(A, D, K, AN)
            keep = _all(forms(spec, "assumptions", "safety"), part, vals, cap, len(sel))
            A, D, K, J, AN = (x[keep] for x in (A, D, K, J, AN))
            if A.size == 0:
                continue
            dn, jn = self.res.strategy.step_many(A, D, AN, J, K)
            self._require(dn >= 0, "no answer to a legal attacker move", A, D, J)
            self._require(rules.defender_legal(A, D, K, dn), "an illegal answer", A, D, J)
            kn = rules.flag(A, D, K, AN, dn)
            self._require(rules.safe(AN, kn), "an unsafe answer (the attacker on the target)", A, D, J)
            vals, cap = state_values(A, D, K, AN, dn, kn)
            ok = _all(forms(spec, "guarantees", "safety"), part, vals, cap, len(A))
            self._require(ok, "an answer that breaks a safety guarantee", A, D, J)
            self._require((jn >= 0) & (jn < self.goals), "a goal counter out of range", A, D, J)
            self.src.append(self.ids(A, D, K, J))
            self.dst.append(self.ids(AN, dn, kn, jn))
            out.append(self.dst[-1])
        return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)

    def _require(self, ok: np.ndarray, what: str, a, d, j) -> None:
        if not ok.all():
            i = int(np.argmin(ok))
            raise _fail(self.spec, what, int(a[i]), int(d[i]), int(j[i]))

    def run(self, start: np.ndarray) -> np.ndarray:
        """Breadth-first from ``start`` (ids); returns every node reached."""
        seen = np.zeros(self.goals * 2 * self.n * self.n, dtype=bool)
        frontier = np.flatnonzero(np.bincount(start, minlength=seen.size))
        while frontier.size:
            seen[frontier] = True
            nxt = self.expand(*self.decode(frontier))
            nxt = np.flatnonzero(np.bincount(nxt, minlength=seen.size)) if nxt.size else nxt
            frontier = nxt[~seen[nxt]]
        return np.flatnonzero(seen)


def _bad_cycle(loop: _Loop, nodes: np.ndarray) -> tuple[int, int] | None:
    """A (node, goal) where a strongly connected set avoiding the goal meets every assumption, else None."""
    src = np.concatenate(loop.src) if loop.src else np.zeros(0, dtype=np.int64)
    dst = np.concatenate(loop.dst) if loop.dst else np.zeros(0, dtype=np.int64)
    pos = np.full(loop.goals * 2 * loop.n * loop.n, -1, dtype=np.int64)
    pos[nodes] = np.arange(len(nodes))
    goals, env = goal_masks(loop.spec, *loop.decode(nodes)[:3])
    for g, inside in enumerate(goals):
        off = ~inside
        keep = off[pos[src]] & off[pos[dst]]
        s, t = pos[src[keep]], pos[dst[keep]]
        graph = csr_matrix((np.ones(len(s)), (s, t)), shape=(len(nodes), len(nodes)))
        _, label = connected_components(graph, directed=True, connection="strong")
        size = np.bincount(label, minlength=len(nodes))
        loops = np.zeros(len(nodes), dtype=bool)
        loops[label[s[s == t]]] = True
        cyclic = ((size >= 2) | loops) & (np.bincount(label[off], minlength=len(nodes)) > 0)
        for comp in np.nonzero(cyclic)[0]:
            members = (label == comp) & off
            if all(e[members].any() for e in env):
                return int(nodes[np.argmax(members)]), g
    return None


def _states(res: Any) -> tuple:
    """Every state ``(a, d, k)`` a play can visit: k = a == d, or with swap capture any k, and k when a == d."""
    n = res.spec.abstraction.partition.size
    a, d = np.divmod(np.arange(n * n), n)
    if res.scenario.capture != "swap":
        return a, d, a == d
    a, d, k = np.tile(a, 2), np.tile(d, 2), np.repeat([False, True], n * n)
    keep = k | (a != d)
    return a[keep], d[keep], k[keep]


def _check_initial(res: Any) -> None:
    """The attacker starts the assumptions allow, and each claimed defender start."""
    spec = res.spec
    ab, part = spec.abstraction, spec.abstraction.partition
    a0 = np.array(ab.initial("attacker"), dtype=np.int64)
    vals, cap = state_values(a0, a0, np.zeros(len(a0), dtype=bool))
    allowed = a0[_all(forms(spec, "assumptions", "init"), part, vals, cap, len(a0))]
    if tuple(allowed.tolist()) != tuple(res.starts):
        raise VerificationError(f"{spec.scenario.name}: the attacker starts allowed by the initial "
                                f"assumptions are {allowed.tolist()}, the engine claims {list(res.starts)}")
    for a, d in res.witness.items():
        if d < 0:
            continue
        av, dv = np.array([a]), np.array([d])
        vals, cap = state_values(av, dv, av == dv)
        ok = d in ab.initial("defender") and bool(res.contains(av, dv)[0])
        ok = ok and bool(_all(forms(spec, "guarantees", "init"), part, vals, cap, 1)[0])
        if spec.scenario.objective in ("reach-avoid", "capture"):
            ok = ok and not (a == ab.target and a != d)
        if not ok:
            raise _fail(spec, "the claimed defender start is not a winning, allowed start", a, d, 0)


def check_gr1_explicit(res: Any) -> GR1Report:
    """The explicit closed-loop check of the module docstring (raises :class:`VerificationError`)."""
    from reachavoid.common.errors import SizeLimitError

    n = res.spec.abstraction.partition.size
    if res.strategy is None:
        raise ValueError("the explicit check needs the engine's strategy (not the omega engine)")
    size = res.strategy.goals * 2 * n * n
    if size > EXPLICIT_LIMIT:
        raise SizeLimitError(f"{size} closed-loop nodes: the explicit GR(1) check runs up to {EXPLICIT_LIMIT}")
    _check_initial(res)
    a, d, k = _states(res)
    win = res.contains(a, d, k)
    loop = _Loop(res)
    nodes = loop.run(loop.ids(a[win], d[win], k[win], np.zeros(int(win.sum()), dtype=np.int64)))
    bad = _bad_cycle(loop, nodes)
    if bad is not None:
        node, goal = bad
        ba, bd, _, bj = loop.decode(np.array([node]))
        raise _fail(res.spec, f"a cycle keeps every assumption and misses goal {goal}", int(ba[0]), int(bd[0]),
                    int(bj[0]))
    edges = sum(len(x) for x in loop.src)
    return GR1Report("explicit", len(nodes), edges, True)


def _omega_cpre(spec: Any):
    """``typed /\\ \\A a'. Env => \\E d', k'. Sys /\\ Safe' /\\ X'`` from the automaton's own actions.

    The relations are omega's ``aut.action`` (what omega's solver reads), the
    quantifiers CUDD's fused ``and_exists`` over omega's bit names.
    """
    import dd.cudd as cudd

    from reachavoid.common.bddops import bit_names

    aut = spec.aut
    env, sys_ = aut.action["env"], aut.action["sys"]
    names = aut.varlist["env"] + aut.varlist["sys"]
    env_p, sys_p = bit_names(aut, aut.varlist["env'"]), bit_names(aut, aut.varlist["sys'"])

    def cpre(x: Any) -> Any:
        inner = cudd.and_exists(sys_, aut.replace_with_primed(names, x), sys_p)
        return spec.typed & ~cudd.and_exists(env, ~inner, env_p)

    return cpre


def check_gr1_symbolic(res: Any) -> GR1Report:
    """The iterates of the BDD engine certify that every state of W wins (see the module docstring).

    With ``Z`` the claimed W, per goal j: ``W <= Y^j_m``, ``starts_j <= J^s_j /\\ CPre(W)``,
    ``Y^j_r <= Y^j_{r-1} \\/ \\/_i X^j_{r,i}`` and
    ``X^j_{r,i} <= starts_j \\/ CPre(Y^j_{r-1}) \\/ (~J^e_i /\\ CPre(X^j_{r,i}))``.
    """
    spec, it = res.spec, res.strategy.it
    bdd = spec.encoding.bdd
    cpre = _omega_cpre(spec)
    holds_e = [spec.typed & ~g for g in spec.env_goals] or [bdd.false]
    win, count = res.winning, 0

    def need(ok: bool, what: str) -> None:
        if not ok:
            raise VerificationError(f"{spec.scenario.name}: general GR(1) certificate refuted: {what}")

    need(win & ~spec.typed == bdd.false, "W holds untyped states")
    need(len(it.starts) == len(spec.sys_goals), "one set of iterates per goal")
    for j, goal in enumerate(spec.sys_goals):
        ys = it.ys[j]
        need(win & ~(ys[-1] if ys else bdd.false) == bdd.false, f"W is not inside the last Y of goal {j}")
        need(it.starts[j] & ~(goal & cpre(win)) == bdd.false, f"start set of goal {j}")
        prev = bdd.false
        for r, y in enumerate(ys):
            xs = it.xs[j][r]
            union = prev
            for x in xs:
                union |= x
            need(y & ~union == bdd.false, f"Y_{r + 1} of goal {j} is not the union of its X")
            reach = it.starts[j] | cpre(prev)
            for i, x in enumerate(xs):
                count += 1
                need(x & ~(reach | (holds_e[i] & cpre(x))) == bdd.false, f"X_{r + 1},{i} of goal {j}")
            prev = y
    return GR1Report("symbolic", len(win), count, True)
