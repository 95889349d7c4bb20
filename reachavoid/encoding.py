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
from typing import Any

import numpy as np
from omega.symbolic import temporal as trl

from reachavoid.abstraction import proposition
from reachavoid.bddops import from_table, int_table_bits, require_cudd
from reachavoid.errors import SizeLimitError
from reachavoid.partition import Partition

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
        """BDD over (d, a) of ``table[d, a]`` (bool ``(N, N)``), unprimed."""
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
        self.bdd.configure(reordering=False)  # the static order beats sifting here (README)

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

    def pairs(self, table):
        """Built block by block: one truth table per value of the defender's high bits
        (at most ``PAIRS_BLOCK`` entries each), so no 2^(2w)-entry table is ever allocated."""
        table = np.asarray(table, dtype=bool)
        w = self.width
        high = max(0, min(w, 2 * w - PAIRS_BLOCK_BITS))  # defender bits fixed per block
        low = w - high
        d_bits = self.bits["d"]  # little-endian: d_bits[i] has weight 2**i
        axes = [b for b in int_table_bits(d_bits[:low])] + self._axes("a", False)
        block_of = self.slot >> low
        u = self.bdd.false
        for p in np.unique(block_of[table.any(axis=1)]).tolist():
            rows = np.nonzero(block_of == p)[0]
            big = np.zeros((1 << low, 1 << w), dtype=bool)
            big[np.ix_(self.slot[rows] & ((1 << low) - 1), self.slot)] = table[rows]
            part = from_table(self.bdd, axes, big.reshape((2,) * (low + w)))
            for i in range(low, w):  # the block's defender high bits
                v = self.bdd.var(d_bits[i])
                part &= v if (p >> (i - low)) & 1 else ~v
            u |= part
        return u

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

    def pairs(self, table):
        u = self.bdd.false
        for d in range(self.part.size):
            row = np.nonzero(table[d])[0]
            if row.size:
                u |= self._var("d", d, False) & self.in_set("a", np.isin(np.arange(self.part.size), row))
        return u & self.mutex("d")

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


def make_encoding(name: str, part: Partition, with_flag: bool) -> Encoding:
    """The encoding called ``name`` ('integer' or 'onehot')."""
    return {"integer": IntegerEncoding, "onehot": OneHotEncoding}[name](part, with_flag)
