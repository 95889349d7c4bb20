"""Synthesis of the defender's strategy (section 3.3) over ``dd.cudd`` BDDs.

Two engines on the same omega automaton (:mod:`reachavoid.grid.solve.spec`):

- ``fixpoint`` (default): the game has no attacker liveness (eq. (14)) and one
  defender goal, so the GR(1) fixpoint of Bloem et al. (2012) collapses to a
  safety game (``reach-avoid``: nu Z. Safe /\\ CPre(Z)) or a constrained
  reachability game (``paper``/``capture``: mu Y. Safe /\\ (Goal \\/ CPre(Y))),
  computed with relational products (``and_exists``): through the transition
  relations for a free defender, one pair of move slots at a time for the
  game-guided one (:meth:`BddGame.cpre_shifted`). Its layers give a positional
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

import numpy as np

from reachavoid.common.bddops import evaluate, gc_paused
from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.grid.model.games import build_games
from reachavoid.grid.model.scenario import Scenario
from reachavoid.grid.solve.game import BddGame, candidates, distinct_cells, rank_of, state_columns
from reachavoid.grid.solve.preference import preferred
from reachavoid.grid.solve.result import (
    ENUMERATION_LIMIT,
    AttackerQueries,
    DefenderQueries,
    SynthesisResult,
)
from reachavoid.grid.solve.spec import GR1Spec, build_spec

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
class Strategy(DefenderQueries):
    """The defender's positional strategy, kept symbolic as nested layers.

    ``layers[0] <= layers[1] <= ... <= layers[-1] = W``. From a state of rank
    r > 0 (first layer holding it) the defender answers with a move allowed by
    ``SysTrans /\\ Safe'`` into ``layers[r - 1]`` (progress toward the goal);
    from rank 0 with a move into W (for safety games ``layers = (W,)``).
    Queries evaluate BDDs on the candidate moves, tried in the order of
    :func:`reachavoid.grid.solve.preference.preferred` (closest to the attacker, then to the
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
        rank = rank_of(spec, self.layers, a, d, k)
        goal_layer = np.where(rank > 0, rank - 1, len(self.layers) - 1)
        cand = preferred(candidates(ab)[d], ab.partition.centres, a_new, ab.target)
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
                cols = {**state_columns(spec, a[idx], d[idx], k[idx])}
                cols.update(spec.encoding.columns("a", a_new[idx], primed=True))
                cols.update(spec.encoding.columns("d", dn[idx], primed=True))
                if kp is not None:
                    cols["k'"] = np.full(len(idx), kp)
                legal = evaluate(bdd, self.sys_eff, cols)
                for m in distinct_cells(goal_layer[idx[legal]]):
                    sel = idx[legal][goal_layer[idx[legal]] == m]
                    ksel = None if kp is None else np.full(len(sel), kp)
                    ok[sel] |= evaluate(bdd, self.layers[m], state_columns(spec, a_new[sel], dn[sel], ksel))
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
        inside = evaluate(bdd, self._upto[-1], state_columns(spec, a, d, k))
        lo = np.zeros(len(a), dtype=np.int64)
        hi = np.full(len(a), n - 1, dtype=np.int64)  # invariant: the rank lies in [lo, hi]
        while True:
            todo = np.nonzero(inside & (lo < hi))[0]
            if todo.size == 0:
                break
            mid = (lo[todo] + hi[todo]) // 2
            for m in distinct_cells(mid):
                sel = todo[mid == m]
                hit = evaluate(bdd, self._upto[m], state_columns(spec, a[sel], d[sel], k[sel]))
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
        cand = candidates(ab)
        flags = (False, True) if enc.with_flag else (None,)
        out = np.full(len(a), -1, dtype=np.int64)
        for c in range(cand.shape[1]):
            an = cand[a, c].astype(np.int64)
            todo = (out < 0) & (an >= 0) & (ring >= 0)
            if not todo.any():
                continue
            idx = np.nonzero(todo)[0]
            cols = state_columns(spec, a[idx], d[idx], k[idx])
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
                    for i in distinct_cells(ring[idx[sel]][hits]):
                        m = hits & (ring[idx[sel]] == i)
                        nxt = state_columns(spec, an[idx[sel]][m], dn[sel][m], None if kk is None else kk[m])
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


def _fixpoint(game: BddGame, progress: Progress | None):
    """Returns ``(W, strategy layers, counter rings, counter targets, iterations)``."""
    with gc_paused(game.spec.encoding.bdd):
        return _fixpoint_sets(game, progress)


def _fixpoint_sets(game: BddGame, progress: Progress | None):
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


def _omega(game: BddGame) -> tuple[Any, int]:
    from omega.games import gr1

    z, yij, _ = gr1.solve_streett_game(game.spec.aut)
    return z & game.spec.typed, sum(len(y) for y in yij)


def solve(spec: GR1Spec, engine: str = "fixpoint", progress: Progress | None = None,
          memory_limit: int | None = None) -> SynthesisResult:
    """Solve the game of a specification with the chosen engine (``auto``: :mod:`reachavoid.grid.solve.engine_choice`).

    ``memory_limit`` (bytes, default the available memory) bounds the explicit engine.
    """
    if engine not in ENGINES + ("auto",):
        raise ValueError(f"unknown engine {engine!r}; valid: auto, {', '.join(ENGINES)}")
    if spec.formulas is not None:  # the scenario's own formulas: the general GR(1) engine
        from reachavoid.grid.solve.gr1_engine import solve_gr1

        return solve_gr1(spec, engine, progress, memory_limit)  # type: ignore[return-value]
    choice = None
    if engine == "auto":
        from reachavoid.grid.solve.engine_choice import choose

        choice = choose(spec, memory_limit)
        engine = choice.engine
    if engine == "explicit":
        from reachavoid.grid.solve.explicit import solve_explicit

        res: SynthesisResult = solve_explicit(spec, progress, memory_limit)
    else:
        res = _solve_bdd(spec, engine, progress)
    return res if choice is None else replace(res, choice=choice)


def _solve_bdd(spec: GR1Spec, engine: str, progress: Progress | None) -> SynthesisResult:
    game = BddGame.of(spec)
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
