"""The symbolic check by closure: a certificate of the whole winning set at every size.

Written apart from the fixpoints of :mod:`reachavoid.grid.solve.synthesis` (it calls none
of them): it takes the claimed winning set ``W``, the strategy's layers and the
attacker's rings as *claims*, and checks each with a few relational products
(``dd.cudd.and_exists``) over the specification's own relations, ``EnvTrans``
and ``SysEff = SysTrans /\\ Safe'`` of :mod:`reachavoid.grid.solve.spec`. With ``X'`` the
primed copy of a set ``X``:

- ``CPre(X)  = \\A a'. EnvTrans => \\E d', k'. SysEff /\\ X'`` (the defender can keep the next state in X);
- ``APre(X)  = \\E a'. EnvTrans /\\ \\A d', k'. SysEff => X'`` (the attacker can keep it in X).

What holds when the check passes (proofs in docs/SEMANTICS.md, "What the checks establish"):

1. *Defender side.* ``W`` is safe (``reach-avoid``, ``capture``) and every
   state of ``W`` is winning: for a safety game ``W <= CPre(W)`` (closure);
   for a reachability game the layers are nested, ``L_0 <= Goal``,
   ``L_last = W`` and every ring ``L_i \\ L_{i-1} <= CPre(L_{i-1})`` (a rank
   that drops every round until the goal).
2. *Attacker side.* Every typed state outside ``W`` is losing: the rings
   ``R_0, R_1, ...`` of the attacker's strategy cover ``Lose = typed \\ W``
   exactly and ``R_i <= APre(Lose_i)`` where ``Lose_i`` is the complement of
   the ring's target set. Safety game: ``R_0 <= ~Safe`` and
   ``Lose_i <= R_0 \\/ ... \\/ R_{i-1}`` (the attacker's rank drops until it
   stands on the target). Reachability game: ``Lose_i <= Lose`` and
   ``Lose /\\ Goal`` is empty (the play stays out of the goal forever).
3. The reported initial verdicts agree with ``W`` on the initial pairs.

Together 1 and 2 say ``W`` is exactly the winning set (the check trusts the
relations of the spec, which the explicit check and the tests' oracles
re-derive independently from docs/SEMANTICS.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import dd.cudd as cudd
import numpy as np

from reachavoid.common.bddops import bit_names, evaluate, gc_paused
from reachavoid.common.errors import VerificationError
from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["ClosureReport", "check_closure"]


@dataclass(frozen=True)
class ClosureReport:
    """What the symbolic check certified.

    Attributes
    ----------
    states
        Typed states (attacker cell, defender cell, flag) classified: winning plus losing.
    transitions
        Attacker moves ``(state, a')`` from those states, every one checked against
        every defender reply.
    products
        Relational products computed.
    strategy_checked, counter_checked
        The defender side (W winning) and the attacker side (its complement losing).
    """

    states: int
    transitions: int
    products: int
    strategy_checked: bool
    counter_checked: bool


class _Ops:
    """The two predecessors over one spec, with a product counter.

    ``APre`` is computed through the duality ``typed \\ APre(X) = CPre(typed \\ X)``
    (negate the two quantifiers of its definition). ``CPre`` is two relational
    products through ``EnvTrans`` and ``SysEff`` for a free defender; for the
    game-guided one, whose replies depend on the attacker's current cell, the
    set over (a, d, a') of the relational form is 3x slower than the solve, so
    it is computed per attacker move slot (:class:`_Moves`), from the
    abstraction's move arrays and the spec's ``SysTrans`` (same-cell capture) or
    the security relations (swap capture), which gives the same set. The check
    asks only for the states of the ring at hand (``care``): a ring is a thin
    set, and each guard is restricted to it before the products.
    """

    def __init__(self, spec: GR1Spec) -> None:
        aut = spec.aut
        self.spec = spec
        self.bdd = aut.bdd
        self.env_p = [v + "'" for v in bit_names(aut, aut.varlist["env"])]
        self.sys_p = [v + "'" for v in bit_names(aut, aut.varlist["sys"])]
        self.sys_eff = spec.sys_trans & spec.prime(spec.safe)
        self.products = 0
        self.moves = _Moves(spec) if spec.scenario.defender_moves == "game" else None

    def cpre(self, x: Any, care: Any = None) -> Any:
        """``CPre(x)``; with ``care``, only ``care /\\ CPre(x)``."""
        if self.moves is not None:
            out, n = self.moves.cpre(x, care)
            self.products += n
            return out
        reply = cudd.and_exists(self.sys_eff, self.spec.prime(x), self.sys_p)
        self.products += 2
        out = self.spec.typed & ~cudd.and_exists(self.spec.env_trans, ~reply, self.env_p)
        return out if care is None else care & out

    def cpre_fails(self, ring: Any, x: Any) -> Any:
        """States of ``ring`` outside ``CPre(x)``: an attacker move no defender reply answers in x."""
        # (restricting the relations to the ring first makes the products 100x slower, measured;
        # the game-guided moves restrict their guards instead, see _Moves.cpre)
        return ring & ~self.cpre(x, care=ring)

    def apre_fails(self, ring: Any, x: Any) -> Any:
        """States of ``ring`` outside ``APre(x)``: every attacker move has a defender reply out of x."""
        return self.cpre(self.spec.typed & ~x, care=ring)


class _Moves:
    """``CPre`` move by move for the game-guided defender (round steps 1-5 of docs/SEMANTICS.md).

    With ``a -> g_c(a)`` the attacker's move slots, ``d -> f_r(d)`` the
    defender's game-move slots with security relation ``Sec_r(d, a)``, ``h_j``
    its ordinary moves and ``X_s = X /\\ Safe`` (the next state must be safe):

    - absorbing states (captured; on the target unless ``paper``): ``X_s`` itself;
    - on the target under ``paper``: the attacker stays, ``\\/_j X_s(a, h_j(d))``;
    - otherwise ``/\\_c (no slot c at a \\/ \\/_r Sec_r /\\ X_s(g_c(a), f_r(d)))``,

    with the capture flag of the next state set per slot pair (swap capture).
    Without the flag (same-cell capture) the defender's replies are taken from
    the spec's ``SysTrans`` itself instead of the security relations
    (:meth:`_cpre_trans`), which then depends on (a, d, d') only.
    """

    def __init__(self, spec: GR1Spec) -> None:
        enc, ab, sc = spec.encoding, spec.abstraction, spec.scenario
        bdd = enc.bdd
        self.spec, self.enc = spec, enc
        at_t = enc.cell("a", ab.target)
        stop = spec.captured | (at_t if sc.objective != "paper" else bdd.false)
        self.stop = spec.typed & stop
        self.live = spec.typed & ~stop & ~at_t
        self.on_target = spec.typed & ~stop & at_t
        self.att = [enc.func("a", ab.moves[:, c]) for c in range(ab.moves.shape[1])]
        self.valid = [spec.aut.exist(enc.vars_of("a", True), g) for g in self.att]
        self.game = [enc.func("d", ab.game_moves[:, r]) for r in range(ab.game_moves.shape[1])]
        self.free = [enc.func("d", ab.moves[:, j]) for j in range(ab.moves.shape[1])]
        self.sec = list(spec.security)
        self.a_ren = {b: b + "'" for b in bit_names(spec.aut, enc.vars_of("a"))}
        self.d_ren = {b: b + "'" for b in bit_names(spec.aut, enc.vars_of("d"))}
        self.a_p, self.d_p = list(self.a_ren.values()), list(self.d_ren.values())
        self.swap = enc.with_flag
        if self.swap:  # k' of a move: the two land in one cell or exchange cells
            self.cross = enc.equal(True, True) | (enc.equal(True, False) & enc.equal(False, True))

    def _caught(self, g: Any, f: Any) -> Any:
        """States where the move pair (g, f) ends in a capture: a set over (a, d)."""
        return cudd.and_exists(g & f, self.cross, self.a_p + self.d_p)

    def _cpre_trans(self, xs: Any, care: Any) -> tuple[Any, int]:
        """Without the capture flag: the defender's reply through the spec's own ``SysTrans``.

        ``SysTrans`` then relates (a, d, d') only, so per attacker slot c
        ``\\E d'. SysTrans /\\ X_s(g_c(a), d')`` is two relational products.
        """
        bdd = self.enc.bdd
        sys_trans = self.spec.sys_trans
        x_d = bdd.let(self.d_ren, xs)  # X_s(a, d')
        x_ad = bdd.let(self.a_ren, x_d)  # X_s(a', d')
        within = (lambda u: u) if care is None else (lambda u: u & care)
        out = within(self.stop) & xs
        pre = within(self.live)
        n = 0
        for g, valid in zip(self.att, self.valid):
            landed = cudd.and_exists(g, x_ad, self.a_p)
            pre &= ~valid | cudd.and_exists(sys_trans & pre, landed, self.d_p)
            n += 2
        out |= pre
        on_target = within(self.on_target)
        if on_target != bdd.false:  # the attacker stays (paper): any reply SysTrans allows
            out |= on_target & cudd.and_exists(sys_trans & on_target, x_d, self.d_p)
            n += 1
        return out & self.spec.typed, n

    def cpre(self, x: Any, care: Any = None) -> tuple[Any, int]:
        """``(CPre(x), products)``; with ``care``, ``care /\\ CPre(x)``: every guard is first
        restricted to the states still in question (``care`` and the attacker slots so far)."""
        bdd = self.enc.bdd
        xs = x & self.spec.safe
        if not self.swap:
            return self._cpre_trans(xs, care)
        parts = [bdd.let({"k": False}, xs), bdd.let({"k": True}, xs)]
        n = 0
        shifted_d: dict[tuple[str, int], list] = {}

        def by_defender(kind: str, r: int) -> list:  # X_s(a', f_r(d)), per flag value
            nonlocal n
            if (kind, r) not in shifted_d:
                f = (self.game if kind == "game" else self.free)[r]
                shifted_d[(kind, r)] = [
                    bdd.let(self.a_ren, cudd.and_exists(f, bdd.let(self.d_ren, p), self.d_p)) for p in parts
                ]
                n += len(parts)
            return shifted_d[(kind, r)]

        def landed(g: Any, kind: str, r: int) -> Any:  # X_s(g(a), f_r(d)) with the right k'
            nonlocal n
            got = [cudd.and_exists(g, p, self.a_p) for p in by_defender(kind, r)]
            n += len(got)
            if not self.swap:
                return got[0]
            f = (self.game if kind == "game" else self.free)[r]
            return bdd.ite(self._caught(g, f), got[1], got[0])

        within = (lambda u: u) if care is None else (lambda u: u & care)
        out = within(self.stop) & xs
        pre = within(self.live)
        for g, valid in zip(self.att, self.valid):
            answer = bdd.false
            for r, sec in enumerate(self.sec):
                guard = sec if care is None else sec & pre
                if guard != bdd.false:
                    answer |= guard & landed(g, "game", r)
            pre &= ~valid | answer
        out |= pre
        on_target = within(self.on_target)
        if on_target != bdd.false:
            stay = self.enc.stay("a")
            some = bdd.false
            for j in range(len(self.free)):
                some |= landed(stay, "free", j)
            out |= on_target & some
        return out & self.spec.typed, n


def _refute(spec: GR1Spec, bad: Any, what: str) -> None:
    """Raise with one decoded state of ``bad`` unless it is empty."""
    if bad == spec.aut.false:
        return
    aut = spec.aut
    enc = spec.encoding
    care = enc.vars_of("a") + enc.vars_of("d") + (["k"] if enc.with_flag else [])
    pick = aut.pick(aut.exist([v for v in aut.vars if v.endswith("'")], bad), care_vars=care)
    names = spec.abstraction.partition.names
    where = ""
    if pick is not None:
        try:
            where = f" at attacker {names[enc.decode('a', pick)]}, defender {names[enc.decode('d', pick)]}"
        except (KeyError, ValueError, IndexError):
            where = f" at {pick}"
    raise VerificationError(f"{spec.scenario.name}: symbolic check: {what}{where}")


def _defender_side(ops: _Ops, win: Any, layers: tuple, safety: bool) -> None:
    spec = ops.spec
    f = spec.aut.false
    _refute(spec, win & ~spec.typed, "a claimed winning state is not a state of the game")
    if safety:
        _refute(spec, win & ~spec.safe, "a claimed winning state is unsafe")
    if not layers:
        raise VerificationError(f"{spec.scenario.name}: symbolic check: the strategy has no layers")
    if spec.scenario.objective == "reach-avoid":  # safety game: W is a trap for the attacker
        if layers[0] != win:
            raise VerificationError(f"{spec.scenario.name}: symbolic check: the strategy's set is not W")
        _refute(spec, ops.cpre_fails(win, win), "the defender cannot keep the play in W")
        return
    if layers[-1] != win:
        raise VerificationError(f"{spec.scenario.name}: symbolic check: the strategy's last layer is not W")
    _refute(spec, layers[0] & ~spec.goal, "the strategy's first layer is not inside the goal")
    for i in range(1, len(layers)):
        lower, layer = layers[i - 1], layers[i]
        _refute(spec, lower & ~layer, f"the strategy's layers {i - 1} and {i} are not nested")
        ring = layer & ~lower
        if ring != f:
            _refute(spec, ops.cpre_fails(ring, lower), f"the defender cannot progress from layer {i}")


def _attacker_side(ops: _Ops, win: Any, rings: tuple, targets: tuple, safety_only: bool) -> None:
    spec = ops.spec
    f = spec.aut.false
    lose = spec.typed & ~win
    name = spec.scenario.name
    cover = f
    for r in rings:
        _refute(spec, r & (cover | win), "the attacker's rings overlap each other or W")
        cover |= r
    _refute(spec, lose & ~cover, "a claimed losing state is in no ring of the attacker's strategy")
    if safety_only:
        _refute(spec, rings[0] & spec.safe, "the attacker's first ring is not on the target")
    else:
        _refute(spec, lose & spec.goal, "a claimed losing state is captured")
    below = f
    for i, (r, tgt) in enumerate(zip(rings, targets)):
        escape = spec.typed & ~tgt  # where the attacker keeps the play from ring i
        if safety_only and i > 0:
            _refute(spec, escape & ~below, f"the attacker's ring {i} does not lead to a lower ring")
        elif not safety_only:
            _refute(spec, escape & win, f"the attacker's ring {i} lets the play into W")
        if r != f and not (safety_only and i == 0):
            _refute(spec, ops.apre_fails(r, escape), f"the attacker cannot keep its rank at ring {i}")
        below |= r
    if cover != lose:  # (already implied; kept as the statement of the theorem)
        raise VerificationError(f"{name}: symbolic check: the rings are not the losing set")


def _initial(spec: GR1Spec, win: Any, witness: dict[int, int]) -> None:
    """The verdict per attacker start agrees with W on the initial pairs."""
    ab = spec.abstraction
    enc = spec.encoding
    starts_d = np.array(ab.initial("defender"))
    names = ab.partition.names
    if set(witness) != set(ab.initial("attacker")):
        raise VerificationError(f"{spec.scenario.name}: the verdicts do not cover exactly the attacker's starts")
    for a0, d0 in witness.items():
        if d0 >= 0 and d0 not in starts_d:
            raise VerificationError(f"{spec.scenario.name}: the witness {names[d0]} is not a defender start")
        a = np.full(len(starts_d), a0)
        cols = {**enc.columns("a", a), **enc.columns("d", starts_d)}
        if enc.with_flag:
            cols["k"] = a == starts_d
        ok = evaluate(enc.bdd, win & spec.typed & spec.sys_init, cols)
        if d0 >= 0 and not ok[list(starts_d).index(d0)]:
            raise VerificationError(f"{spec.scenario.name}: the witness start {names[d0]} is not winning")
        if d0 < 0 and ok.any():
            raise VerificationError(f"{spec.scenario.name}: attacker start {names[a0]} is reported lost, "
                                    f"but {names[int(starts_d[np.argmax(ok)])]} wins")


def check_closure(
    spec: GR1Spec,
    win: Any,
    witness: dict[int, int],
    layers: tuple | None,
    rings: tuple | None,
    targets: tuple | None,
) -> ClosureReport:
    """Certify ``win`` as the winning set (see the module docstring); raises :class:`VerificationError`.

    ``layers`` are the defender strategy's nested layers, ``rings``/``targets``
    the attacker strategy's (None: that side is not checked).
    """
    with gc_paused(spec.encoding.bdd):
        return _check(spec, win, witness, layers, rings, targets)


def _check(spec: GR1Spec, win: Any, witness: dict[int, int], layers: tuple | None,
           rings: tuple | None, targets: tuple | None) -> ClosureReport:
    ops = _Ops(spec)
    objective = spec.scenario.objective
    safety = objective in ("reach-avoid", "capture")
    _initial(spec, win, witness)
    if layers is not None:
        _defender_side(ops, win, layers, safety)
    if rings is not None and targets is not None:
        _attacker_side(ops, win, rings, targets, safety_only=objective == "reach-avoid")
    aut = spec.aut
    care = bit_names(aut, aut.varlist["env"] + aut.varlist["sys"])
    moves = aut.bdd.count(spec.typed & spec.env_trans, nvars=len(care) + len(ops.env_p))
    return ClosureReport(
        states=int(aut.bdd.count(spec.typed, nvars=len(care))),
        transitions=int(moves),
        products=ops.products,
        strategy_checked=layers is not None,
        counter_checked=rings is not None,
    )
