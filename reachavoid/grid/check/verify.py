"""Independent explicit-state checks of what synthesis reports.

The rules of a round are re-implemented here from docs/SEMANTICS.md with the
abstraction's move arrays and the decision table, not from the BDDs of
:mod:`reachavoid.grid.solve.spec`, and the objectives are checked by graph search, not
by the fixpoints of :mod:`reachavoid.grid.solve.synthesis`:

- strategy: from every claimed winning state, for every legal attacker move,
  the strategy's answer is a legal defender move into a claimed winning state
  (closure), every such state is safe (``reach-avoid``/``capture``), and the
  closed loop has no cycle of uncaptured states (``paper``/``capture``), so
  every play is eventually captured;
- counterstrategy: from every state claimed losing, the attacker's answer is
  legal and every legal defender reply stays losing; under ``reach-avoid`` the
  closed loop has no cycle before the attacker stands on the target.

Together the two certify the whole winning set, and also the query code of
the strategies (what ``next`` answers). :func:`check` always runs the symbolic
check by closure (:mod:`reachavoid.grid.check.closure`), which certifies the sets at every
size; the explicit check runs on top of it on small arenas
(``EXPLICIT_AUTO_LIMIT``) or on request (``method="explicit"``, up to
``CHECK_LIMIT`` pairs). docs/SEMANTICS.md says what each establishes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from reachavoid.common.errors import SizeLimitError, VerificationError
from reachavoid.grid.check.closure import check_closure
from reachavoid.grid.solve.synthesis import SynthesisResult

__all__ = ["CHECK_LIMIT", "CHECKS", "EXPLICIT_AUTO_LIMIT", "CheckReport", "check", "check_ranked", "check_symbolic"]

#: Largest number of cell pairs checked explicitly.
CHECK_LIMIT = 1_000_000
#: The explicit check runs by default up to this many pairs (milliseconds there).
EXPLICIT_AUTO_LIMIT = 2_500
#: Values of ``check(method=...)`` and of ``synth --check``.
CHECKS = ("auto", "symbolic", "explicit")


@dataclass(frozen=True)
class CheckReport:
    """What was checked.

    Attributes
    ----------
    method
        ``'symbolic'`` (closure, every size) or ``'rank'`` (the explicit
        engine's rank certificate, every size), each with ``'+explicit'`` when
        the explicit check ran too.
    states, transitions
        Typed states classified (winning or losing) and attacker moves from
        them, each checked against every defender reply (symbolic check).
    strategy_checked, counter_checked
        The defender's strategy (W is winning) and the attacker's (its
        complement is losing) were certified; both together certify W.
    products
        Relational products of the symbolic check.
    explicit_transitions
        Closed-loop transitions enumerated by the explicit check (0 if it did not run).
    """

    method: str
    states: int
    transitions: int
    strategy_checked: bool
    counter_checked: bool
    products: int = 0
    explicit_transitions: int = 0


class _Rules:
    """The round of docs/SEMANTICS.md on explicit states, vectorized over arrays."""

    def __init__(self, res: SynthesisResult):
        sc = res.scenario
        self.ab = res.spec.abstraction
        self.games = res.spec.games
        self.t = self.ab.target
        self.paper = sc.objective == "paper"
        self.safety = sc.objective in ("reach-avoid", "capture")
        self.reach = sc.objective in ("paper", "capture")
        self.swap = sc.capture == "swap"
        self.game = sc.defender_moves == "game"
        n = self.ab.partition.size
        self.n = n

    def attacker_moves(self, a, d, k) -> np.ndarray:
        """(M, K) legal a' (padded -1)."""
        moves = self.ab.moves[a].astype(np.int64)
        frozen = k | (a == self.t)
        only = np.full_like(moves, -1)
        only[:, 0] = a
        return np.where(frozen[:, None], only, moves)

    def defender_legal(self, a, d, k, dn) -> np.ndarray:
        """Is d' = dn a legal defender move at state (a, d, k)? (the attacker's move is irrelevant)"""
        on_t = (a == self.t) & ~k
        stop = k | (on_t & (not self.paper))
        free = (self.ab.moves[d] == dn[:, None]).any(axis=1)
        if self.game and self.games is not None:
            rows = self.ab.game_moves[d]
            bits = self.games.security[d, a].astype(np.int64)
            sec = ((bits[:, None] >> np.arange(rows.shape[1])) & 1).astype(bool) & (rows >= 0)
            guided = (sec & (rows == dn[:, None])).any(axis=1)
            allowed = np.where(on_t, free, guided)
        else:
            allowed = free
        return np.where(stop, dn == d, allowed)

    def defender_moves(self, a, d, k) -> np.ndarray:
        """(M, K') every legal d' (padded -1), for the counterstrategy check."""
        cand = np.concatenate([self.ab.moves[d], d[:, None]], axis=1).astype(np.int64)
        out = np.full_like(cand, -1)
        for c in range(cand.shape[1]):
            ok = (cand[:, c] >= 0) & self.defender_legal(a, d, k, np.where(cand[:, c] >= 0, cand[:, c], 0))
            out[:, c] = np.where(ok, cand[:, c], -1)
        # the stay column may repeat a move of M(d); duplicates are harmless
        return out

    def flag(self, a, d, k, an, dn) -> np.ndarray:
        kn = k | (an == dn)
        if self.swap:
            kn |= (an == d) & (dn == a)
        return kn

    def safe(self, a, k) -> np.ndarray:
        return ~((a == self.t) & ~k) if self.safety else np.ones(len(a), dtype=bool)


def _acyclic(n_nodes: int, src: np.ndarray, dst: np.ndarray) -> bool:
    """Kahn's algorithm on an explicit graph with integer nodes."""
    if len(src) == 0:
        return True
    order = np.argsort(src, kind="stable")
    src, dst = src[order], dst[order]
    start = np.searchsorted(src, np.arange(n_nodes + 1))
    indeg = np.bincount(dst, minlength=n_nodes)
    # iterative peeling of sinks is equivalent; peel sources in numpy rounds
    alive = np.ones(n_nodes, dtype=bool)
    frontier = np.nonzero(indeg == 0)[0]
    removed = 0
    while frontier.size:
        removed += frontier.size
        alive[frontier] = False
        lo, hi = start[frontier], start[frontier + 1]
        if (hi > lo).any():
            idx = np.concatenate([np.arange(x, y) for x, y in zip(lo, hi) if y > x])
            np.subtract.at(indeg, dst[idx], 1)
            cand = np.flatnonzero(np.bincount(dst[idx], minlength=n_nodes))  # np.unique imports numpy.ma
            frontier = cand[(indeg[cand] == 0) & alive[cand]]
        else:
            frontier = np.zeros(0, dtype=np.int64)
    return removed == n_nodes


def _fail(res: SynthesisResult, what: str, a: int, d: int, detail: str) -> VerificationError:
    names = res.spec.abstraction.partition.names
    return VerificationError(
        f"{res.scenario.name}: {what} refuted at attacker {names[a]}, defender {names[d]}: {detail}"
    )


def _check_strategy(res: SynthesisResult, rules: _Rules, win: np.ndarray) -> int:
    n = rules.n
    a, d = np.nonzero(win)  # uncaptured-by-swap states (k = a == d)
    k = a == d
    if rules.safety:
        bad = ~rules.safe(a, k)
        if bad.any():
            i = int(np.argmax(bad))
            raise _fail(res, "strategy", a[i], d[i], "a claimed winning state is unsafe")
    live = ~k
    a, d, k = a[live], d[live], k[live]
    moves = rules.attacker_moves(a, d, k)
    src, dst = [], []
    node = np.full((n, n), -1, dtype=np.int64)
    node[a, d] = np.arange(len(a))
    count = 0
    assert res.strategy is not None
    for c in range(moves.shape[1]):
        an = moves[:, c]
        has = an >= 0
        if not has.any():
            continue
        sa, sd, sk, san = a[has], d[has], k[has], an[has]
        dn = res.strategy.next_many(sa, sd, san, sk)
        none = dn < 0
        if none.any():
            i = int(np.argmax(none))
            raise _fail(res, "strategy", sa[i], sd[i], f"no answer to the attacker's move to cell {san[i]}")
        legal = rules.defender_legal(sa, sd, sk, dn)
        if not legal.all():
            i = int(np.argmin(legal))
            raise _fail(res, "strategy", sa[i], sd[i], f"illegal defender move to cell {dn[i]}")
        kn = rules.flag(sa, sd, sk, san, dn)
        if rules.safety and not rules.safe(san, kn).all():
            i = int(np.argmin(rules.safe(san, kn)))
            raise _fail(res, "strategy", sa[i], sd[i], "the next state is unsafe")
        swap_caught = kn & (san != dn)  # captured by swap: absorbing, nothing more to check
        inside = win[san, dn] | swap_caught
        if not inside.all():
            i = int(np.argmin(inside))
            raise _fail(res, "strategy", sa[i], sd[i], "the next state is outside the claimed winning set")
        count += len(sa)
        loop = ~kn
        src.append(node[sa[loop], sd[loop]])
        dst.append(node[san[loop], dn[loop]])
    if rules.reach and src:
        s, t = np.concatenate(src), np.concatenate(dst)
        if not _acyclic(len(a), s, t):
            raise VerificationError(
                f"{res.scenario.name}: strategy refuted: a closed-loop cycle avoids capture forever"
            )
    return count


def _check_counter(res: SynthesisResult, rules: _Rules, win: np.ndarray) -> int:
    n = rules.n
    a, d = np.nonzero(~win)
    k = a == d
    if k.any():
        i = int(np.argmax(k))
        raise _fail(res, "winning set", a[i], d[i], "a captured state is claimed losing")
    assert res.attacker is not None
    an = res.attacker.next_many(a, d, k)
    legal = (rules.attacker_moves(a, d, k) == an[:, None]).any(axis=1) & (an >= 0)
    if not legal.all():
        i = int(np.argmin(legal))
        raise _fail(res, "counterstrategy", a[i], d[i], f"no legal attacker move (got {an[i]})")
    replies = rules.defender_moves(a, d, k)
    node = np.full((n, n), -1, dtype=np.int64)
    node[a, d] = np.arange(len(a))
    src, dst = [], []
    count = 0
    for c in range(replies.shape[1]):
        dn = replies[:, c]
        has = dn >= 0
        sa, sd, sk, san, sdn = a[has], d[has], k[has], an[has], dn[has]
        kn = rules.flag(sa, sd, sk, san, sdn)
        if kn.any():
            i = int(np.argmax(kn))
            raise _fail(res, "counterstrategy", sa[i], sd[i], "the defender can capture")
        lost = ~win[san, sdn]
        if not lost.all():
            i = int(np.argmin(lost))
            raise _fail(res, "counterstrategy", sa[i], sd[i], "a defender reply reaches a winning state")
        count += len(sa)
        if rules.safety and not rules.reach:
            going = rules.safe(sa, sk)  # on the target the attacker has already won
            src.append(node[sa[going], sd[going]])
            dst.append(node[san[going], sdn[going]])
    if src and not _acyclic(len(a), np.concatenate(src), np.concatenate(dst)):
        raise VerificationError(
            f"{res.scenario.name}: counterstrategy refuted: a cycle never reaches the target"
        )
    return count


def check(res: SynthesisResult, method: str = "auto") -> CheckReport:
    """Check a synthesis result; raises :class:`VerificationError` on the first refuted claim.

    The symbolic check by closure (:mod:`reachavoid.grid.check.closure`) runs at every
    size; for the explicit engine's results (which hold their sets as arrays)
    the rank check (:func:`check_ranked`) runs instead, unless ``method`` is
    ``"symbolic"``. The explicit check runs as well with ``method="explicit"`` (up to
    ``CHECK_LIMIT`` pairs), and with ``"auto"`` on arenas up to
    ``EXPLICIT_AUTO_LIMIT`` pairs, where it costs milliseconds.
    """
    if method not in CHECKS:
        raise ValueError(f"unknown check {method!r}; valid: {', '.join(CHECKS)}")
    if res.spec.formulas is not None:
        raise ValueError("a result of the general GR(1) engine (the scenario has its own formulas): "
                         "check it with reachavoid.cli.gr1.check_gr1")
    n = res.spec.abstraction.partition.size
    ranked = res.engine == "explicit" and method != "symbolic"
    sym = check_ranked(res) if ranked else check_symbolic(res)
    explicit = method == "explicit" or (method == "auto" and n * n <= EXPLICIT_AUTO_LIMIT)
    if not explicit:
        return sym
    if n * n > CHECK_LIMIT:
        raise SizeLimitError(f"{n * n} pairs: the explicit check runs up to {CHECK_LIMIT} pairs")
    rules = _Rules(res)
    win = res.winning_mask()
    for a0, d0 in res.witness.items():
        if d0 >= 0 and not win[a0, d0]:
            raise _fail(res, "initial witness", a0, d0, "not in the winning set")
    trans = 0
    if res.strategy is not None:
        trans += _check_strategy(res, rules, win)
    if res.attacker is not None:
        trans += _check_counter(res, rules, win)
    return replace(sym, method=f"{sym.method}+explicit", explicit_transitions=trans)


def check_ranked(res: SynthesisResult) -> CheckReport:
    """The rank check (:mod:`reachavoid.grid.check.rankcheck`) of an explicit engine's result: its sets and ranks.

    The explicit engine keeps W and the ranks as arrays, so the certificate is
    checked in one pass over them instead of through BDDs of the layers.
    """
    from reachavoid.grid.check.rankcheck import check_ranks
    from reachavoid.grid.solve.explicit.result import (
        ExplicitCounter,
        ExplicitResult,
        ExplicitStrategy,
    )

    strat, att = res.strategy, res.attacker
    if not (isinstance(res, ExplicitResult) and isinstance(strat, ExplicitStrategy)
            and isinstance(att, ExplicitCounter)):
        raise ValueError("the rank check needs a result of the explicit engine")
    reach = res.scenario.objective != "reach-avoid"
    rep = check_ranks(res.spec.abstraction, res.spec.games, res.win,
                      strategy_rank=strat.ranks.array if reach else None,
                      attacker_rank=att.ranks.array if not reach else None,
                      witness=res.witness)
    return CheckReport("rank", rep.states, rep.transitions, rep.strategy_checked, rep.counter_checked)


def check_symbolic(res: SynthesisResult) -> CheckReport:
    """The symbolic check by closure of the winning set, the strategy and the attacker's strategy."""
    strat, att = res.strategy, res.attacker
    spec = res.spec
    layers = strat.layers if strat is not None else None
    rings = att.rings if att is not None else None
    targets = att.targets if att is not None else None
    # Without strategies (omega's engine), W alone is a certificate of one side:
    # of the defender's for a safety game (closure), of the attacker's for a reachability one.
    if layers is None and res.scenario.objective == "reach-avoid":
        layers = (res.winning,)
    if rings is None and res.scenario.objective != "reach-avoid":
        rings, targets = (spec.typed & ~res.winning,), (res.winning,)
    rep = check_closure(spec, res.winning, res.witness, layers, rings, targets)
    return CheckReport(
        "symbolic", rep.states, rep.transitions, rep.strategy_checked, rep.counter_checked, rep.products
    )
