"""The grid game over BDDs: its relations and controllable predecessor, and the queries strategies share.

:class:`BddGame` holds what the fixpoints of :mod:`reachavoid.grid.solve.synthesis` and the general
GR(1) engine (:mod:`reachavoid.grid.solve.gr1`) iterate: the per-direction move relations, CPre,
and the state columns and candidate moves that their strategies evaluate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import dd.cudd as cudd
import numpy as np

from reachavoid.common.bddops import bit_names, evaluate
from reachavoid.grid.solve.spec import GR1Spec


@dataclass(frozen=True, eq=False)
class _Shift:
    """One pair of move slots: attacker slot c, defender slot r (static per spec).

    The move is (a, d) -> (g_c(a), f_r(d)); ``guard`` is where the defender may
    use slot r; ``caught`` (swap capture) is where the move ends in a capture,
    so that k' holds.
    """

    att: int  # index into BddGame.att_rels
    dfd: int  # index into BddGame.def_rels (or the free ones, for the target slots)
    guard: Any
    caught: Any


@dataclass(frozen=True, eq=False)
class BddGame:
    """The spec prepared for the fixpoints: move-slot shifts and bit-level variable lists.

    For a game-guided defender, CPre is computed per pair of move slots instead
    of through the transition relations (:meth:`cpre_shifted`): with ``Y_{c,r}(a, d) = Z(g_c(a), f_r(d), k')``,
    ``CPre(Z) = /\\_c (no slot c \\/ \\/_r Guard_r /\\ Y_{c,r})`` on states where the
    game goes on, and ``Z`` itself on absorbing states. Every ``Y_{c,r}`` is a
    relational product of Z with a small function relation, and no set over
    (a, d, a') is ever built. It equals the relational CPre of the spec's
    ``EnvTrans``/``SysTrans`` (the tests compare both engines with omega's
    generic solver and with an explicit oracle).
    """

    spec: GR1Spec
    rename: dict[str, str]
    sys_eff: Any  # SysTrans /\ Safe'
    live: Any  # typed, game goes on, attacker not on the target
    live_target: Any  # typed, game goes on, attacker on the target (objective paper only)
    frozen: Any  # typed and absorbing (captured, or game over on the target)
    slots: tuple  # per attacker slot c: (valid_c(a), tuple of _Shift per defender slot)
    target_slots: tuple  # attacker stays on the target: _Shift per free defender slot
    att_rels: tuple  # a' = g_c(a); the last one is the attacker staying
    def_rels: tuple  # d' = f_r(d) for the slots of the defender's allowed moves
    free_rels: tuple  # d' = f_j(d) for its ordinary moves
    a_bits: tuple  # (unprimed, primed) attacker bits
    d_bits: tuple  # (unprimed, primed) defender bits
    game_moves: Any = None  # M(a, d, d') = \/_r Guard_r /\ d' = f_r(d) (game-guided, no flag)

    @classmethod
    def of(cls, spec: GR1Spec) -> BddGame:
        aut = spec.aut
        enc = spec.encoding
        bdd = enc.bdd
        ab = spec.abstraction
        sc = spec.scenario

        def bits(names: list[str]) -> list[str]:
            return bit_names(aut, names)

        state = bits(aut.varlist["env"]) + bits(aut.varlist["sys"])
        primed = [b + "'" for b in state]
        at_target = enc.cell("a", ab.target)
        stop = spec.captured | (at_target if sc.objective != "paper" else bdd.false)
        live_all = spec.typed & ~stop
        swap = enc.with_flag
        if swap:
            cross = enc.equal(True, True) | (enc.equal(True, False) & enc.equal(False, True))
        game = sc.defender_moves == "game"

        def shift(c: int, att_rel: Any, r: int, def_rel: Any, guard: Any) -> _Shift:
            if swap:
                caught = cudd.and_exists(att_rel & def_rel, cross, [b for b in primed if b != "k'"])
            else:
                caught = bdd.false
            return _Shift(c, r, guard, caught)

        free_rels = [enc.func("d", ab.moves[:, j]) for j in range(ab.moves.shape[1])]
        if game:
            def_rels = [enc.func("d", ab.game_moves[:, r]) for r in range(ab.game_moves.shape[1])]
            guards = list(spec.security)
        else:
            def_rels, guards = free_rels, [bdd.true] * len(free_rels)
        att_rels = [enc.func("a", ab.moves[:, c]) for c in range(ab.moves.shape[1])]
        slots = []
        for c, g in enumerate(att_rels):
            valid = aut.exist(aut.varlist["env'"], g)
            slots.append(
                (valid, tuple(shift(c, g, r, f, gd) for r, (f, gd) in enumerate(zip(def_rels, guards))))
            )
        att_rels.append(enc.stay("a"))
        stay = len(att_rels) - 1
        target_slots = tuple(shift(stay, att_rels[stay], j, f, bdd.true) for j, f in enumerate(free_rels))
        a_bits = bits(aut.varlist["env"])
        d_bits = [b for b in bits(aut.varlist["sys"]) if b != "k"]
        return cls(
            spec=spec,
            rename=dict(zip(state, primed)),
            sys_eff=spec.sys_trans & spec.prime(spec.safe),
            live=live_all & ~at_target,
            live_target=live_all & at_target,
            frozen=spec.typed & stop,
            slots=tuple(slots),
            target_slots=target_slots,
            att_rels=tuple(att_rels),
            def_rels=tuple(def_rels),
            free_rels=tuple(free_rels),
            a_bits=(a_bits, [b + "'" for b in a_bits]),
            d_bits=(d_bits, [b + "'" for b in d_bits]),
            game_moves=_union(bdd, [g & f for g, f in zip(guards, def_rels)]) if game and not swap else None,
        )

    def primed(self, u: Any) -> Any:
        return self.spec.encoding.bdd.let(self.rename, u)

    def stepper(self, safety: bool) -> Callable[[Any], Any]:
        """One step of the fixpoint iteration, ``Z -> Z /\\ CPre(Z)`` (``safety``) or
        ``Y -> Y \\/ (Typed /\\ Safe /\\ CPre(Y))``, returning the same sets as those formulas.

        For the game-guided defender each step after the first asks CPre only on
        the states that can see the last change (the frontier): a state none of
        whose successors changed keeps its answer. Proof (safety): if
        ``Z_i = Z_{i-1} /\\ CPre(Z_{i-1})`` and no successor of ``s`` in ``Z_i``
        lies in ``D = Z_{i-1} \\ Z_i``, the reply that kept ``s`` in ``Z_{i-1}``
        keeps it in ``Z_i``; (reachability) a state outside ``Y_i`` none of whose
        successors is in ``Y_i \\ Y_{i-1}`` has ``CPre(Y_i) = CPre(Y_{i-1})`` there,
        which did not hold. "Can see" over-approximates through every move of
        both players (:meth:`_touching`). Measured 1.3-1.7x on open grids.
        """
        spec = self.spec
        base = spec.typed & spec.safe
        game = spec.scenario.defender_moves == "game"
        last: list = []  # the previous iterate

        def step(z: Any) -> Any:
            prev = last[0] if last else None
            last[:] = [z]
            if safety:
                if prev is None or not game:
                    return self.cpre(z, care=z)
                care = z & self._touching(prev & ~z)
                return (z & ~care) | self.cpre(z, care=care)
            if prev is None or not game:
                return z | (base & self.cpre(z))
            return z | self.cpre(z, care=base & ~z & self._touching(z & ~prev))

        return step

    def _touching(self, changed: Any) -> Any:
        """States with a move of the attacker and one of the defender (any moves) into ``changed``."""
        att, dfd = self._any_moves
        flag = ["k'"] if self.spec.encoding.with_flag else []
        over_d = cudd.and_exists(dfd, self.primed(changed), self.d_bits[1] + flag)
        return cudd.and_exists(att, over_d, self.a_bits[1])

    @cached_property
    def _any_moves(self) -> tuple:
        """(every attacker move, every defender move) as relations."""
        bdd = self.spec.encoding.bdd
        return _union(bdd, list(self.att_rels)), _union(bdd, [*self.def_rels, *self.free_rels])

    def cpre(self, z: Any, care: Any = None) -> Any:
        """Mealy controllable predecessor: the defender can keep the next state in ``z``.

        With ``care``, only ``care /\\ CPre(z)`` is asked for (cheaper for the game-guided defender).
        """
        if self.spec.scenario.defender_moves == "free":
            out = self.cpre_relational(z)
            return out if care is None else care & out
        if self.game_moves is not None:
            return self.cpre_moves(z, care)
        return self.cpre_shifted(z, care)

    def cpre_relational(self, z: Any) -> Any:
        """``\\A a'. EnvTrans => \\E d', k'. SysTrans /\\ Safe' /\\ Z'`` by two relational products.

        Fastest when the defender's reply set does not depend on the attacker's
        current cell (free moves): the inner product is then a set over (a', d).
        """
        spec = self.spec
        sys_p = self.d_bits[1] + (["k'"] if spec.encoding.with_flag else [])
        reply = cudd.and_exists(self.sys_eff, self.primed(z), sys_p)
        return ~cudd.and_exists(spec.env_trans, ~reply, self.a_bits[1]) & spec.typed

    def cpre_moves(self, z: Any, care: Any = None) -> Any:
        """The same predecessor through the defender's move relation (game-guided, no flag).

        ``CPre(Z) = /\\_c (no slot c \\/ \\E d'. M(a, d, d') /\\ T_c(a, d'))`` on states
        where the game goes on, with ``T_c(a, d') = Z_s(g_c(a), d')`` (one shift of
        the attacker per slot) and ``M`` the union of the guarded defender slots, so
        two relational products per attacker slot. ``M`` is restricted once to the
        live states of ``care`` (restricting it again per slot costs more than it
        saves). Measured 3-4x faster than :meth:`cpre_shifted` on the safety
        fixpoints of open grids (128x128: 3.5 s against 12 s).
        """
        spec = self.spec
        bdd = spec.encoding.bdd
        zs_state = z & spec.safe
        zp = bdd.let(dict(zip(*self.a_bits)), bdd.let(dict(zip(*self.d_bits)), zs_state))  # Z_s(a', d')
        pre = self.live if care is None else self.live & care
        moves = self.game_moves & pre
        for c, (valid, _) in enumerate(self.slots):
            landed = cudd.and_exists(self.att_rels[c], zp, self.a_bits[1])  # Z_s(g_c(a), d')
            pre &= ~valid | cudd.and_exists(moves, landed, self.d_bits[1])
        frozen = self.frozen if care is None else self.frozen & care
        out = pre | (frozen & zs_state)
        target = self.live_target if care is None else self.live_target & care
        if target != bdd.false:
            some = bdd.false
            for f in self.free_rels:  # the attacker stays on the target, the defender moves freely
                some |= cudd.and_exists(f, bdd.let(dict(zip(*self.d_bits)), zs_state), self.d_bits[1])
            out |= target & some
        return out & spec.typed

    def cpre_shifted(self, z: Any, care: Any = None) -> Any:
        """The same predecessor, one pair of move slots at a time (game-guided defender).

        Shifts one player at a time: ``S_r(a', d) = Z(a', f_r(d))`` once per
        defender slot, then ``Y_{c,r}(a, d) = S_r(g_c(a), d)``. With ``care``,
        returns ``care /\\ CPre(z)``: each guard is first restricted to the states
        still in question (``care`` and the attacker slots so far), which keeps
        the products small (measured 1.4-2x faster on the safety fixpoints).
        """
        spec = self.spec
        bdd = spec.encoding.bdd
        zs_state = z & spec.safe
        parts: tuple = (zs_state,)
        if spec.encoding.with_flag:
            parts = (bdd.let({"k": False}, zs_state), bdd.let({"k": True}, zs_state))
        d_ren = dict(zip(*self.d_bits))
        a_ren = dict(zip(*self.a_bits))
        by_defender: dict[tuple[int, bool], tuple] = {}

        def shifted(sh: _Shift, free: bool) -> Any:
            key = (sh.dfd, free)
            if key not in by_defender:  # S_r(a', d) = Z(a', f_r(d)), with a' renamed for the next shift
                rel = (self.free_rels if free else self.def_rels)[sh.dfd]
                by_defender[key] = tuple(
                    bdd.let(a_ren, cudd.and_exists(rel, bdd.let(d_ren, part), self.d_bits[1]))
                    for part in parts
                )
            got = [cudd.and_exists(self.att_rels[sh.att], x, self.a_bits[1]) for x in by_defender[key]]
            return got[0] if len(got) == 1 else bdd.ite(sh.caught, got[1], got[0])

        pre = self.live if care is None else self.live & care
        for valid, shifts in self.slots:
            some = bdd.false
            for sh in shifts:
                guard = sh.guard if care is None else sh.guard & pre
                if guard != bdd.false:
                    some |= guard & shifted(sh, False)
            pre &= ~valid | some
        frozen = self.frozen if care is None else self.frozen & care
        out = pre | (frozen & zs_state)
        target = self.live_target if care is None else self.live_target & care
        if target != bdd.false:
            some = bdd.false
            for sh in self.target_slots:
                some |= shifted(sh, True)
            out |= target & some
        return out & spec.typed


def _union(bdd, parts: list) -> Any:
    out = bdd.false
    for u in parts:
        out |= u
    return out


def distinct_cells(x: np.ndarray) -> list[int]:
    """The distinct values of ``x``, ascending (``np.unique`` imports ``numpy.ma``: 20-40 ms)."""
    return sorted(set(x.tolist()))


def state_columns(spec: GR1Spec, a, d, k=None, primed: bool = False) -> dict[str, np.ndarray]:
    enc = spec.encoding
    cols = {**enc.columns("a", a, primed), **enc.columns("d", d, primed)}
    if enc.with_flag:
        cols["k'" if primed else "k"] = (np.asarray(a) == np.asarray(d)) if k is None else np.asarray(k, bool)
    return cols


def candidates(ab) -> np.ndarray:
    """Every cell a player may be asked about next: its moves, then itself (absorbing states)."""
    return np.concatenate([ab.moves, np.arange(ab.partition.size, dtype=np.int32)[:, None]], axis=1)


def rank_of(spec: GR1Spec, layers: tuple, a, d, k) -> np.ndarray:
    """Index of the first (nested, growing) layer holding each state; len(layers) if none."""
    bdd = spec.encoding.bdd
    lo = np.zeros(len(a), dtype=np.int64)
    hi = np.full(len(a), len(layers), dtype=np.int64)
    while (lo < hi).any():
        mid = (lo + hi) // 2
        inside = np.zeros(len(a), dtype=bool)
        todo = lo < hi
        for m in distinct_cells(mid[todo]):
            idx = np.nonzero(todo & (mid == m))[0]
            inside[idx] = evaluate(bdd, layers[m], state_columns(spec, a[idx], d[idx], k[idx]))
        hi = np.where(todo & inside, mid, hi)
        lo = np.where(todo & ~inside, mid + 1, lo)
    return lo
