"""The GR(1) specification of section 3.2, eq. (6): phi = phi_a -> phi_d.

The attacker (environment) and defender (system) pieces are emitted as BDDs
over an omega ``temporal.Automaton`` (see :mod:`reachavoid.grid.solve.encoding`) and, for
small arenas, in the paper's notation (:mod:`reachavoid.grid.solve.spectext`):

- initial conditions, eqs. (8) and (15);
- possible transitions (11) and the game-guided defender transitions (17)
  (or all legal moves with ``defender_moves="free"``);
- winning (terminating) transitions (12) and (18);
- mutual exclusion (13) and (19) (the one-hot type invariant);
- liveness (14) and (20); and, for the ``reach-avoid`` and ``capture``
  objectives, the safety guarantee "never the attacker on the target uncaptured".

Semantics: docs/SEMANTICS.md. The attacker moves first; the defender sees its
new cell (Mealy, omega ``moore=False``); initial states are quantified
``\\A \\E``; the defender's obligations are required on legal attacker moves
only (``plus_one=False``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.grid.model.abstraction import Abstraction
from reachavoid.grid.model.games import GameTable
from reachavoid.grid.solve.encoding import Encoding, IntegerEncoding, make_encoding

__all__ = ["GR1Spec", "build_spec"]


@dataclass(frozen=True, eq=False)
class GR1Spec:
    """Named pieces of the specification, as BDDs of ``encoding.aut``.

    Attributes
    ----------
    env_init, sys_init
        Eqs. (8)/(15) with the type invariants (and safety of the initial state).
    env_trans
        Attacker moves (11), staying on the target (12), staying once captured.
    sys_trans
        Defender moves (17) or free moves, staying once captured (18), the
        capture flag's update for ``swap`` capture; type invariant of d'.
    safe
        State predicate the defender must keep (TRUE under ``paper``).
    goal
        Defender recurrence goal (captured, eq. (20)); TRUE under ``reach-avoid``.
    captured, on_target, typed
        State predicates.
    security
        ``security[r]``: BDD over (d, a) of "row r of the game at (d, a) is a
        security move" (``defender_moves="game"``; empty otherwise).
    """

    abstraction: Abstraction
    games: GameTable | None
    encoding: Encoding
    env_init: Any
    sys_init: Any
    env_trans: Any
    sys_trans: Any
    safe: Any
    goal: Any
    captured: Any
    on_target: Any
    typed: Any
    security: tuple = ()
    formulas: Any = None  # reachavoid.grid.model.formulas.Compiled: the scenario's own assumptions and guarantees

    @property
    def env_goals(self) -> tuple:
        """The attacker's liveness assumptions ``[]<> J_e`` (none: the built-in game has none)."""
        return self.formulas.env_live if self.formulas is not None else ()

    @property
    def sys_goals(self) -> tuple:
        """The defender's liveness goals: the built-in one (unless TRUE and others exist), then the scenario's."""
        own = self.formulas.sys_live if self.formulas is not None else ()
        return own if own and self.goal == self.encoding.bdd.true else (self.goal, *own)

    @property
    def aut(self):
        """The omega automaton (variables, init, actions, winning condition)."""
        return self.encoding.aut

    @property
    def scenario(self):
        return self.abstraction.scenario

    def prime(self, u: Any) -> Any:
        """Rename every unprimed state variable of ``u`` to its primed copy."""
        aut = self.aut
        return aut.replace_with_primed(aut.varlist["env"] + aut.varlist["sys"], u)


def _security(enc: Encoding, ab: Abstraction, games: GameTable) -> tuple:
    """Sec_r(d, a) for every row r of the games: on an open grid by blocks of the variable
    order (:mod:`reachavoid.grid.solve.opengrid_bdd`), else from the decision table's bit masks,
    a block of defender rows at a time (a table that is not stored computes each block
    in a worker thread while the previous one becomes BDDs)."""
    slots = ab.game_moves.shape[1]
    og = games.open_grid() if isinstance(enc, IntegerEncoding) else None
    if og is not None:
        from reachavoid.grid.solve.opengrid_bdd import security_bdds

        built = security_bdds(og, enc, slots)
        if built is not None:
            return built
    return tuple(enc.pairs_blockwise(games.security_rows, bits=slots))


def _game_relation(enc: Encoding, ab: Abstraction, security: tuple) -> Any:
    """Eq. (17) generated from the decision table: OR over rows r of Sec_r(d, a) /\\ d' = G_r(d)."""
    u = enc.bdd.false
    for r, sec in enumerate(security):
        if sec != enc.bdd.false:
            u |= sec & enc.func("d", ab.game_moves[:, r])
    return u


def _moves(enc: Encoding, player: str, moves: np.ndarray) -> Any:
    u = enc.bdd.false
    for k in range(moves.shape[1]):
        u |= enc.func(player, moves[:, k])
    return u


