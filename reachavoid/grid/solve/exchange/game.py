"""The grid game of docs/SEMANTICS.md as GR(1) formulas over integer cells, for the exporters.

Variables: ``a`` (environment: the attacker) and ``d`` (system: the defender)
hold cell indices ``0 .. N-1`` (the partition's free cells, in its order); with
``capture="swap"`` a system Boolean ``k`` is the capture flag, with
``same-cell`` capture is the formula ``a = d``. When some cell has no attacker
move (``stay=False`` and no neighbour) ``a`` also takes the value ``N``, the
*sink*: the stuck attacker moves there (step 3: the defender wins), the defender
stays on that round, and at the sink both stay for ever with the defender's goal
holding. Without the sink the attacker would have no successor, which is the
same verdict in GR(1) semantics, but gr1py mishandles it (tests/gr1py_oracle.py).

The formulas are generated from the abstraction's move arrays and, for
``defender_moves="game"``, from the decision table's security masks (per
defender cell, the attacker cells grouped by the moves they leave, as eq. (17)
of :mod:`reachavoid.grid.solve.spectext`). Each line of :class:`ExportGame` is one
conjunct; ``env_trans`` and ``sys_trans`` hold over a state and the next one
(primed variables), the defender reading the attacker's next cell (Mealy).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from reachavoid.common.errors import SpecError
from reachavoid.grid.model.abstraction import Abstraction, build_abstraction
from reachavoid.grid.model.scenario import Scenario
from reachavoid.grid.solve.exchange.formula import (
    FALSE,
    conj,
    disj,
    flag,
    iff,
    implies,
    is_in,
    neg,
    same,
)

__all__ = ["ExportGame", "export_game", "GAME_LIMIT"]

#: Largest arena whose game-guided defender is written out (its security table is N^2 pairs).
GAME_LIMIT = 16_384
_BLOCK = 256


@dataclass(frozen=True)
class ExportGame:
    """One GR(1) game: variables, then each part as a tuple of formulas (a conjunction).

    Attributes
    ----------
    names
        Cell names; value ``i`` of ``a`` and ``d`` is cell ``names[i]``.
    a_size, d_size
        Values of ``a`` (``N``, or ``N + 1`` with the sink) and of ``d`` (``N``).
    swap
        Whether the system Boolean ``k`` exists.
    env_init, env_trans, env_live, sys_init, sys_trans, sys_live
        The parts; ``*_live`` are recurrence (``[]<>``) formulas.
    """

    scenario: Scenario
    names: tuple[str, ...]
    target: int
    a_size: int
    d_size: int
    swap: bool
    env_init: tuple
    env_trans: tuple
    env_live: tuple
    sys_init: tuple
    sys_trans: tuple
    sys_live: tuple

    @property
    def sink(self) -> int | None:
        """The attacker's sink value, or None."""
        return self.d_size if self.a_size > self.d_size else None


def _user_formulas(sc: Scenario) -> None:
    for field in ("assumptions", "guarantees"):
        if getattr(sc, field, ()):
            raise SpecError(f"'reachavoid export' does not write {field}= yet (docs/exchange.md); "
                            f"remove them to export the built-in game", field=field)


def _security_masks(ab: Abstraction) -> Iterator[np.ndarray]:
    """The decision table's bit masks ``[a]`` for each defender cell in turn (blocks of rows)."""
    from reachavoid.grid.model.games import build_games

    n = ab.partition.size
    if n > GAME_LIMIT:
        raise SpecError(f"{n} cells: the game-guided defender is exported up to {GAME_LIMIT} cells "
                        "(its table has N^2 pairs); use --defender-moves free", field="defender_moves")
    games = build_games(ab, keep_values=False, store=False)
    for lo in range(0, n, _BLOCK):
        yield from games.security_rows(np.arange(lo, min(n, lo + _BLOCK)))


