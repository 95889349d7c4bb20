"""Explicit check of the attacker's counterstrategy in a general GR(1) game (small arenas).

The closed loop of :class:`reachavoid.grid.solve.gr1counter.GR1Counter` with its memory
``(z, j, i)``, from every state claimed losing, against every reply the round
allows the defender (legal, safe, and keeping the guarantees' safety
formulas), is built as an explicit graph with the round of
:class:`reachavoid.grid.check.verify._Rules` and the formulas evaluated on arrays. Every
attacker move must be legal and keep the assumptions' safety formulas. A play
that ends because the defender has no reply is lost by the defender. An
infinite play lies in a cycle of the graph, so the attacker wins every play iff

- for each assumption ``J^e_i``: no cycle avoids ``J^e_i`` (no strongly
  connected component of the nodes outside ``J^e_i`` has an edge), and
- no cycle meets every defender goal (every strongly connected component with
  an edge misses some goal entirely).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from reachavoid.common.errors import SizeLimitError, VerificationError
from reachavoid.grid.check.gr1check import (
    EXPLICIT_LIMIT,
    GR1Report,
    _all,
    _states,
)
from reachavoid.grid.solve.goals import forms, goal_masks, state_values

__all__ = ["check_counter_explicit", "check_counter_symbolic"]


class _Loop:
    def __init__(self, res: Any, counter: Any) -> None:
        from reachavoid.grid.check.verify import _Rules

        self.res, self.spec, self.counter = res, res.spec, counter
        self.rules = _Rules(res)
        self.n = res.spec.abstraction.partition.size
        self.dims = (len(counter.it.zs), len(res.spec.sys_goals), len(counter.it.env_goals), 2)
        self.src: list = []
        self.dst: list = []

    @property
    def size(self) -> int:
        return int(np.prod(self.dims)) * self.n * self.n

    def ids(self, a, d, k, z, j, i) -> np.ndarray:
        _, g, e, _ = self.dims
        return ((((np.asarray(z) * g + j) * e + i) * 2 + np.asarray(k, dtype=np.int64)) * self.n + a) * self.n + d

    def decode(self, ids: np.ndarray) -> tuple:
        _, g, e, _ = self.dims
        rest, d = np.divmod(ids, self.n)
        rest, a = np.divmod(rest, self.n)
        rest, k = np.divmod(rest, 2)
        rest, i = np.divmod(rest, e)
        z, j = np.divmod(rest, g)
        return a, d, k.astype(bool), z, j, i

    def fail(self, what: str, a: int, d: int) -> VerificationError:
        names = self.spec.abstraction.partition.names
        return VerificationError(f"{self.spec.scenario.name}: general GR(1) counterstrategy refuted at attacker "
                                 f"{names[a]}, defender {names[d]}: {what}")

    def expand(self, a, d, k, z, j, i) -> list:
        out = []
        for key in sorted(set(zip(z.tolist(), j.tolist(), i.tolist()))):
            sel = np.nonzero((z == key[0]) & (j == key[1]) & (i == key[2]))[0]
            out += self._expand(a[sel], d[sel], k[sel], *key)
        return out

    def _expand(self, a, d, k, z: int, j: int, i: int) -> list:
        spec, rules = self.spec, self.rules
        part = spec.abstraction.partition
        an, case = self.counter.respond(a, d, k, z, j, i)
        if (an < 0).any():
            raise self.fail("no attacker move", int(a[np.argmax(an < 0)]), int(d[np.argmax(an < 0)]))
        legal = (rules.attacker_moves(a, d, k) == an[:, None]).any(axis=1)
        vals, cap = state_values(a, d, k, an)
        legal &= _all(forms(spec, "assumptions", "safety"), part, vals, cap, len(a))
        if not legal.all():
            raise self.fail("an illegal attacker move", int(a[np.argmin(legal)]), int(d[np.argmin(legal)]))
        replies = rules.defender_moves(a, d, k)
        out = []
        for c in range(replies.shape[1]):
            sel = np.nonzero(replies[:, c] >= 0)[0]
            A, D, K, AN, DN = a[sel], d[sel], k[sel], an[sel], replies[sel, c]
            kn = rules.flag(A, D, K, AN, DN)
            vals, cap = state_values(A, D, K, AN, DN, kn)
            ok = rules.safe(AN, kn) & _all(forms(spec, "guarantees", "safety"), part, vals, cap, len(A))
            if not ok.any():
                continue
            sel, A, D, K, AN, DN, kn = sel[ok], A[ok], D[ok], K[ok], AN[ok], DN[ok], kn[ok]
            mem = self.counter.memory(case[sel], z, j, i, AN, DN, kn)
            if (mem[0] < 0).any():
                raise self.fail("a reply leaves the attacker's winning set", int(A[0]), int(D[0]))
            self.src.append(self.ids(A, D, K, z, j, i))
            self.dst.append(self.ids(AN, DN, kn, *mem))
            out.append(self.dst[-1])
        return out

    def run(self, start: np.ndarray) -> np.ndarray:
        seen = np.zeros(self.size, dtype=bool)
        frontier = np.flatnonzero(np.bincount(start, minlength=self.size))
        while frontier.size:
            seen[frontier] = True
            parts = self.expand(*self.decode(frontier))
            nxt = np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)
            nxt = np.flatnonzero(np.bincount(nxt, minlength=self.size)) if nxt.size else nxt
            frontier = nxt[~seen[nxt]]
        return np.flatnonzero(seen)


def _cyclic(nodes: np.ndarray, pos: np.ndarray, src, dst, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Component labels of the nodes in ``keep`` and which components hold a cycle."""
    ok = keep[pos[src]] & keep[pos[dst]]
    s, t = pos[src[ok]], pos[dst[ok]]
    graph = csr_matrix((np.ones(len(s)), (s, t)), shape=(len(nodes), len(nodes)))
    _, label = connected_components(graph, directed=True, connection="strong")
    size = np.bincount(label[keep], minlength=len(nodes))
    cyc = size >= 2
    cyc[label[s[s == t]]] = True
    return label, cyc


