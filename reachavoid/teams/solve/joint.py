"""The joint game of one attacker against k defenders, over BDDs (docs/SEMANTICS.md, Teams).

State ``(a, d1, ..., dk)``: one integer per robot in the slot encoding of
:class:`reachavoid.grid.solve.encoding.IntegerEncoding`, the bits of equal significance of
all robots interleaved, most significant first, each primed bit next to its
unprimed one. A state is captured when some ``d_i == a``; captured states are
absorbing and winning for the defenders under every objective, so a capture by
swap (which leaves the cells distinct) is folded into the predecessor: the
defenders' reply is good if it swaps with the attacker or lands in ``Z``.

Two forms of the Mealy controllable predecessor, equal by construction and
compared in the tests and by :mod:`reachavoid.teams.check.verify`:

- ``relational`` (free defenders, same-cell capture): ``R(a', d) = \\E d'.
  /\\_i M(d_i, d_i') /\\ Z(a', d')``, one defender at a time, then
  ``CPre = \\A a'. M(a, a') => R(a', d)``;
- ``slots``: per attacker move slot c, ``Z_c(a, d') = Z(g_c(a), d')`` (or a
  swap), then the defenders' relations ``Allowed_i(d_i, a, d_i')`` are
  quantified one at a time, and ``CPre = /\\_c (no slot c \\/ R_c)``; no set
  over (a, a', d) is built, which is what a game-guided or swap rule needs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import dd.cudd as cudd
import numpy as np

from reachavoid.common.bddops import from_table, int_table_bits
from reachavoid.grid.solve.encoding import IntegerEncoding
from reachavoid.teams.model.team import Team

__all__ = ["JointGame", "build_joint", "CPRE_FORMS"]

CPRE_FORMS = ("relational", "slots")


def _players(k: int) -> tuple[str, ...]:
    return ("a",) + tuple(f"d{i + 1}" for i in range(k))


@dataclass(frozen=True, eq=False)
class JointGame:
    """The BDDs of the joint game (all over the variables of ``enc``).

    Attributes
    ----------
    typed, captured, safe, goal
        State predicates; ``goal`` is ``captured`` (``paper``/``capture``).
    live, live_target
        Uncaptured states where the attacker moves (not on the target), and
        uncaptured states on the target under ``paper`` (the attacker stays).
    att_rels, att_valid
        Per attacker move slot c: ``a' = g_c(a)`` and "slot c exists at a".
    allowed, free
        Per defender: its allowed moves ``(d_i, a, d_i')`` in a live state, and its
        ordinary moves ``(d_i, d_i')`` (used on the target under ``paper``).
    swaps
        Per attacker slot c: "some defender swaps with the attacker", over
        ``(a, d, d')`` (FALSE for same-cell capture).
    """

    team: Team
    enc: IntegerEncoding
    players: tuple[str, ...]
    typed: Any
    captured: Any
    safe: Any
    goal: Any
    live: Any
    live_target: Any
    att_rels: tuple
    att_valid: tuple
    allowed: tuple
    free: tuple
    swaps: tuple

    @property
    def bdd(self):
        return self.enc.bdd

    @property
    def k(self) -> int:
        return len(self.players) - 1

    @property
    def safety(self) -> bool:
        """The objective is the safety game (``reach-avoid``)."""
        return self.team.scenario.objective == "reach-avoid"

    def bits(self, p: str, primed: bool = False) -> list[str]:
        b = self.enc.bits[p]
        return [x + "'" for x in b] if primed else list(b)

    def state_bits(self, primed: bool = False) -> list[str]:
        return [b for p in self.players for b in self.bits(p, primed)]

    def prime(self, u: Any, players: tuple[str, ...] | None = None) -> Any:
        """``u`` with the variables of ``players`` (default: all) renamed to primed."""
        ren: dict[str, str] = {}
        for p in players or self.players:
            ren.update(zip(self.bits(p), self.bits(p, True)))
        return self.bdd.let(ren, u)

    def default_form(self) -> str:
        sc = self.team.scenario
        return "relational" if sc.defender_moves == "free" and sc.capture == "same-cell" else "slots"

    def cpre(self, z: Any, form: str | None = None) -> Any:
        """Mealy CPre: the defenders can keep the next state in ``z`` (``z`` holds the captured states)."""
        form = form or self.default_form()
        if form == "relational":
            pre = self._cpre_relational(z)
        elif form == "slots":
            pre = self._cpre_slots(z)
        else:
            raise ValueError(f"unknown CPre form {form!r}; valid: {', '.join(CPRE_FORMS)}")
        out = pre | (self.captured & z)
        if self.live_target != self.bdd.false:
            r = self.prime(z, self.players[1:])
            for i in reversed(range(self.k)):
                r = cudd.and_exists(self.free[i], r, self.bits(self.players[i + 1], True))
            out |= self.live_target & r
        return out & self.typed

    def _cpre_relational(self, z: Any) -> Any:
        if self.team.scenario.defender_moves != "free" or self.team.scenario.capture != "same-cell":
            raise ValueError("the relational CPre needs free defenders and same-cell capture")
        r = self.prime(z)
        for i in reversed(range(self.k)):
            r = cudd.and_exists(self.free[i], r, self.bits(self.players[i + 1], True))
        move = self.bdd.false
        for g in self.att_rels:
            move |= g
        escape = cudd.and_exists(move, ~r, self.bits("a", True))
        return self.live & ~escape

    def _cpre_slots(self, z: Any) -> Any:
        zp = self.prime(z)
        a_p = self.bits("a", True)
        pre = self.live
        for c, g in enumerate(self.att_rels):
            r = cudd.and_exists(g, zp, a_p) | self.swaps[c]
            for i in reversed(range(self.k)):
                r = cudd.and_exists(self.allowed[i], r, self.bits(self.players[i + 1], True))
            pre &= ~self.att_valid[c] | r
        return pre

    def fixpoint(self, form: str | None = None, progress: Callable | None = None) -> list:
        """Iterates of the objective's fixpoint; the winning set is the last.

        ``reach-avoid``: ``Z_0 = Safe``, ``Z_{i+1} = Z_i /\\ CPre(Z_i)``;
        ``paper``/``capture``: ``Y_0 = Safe /\\ captured``, ``Y_{i+1} = Y_i \\/ (Safe /\\ CPre(Y_i))``.
        """
        base = self.typed & self.safe

        def step(z: Any) -> Any:
            return z & self.cpre(z, form) if self.safety else z | (base & self.cpre(z, form))

        seq = [base if self.safety else base & self.goal]
        while True:
            nxt = step(seq[-1])
            if progress is not None:
                progress(len(seq), len(nxt))
            if nxt == seq[-1]:
                return seq
            seq.append(nxt)


def _equal(enc: IntegerEncoding, p: str, q: str, pp: bool = False, qp: bool = False) -> Any:
    """Robot p (primed if ``pp``) and robot q (primed if ``qp``) in one cell (both typed)."""
    bdd = enc.bdd
    u = bdd.true
    for bp, bq in zip(enc.bits[p], enc.bits[q]):
        u &= bdd.apply("<=>", bdd.var(bp + "'" if pp else bp), bdd.var(bq + "'" if qp else bq))
    return u & enc.typed(p, pp) & enc.typed(q, qp)


def _pair_table(enc: IntegerEncoding, p: str, q: str, table: np.ndarray) -> Any:
    """BDD over unprimed (p, q) of ``table[p_cell, q_cell]`` (bool ``(N, N)``)."""
    w = enc.width
    big = np.zeros((1 << w, 1 << w), dtype=bool)
    big[np.ix_(enc.slot, enc.slot)] = np.asarray(table, dtype=bool)
    axes = int_table_bits(enc.bits[p]) + int_table_bits(enc.bits[q])
    return from_table(enc.bdd, axes, big.reshape((2,) * (2 * w)))


def _defender_relations(team: Team, enc: IntegerEncoding, p: str) -> tuple[Any, Any]:
    """(allowed, free) relations of the defender called ``p``."""
    ab = team.abstraction
    bdd = enc.bdd
    free = bdd.false
    for j in range(ab.moves.shape[1]):
        free |= enc.func(p, ab.moves[:, j])
    if team.games is None:
        return free, free
    allowed = bdd.false
    sec = team.games.security
    for r in range(ab.game_moves.shape[1]):
        table = ((sec >> r) & 1).astype(bool)  # [d, a]
        if table.any():
            allowed |= _pair_table(enc, p, "a", table) & enc.func(p, ab.game_moves[:, r])
    return allowed, free


def build_joint(team: Team) -> JointGame:
    """The joint game of ``team`` (one attacker, ``team.k`` defenders)."""
    if team.m != 1:
        raise ValueError("the joint defender game takes one attacker")
    sc = team.scenario
    ab = team.abstraction
    players = _players(team.k)
    enc = IntegerEncoding(ab.partition, with_flag=False, players=players)
    bdd = enc.bdd
    typed = bdd.true
    for p in players:
        typed &= enc.typed(p)
    captured = bdd.false
    for p in players[1:]:
        captured |= _equal(enc, "a", p)
    captured &= typed
    at_target = enc.cell("a", ab.target)
    safe = bdd.true if sc.objective == "paper" else ~(at_target & ~captured)
    live = typed & ~captured & ~at_target
    live_target = (typed & ~captured & at_target) if sc.objective == "paper" else bdd.false
    att_rels = tuple(enc.func("a", ab.moves[:, c]) for c in range(ab.moves.shape[1]))
    a_primed = [b + "'" for b in enc.bits["a"]]
    att_valid = tuple(bdd.exist(a_primed, g) for g in att_rels)
    rels = [_defender_relations(team, enc, p) for p in players[1:]]
    swaps = []
    for g in att_rels:
        s = bdd.false
        if sc.capture == "swap":
            for p in players[1:]:  # g_c(a) == d_i and d_i' == a
                s |= cudd.and_exists(g, _equal(enc, "a", p, pp=True), a_primed) & _equal(enc, "a", p, qp=True)
        swaps.append(s)
    return JointGame(
        team=team, enc=enc, players=players, typed=typed, captured=captured, safe=safe,
        goal=captured, live=live, live_target=live_target, att_rels=att_rels, att_valid=att_valid,
        allowed=tuple(r[0] for r in rels), free=tuple(r[1] for r in rels), swaps=tuple(swaps),
    )
