"""Synthesis of the defender's strategy (section 3.3) over ``dd.cudd`` BDDs.

Two engines on the same omega automaton (:mod:`reachavoid.spec`):

- ``fixpoint`` (default): the game has no attacker liveness (eq. (14)) and one
  defender goal, so the GR(1) fixpoint of Bloem et al. (2012) collapses to a
  safety game (``reach-avoid``: nu Z. Safe /\\ CPre(Z)) or a constrained
  reachability game (``paper``/``capture``: mu Y. Safe /\\ (Goal \\/ CPre(Y))),
  computed with relational products (``and_exists``): through the transition
  relations for a free defender, one pair of move slots at a time for the
  game-guided one (:meth:`_Game.cpre_shifted`). Its layers give a positional
  strategy (rank-decreasing moves) and, where the defender loses, the
  attacker's positional counterstrategy.
- ``omega``: omega's generic ``solve_streett_game`` (nested GR(1) fixpoints);
  used to confirm the dedicated engine and as a benchmark baseline.

CPre is Mealy: ``CPre(Z) = \\A a'. EnvTrans => \\E d'. SysTrans /\\ Safe' /\\ Z'``.
Nothing here enumerates states; strategies are nested BDD layers queried step by
step by evaluating the candidate moves.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import dd.cudd as cudd
import numpy as np

from reachavoid.abstraction import build_abstraction
from reachavoid.bddops import bit_names, evaluate, gc_paused
from reachavoid.games import build_games
from reachavoid.preference import preferred
from reachavoid.result import ENUMERATION_LIMIT, AttackerQueries, DefenderQueries, SynthesisResult
from reachavoid.scenario import Scenario
from reachavoid.spec import GR1Spec, build_spec

__all__ = [
    "Strategy",
    "CounterStrategy",
    "SynthesisResult",
    "synthesize",
    "solve",
    "ENGINES",
    "ENUMERATION_LIMIT",
]

ENGINES = ("fixpoint", "explicit", "omega")

Progress = Callable[[str, int, int, float], None]


@dataclass(frozen=True, eq=False)
class _Shift:
    """One pair of move slots: attacker slot c, defender slot r (static per spec).

    The move is (a, d) -> (g_c(a), f_r(d)); ``guard`` is where the defender may
    use slot r; ``caught`` (swap capture) is where the move ends in a capture,
    so that k' holds.
    """

    att: int  # index into _Game.att_rels
    dfd: int  # index into _Game.def_rels (or the free ones, for the target slots)
    guard: Any
    caught: Any


@dataclass(frozen=True, eq=False)
class _Game:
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
    def of(cls, spec: GR1Spec) -> _Game:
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


def _distinct(x: np.ndarray) -> list[int]:
    """The distinct values of ``x``, ascending (``np.unique`` imports ``numpy.ma``: 20-40 ms)."""
    return sorted(set(x.tolist()))


def _state_columns(spec: GR1Spec, a, d, k=None, primed: bool = False) -> dict[str, np.ndarray]:
    enc = spec.encoding
    cols = {**enc.columns("a", a, primed), **enc.columns("d", d, primed)}
    if enc.with_flag:
        cols["k'" if primed else "k"] = (np.asarray(a) == np.asarray(d)) if k is None else np.asarray(k, bool)
    return cols


def _candidates(ab) -> np.ndarray:
    """Every cell a player may be asked about next: its moves, then itself (absorbing states)."""
    return np.concatenate([ab.moves, np.arange(ab.partition.size, dtype=np.int32)[:, None]], axis=1)


def _rank(spec: GR1Spec, layers: tuple, a, d, k) -> np.ndarray:
    """Index of the first (nested, growing) layer holding each state; len(layers) if none."""
    bdd = spec.encoding.bdd
    lo = np.zeros(len(a), dtype=np.int64)
    hi = np.full(len(a), len(layers), dtype=np.int64)
    while (lo < hi).any():
        mid = (lo + hi) // 2
        inside = np.zeros(len(a), dtype=bool)
        todo = lo < hi
        for m in _distinct(mid[todo]):
            idx = np.nonzero(todo & (mid == m))[0]
            inside[idx] = evaluate(bdd, layers[m], _state_columns(spec, a[idx], d[idx], k[idx]))
        hi = np.where(todo & inside, mid, hi)
        lo = np.where(todo & ~inside, mid + 1, lo)
    return lo


@dataclass(frozen=True, eq=False)
class Strategy(DefenderQueries):
    """The defender's positional strategy, kept symbolic as nested layers.

    ``layers[0] <= layers[1] <= ... <= layers[-1] = W``. From a state of rank
    r > 0 (first layer holding it) the defender answers with a move allowed by
    ``SysTrans /\\ Safe'`` into ``layers[r - 1]`` (progress toward the goal);
    from rank 0 with a move into W (for safety games ``layers = (W,)``).
    Queries evaluate BDDs on the candidate moves, tried in the order of
    :func:`reachavoid.preference.preferred` (closest to the attacker, then to the
    target); nothing is enumerated.
    """

    spec: GR1Spec
    sys_eff: Any
    layers: tuple


    def next_many(self, a, d, a_new, k=None) -> np.ndarray:
        """Vectorized :meth:`next`: -1 where the strategy has no move."""
        spec = self.spec
        ab = spec.abstraction
        bdd = spec.encoding.bdd
        a, d, a_new = (np.asarray(x, dtype=np.int64) for x in (a, d, a_new))
        k = (a == d) if k is None else np.asarray(k, dtype=bool)
        rank = _rank(spec, self.layers, a, d, k)
        goal_layer = np.where(rank > 0, rank - 1, len(self.layers) - 1)
        cand = preferred(_candidates(ab)[d], ab.partition.centres, a_new, ab.target)
        out = np.full(len(a), -1, dtype=np.int64)
        flags = (False, True) if spec.encoding.with_flag else (None,)
        for c in range(cand.shape[1]):
            dn = cand[:, c].astype(np.int64)
            todo = (out < 0) & (dn >= 0) & (rank < len(self.layers))
            if not todo.any():
                continue
            ok = np.zeros(len(a), dtype=bool)
            for kp in flags:
                idx = np.nonzero(todo)[0]
                cols = {**_state_columns(spec, a[idx], d[idx], k[idx])}
                cols.update(spec.encoding.columns("a", a_new[idx], primed=True))
                cols.update(spec.encoding.columns("d", dn[idx], primed=True))
                if kp is not None:
                    cols["k'"] = np.full(len(idx), kp)
                legal = evaluate(bdd, self.sys_eff, cols)
                for m in _distinct(goal_layer[idx[legal]]):
                    sel = idx[legal][goal_layer[idx[legal]] == m]
                    ksel = None if kp is None else np.full(len(sel), kp)
                    ok[sel] |= evaluate(bdd, self.layers[m], _state_columns(spec, a_new[sel], dn[sel], ksel))
            out[ok] = dn[ok]
        return out


@dataclass(frozen=True, eq=False)
class CounterStrategy(AttackerQueries):
    """The attacker's positional winning strategy where the defender loses.

    ``rings[i]`` are the states of attacker rank i and ``targets[i]`` the set
    the attacker keeps the defender out of from there: it picks a legal a'
    such that no legal defender reply (``SysTrans /\\ Safe'``) lands in
    ``targets[i]``. For safety games the rank drops every round until the
    attacker stands on the target; for reachability games the attacker stays
    outside the defender's winning set forever.
    """

    spec: GR1Spec
    sys_eff: Any
    rings: tuple
    targets: tuple

    @cached_property
    def _upto(self) -> tuple:
        """``_upto[i]`` is the union of ``rings[0..i]`` (built once, on the first query)."""
        acc = self.spec.encoding.bdd.false
        out = []
        for r in self.rings:
            acc = acc | r
            out.append(acc)
        return tuple(out)

    def _rank(self, a: np.ndarray, d: np.ndarray, k: np.ndarray) -> np.ndarray:
        """The first ring holding each state (-1 in none), by bisection over :attr:`_upto`.

        The first i with a state in ``rings[i]`` is the first i with it in
        ``_upto[i]``, a predicate monotone in i: about log2(len(rings))
        evaluations per distinct midpoint instead of one per ring.
        """
        spec, bdd = self.spec, self.spec.encoding.bdd
        n = len(self.rings)
        ring = np.full(len(a), -1, dtype=np.int64)
        if n == 0 or len(a) == 0:
            return ring
        inside = evaluate(bdd, self._upto[-1], _state_columns(spec, a, d, k))
        lo = np.zeros(len(a), dtype=np.int64)
        hi = np.full(len(a), n - 1, dtype=np.int64)  # invariant: the rank lies in [lo, hi]
        while True:
            todo = np.nonzero(inside & (lo < hi))[0]
            if todo.size == 0:
                break
            mid = (lo[todo] + hi[todo]) // 2
            for m in _distinct(mid):
                sel = todo[mid == m]
                hit = evaluate(bdd, self._upto[m], _state_columns(spec, a[sel], d[sel], k[sel]))
                hi[sel[hit]] = m
                lo[sel[~hit]] = m + 1
        ring[inside] = lo[inside]
        return ring

    def next_many(self, a, d, k=None) -> np.ndarray:
        """The attacker's next cell from each state (-1 outside the attacker's winning set)."""
        spec = self.spec
        ab = spec.abstraction
        enc = spec.encoding
        bdd = enc.bdd
        a, d = np.asarray(a, dtype=np.int64), np.asarray(d, dtype=np.int64)
        k = (a == d) if k is None else np.asarray(k, dtype=bool)
        ring = self._rank(a, d, k)
        cand = _candidates(ab)
        flags = (False, True) if enc.with_flag else (None,)
        out = np.full(len(a), -1, dtype=np.int64)
        for c in range(cand.shape[1]):
            an = cand[a, c].astype(np.int64)
            todo = (out < 0) & (an >= 0) & (ring >= 0)
            if not todo.any():
                continue
            idx = np.nonzero(todo)[0]
            cols = _state_columns(spec, a[idx], d[idx], k[idx])
            cols.update(enc.columns("a", an[idx], primed=True))
            good = evaluate(bdd, spec.env_trans, cols)
            for j in range(cand.shape[1]):  # every defender reply must miss the target set
                dn = cand[d[idx], j].astype(np.int64)
                has = good & (dn >= 0)
                if not has.any():
                    continue
                sel = np.nonzero(has)[0]
                for kp in flags:
                    sub = {v: col[sel] for v, col in cols.items()}
                    sub.update(enc.columns("d", dn[sel], primed=True))
                    kk = None
                    if kp is not None:
                        kk = np.full(len(sel), kp)
                        sub["k'"] = kk
                    hits = evaluate(bdd, self.sys_eff, sub)
                    for i in _distinct(ring[idx[sel]][hits]):
                        m = hits & (ring[idx[sel]] == i)
                        nxt = _state_columns(spec, an[idx[sel]][m], dn[sel][m], None if kk is None else kk[m])
                        hits[m] = evaluate(bdd, self.targets[i], nxt)
                    good[sel[hits]] = False
            out[idx[good]] = an[idx[good]]
        return out



def _witness(spec: GR1Spec, win: Any) -> dict[int, int]:
    """For each attacker start, the first defender start from which the defender wins."""
    ab = spec.abstraction
    enc = spec.encoding
    starts_a = np.array(ab.initial("attacker"))
    starts_d = np.array(ab.initial("defender"))
    a = np.repeat(starts_a, len(starts_d))
    d = np.tile(starts_d, len(starts_a))
    cols = {**enc.columns("a", a), **enc.columns("d", d)}
    if enc.with_flag:
        cols["k"] = a == d
    ok = evaluate(enc.bdd, win & spec.sys_init, cols).reshape(len(starts_a), len(starts_d))
    return {
        int(x): (int(starts_d[np.argmax(ok[i])]) if ok[i].any() else -1) for i, x in enumerate(starts_a)
    }


def _fixpoint(game: _Game, progress: Progress | None):
    """Returns ``(W, strategy layers, counter rings, counter targets, iterations)``."""
    with gc_paused(game.spec.encoding.bdd):
        return _fixpoint_sets(game, progress)


def _fixpoint_sets(game: _Game, progress: Progress | None):
    spec = game.spec
    base = spec.typed & spec.safe
    if spec.scenario.objective == "reach-avoid":  # safety: nu Z. Safe /\ CPre(Z)
        zs = _iterate(base, game.stepper(safety=True), "safety", progress)
        win = zs[-1]
        # attacker rank i + 1: in Z_i but not Z_{i+1}; it escapes Z_i whatever the defender replies
        rings = [spec.typed & ~spec.safe] + [zi & ~zj for zi, zj in zip(zs, zs[1:])]
        targets = [spec.encoding.bdd.false] + zs[:-1]
        return win, (win,), tuple(rings), tuple(targets), len(zs)
    # reachability: mu Y. Safe /\ (Goal \/ CPre(Y))
    ys = _iterate(base & spec.goal, game.stepper(safety=False), "reach", progress)
    win = ys[-1]
    return win, tuple(ys), (spec.typed & ~win,), (win,), len(ys)


def _iterate(start: Any, step: Callable[[Any], Any], kind: str, progress: Progress | None) -> list:
    """The iterates of a monotone BDD sequence up to its fixpoint (the fixpoint is last)."""
    t0 = time.perf_counter()
    seq = [start]
    while True:
        nxt = step(seq[-1])
        if progress:
            progress(kind, len(seq), len(nxt), time.perf_counter() - t0)
        if nxt == seq[-1]:
            return seq
        seq.append(nxt)


def _omega(game: _Game) -> tuple[Any, int]:
    from omega.games import gr1

    z, yij, _ = gr1.solve_streett_game(game.spec.aut)
    return z & game.spec.typed, sum(len(y) for y in yij)


def solve(spec: GR1Spec, engine: str = "fixpoint", progress: Progress | None = None,
          memory_limit: int | None = None) -> SynthesisResult:
    """Solve the game of a specification with the chosen engine (``auto``: :mod:`reachavoid.engine_choice`).

    ``memory_limit`` (bytes, default the available memory) bounds the explicit engine.
    """
    if engine not in ENGINES + ("auto",):
        raise ValueError(f"unknown engine {engine!r}; valid: auto, {', '.join(ENGINES)}")
    if spec.formulas is not None:  # the scenario's own formulas: the general GR(1) engine
        from reachavoid.gr1 import solve_gr1

        return solve_gr1(spec, engine, progress, memory_limit)  # type: ignore[return-value]
    choice = None
    if engine == "auto":
        from reachavoid.engine_choice import choose

        choice = choose(spec, memory_limit)
        engine = choice.engine
    if engine == "explicit":
        from reachavoid.explicit import solve_explicit

        res: SynthesisResult = solve_explicit(spec, progress, memory_limit)
    else:
        res = _solve_bdd(spec, engine, progress)
    return res if choice is None else replace(res, choice=choice)


def _solve_bdd(spec: GR1Spec, engine: str, progress: Progress | None) -> SynthesisResult:
    game = _Game.of(spec)
    t0 = time.perf_counter()
    if engine == "omega":
        win, iters = _omega(game)
        strategy = counter = None
    else:
        win, layers, rings, targets, iters = _fixpoint(game, progress)
        strategy = Strategy(spec, game.sys_eff, layers)
        counter = CounterStrategy(spec, game.sys_eff, rings, targets)
    t1 = time.perf_counter()
    witness = _witness(spec, win)
    realizable = all(d >= 0 for d in witness.values())
    attacker = counter
    if realizable:
        counter = None  # the strategy also wins from every winning state of an unrealizable game
    return SynthesisResult(
        attacker=attacker,
        spec=spec,
        engine=engine,
        realizable=realizable,
        winning=win,
        strategy=strategy,
        counter=counter,
        witness=witness,
        iterations=iters,
        timings={"solve": t1 - t0, "initial": time.perf_counter() - t1},
    )


def synthesize(scenario: Scenario, engine: str = "fixpoint", progress: Progress | None = None,
               memory_limit: int | None = None) -> SynthesisResult:
    """The whole discrete pipeline: partition, abstraction, games, spec, synthesis (timed)."""
    times: dict[str, float] = {}
    t = time.perf_counter()
    ab = build_abstraction(scenario)
    times["abstraction"] = time.perf_counter() - t
    t = time.perf_counter()
    games = build_games(ab) if scenario.defender_moves == "game" else None
    times["games"] = time.perf_counter() - t
    t = time.perf_counter()
    spec = build_spec(ab, games)
    times["spec"] = time.perf_counter() - t
    res = solve(spec, engine, progress, memory_limit)
    res.timings.update(times)
    return res
