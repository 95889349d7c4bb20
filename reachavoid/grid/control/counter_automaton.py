"""The attacker's winning counterstrategy as an automaton (drawn where the defender loses).

Where the scenario is unrealizable, the attacker's positional counterstrategy
(:class:`reachavoid.grid.solve.synthesis.CounterStrategy`) beats every defender. This
module enumerates its closed loop from the losing initial states, against
*every* legal defender reply (the spec's ``SysTrans``), the dual of the
defender's automaton of :mod:`reachavoid.grid.control.automaton`:

- a state is a cell pair ``(attacker, defender)`` before a round; its output
  is the attacker's next cell ``counter(a, d)``;
- an edge is labelled with one legal defender reply ``d'`` and leads to
  ``(counter(a, d), d')``;
- a state in which the attacker stands on the target uncaptured is terminal
  under the objectives ``reach-avoid`` and ``capture`` (the attacker has won);
  under ``paper`` the play goes on and the attacker avoids capture forever.

A reply that captures the attacker would refute the counterstrategy, so it
raises :class:`~reachavoid.common.errors.VerificationError` (the independent check of
:mod:`reachavoid.grid.check.verify` rules this out beforehand). Enumeration is for small
arenas only: it is refused above ``limit`` states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachavoid.common.bddops import evaluate
from reachavoid.common.errors import SizeLimitError, VerificationError
from reachavoid.grid.control.automaton import Chaser
from reachavoid.grid.solve.synthesis import SynthesisResult

__all__ = ["CounterAutomaton", "enumerate_counter_automaton", "COUNTER_LIMIT"]

#: Most states enumerated (the automaton is drawn only when it is this small: a readable picture).
COUNTER_LIMIT = 60


@dataclass(frozen=True)
class CounterAutomaton:
    """The attacker's counterstrategy, enumerated.

    Attributes
    ----------
    states
        ``(attacker, defender, won)`` cell names per state; ``won`` is True where
        the attacker stands on the target uncaptured and the game is over.
    moves
        The attacker's next cell per state (None where the game is over).
    initial
        Indices of the initial states.
    edges
        ``(source, defender_reply, target)``.
    """

    states: tuple[tuple[str, str, bool], ...]
    moves: tuple[str | None, ...]
    initial: tuple[int, ...]
    edges: tuple[tuple[int, str, int], ...]

    @property
    def size(self) -> int:
        return len(self.states)


def _replies(res: SynthesisResult, chaser: Chaser, a: int, d: int, k: bool, a_new: int) -> list[int]:
    """Every legal defender move at (a, d, k) after the attacker moved to ``a_new``."""
    ab = res.spec.abstraction
    enc = res.spec.encoding
    cand = np.array(sorted({int(c) for c in ab.moves[d] if c >= 0} | {d}), dtype=np.int64)
    n = len(cand)
    cols = {
        **enc.columns("a", np.full(n, a)),
        **enc.columns("d", np.full(n, d)),
        **enc.columns("a", np.full(n, a_new), primed=True),
        **enc.columns("d", cand, primed=True),
    }
    if enc.with_flag:
        cols["k"] = np.full(n, k)
    return [int(x) for x in cand[evaluate(enc.bdd, chaser.relation, cols)]]


def enumerate_counter_automaton(res: SynthesisResult, limit: int = COUNTER_LIMIT) -> CounterAutomaton:
    """Enumerate the counterstrategy's closed loop (unrealizable results only), layer by layer.

    Raises
    ------
    ValueError
        The result has no counterstrategy (it is realizable, or engine ``omega``).
    SizeLimitError
        More than ``limit`` states.
    VerificationError
        A legal defender reply captures the attacker, or the counterstrategy has no move.
    """
    if res.counter is None:
        raise ValueError("enumerate_counter_automaton needs an unrealizable result with a counterstrategy")
    ab = res.spec.abstraction
    names = ab.partition.names
    game_over = res.scenario.objective != "paper"
    chaser = Chaser(res.spec)
    index: dict[tuple[int, int], int] = {}
    order: list[tuple[int, int]] = []
    starts = [(a, d) for a, w in res.witness.items() if w < 0 for d in ab.initial("defender")]
    for s in starts:
        if s not in index:
            index[s] = len(order)
            order.append(s)
    moves: dict[int, str | None] = {}
    edges: list[tuple[int, str, int]] = []
    frontier = list(range(len(order)))
    while frontier:
        if len(order) > limit:
            raise SizeLimitError(f"the counterstrategy's automaton has more than {limit} states; "
                                 "it is drawn only when small")
        live = [i for i in frontier if not (order[i][0] == ab.target and game_over)]
        moves.update({i: None for i in frontier if i not in live})
        a = np.array([order[i][0] for i in live], dtype=np.int64)
        d = np.array([order[i][1] for i in live], dtype=np.int64)
        a_new = res.counter.next_many(a, d, np.zeros(len(live), dtype=bool)) if live else a
        frontier = []
        for i, x, y, xn in zip(live, a, d, a_new):
            if xn < 0:
                raise VerificationError(f"counterstrategy: no move at attacker {names[x]}, defender {names[y]}")
            moves[i] = names[xn]
            for yn in _replies(res, chaser, int(x), int(y), False, int(xn)):
                _caught(res, names, int(x), int(y), int(xn), yn)
                key = (int(xn), yn)
                if key not in index:
                    index[key] = len(order)
                    order.append(key)
                    frontier.append(index[key])
                edges.append((i, names[yn], index[key]))
    return CounterAutomaton(
        states=tuple((names[a], names[d], a == ab.target and game_over) for a, d in order),
        moves=tuple(moves[i] for i in range(len(order))),
        initial=tuple(index[s] for s in dict.fromkeys(starts)),
        edges=tuple(edges),
    )


def _caught(res: SynthesisResult, names, a: int, d: int, a_new: int, d_new: int) -> None:
    swap = res.scenario.capture == "swap"
    if a_new == d_new or (swap and a_new == d and d_new == a):
        raise VerificationError(
            f"the counterstrategy is caught: attacker {names[a]} -> {names[a_new]}, "
            f"defender {names[d]} -> {names[d_new]}"
        )
