"""The synthesized automaton G = (R, r0, A, D, delta, h) of section 3.3, enumerated.

States are the closed-loop states (attacker cell, defender cell, capture flag)
reachable from the initial states under the defender's strategy, for every
legal attacker move; an edge is labelled with the attacker's new cell and
leads to the state whose output is the defender's answer (the paper's
``h(r_k) = d_{k-1}``). Enumeration is for small arenas only
(``AUTOMATON_LIMIT``); the symbolic strategy is never enumerated elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachavoid.common.bddops import evaluate
from reachavoid.common.errors import SizeLimitError
from reachavoid.grid.solve.spec import GR1Spec
from reachavoid.grid.solve.synthesis import SynthesisResult

__all__ = ["Automaton", "Chaser", "enumerate_automaton", "counter_play", "AUTOMATON_LIMIT"]

#: Most automaton states enumerated.
AUTOMATON_LIMIT = 20_000


@dataclass(frozen=True)
class Automaton:
    """An enumerated Mealy automaton of the defender.

    Attributes
    ----------
    states
        ``(attacker, defender, captured)`` cell names and flag, one per state;
        state 0.. are the initial states, one per attacker start.
    initial
        Indices of the initial states.
    edges
        ``(source, attacker_cell, target)``: on the attacker moving to
        ``attacker_cell``, the defender moves to ``states[target][1]``.
    """

    states: tuple[tuple[str, str, bool], ...]
    initial: tuple[int, ...]
    edges: tuple[tuple[int, str, int], ...]

    @property
    def size(self) -> int:
        return len(self.states)

    def run(self, attacker_path: list[str]) -> list[str]:
        """The defender's cells along an attacker path (first cell = the attacker's start).

        Stops early when the game is over (capture): the rest of the path is never played.
        """
        start = [i for i in self.initial if self.states[i][0] == attacker_path[0]]
        if not start:
            raise ValueError(f"no initial state with the attacker in {attacker_path[0]}")
        out = {(s, a): t for s, a, t in self.edges}
        cur = start[0]
        cells = [self.states[cur][1]]
        for a in attacker_path[1:]:
            if self.states[cur][2]:
                break
            if (cur, a) not in out:
                raise ValueError(f"the attacker cannot move to {a} from state {self.states[cur]}")
            cur = out[(cur, a)]
            cells.append(self.states[cur][1])
        return cells


def enumerate_automaton(res: SynthesisResult, limit: int = AUTOMATON_LIMIT) -> Automaton:
    """Enumerate the closed loop from the initial states (realizable results only)."""
    if res.strategy is None or not res.realizable:
        raise ValueError("enumerate_automaton needs a realizable result with a strategy")
    ab = res.spec.abstraction
    names = ab.partition.names
    t = ab.target
    swap = res.scenario.capture == "swap"
    index: dict[tuple[int, int, bool], int] = {}
    order: list[tuple[int, int, bool]] = []
    for a0, d0 in res.witness.items():
        key = (a0, d0, a0 == d0)
        if key not in index:
            index[key] = len(order)
            order.append(key)
    initial = tuple(range(len(order)))
    edges: list[tuple[int, str, int]] = []
    frontier = list(order)
    while frontier:
        if len(order) > limit:
            raise SizeLimitError(f"the automaton has more than {limit} states; it is drawn only when small")
        a = np.array([s[0] for s in frontier])
        d = np.array([s[1] for s in frontier])
        k = np.array([s[2] for s in frontier])
        new: list[tuple[int, int, bool]] = []
        moves = ab.moves[a]
        for c in range(moves.shape[1]):
            frozen = k | (a == t)
            an = np.where(frozen, a if c == 0 else -1, moves[:, c])
            has = an >= 0
            if not has.any():
                continue
            idx = np.nonzero(has)[0]
            dn = res.strategy.next_many(a[idx], d[idx], an[idx], k[idx])
            for j, i in enumerate(idx):
                if dn[j] < 0:
                    raise KeyError(f"the strategy has no move from {names[a[i]]}, {names[d[i]]}")
                kn = bool(k[i] or an[i] == dn[j] or (swap and an[i] == d[i] and dn[j] == a[i]))
                key = (int(an[i]), int(dn[j]), kn)
                if key not in index:
                    index[key] = len(order)
                    order.append(key)
                    new.append(key)
                edges.append((index[(int(a[i]), int(d[i]), bool(k[i]))], names[an[i]], index[key]))
        frontier = new
    return Automaton(
        states=tuple((names[a], names[d], k) for a, d, k in order),
        initial=initial,
        edges=tuple(edges),
    )


class Chaser:
    """A defender that makes legal moves (the spec's ``SysTrans``) toward the attacker's new cell.

    It plays against the attacker's counterstrategy (:func:`counter_play`) and
    stands in for the strategy off the defender's winning set in simulations.
    """

    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        rel = spec.sys_trans
        if spec.encoding.with_flag:  # k' is determined by the rest of the move
            rel = spec.aut.exist(["k'"], rel)
        self.relation = rel

    def move(self, a: int, d: int, k: bool, a_new: int) -> int:
        """The legal defender move closest to the attacker's new cell, or -1 if it has none."""
        ab = self.spec.abstraction
        enc = self.spec.encoding
        cand = np.array([c for c in ab.moves[d] if c >= 0] + [d], dtype=np.int64)
        n = len(cand)
        cols = {
            **enc.columns("a", np.full(n, a)),
            **enc.columns("d", np.full(n, d)),
            **enc.columns("a", np.full(n, a_new), primed=True),
            **enc.columns("d", cand, primed=True),
        }
        if enc.with_flag:
            cols["k"] = np.full(n, k)
        allowed = cand[evaluate(enc.bdd, self.relation, cols)]
        if allowed.size == 0:
            return -1
        centres = ab.partition.centres
        gap = np.linalg.norm(centres[allowed] - centres[a_new], axis=1)
        return int(allowed[int(np.argmin(gap))])


def counter_play(res: SynthesisResult, defender_start: int | None = None, rounds: int = 20) -> list[tuple[str, str]]:
    """One play of the attacker's counterstrategy against a :class:`Chaser`.

    Returns the ``(attacker, defender)`` cells per round, from the start, until
    the attacker stands on the target, a state repeats (both players are
    positional, so the play then cycles forever; the repeated state is the last
    entry) or ``rounds`` rounds have passed.
    """
    if res.counter is None:
        raise ValueError("counter_play needs an unrealizable result")
    ab = res.spec.abstraction
    part = ab.partition
    chaser = Chaser(res.spec)
    lost = [a for a, d in res.witness.items() if d < 0]
    a = lost[0]
    d = defender_start if defender_start is not None else ab.initial("defender")[0]
    k = a == d
    play = [(part.names[a], part.names[d])]
    swap = res.scenario.capture == "swap"
    seen = {(a, d, k)}
    for _ in range(rounds):
        if a == ab.target and not k:
            break
        an = res.counter.next(a, d, k)
        dn = chaser.move(a, d, k, an)
        if dn < 0:
            break
        k = bool(k or an == dn or (swap and an == d and dn == a))
        a, d = int(an), dn
        play.append((part.names[a], part.names[d]))
        if (a, d, k) in seen:
            break
        seen.add((a, d, k))
    return play
