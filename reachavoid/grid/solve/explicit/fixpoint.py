"""The fixpoints of the grid game over bit-packed state sets (no BDDs).

The same iterates as :mod:`reachavoid.grid.solve.synthesis` computes with BDDs, so the
same winning set, strategy layers and attacker rings:

- ``reach-avoid`` (safety): ``Z_0 = Safe``, ``Z_{i+1} = Z_i /\\ CPre(Z_i)``;
- ``paper``/``capture`` (reachability): ``Y_0 = Safe /\\ Goal``,
  ``Y_{i+1} = Y_i \\/ (Safe /\\ CPre(Y_i))``.

The iterates are not kept: each state's first (or last) iterate is recorded
as a rank in bit planes, one packed set per bit of the rank.

``CPre(X)`` (the defender can keep the next state in X; Mealy) with
``Xs = X /\\ Safe`` and ``Xm(a', d') = Xs(k' = [a' = d'], a', d')``:

- free defender: ``Reply(a', d) = \\/_j Xm(a', f_j(d))`` (column pulls), and
  ``CPre(a, d) = /\\_c Reply(g_c(a), d)`` over the attacker's moves (row pulls);
- game-guided: ``\\/_r Sec_r(a, d) /\\ Xm(g_c(a), f_r(d))`` inside the conjunction;
- absorbing states keep their own value, and under ``paper`` an attacker on
  the target stays while the defender moves freely;
- under ``swap`` capture the next flag also holds when the players swap cells;
  the few pairs where that can happen (:attr:`Model.adjacent`) are recomputed
  move by move.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from reachavoid.grid.solve.explicit.bits import count, pull_columns, pull_rows
from reachavoid.grid.solve.explicit.model import Model

__all__ = ["Solved", "solve_model"]

_ALL = np.uint64(0xFFFF_FFFF_FFFF_FFFF)
Progress = Callable[[str, int, int, float], None]


@dataclass(frozen=True, eq=False)
class Solved:
    """The fixpoint's outcome over positions (packed) and its ranks.

    ``win``: the winning set (packed, ``(planes, L, words)``). ``rank``: the
    ``(planes, N, N)`` ranks over cells, indexed ``[k, a, d]`` (``int16`` or
    ``int32``): for a reachability game the first iterate holding a winning
    state (-1 outside W); for a safety game the attacker's rank of a losing
    state (0: unsafe; ``i + 1``: in ``Z_i`` but not ``Z_{i+1}``; -1 in W).
    ``iterations``: the number of iterates, the fixpoint included.
    """

    win: np.ndarray
    rank: np.ndarray
    iterations: int


def _merged(m: Model, xs: np.ndarray, r0: int) -> np.ndarray:
    """``Xm`` on the block of rows ``r0 .. r0 + len(xs[0])``: plane 0 off the diagonal, plane 1
    on it (swap); the one plane otherwise."""
    if not m.swap:
        return xs[0]
    diagonal = m.diagonal[r0:r0 + xs.shape[1]]
    return (xs[0] & ~diagonal) | (xs[1] & diagonal)


#: Words of a block of rows (256 KB): the pulls of one block stay in the processor's cache.
_BLOCK_WORDS = 1 << 15


def _step(m: Model) -> int:
    return max(8, _BLOCK_WORDS // m.typed.shape[-1])


def _and_rows(pre: np.ndarray, src: np.ndarray, move, r0: int) -> None:
    """``pre &= pull_rows(src, move, r0, r1)`` in place, on the rows where the move is defined."""
    r1 = r0 + pre.shape[0]
    if move.shift is None:
        np.bitwise_and(pre, src[np.maximum(move.dest[r0:r1], 0)], out=pre, where=move.rows[r0:r1, None])
        return
    s = move.shift
    lo, hi = max(r0, -s), min(r1, src.shape[0] - s)
    if hi > lo:
        view = pre[lo - r0:hi - r0]
        np.bitwise_and(view, src[lo + s:hi + s], out=view, where=move.rows[lo:hi, None])


class CPre:
    """The controllable predecessor of packed state sets, recomputed only where its argument changed.

    Row ``a`` of ``CPre(X)`` reads the rows ``g_c(a)`` of ``Reply``, and a row
    of ``Reply`` reads the same row of ``X``. On a grid every attacker move is
    a row offset of at most ``halo`` rows, so a block of rows whose rows within
    ``halo`` did not change since the last call keeps its value (as do its
    ``Reply`` rows). Elsewhere (gather moves) every call recomputes all.
    The returned array is this object's buffer, overwritten by the next call.
    """

    def __init__(self, m: Model) -> None:
        self.m = m
        self.step = _step(m)
        shifts = [g.shift for g in m.att]
        self.halo = None if any(x is None for x in shifts) else max((abs(x) for x in shifts if x is not None), default=0)
        self.out: np.ndarray = np.empty((0,), dtype=np.uint64)
        self.xs: np.ndarray = self.out
        self.reply: np.ndarray = self.out
        self.shifted: list[np.ndarray] = []

    def _blocks(self) -> list[tuple[int, int]]:
        size = self.m.size
        return [(r0, min(size, r0 + self.step)) for r0 in range(0, size, self.step)]

    def __call__(self, x: np.ndarray, dirty: np.ndarray | None = None) -> np.ndarray:
        """``CPre(x)``; ``dirty`` marks the rows where ``x`` differs from the last call's argument."""
        m = self.m
        blocks = self._blocks()
        if self.out.shape != x.shape or dirty is None or self.halo is None:
            self.xs, self.out = np.empty_like(x), np.empty_like(x)
            self.reply = np.empty(x.shape[1:], dtype=np.uint64)
            self.shifted = [np.empty_like(self.reply) for _ in m.guided]
            replies, pres = blocks, blocks
        else:
            c = np.concatenate([[0], np.cumsum(dirty)])
            h, n = self.halo, m.size
            replies = [(r0, r1) for r0, r1 in blocks if c[r1] > c[r0]]
            pres = [(r0, r1) for r0, r1 in blocks if c[min(n, r1 + h)] > c[max(0, r0 - h)]]
        for r0, r1 in replies:
            self._reply(x, r0, r1)
        for r0, r1 in pres:
            self._pre(r0, r1)
        if m.swap and len(m.adjacent):
            _swap_fix(m, self.xs, self.out)
        return self.out

    def _reply(self, x: np.ndarray, r0: int, r1: int) -> None:
        """``Xs``, ``Reply`` (free moves) and the game moves' column pulls of ``Xm`` on rows r0..r1."""
        m = self.m
        xs = self.xs[:, r0:r1]
        np.bitwise_and(x[:, r0:r1], m.safe[:, r0:r1], out=xs)
        xm = _merged(m, xs, r0)
        acc = np.zeros_like(xm)
        for f in m.free:
            acc |= pull_columns(xm, f, m.size)
        self.reply[r0:r1] = acc
        for out, g in zip(self.shifted, m.guided):
            out[r0:r1] = pull_columns(xm, g, m.size)

    def _pre(self, r0: int, r1: int) -> None:
        """Rows r0..r1 of the predecessor, from ``Reply`` (or the game moves' pulls) and ``Xs``."""
        m, reply = self.m, self.reply
        pre = np.full(reply[r0:r1].shape, _ALL)
        guided = m.ab.scenario.defender_moves == "game"  # even with no game move anywhere (stuck)
        for g in m.att:
            if guided:
                some = np.zeros_like(pre)
                for sh, sec in zip(self.shifted, m.security):
                    some |= pull_rows(sh, g, r0, r1) & sec[r0:r1]
                some[~g.rows[r0:r1]] = _ALL
                pre &= some
            else:
                _and_rows(pre, reply, g, r0)
        b = slice(r0, r1)
        block = self.out[:, b]  # (every set here lies in typed: live, stop and target_row do)
        np.bitwise_and(m.live[:, b], pre, out=block)
        block |= m.stop[:, b] & self.xs[:, b]
        if m.objective == "paper":
            block |= m.target_row[:, b] & reply[b]