def _attacker(ab: Abstraction, cap: tuple, sink: int | None) -> list:
    """Steps 1-3 as the environment's transitions."""
    n, t = ab.partition.size, ab.target
    at_sink = is_in("a", [sink]) if sink is not None else FALSE
    rows = [implies(disj([cap, is_in("a", [t]), at_sink]), same("a", "a", False, True))]
    for c in range(n):
        if c != t:
            dests = [int(x) for x in ab.moves[c] if x >= 0] or ([sink] if sink is not None else [])
            rows.append(implies(conj([is_in("a", [c]), neg(cap)]), is_in("a", dests, True)))
    return rows


def _defender_moves(ab: Abstraction, live: tuple) -> Iterator[tuple]:
    """Step 4: the defender's allowed moves from each cell, while the game goes on."""
    sc, t = ab.scenario, ab.target
    moves = [[int(x) for x in row if x >= 0] for row in ab.moves]
    if sc.defender_moves == "free":
        for d, dests in enumerate(moves):
            yield implies(conj([is_in("d", [d]), live]), is_in("d", dests, True))
        return
    gm = ab.game_moves
    for d, row in enumerate(_security_masks(ab)):
        groups: dict[int, list[int]] = defaultdict(list)
        for a in np.flatnonzero((np.arange(len(row)) != d) & (np.arange(len(row)) != t)):
            groups[int(row[a])].append(int(a))
        for mask, atts in groups.items():
            dests = [int(c) for r, c in enumerate(gm[d]) if c >= 0 and mask >> r & 1]
            yield implies(conj([is_in("d", [d]), is_in("a", atts), live]), is_in("d", dests, True))
        if sc.objective == "paper":  # eq. (12): the attacker stays on the target, ordinary moves
            yield implies(conj([is_in("d", [d]), is_in("a", [t]), live]), is_in("d", moves[d], True))


def _defender(ab: Abstraction, cap: tuple, cap_next: tuple, sink: int | None) -> list:
    """Steps 1, 2, 4 and 5 and the safety objective as the system's transitions."""
    sc, t = ab.scenario, ab.target
    on_target = conj([is_in("a", [t]), neg(cap)])
    to_sink = is_in("a", [sink], True) if sink is not None else FALSE
    stop = disj([cap, is_in("a", [sink]) if sink is not None else FALSE]
                + ([on_target] if sc.objective != "paper" else []))
    rows = [implies(stop, same("d", "d", False, True))]
    if sink is not None:
        rows.append(implies(to_sink, same("d", "d", False, True)))
    rows.extend(_defender_moves(ab, conj([neg(stop), neg(to_sink)])))
    if sc.capture == "swap":
        swapped = conj([same("a", "d", True, False), same("d", "a", True, False)])
        rows.append(iff(flag("k", True), disj([flag("k"), same("a", "d", True, True), swapped])))
    if sc.objective in ("reach-avoid", "capture"):
        rows.append(neg(conj([is_in("a", [t], True), neg(cap_next)])))
    return rows


def export_game(scenario: Scenario) -> ExportGame:
    """The scenario's game as GR(1) formulas (see the module docstring)."""
    _user_formulas(scenario)
    ab = build_abstraction(scenario)
    n, t = ab.partition.size, ab.target
    sink = n if bool((ab.moves < 0).all(axis=1).any()) else None
    swap = scenario.capture == "swap"
    cap = flag("k") if swap else same("a", "d")
    cap_next = flag("k", True) if swap else same("a", "d", True, True)
    sys_init = [is_in("d", ab.initial("defender"))]
    if swap:
        sys_init.append(iff(flag("k"), same("a", "d")))
    if scenario.objective in ("reach-avoid", "capture"):
        sys_init.append(neg(conj([is_in("a", [t]), neg(cap)])))
    goal = disj([cap, is_in("a", [sink]) if sink is not None else FALSE])
    return ExportGame(
        scenario=scenario, names=ab.partition.names, target=t,
        a_size=n + (sink is not None), d_size=n, swap=swap,
        env_init=(is_in("a", ab.initial("attacker")),),
        env_trans=tuple(_attacker(ab, cap, sink)), env_live=(),
        sys_init=tuple(sys_init), sys_trans=tuple(_defender(ab, cap, cap_next, sink)),
        sys_live=(goal,) if scenario.objective in ("paper", "capture") else (),
    )
