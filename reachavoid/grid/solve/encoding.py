"""Encodings of the players' cells as BDD variables of an omega automaton.

``integer``: one bounded integer per player. On a grid its value is the *slot*
``(i - 1) * 2**cb + (j - 1)`` (``cb`` bits for the column), so the high bits are
the row and the low bits the column, and grid moves are small adders; other
arenas number their cells. The BDD order interleaves the two players' bits of
equal significance with each primed bit next to its unprimed one.

``onehot``: the paper's propositions ``a11 .. a33`` and ``d11 .. d33``, one
Boolean per cell, with the mutual exclusion of eqs. (13) and (19) as the type
invariant.

Every relation is built from numpy arrays (truth tables), never by parsing
one formula per cell pair; omega does not enforce declared integer ranges, so
the type invariants are explicit BDDs that the spec conjoins.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Generator
from contextlib import closing
from typing import Any

import numpy as np
from omega.symbolic import temporal as trl

from reachavoid.common import progress
from reachavoid.common.bddops import TableBuilder, from_table, int_table_bits, require_cudd
from reachavoid.common.errors import SizeLimitError
from reachavoid.grid.model.abstraction import proposition
from reachavoid.grid.model.partition import Partition

__all__ = ["Encoding", "IntegerEncoding", "OneHotEncoding", "make_encoding", "ONEHOT_LIMIT"]

#: Truth tables of cell-pair relations are built in blocks of at most 2**PAIRS_BLOCK_BITS entries.
PAIRS_BLOCK_BITS = 22
#: Largest arena for the one-hot encoding (its relations grow with the number of pairs).
ONEHOT_LIMIT = 400

PLAYERS = ("a", "d")


def _prime(v: str) -> str:
    return v + "'"


class Encoding:
    """Common interface; ``player`` is ``'a'`` (attacker) or ``'d'`` (defender)."""

    name = "?"

    def __init__(self, part: Partition, with_flag: bool):
        self.part = part
        self.with_flag = with_flag
        self.aut = trl.Automaton()
        require_cudd(self.aut.bdd)
        self.bdd = self.aut.bdd

    # -- to be provided by subclasses
    def in_set(self, player: str, mask: np.ndarray, primed: bool = False) -> Any:
        """BDD of "the player is in one of the cells of ``mask``" (bool array over cells)."""
        raise NotImplementedError

    def func(self, player: str, f: np.ndarray) -> Any:
        """BDD over (x, x') of ``f[x] >= 0 and x' = f[x]`` (f: cell -> cell or -1)."""
        raise NotImplementedError

    def pairs(self, table: np.ndarray) -> Any:
        """BDD over (d, a) of ``table[d, a]`` (bool ``(N, N)``), unprimed.

        Built block by block (:meth:`pairs_blockwise`): the extra memory is one block.
        """
        table = np.asarray(table)
        if table.shape != (self.part.size, self.part.size):
            raise ValueError(f"pair table of shape {table.shape}, expected {(self.part.size,) * 2}")
        return self.pairs_blockwise(lambda d: table[d].astype(bool, copy=False))

    def pairs_blockwise(self, rows: Callable[[np.ndarray], np.ndarray], bits: int | None = None) -> Any:
        """BDDs over unprimed (d, a) of a pair relation handed over a block of defender rows at a time.

        Parameters
        ----------
        rows
            ``rows(d)`` is called with a 1-D int64 array of defender cell indices
            (each cell exactly once over all calls, in blocks of at most about
            ``2**PAIRS_BLOCK_BITS / N`` cells) and returns an array of shape
            ``(len(d), N)`` indexed ``[i, a]``: Boolean (the relation holds at
            ``(d[i], a)``) when ``bits`` is None, else unsigned integers whose
            bit j is relation j (nonzero is true without ``bits``). With more
            than one block it is called from up to ``PAIRS_WORKERS`` worker
            threads at once, each walking a contiguous run of blocks, while the
            calling thread turns finished blocks into BDDs: it must be
            thread-safe and must not touch the BDD manager.
        bits
            None for one relation, else the number of relations packed as bits.

        Returns
        -------
        One BDD (``bits`` None) or a tuple of ``bits`` BDDs. Peak extra memory:
        about two blocks per worker (the ones being computed and queued) and
        the one being converted.
        """
        raise NotImplementedError

    def equal(self, pa: bool, pd: bool) -> Any:
        """BDD of "attacker (primed if ``pa``) and defender (primed if ``pd``) in one cell"."""
        raise NotImplementedError

    def columns(self, player: str, cells: np.ndarray, primed: bool = False) -> dict[str, np.ndarray]:
        """Bit columns (var -> bool array) of the player being in ``cells`` (for evaluation)."""
        raise NotImplementedError

    def decode(self, player: str, values: dict[str, Any]) -> int:
        """Cell index from a satisfying assignment of unprimed variables."""
        raise NotImplementedError

    def vars_of(self, player: str, primed: bool = False) -> list[str]:
        """The (bit-level or integer) variables of a player, as omega names them."""
        raise NotImplementedError

    # -- shared
    def cell(self, player: str, k: int, primed: bool = False) -> Any:
        mask = np.zeros(self.part.size, dtype=bool)
        mask[k] = True
        return self.in_set(player, mask, primed)

    def typed(self, player: str, primed: bool = False) -> Any:
        """Type invariant: the player is in exactly one free cell."""
        return self.in_set(player, np.ones(self.part.size, dtype=bool), primed)

    def stay(self, player: str) -> Any:
        """x' = x (for a typed x)."""
        return self.func(player, np.arange(self.part.size))

    def flag(self, primed: bool = False) -> Any:
        return self.aut.add_expr("k'" if primed else "k")


class IntegerEncoding(Encoding):
    """One integer per player (a slot number, see the module docstring)."""

    name = "integer"

    def __init__(self, part: Partition, with_flag: bool, players: tuple[str, ...] = PLAYERS):
        super().__init__(part, with_flag)
        self.players = tuple(players)  # reachavoid.teams declares one integer per robot
        self.col_bits = 0
        if part.grid is not None and part.rowcol is not None:
            cb = max(1, math.ceil(math.log2(part.grid[1])))
            rb = max(1, math.ceil(math.log2(part.grid[0])))
            self.col_bits = cb
            self.slot = ((part.rowcol[:, 0].astype(np.int64) - 1) << cb) | (part.rowcol[:, 1] - 1)
            self.width = rb + cb
        else:
            self.width = max(1, math.ceil(math.log2(part.size)))
            self.slot = np.arange(part.size, dtype=np.int64)
        nslots = 1 << self.width
        self.cell_of_slot = np.full(nslots, -1, dtype=np.int64)
        self.cell_of_slot[self.slot] = np.arange(part.size)
        decl: dict[str, Any] = {p: (0, nslots - 1) for p in self.players}
        if with_flag:
            decl["k"] = "bool"
        self.aut.declare_variables(**decl)
        self.bits = {p: list(self.aut.vars[p]["bitnames"]) for p in self.players}
        order: list[str] = []
        for i in self.bit_order():
            for p in self.players:
                b = self.bits[p][i]
                order += [b, _prime(b)]
        if with_flag:
            order += ["k", "k'"]
        self.bdd.reorder({v: lvl for lvl, v in enumerate(order)})
        self.bdd.configure(reordering=False)  # the static order beats sifting here (docs/performance.md)

    def bit_order(self) -> list[int]:
        """Bit positions from the top of the BDD down: most significant first; on a grid the
        row and column bits alternate (measured: 7x faster than rows-then-columns at 64x64,
        and intermediate fixpoint sets stay ~20x smaller)."""
        if not self.col_bits:
            return list(reversed(range(self.width)))
        rows = list(reversed(range(self.col_bits, self.width)))
        cols = list(reversed(range(self.col_bits)))
        out: list[int] = []
        for k in range(max(len(rows), len(cols))):
            out += rows[k : k + 1] + cols[k : k + 1]
        return out

    def vars_of(self, player: str, primed: bool = False) -> list[str]:
        return [_prime(player) if primed else player]

    def _axes(self, player: str, primed: bool) -> list[str]:
        bits = int_table_bits(self.bits[player])
        return [_prime(b) for b in bits] if primed else bits

    def _slot_table(self, mask: np.ndarray) -> np.ndarray:
        t = np.zeros(1 << self.width, dtype=bool)
        t[self.slot[mask]] = True
        return t.reshape((2,) * self.width)

    def in_set(self, player, mask, primed=False):
        return from_table(self.bdd, self._axes(player, primed), self._slot_table(np.asarray(mask, bool)))

    def func(self, player, f):
        """``player' = f(player)`` (memoized: the spec and the solver ask for the same moves)."""
        f = np.asarray(f)
        key = (player, f.dtype.str, f.shape, f.tobytes())
        memo = self.__dict__.setdefault("_func_memo", {})
        if key not in memo:
            memo[key] = self._func(player, f)
        return memo[key]

    def _func(self, player, f):
        valid = f >= 0
        u = self.in_set(player, valid)
        target_slot = np.zeros(1 << self.width, dtype=np.int64)
        target_slot[self.slot[valid]] = self.slot[f[valid]]
        axes = self._axes(player, False)
        for i, b in enumerate(self.bits[player]):
            bit = ((target_slot >> i) & 1).astype(bool).reshape((2,) * self.width)
            u &= self.bdd.apply("<=>", self.bdd.var(_prime(b)), from_table(self.bdd, axes, bit))
        return u

    def pairs_blockwise(self, rows, bits=None):
        """Blocks of defender cells sharing the defender's high slot bits: a truth table
        of at most ``2**PAIRS_BLOCK_BITS`` entries per block over the rest of the bits
        (:class:`reachavoid.common.bddops.TableBuilder`), joined under the high bits."""
        w = self.width
        high = max(0, min(w, 2 * w - PAIRS_BLOCK_BITS))  # defender bits fixed per block
        low = w - high
        d_bits = self.bits["d"]  # little-endian: d_bits[i] has weight 2**i
        builder = TableBuilder(self.bdd, int_table_bits(d_bits[:low]) + self._axes("a", False))
        block_of = self.slot >> low
        order = np.argsort(block_of, kind="stable")
        starts = np.r_[0, np.flatnonzero(np.diff(block_of[order])) + 1]
        blocks = [(int(block_of[order[s]]), order[s:e]) for s, e in zip(starts, np.r_[starts[1:], order.size])]
        count = 1 if bits is None else bits
        out = [self.bdd.false] * count
        with closing(_prefetched(rows, blocks)) as ready:  # closed (workers stopped) on any error
            for done, (p, cells, vals) in enumerate(ready, start=1):
                self._add_block(out, builder, p, cells, np.asarray(vals), low, bits)
                progress.tick(f"pair relations (games) of {self.part.size} cells: block {done} of {len(blocks)}")
        progress.clear()
        return out[0] if bits is None else tuple(out)

    def _add_block(self, out: list, builder: TableBuilder, p: int, cells: np.ndarray, vals: np.ndarray,
                   low: int, bits: int | None) -> None:
        """OR one block's relations (defender high bits ``p``) into ``out``."""
        w = self.width
        if bits is None and vals.dtype != np.bool_:
            vals = vals != 0
        if vals.shape != (cells.size, self.part.size):
            raise ValueError(f"rows() returned shape {vals.shape}, expected {(cells.size, self.part.size)}")
        if not vals.any():
            return
        flat = builder.level_order(self._block_table(cells, low, vals, len(out)).reshape((2,) * (low + w)))
        cube = self.bdd.true
        for i in range(low, w):  # the block's defender high bits
            v = self.bdd.var(self.bits["d"][i])
            cube &= v if (p >> (i - low)) & 1 else ~v
        for j in range(len(out)):
            u = builder.build(flat if bits is None else flat & flat.dtype.type(1 << j))
            if u != self.bdd.false:
                out[j] |= u & cube

    def _block_table(self, cells: np.ndarray, low: int, vals: np.ndarray, count: int) -> np.ndarray:
        """``vals[i, a]`` placed at ``[slot(cells[i]) mod 2**low, slot(a)]`` of a
        ``(2**low, 2**w)`` table (0 on slots that are no cell); uint8 when ``count <= 8``
        relations fit (a smaller table to transpose)."""
        dtype = np.bool_ if vals.dtype == np.bool_ else (np.uint8 if count <= 8 else vals.dtype)
        rows = self.slot[cells] & ((1 << low) - 1)
        full = self.slot.size == 1 << self.width and bool((self.slot == np.arange(self.slot.size)).all())
        if full and rows.size == 1 << low and bool((rows == np.arange(rows.size)).all()):
            return vals.astype(dtype, copy=False)
        big = np.zeros((1 << low, 1 << self.width), dtype=dtype)
        if full:
            big[rows] = vals
        else:
            big[np.ix_(rows, self.slot)] = vals
        return big

    def equal(self, pa, pd):
        u = self.bdd.true
        for ba, bd in zip(self.bits["a"], self.bits["d"]):
            va = self.bdd.var(_prime(ba) if pa else ba)
            vd = self.bdd.var(_prime(bd) if pd else bd)
            u &= self.bdd.apply("<=>", va, vd)
        return u & self.typed("a", pa)

    def columns(self, player, cells, primed=False):
        s = self.slot[np.asarray(cells)]
        return {
            (_prime(b) if primed else b): ((s >> i) & 1).astype(bool)
            for i, b in enumerate(self.bits[player])
        }

    def decode(self, player, values):
        return int(self.cell_of_slot[int(values[player])])


class OneHotEncoding(Encoding):
    """The paper's propositions, one Boolean per cell and player."""

    name = "onehot"

    def __init__(self, part: Partition, with_flag: bool):
        if part.size > ONEHOT_LIMIT:
            raise SizeLimitError(
                f"{part.size} cells: the one-hot encoding is limited to {ONEHOT_LIMIT} cells; "
                "use encoding='integer'"
            )
        super().__init__(part, with_flag)
        self.props = {p: [proposition(p, n) for n in part.names] for p in PLAYERS}
        decl: dict[str, Any] = {v: "bool" for p in PLAYERS for v in self.props[p]}
        if with_flag:
            decl["k"] = "bool"
        self.aut.declare_variables(**decl)
        order: list[str] = []
        for k in range(part.size):
            for p in PLAYERS:
                v = self.props[p][k]
                order += [v, _prime(v)]
        if with_flag:
            order += ["k", "k'"]
        self.bdd.reorder({v: lvl for lvl, v in enumerate(order)})
        self._mutex: dict[tuple[str, bool], Any] = {}

    def vars_of(self, player, primed=False):
        return [_prime(v) if primed else v for v in self.props[player]]

    def _var(self, player: str, k: int, primed: bool):
        v = self.props[player][k]
        return self.bdd.var(_prime(v) if primed else v)

    def mutex(self, player: str, primed: bool = False):
        """Exactly one proposition of the player holds (eqs. (13), (19))."""
        key = (player, primed)
        if key not in self._mutex:
            none, one = self.bdd.true, self.bdd.false
            for k in range(self.part.size):
                x = self._var(player, k, primed)
                one = (one & ~x) | (none & x)
                none &= ~x
            self._mutex[key] = one
        return self._mutex[key]

    def in_set(self, player, mask, primed=False):
        u = self.bdd.false
        for k in np.nonzero(mask)[0]:
            u |= self._var(player, int(k), primed)
        return u & self.mutex(player, primed)

    def func(self, player, f):
        u = self.bdd.false
        for k, t in enumerate(np.asarray(f)):
            if t >= 0:
                u |= self._var(player, k, False) & self._var(player, int(t), True)
        return u & self.mutex(player) & self.mutex(player, True)

    def pairs_blockwise(self, rows, bits=None):
        """One block (the one-hot encoding is limited to ``ONEHOT_LIMIT`` cells)."""
        n = self.part.size
        vals = np.asarray(rows(np.arange(n, dtype=np.int64)))
        if vals.shape != (n, n):
            raise ValueError(f"rows() returned shape {vals.shape}, expected {(n, n)}")
        out = []
        for j in range(1 if bits is None else bits):
            table = vals.astype(bool) if bits is None else ((vals >> j) & 1).astype(bool)
            u = self.bdd.false
            for d in np.flatnonzero(table.any(axis=1)).tolist():
                u |= self._var("d", d, False) & self.in_set("a", table[d])
            out.append(u & self.mutex("d"))
        return out[0] if bits is None else tuple(out)

    def equal(self, pa, pd):
        u = self.bdd.false
        for k in range(self.part.size):
            u |= self._var("a", k, pa) & self._var("d", k, pd)
        return u & self.mutex("a", pa) & self.mutex("d", pd)

    def columns(self, player, cells, primed=False):
        cells = np.asarray(cells)
        return {
            (_prime(v) if primed else v): cells == k for k, v in enumerate(self.props[player])
        }

    def decode(self, player, values):
        hits = [k for k, v in enumerate(self.props[player]) if values.get(v)]
        if len(hits) != 1:
            raise ValueError(f"not a one-hot assignment of {player}: {hits}")
        return hits[0]


#: Worker threads computing the blocks of :meth:`Encoding.pairs_blockwise` (numpy releases the GIL).
PAIRS_WORKERS = 2


def _prefetched(rows: Callable[[np.ndarray], np.ndarray], blocks: list) -> Generator[tuple, None, None]:
    """``(key, cells, rows(cells))`` for every block, in the order they are ready.

    Up to ``PAIRS_WORKERS`` threads each walk a contiguous run of the blocks (so
    that consecutive calls of one thread see neighbouring cells) and hand each
    result over a queue of one slot per worker: at most two blocks per worker
    are alive at a time.
    """
    workers = max(1, min(PAIRS_WORKERS, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1))
    if len(blocks) < 2 or workers < 1:
        for p, cells in blocks:
            yield p, cells, rows(cells)
        return
    import queue
    import threading

    runs = [r for r in np.array_split(np.arange(len(blocks)), min(workers, len(blocks))) if r.size]
    out: queue.Queue = queue.Queue(maxsize=len(runs))
    stop = threading.Event()

    def work(run: np.ndarray) -> None:
        try:
            for k in run.tolist():
                if stop.is_set():
                    return
                p, cells = blocks[k]
                out.put((p, cells, rows(cells)))
        except BaseException as exc:  # handed to the consumer, which re-raises it
            out.put(exc)

    threads = [threading.Thread(target=work, args=(r,), daemon=True) for r in runs]
    for t in threads:
        t.start()
    try:
        for _ in range(len(blocks)):
            got = out.get()
            if isinstance(got, BaseException):
                raise got
            yield got
    finally:
        stop.set()
        while any(t.is_alive() for t in threads):  # unblock workers waiting on a full queue
            try:
                out.get(timeout=0.05)
            except queue.Empty:
                pass
        for t in threads:
            t.join()


def make_encoding(name: str, part: Partition, with_flag: bool) -> Encoding:
    """The encoding called ``name`` ('integer' or 'onehot')."""
    return {"integer": IntegerEncoding, "onehot": OneHotEncoding}[name](part, with_flag)