def _bit(x: np.ndarray, k, pa, pd) -> np.ndarray:
    return ((x[k, pa, pd >> 6] >> (pd & 63).astype(np.uint64)) & np.uint64(1)).astype(bool)


def _swap_fix(m: Model, xs: np.ndarray, out: np.ndarray) -> None:
    """Recompute CPre on plane 0 at the pairs where the players can swap cells."""
    ab = m.ab
    a, d = m.adjacent[:, 0], m.adjacent[:, 1]
    live = a != ab.target
    a, d = a[live], d[live]
    if a.size == 0:
        return
    pos = m.pos
    ok = np.ones(len(a), dtype=bool)
    guided = ab.scenario.defender_moves == "game"
    reply_cells = ab.game_moves[d] if guided else ab.moves[d]
    if guided:
        assert m.games is not None
        sec = m.games.security[d, a].astype(np.int64)
    for c in range(ab.moves.shape[1]):
        an = ab.moves[a, c].astype(np.int64)
        some = np.zeros(len(a), dtype=bool)
        for r in range(reply_cells.shape[1]):
            dn = reply_cells[:, r].astype(np.int64)
            legal = dn >= 0
            if guided:
                legal &= ((sec >> r) & 1).astype(bool)
            kn = (an == dn) | ((an == d) & (dn == a))
            val = _bit(xs, kn.astype(np.int64), pos[np.maximum(an, 0)], pos[np.maximum(dn, 0)])
            some |= legal & val
        ok &= (an < 0) | some
    pa, pd = pos[a], pos[d]
    word, bit = pd >> 6, (np.uint64(1) << (pd & 63).astype(np.uint64))
    plane = out[0]
    np.bitwise_and.at(plane, (pa, word), ~bit)  # .at: several pairs may share a word
    np.bitwise_or.at(plane, (pa, word), np.where(ok, bit, np.uint64(0)))