def build_spec(ab: Abstraction, games: GameTable | None = None) -> GR1Spec:
    """Emit the specification of a scenario; ``games`` is needed for ``defender_moves="game"``."""
    sc = ab.scenario
    part = ab.partition
    swap = sc.capture == "swap"
    enc = make_encoding(sc.encoding, part, with_flag=swap)
    bdd = enc.bdd
    n = part.size
    t = ab.target
    init_mask = {p: np.isin(np.arange(n), ab.initial(w)) for p, w in (("a", "attacker"), ("d", "defender"))}

    typed = enc.typed("a") & enc.typed("d")
    same = enc.equal(False, False)
    captured = enc.flag() if swap else same
    at_target = enc.cell("a", t)
    on_target = at_target & ~captured
    safety = sc.objective in ("reach-avoid", "capture")
    safe = ~on_target if safety else bdd.true
    goal = captured if sc.objective in ("paper", "capture") else bdd.true

    # attacker: (11), (12), absorbing capture
    env_trans = enc.typed("a", True) & bdd.ite(
        captured | at_target, enc.stay("a"), _moves(enc, "a", ab.moves)
    )
    sys_trans, security = _defender(enc, ab, games, captured, at_target, swap)

    env_init = enc.in_set("a", init_mask["a"])
    sys_init = enc.in_set("d", init_mask["d"])
    if swap:
        sys_init &= bdd.apply("<=>", enc.flag(), same)
    if safety:
        sys_init &= safe
    formulas = _formulas(sc, enc, part, captured)  # the scenario's own GR(1) formulas join the objective
    if formulas is not None:
        env_init, env_trans = env_init & formulas.env_init, env_trans & formulas.env_safe
        sys_init, sys_trans = sys_init & formulas.sys_init, sys_trans & formulas.sys_safe
    spec = GR1Spec(
        abstraction=ab,
        games=games,
        encoding=enc,
        env_init=env_init,
        sys_init=sys_init,
        env_trans=env_trans,
        sys_trans=sys_trans,
        safe=safe,
        goal=goal,
        captured=captured,
        on_target=on_target,
        typed=typed,
        security=security,
        formulas=formulas,
    )
    _configure(spec, swap)
    return spec


def _defender(enc: Encoding, ab: Abstraction, games: GameTable | None, captured: Any, at_target: Any,
              swap: bool) -> tuple[Any, tuple]:
    """SysTrans: (17) or free moves, (18), game over on the target (not under `paper`); and the
    security relations of a game-guided defender."""
    sc, bdd = ab.scenario, enc.bdd
    free = _moves(enc, "d", ab.moves)
    security: tuple = ()
    if sc.defender_moves == "game":
        if games is None:
            raise ValueError("defender_moves='game' needs the game table")
        security = _security(enc, ab, games)
        allowed = bdd.ite(at_target, free, _game_relation(enc, ab, security))
    else:
        allowed = free
    stop = captured | (at_target if sc.objective != "paper" else bdd.false)
    hold = enc.stay("d")
    if swap:
        k_next = enc.equal(True, True) | (enc.equal(True, False) & enc.equal(False, True))
        hold &= bdd.apply("<=>", enc.flag(True), enc.flag())
        allowed &= bdd.apply("<=>", enc.flag(True), k_next)
    return enc.typed("d", True) & bdd.ite(stop, hold, allowed), security


def _formulas(sc: Any, enc: Encoding, part: Any, captured: Any) -> Any:
    """The BDDs of the scenario's assumptions and guarantees (:mod:`reachavoid.grid.model.formulas`), None without any."""
    if not (sc.assumptions or sc.guarantees):
        return None
    from reachavoid.grid.model.formulas import compile_scenario

    cap_next = enc.flag(True) if enc.with_flag else enc.equal(True, True)
    return compile_scenario(sc, enc, part, (captured, cap_next))


def _configure(spec: GR1Spec, swap: bool) -> None:
    """Fill the omega automaton: players, init, actions, winning condition, semantics."""
    aut, enc = spec.aut, spec.encoding
    aut.varlist["env"] = enc.vars_of("a")
    aut.varlist["sys"] = enc.vars_of("d") + (["k"] if swap else [])
    aut.prime_varlists()
    aut.init["env"] = spec.env_init
    aut.init["sys"] = spec.sys_init
    aut.action["env"] = spec.env_trans
    aut.action["sys"] = spec.sys_trans & spec.prime(spec.safe)
    # negated attacker liveness (none in the built-in game, (14)); defender liveness (20), TRUE when none
    aut.win["<>[]"] = [~g for g in spec.env_goals] or [aut.false]
    aut.win["[]<>"] = list(spec.sys_goals)
    aut.moore = False
    aut.plus_one = False
    aut.qinit = "\\A \\E"