def check_counter_explicit(res: Any, counter: Any) -> GR1Report:
    """The check of the module docstring; raises :class:`VerificationError` on a refuted claim."""
    loop = _Loop(res, counter)
    if loop.size > EXPLICIT_LIMIT:
        raise SizeLimitError(f"{loop.size} closed-loop nodes: the explicit counterstrategy check runs up to "
                             f"{EXPLICIT_LIMIT}")
    a, d, k = _states(res)
    lose = ~res.contains(a, d, k)
    a, d, k = a[lose], d[lose], k[lose]
    z, j, i = counter.initial(a, d, k)
    if (z < 0).any():
        raise loop.fail("a losing state outside the attacker's winning set", int(a[np.argmax(z < 0)]),
                        int(d[np.argmax(z < 0)]))
    nodes = loop.run(loop.ids(a, d, k, z, j, i))
    src = np.concatenate(loop.src) if loop.src else np.zeros(0, dtype=np.int64)
    dst = np.concatenate(loop.dst) if loop.dst else np.zeros(0, dtype=np.int64)
    pos = np.full(loop.size, -1, dtype=np.int64)
    pos[nodes] = np.arange(len(nodes))
    na, nd, nk, *_ = loop.decode(nodes)
    goals, env = goal_masks(res.spec, na, nd, nk)
    for e in env:
        label, cyc = _cyclic(nodes, pos, src, dst, ~e)
        if (cyc[label] & ~e).any():
            at = int(np.argmax(cyc[label] & ~e))
            raise loop.fail("a cycle misses an assumption", int(na[at]), int(nd[at]))
    label, cyc = _cyclic(nodes, pos, src, dst, np.ones(len(nodes), dtype=bool))
    for comp in np.nonzero(cyc)[0]:
        members = label == comp
        if all(g[members].any() for g in goals):
            at = int(np.argmax(members))
            raise loop.fail("a cycle meets every defender goal", int(na[at]), int(nd[at]))
    return GR1Report("explicit", len(nodes), len(src), False, True)


def check_counter_symbolic(res: Any, counter: Any) -> GR1Report:
    """The counterstrategy's iterates certify that every state outside W loses (every size).

    With ``APre`` from omega's quantifiers (:func:`reachavoid.grid.check.gr1check._omega_cpre`):
    ``typed \\ W <= Z_last``, ``Z_z <= Z_{z-1} \\/ \\/_j Y^{z,j}``, ``Y^{z,j} <= X^{z,j,i}_last`` for every i,
    and every iterate ``X_m <= (~J^s_j \\/ APre(Z_{z-1})) /\\ APre(Y^{z,j}) /\\ (J^e_i \\/ APre(X_{m-1}))``
    (``X_0 = FALSE``): the proof of :mod:`reachavoid.grid.solve.gr1counter` needs exactly these.
    """
    from reachavoid.grid.check.gr1check import _omega_cpre

    spec, it = res.spec, counter.it
    bdd, typed = spec.encoding.bdd, spec.typed
    cpre = _omega_cpre(spec)

    def apre(x: Any) -> Any:
        return typed & ~cpre(typed & ~x)

    def need(ok: bool, what: str) -> None:
        if not ok:
            raise VerificationError(f"{spec.scenario.name}: general GR(1) counterstrategy certificate refuted: {what}")

    env = [typed & g for g in spec.env_goals] or [typed]
    need(typed & ~res.winning & ~it.zs[-1] == bdd.false, "a losing state outside the last level")
    count = 0
    for z in range(1, len(it.zs)):
        union = it.zs[z - 1]
        for j, goal in enumerate(spec.sys_goals):
            y = it.ys[z][j]
            union |= y
            base = (~goal | apre(it.zs[z - 1])) & apre(y)
            for i, e in enumerate(env):
                xs = it.xs[z][j][i]
                need(y & ~(xs[-1] if xs else bdd.false) == bdd.false, f"Y of level {z}, goal {j}, assumption {i}")
                prev = bdd.false
                for x in xs:
                    count += 1
                    need(x & ~(base & (e | apre(prev))) == bdd.false, f"an X of level {z}, goal {j}")
                    prev = x
        need(it.zs[z] & ~union == bdd.false, f"level {z} is not the union of its Y")
    return GR1Report("symbolic", len(it.zs), count, False, True)