_BLOCK = 1024


def _ranks(m: Model, planes: list[np.ndarray], final: np.ndarray, inside: bool) -> np.ndarray:
    """Bit planes of ranks (packed, over positions) to ``(P, N, N)`` ranks over cells.

    States of the packed set ``final`` keep their rank and the others get -1
    when ``inside``; the other way round when not. Built a block of attacker
    rows at a time, so that no ``L x L`` array is allocated.
    """
    pos, size = m.pos, m.size
    n = len(pos)
    dtype = np.dtype(np.int16 if len(planes) < 15 else np.int32)
    rank: np.ndarray = np.empty((m.planes, n, n), dtype=dtype)

    def bits(x: np.ndarray) -> np.ndarray:
        return np.unpackbits(np.ascontiguousarray(x).view(np.uint8), axis=-1, count=size, bitorder="little")

    for k in range(m.planes):
        for i0 in range(0, n, _BLOCK):
            rows = pos[i0:i0 + _BLOCK]
            acc: np.ndarray = np.zeros((len(rows), size), dtype=dtype)
            for b, plane in enumerate(planes):
                acc |= np.left_shift(bits(plane[k, rows]).astype(dtype), b)
            keep = bits(final[k, rows]).astype(bool)
            acc[~keep if inside else keep] = -1
            rank[k, i0:i0 + _BLOCK] = acc[:, pos]
    return rank


def _record(planes: list[np.ndarray], fresh: np.ndarray, value: int) -> None:
    """Add ``value`` to the rank bit planes on the states of ``fresh``."""
    b = 0
    while value >> b:
        if b == len(planes):
            planes.append(np.zeros_like(fresh))
        if (value >> b) & 1:
            planes[b] |= fresh
        b += 1


def _iterate(m: Model, start: np.ndarray, combine, fresh, kind: str, progress: Progress | None):
    """Iterate ``x -> combine(x, CPre(x))`` from ``start`` to its fixpoint.

    Returns the fixpoint, the rank planes of the states ``fresh(old, new)``
    of each step, and the number of iterates.
    """
    t0 = time.perf_counter()
    op = CPre(m)
    planes: list[np.ndarray] = []
    x, iters, dirty = start, 1, None
    while True:
        nxt = combine(x, op(x, dirty))
        if progress:
            progress(kind, iters, count(nxt), time.perf_counter() - t0)
        dirty = (nxt ^ x).any(axis=(0, 2))
        if not dirty.any():
            return x, planes, iters
        _record(planes, fresh(x, nxt), iters)
        x, iters = nxt, iters + 1


def solve_model(m: Model, progress: Progress | None = None) -> Solved:
    """Run the fixpoint of the scenario's objective on the explicit model."""
    base = m.typed & m.safe
    if m.objective == "reach-avoid":  # a state leaving Z at step i gets the attacker's rank i
        z, planes, iters = _iterate(m, base, lambda z, c: z & c, lambda old, new: old & ~new, "safety", progress)
        return Solved(z, _ranks(m, planes, z, inside=False), iters)
    y, planes, iters = _iterate(m, base & m.goal, lambda y, c: y | (base & c), lambda old, new: new & ~old,
                                "reach", progress)
    return Solved(y, _ranks(m, planes, y, inside=True), iters)
