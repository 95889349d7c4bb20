"""The explicit engine's strategies and result, with the interface of :mod:`reachavoid.grid.solve.synthesis`.

:class:`ExplicitStrategy` and :class:`ExplicitCounter` answer ``next`` and
``next_many`` exactly as :class:`reachavoid.grid.solve.synthesis.Strategy` and
:class:`reachavoid.grid.solve.synthesis.CounterStrategy` do on the same layers and rings
(same candidate order, same tests), but look the ranks up in arrays instead
of evaluating BDDs. Their ``layers``, ``rings`` and ``targets`` are built as
BDDs on first use (the strategy's export, the symbolic check on request),
from one BDD per bit of the rank.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from reachavoid.grid.solve.preference import preferred
from reachavoid.grid.solve.result import (  # noqa: F401  (inherited annotations, for pdoc)
    AttackerQueries,
    AttackerStrategy,
    DefenderQueries,
    DefenderStrategy,
    SynthesisResult,
)
from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["Round", "Ranks", "ExplicitStrategy", "ExplicitCounter", "ExplicitResult", "bdd_of", "count_winning"]


def bdd_of(spec: GR1Spec, mask: np.ndarray) -> Any:
    """The BDD of a ``(planes, N, N)`` boolean set of states ``[k, a, d]``."""
    def rows_of(plane: np.ndarray):
        return lambda d: np.ascontiguousarray(plane[:, d].T)  # rows [d, a] of the plane [a, d]

    return _join(spec, [spec.encoding.pairs_blockwise(rows_of(mask[k])) for k in range(mask.shape[0])])


def bdd_of_states(spec: GR1Spec, shape: tuple, flat: np.ndarray) -> Any:
    """The BDD of the states at the flat indices ``flat`` of a ``(planes, N, N)`` array.

    For a sparse set: each block of defender rows is filled from the states
    in it (sorted by defender cell once), so no ``N^2`` array is scanned.
    """
    planes, n, _ = shape
    k, a, d = np.unravel_index(np.asarray(flat, dtype=np.int64), shape)
    parts = []
    for plane in range(planes):
        sel = k == plane
        order = np.argsort(d[sel], kind="stable")
        ds, as_ = d[sel][order], a[sel][order]
        starts = np.searchsorted(ds, np.arange(n + 1))

        def rows(block: np.ndarray, ds=ds, as_=as_, starts=starts) -> np.ndarray:
            out = np.zeros((len(block), n), dtype=bool)
            lo, hi = starts[block], starts[block + 1]
            length = hi - lo
            at = np.repeat(np.arange(len(block)), length)
            idx = np.repeat(lo - np.cumsum(np.r_[0, length[:-1]]), length) + np.arange(int(length.sum()))
            out[at, as_[idx]] = True
            return out

        parts.append(spec.encoding.pairs_blockwise(rows))
    return _join(spec, parts)


def _join(spec: GR1Spec, parts: list) -> Any:
    if len(parts) == 1:
        return parts[0]
    return spec.encoding.bdd.ite(spec.encoding.flag(), parts[1], parts[0])


def count_winning(win: np.ndarray) -> int:
    """Winning pairs ``(a, d)`` of a ``(planes, N, N)`` set, with ``k = (a == d)`` under swap capture."""
    if win.shape[0] == 1:
        return int(win[0].sum())
    diag = np.einsum("ii->i", win[1]).sum()
    return int(win[0].sum() - np.einsum("ii->i", win[0]).sum() + diag)


class Round:
    """The legal moves of one round (docs/SEMANTICS.md), vectorized over queries in cells."""

    def __init__(self, spec: GR1Spec) -> None:
        sc = spec.scenario
        self.ab = spec.abstraction
        self.games = spec.games
        self.t = self.ab.target
        self.swap = sc.capture == "swap"
        self.paper = sc.objective == "paper"
        self.safety = sc.objective in ("reach-avoid", "capture")
        self.guided = sc.defender_moves == "game"
        self.cand = np.concatenate(
            [self.ab.moves, np.arange(self.ab.partition.size, dtype=np.int32)[:, None]], axis=1
        ).astype(np.int64)

    def captured(self, a, d, k) -> np.ndarray:
        return k if self.swap else a == d

    def attacker_ok(self, a, d, k, an) -> np.ndarray:
        frozen = self.captured(a, d, k) | (a == self.t)
        return (an >= 0) & np.where(frozen, an == a, (self.ab.moves[a] == an[:, None]).any(axis=1))

    def defender_ok(self, a, d, k, an, dn) -> tuple[np.ndarray, np.ndarray]:
        """Is ``dn`` a legal reply with a safe next state (``SysTrans /\\ Safe'``), and the next flag."""
        on_t = a == self.t
        stop = self.captured(a, d, k) | (on_t & (not self.paper))
        kn = np.where(stop, k, (an == dn) | (self.swap & (an == d) & (dn == a)))
        allowed = (self.ab.moves[d] == dn[:, None]).any(axis=1)
        if self.guided and self.games is not None:
            bits = self.games.security[d, a].astype(np.int64)
            rows = self.ab.game_moves[d]
            sec = ((bits[:, None] >> np.arange(rows.shape[1])) & 1).astype(bool)
            allowed = np.where(on_t, allowed, (sec & (rows == dn[:, None])).any(axis=1))
        ok = (dn >= 0) & np.where(stop, dn == d, allowed)
        if self.safety:
            ok &= ~((an == self.t) & ~kn)
        return ok, kn


@dataclass(frozen=True, eq=False)
class Ranks:
    """Ranks of the states ``[k, a, d]``, -1 for a state without one.

    Either an integer ``array``, or only the boolean ``member`` set when every
    state in it has rank 0 (a safety game's strategy, a reachability game's
    attacker): no array of ``N^2`` integers is then allocated.
    """

    array: np.ndarray | None
    member: np.ndarray | None = None

    def at(self, k, a, d) -> np.ndarray:
        if self.array is not None:
            return self.array[k, a, d].astype(np.int64)
        assert self.member is not None
        return np.where(self.member[k, a, d], 0, -1)

    @property
    def top(self) -> int:
        return 0 if self.array is None else int(self.array.max(initial=0))


def _plane(rnd: Round, k: np.ndarray) -> np.ndarray:
    return k.astype(np.int64) if rnd.swap else np.zeros(len(k), dtype=np.int64)


def _query(a, d, k) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a, d = np.asarray(a, dtype=np.int64), np.asarray(d, dtype=np.int64)
    return a, d, (a == d) if k is None else np.asarray(k, dtype=bool)


@dataclass(frozen=True, eq=False)
class ExplicitStrategy(DefenderQueries):
    """The defender's positional strategy over rank arrays (see :class:`reachavoid.grid.solve.synthesis.Strategy`).

    ``ranks``: the first layer holding each state, -1 outside W (all of W is
    rank 0 for a safety game, whose only layer is W).
    """

    spec: GR1Spec
    ranks: Ranks
    count: int
    winning: Any  # the BDD of W (the states of rank >= 0)

    @cached_property
    def round(self) -> Round:
        return Round(self.spec)

    @cached_property
    def sys_eff(self) -> Any:
        return self.spec.sys_trans & self.spec.prime(self.spec.safe)

    @cached_property
    def layers(self) -> tuple:
        """The nested layers as BDDs (for the strategy's export)."""
        if self.count == 1:
            return (self.winning,)
        return _Planes(self.spec, self.ranks, self.winning).at_most(range(self.count))

    def next_many(self, a, d, a_new, k=None) -> np.ndarray:
        """The defender's next cell per query, -1 where the strategy has no move."""
        rnd = self.round
        a, d, k = _query(a, d, k)
        a_new = np.asarray(a_new, dtype=np.int64)
        rank = self.ranks.at(_plane(rnd, k), a, d)
        bound = np.where(rank > 0, rank - 1, self.count - 1)
        ab = self.spec.abstraction
        cand = preferred(rnd.cand[d], ab.partition.centres, a_new, ab.target)
        out = np.full(len(a), -1, dtype=np.int64)
        for c in range(cand.shape[1]):
            dn = cand[:, c]
            legal, kn = rnd.defender_ok(a, d, k, a_new, dn)
            todo = (out < 0) & (rank >= 0) & legal
            r = self.ranks.at(_plane(rnd, kn), np.where(todo, a_new, 0), np.where(todo, dn, 0))
            hit = todo & (r >= 0) & (r <= bound)
            out[hit] = dn[hit]
        return out


@dataclass(frozen=True, eq=False)
class ExplicitCounter(AttackerQueries):
    """The attacker's positional strategy over rank arrays (see :class:`reachavoid.grid.solve.synthesis.CounterStrategy`).

    ``ranks``: the attacker's rank of each losing state (its ring), -1 in W.
    From ring ``i`` it keeps the defender out of ``targets[i]``: for a safety
    game W and the losing states of rank ``>= i`` (nothing from ring 0); for
    a reachability game W.
    """

    spec: GR1Spec
    ranks: Ranks
    count: int
    safety: bool
    winning: Any  # the BDD of W (the states of rank -1)

    @cached_property
    def round(self) -> Round:
        return Round(self.spec)

    @cached_property
    def _planes(self) -> _Planes:
        return _Planes(self.spec, self.ranks, self.spec.typed & ~self.winning)

    @cached_property
    def rings(self) -> tuple:
        return self._planes.equal(range(self.count))

    @cached_property
    def targets(self) -> tuple:
        typed = self.spec.typed
        if not self.safety:
            return (typed & ~self.rings[0],)
        lower = self._planes.at_most(range(self.count - 1))
        return (self.spec.encoding.bdd.false, *(typed & ~x for x in lower))

    def _in_target(self, ring: np.ndarray, kn, an, dn) -> np.ndarray:
        r = self.ranks.at(_plane(self.round, kn), an, dn)
        if not self.safety:
            return r < 0
        return (ring > 0) & ((r < 0) | (r >= ring))

    def next_many(self, a, d, k=None) -> np.ndarray:
        """The attacker's next cell per state, -1 outside its winning set."""
        rnd = self.round
        a, d, k = _query(a, d, k)
        ring = self.ranks.at(_plane(rnd, k), a, d)
        out = np.full(len(a), -1, dtype=np.int64)
        for c in range(rnd.cand.shape[1]):
            an = rnd.cand[a, c]
            good = (out < 0) & (ring >= 0) & rnd.attacker_ok(a, d, k, an)
            for j in range(rnd.cand.shape[1]):
                dn = rnd.cand[d, j]
                legal, kn = rnd.defender_ok(a, d, k, an, dn)
                hit = good & legal
                hit[hit] = self._in_target(ring[hit], kn[hit], an[hit], dn[hit])
                good &= ~hit
            out[good] = an[good]
        return out


class _Planes:
    """A rank array as one BDD per bit (of the non-negative ranks), for sets ``rank <= m`` and ``== m``.

    ``has`` is the BDD of the states with a rank (given: it is already built).
    """

    def __init__(self, spec: GR1Spec, ranks: Ranks, has: Any) -> None:
        self.spec = spec
        self.bdd = spec.encoding.bdd
        self.has = has  # the BDD of the states of rank >= 0
        rank = ranks.array
        self.bits: list = []
        if rank is None:
            return
        width = ranks.top.bit_length()
        if np.count_nonzero(rank >= 0) > rank.size // 16:  # dense: one pass over the array per bit
            self.bits = [bdd_of(spec, (rank >= 0) & ((rank >> b) & 1).astype(bool)) for b in range(width)]
            return
        flat = np.flatnonzero(rank >= 0)  # sparse: the ranked states only
        values = rank.reshape(-1)[flat]
        self.bits = [bdd_of_states(spec, rank.shape, flat[(values >> b) & 1 == 1]) for b in range(width)]

    def at_most(self, values) -> tuple:
        out = []
        for m in values:
            acc = self.bdd.true
            for b, bit in enumerate(self.bits):
                acc = (~bit | acc) if (m >> b) & 1 else (~bit & acc)
            out.append(self.has & acc)
        return tuple(out)

    def equal(self, values) -> tuple:
        out = []
        for m in values:
            acc = self.has
            for b, bit in enumerate(self.bits):
                acc &= bit if (m >> b) & 1 else ~bit
            out.append(acc)
        return tuple(out)


@dataclass(frozen=True, eq=False)
class ExplicitResult(SynthesisResult):
    """A :class:`reachavoid.grid.solve.synthesis.SynthesisResult` whose sets are arrays (``win[k, a, d]``)."""

    win: np.ndarray = field(default_factory=lambda: np.zeros((1, 0, 0), dtype=bool))

    def winning_mask(self) -> np.ndarray:
        """Boolean ``(N, N)`` array indexed ``[a, d]`` (with k = a == d under swap capture)."""
        if self.win.shape[0] == 1:
            return self.win[0]
        return np.where(np.eye(self.win.shape[1], dtype=bool), self.win[1], self.win[0])

    def contains(self, a: np.ndarray, d: np.ndarray, k: np.ndarray | None = None) -> np.ndarray:
        a, d, k = _query(a, d, k)
        return self.win[k.astype(np.int64) if self.win.shape[0] == 2 else 0, a, d]

    def winning_count(self) -> int:
        return count_winning(self.win)

    def bdd_nodes(self) -> dict[str, int]:
        out = {"env_trans": len(self.spec.env_trans), "sys_trans": len(self.spec.sys_trans),
               "winning": len(self.winning)}
        out["manager"] = len(self.spec.encoding.bdd)
        return out
