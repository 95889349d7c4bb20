"""Independent explicit solvers for teams: k defenders against one attacker, and m attackers.

Written from docs/SEMANTICS.md (sections "The discrete game" and "Teams") alone;
it imports nothing from ``reachavoid``. Arenas, move sets and the matrix games of
eq. (7) come from ``tests/oracle.py`` (itself independent of the package).

Joint defender game
-------------------
States are tuples ``(a, d1, ..., dk)`` numbered in mixed radix; every state and
every attacker choice gets the explicit list of successor indices over all
joint defender replies (the cartesian product of the defenders' allowed sets),
with one extra index ``CAPTURED`` for a swap capture. The game is then solved by
plain fixpoint iteration on these successor tables (greatest fixpoint for
``reach-avoid``, least for ``paper`` and ``capture``).

Several attackers
-----------------
Each attacker is a cell, ``OUT`` (captured) or ``SCORED``. The value is computed
by value iteration ``V <- max over joint attacker moves, min over joint defender
replies, of V(next)`` from ``V = number scored``, to its fixpoint.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from oracle import OracleArena, matrix_game, moves

__all__ = ["TeamRules", "solve_defenders", "attackers_value"]


@dataclass(frozen=True)
class TeamRules:
    """The options of docs/SEMANTICS.md that define a round."""

    target: int
    neighbours: int = 4
    stay: bool = True
    game_stay: bool = False
    capture: str = "same-cell"
    objective: str = "reach-avoid"
    defender_moves: str = "free"


def _move_lists(arena: OracleArena, r: TeamRules) -> list[list[int]]:
    return [sorted(moves(arena, c, neighbours=r.neighbours, stay=r.stay)) for c in range(arena.n)]


def _security(arena: OracleArena, r: TeamRules) -> dict[tuple[int, int], list[int]]:
    """``(d, a) ->`` security destinations of the matrix game at (d, a), non-terminal pairs."""
    out = {}
    for d in range(arena.n):
        for a in range(arena.n):
            if a != d and a != r.target:
                g = matrix_game(arena, r.target, d, a, neighbours=r.neighbours, game_stay=r.game_stay)
                out[(d, a)] = sorted(g.security)
    return out


def solve_defenders(arena: OracleArena, r: TeamRules, k: int) -> np.ndarray:
    """Winning set of k defenders against one attacker: bool array indexed ``[a, d1, ..., dk]``."""
    n = arena.n
    mv = _move_lists(arena, r)
    sec = _security(arena, r) if r.defender_moves == "game" else {}
    shape = (n,) * (k + 1)
    states = list(itertools.product(range(n), repeat=k + 1))
    size = len(states)
    captured_sink = size
    radix = [n ** (k - j) for j in range(k + 1)]

    def index(s: tuple[int, ...]) -> int:
        return sum(x * w for x, w in zip(s, radix))

    captured = np.array([any(d == s[0] for d in s[1:]) for s in states])
    on_target = np.array([s[0] == r.target for s in states]) & ~captured
    safe = np.ones(size, bool) if r.objective == "paper" else ~on_target
    # per state: list (over attacker choices) of arrays of successor indices, or a kind
    choices: list[list[np.ndarray] | None] = []
    for s in states:
        a, ds = s[0], s[1:]
        if captured[index(s)] or (on_target[index(s)] and r.objective != "paper"):
            choices.append(None)
            continue
        on = a == r.target
        att = [a] if on else mv[a]
        allowed = [mv[d] if (on or r.defender_moves == "free") else sec[(d, a)] for d in ds]
        branch = []
        for a2 in att:
            succ = []
            for reply in itertools.product(*allowed):
                caught = any(d2 == a2 for d2 in reply)
                if r.capture == "swap":
                    caught = caught or any(d == a2 and d2 == a for d, d2 in zip(ds, reply))
                succ.append(captured_sink if caught else index((a2, *reply)))
            branch.append(np.array(succ, dtype=np.int64))
        choices.append(branch)

    def ctrl(z: np.ndarray) -> np.ndarray:
        zz = np.append(z, True)
        out = np.zeros(size, bool)
        for i, br in enumerate(choices):
            if br is None:
                out[i] = bool(captured[i])
            else:  # no attacker move: vacuously true; no joint reply: empty any -> False
                out[i] = all(bool(zz[succ].any()) for succ in br)
        return out

    if r.objective == "reach-avoid":
        z = safe.copy()
        while True:
            nz = z & ctrl(z)
            if (nz == z).all():
                return z.reshape(shape)
            z = nz
    y = captured.copy()
    while True:
        ny = y | (safe & ctrl(y))
        if (ny == y).all():
            return y.reshape(shape)
        y = ny


def attackers_value(
    arena: OracleArena, r: TeamRules, att0: tuple[int, ...], def0: tuple[int, ...]
) -> int:
    """Exact number of attackers that score from one start (free defenders, no isolated cell).

    An attacker is captured (``OUT``) when a defender ends the round in its cell
    or swaps with it (``capture="swap"``); an uncaptured attacker that ends a round
    on the target (or starts there) scores and leaves. Out attackers do not move.
    """
    n = arena.n
    out_, scored = n, n + 1
    mv = _move_lists(arena, r)
    if not all(mv):
        raise ValueError("several attackers need every robot to have a move (stay=True or no isolated cell)")

    def resolve(prev: tuple[int, ...], a2: tuple[int, ...], d_old: tuple[int, ...], d2: tuple[int, ...]):
        res = []
        for a_old, x in zip(prev, a2):
            if a_old >= n:
                res.append(a_old)
                continue
            caught = any(d == x for d in d2)
            if r.capture == "swap":
                caught = caught or any(d == x and dn == a_old for d, dn in zip(d_old, d2))
            res.append(out_ if caught else (scored if x == r.target else x))
        return tuple(res)

    start = resolve(att0, att0, def0, def0)
    # states reachable from the start, explored breadth first
    index = {(start, def0): 0}
    order = [(start, def0)]
    succ: list[list[list[int]]] = []
    i = 0
    while i < len(order):
        a, d = order[i]
        i += 1
        branch = []
        a_opts = [mv[x] if x < n else [x] for x in a]
        for a2 in itertools.product(*a_opts):
            lst = []
            for d2 in itertools.product(*(mv[x] for x in d)):
                nxt = (resolve(a, a2, d, d2), d2)
                if nxt not in index:
                    index[nxt] = len(order)
                    order.append(nxt)
                lst.append(index[nxt])
            branch.append(lst)
        succ.append(branch)
    v = np.array([sum(x == scored for x in a) for a, _ in order], dtype=np.int64)
    while True:
        nv = v.copy()
        for s, branch in enumerate(succ):
            best = v[s]
            for lst in branch:  # every robot always has a move
                best = max(best, min(int(v[t]) for t in lst))
            nv[s] = best
        if (nv == v).all():
            return int(v[0])
        v = nv
