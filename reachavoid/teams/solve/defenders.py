"""Synthesis for one attacker against a team of defenders: fixpoint, strategy, counterstrategy.

The fixpoints are those of :class:`reachavoid.teams.solve.joint.JointGame`. As for one
defender, the strategy is positional and kept as nested BDD layers: from a state
of rank r > 0 the defenders answer with a joint move into layer r - 1 (a capture
counts as being there), from rank 0 with a joint move into the winning set.
The attacker's counterstrategy uses the rings of the fixpoint. Queries evaluate
the layers on the candidate joint moves in numpy; nothing is enumerated.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reachavoid.common.bddops import evaluate
from reachavoid.teams.model.team import Team
from reachavoid.teams.solve.joint import JointGame
from reachavoid.teams.solve.rankset import RankSet

__all__ = ["TeamResult", "TeamStrategy", "TeamCounter", "Moves"]

#: Joint replies evaluated at once per query batch.
_CHUNK = 64


class Moves:
    """The legal moves of a round on explicit states (docs/SEMANTICS.md), vectorized.

    ``a`` has shape ``(M,)``, ``D`` shape ``(M, k)``.
    """

    def __init__(self, team: Team):
        self.team = team
        self.ab = team.abstraction
        self.t = self.ab.target
        self.paper = team.scenario.objective == "paper"
        self.swap = team.scenario.capture == "swap"

    def captured(self, a, D) -> np.ndarray:
        return (np.asarray(D) == np.asarray(a)[:, None]).any(axis=1)

    def frozen(self, a, D) -> np.ndarray:
        """Absorbing states: captured, or on the target (game over) unless ``paper``."""
        on = np.asarray(a) == self.t
        return self.captured(a, D) | (on & (not self.paper))

    def attacker(self, a, D) -> np.ndarray:
        """``(M, K)`` attacker moves (-1 padded); the attacker stays on the target under ``paper``."""
        a = np.asarray(a)
        out = self.ab.moves[a].astype(np.int64)
        on = (a == self.t) & self.paper
        out[on] = -1
        out[on, 0] = a[on]
        out[self.frozen(a, D)] = -1
        return out

    def defender(self, a, D, i: int) -> np.ndarray:
        """``(M, K)`` allowed moves of defender ``i`` in live states (-1 padded)."""
        a = np.asarray(a)
        d = np.asarray(D)[:, i]
        games = self.team.games
        if games is None:
            return self.ab.moves[d].astype(np.int64)
        gm = self.ab.game_moves[d].astype(np.int64)
        bits = games.security[d, a].astype(np.int64)
        ok = ((bits[:, None] >> np.arange(gm.shape[1])) & 1).astype(bool)
        out = np.where(ok, gm, -1)
        on = a == self.t  # only under paper: ordinary moves on the target
        if on.any():
            free = self.ab.moves[d[on]].astype(np.int64)
            pad = max(0, free.shape[1] - out.shape[1])
            out = np.pad(out, ((0, 0), (0, pad)), constant_values=-1)
            out[on] = -1
            out[on, : free.shape[1]] = free
        return out

    def swapped(self, a, D, an, Dn) -> np.ndarray:
        """Some defender exchanged cells with the attacker (``capture="swap"``)."""
        if not self.swap:
            return np.zeros(len(a), dtype=bool)
        D, Dn = np.asarray(D), np.asarray(Dn)
        return ((D == np.asarray(an)[:, None]) & (Dn == np.asarray(a)[:, None])).any(axis=1)


def state_columns(game: JointGame, a, D, primed: bool = False) -> dict[str, np.ndarray]:
    """Bit columns of the states (a, D) for :func:`reachavoid.common.bddops.evaluate`."""
    cols = dict(game.enc.columns("a", np.asarray(a), primed))
    for i, p in enumerate(game.players[1:]):
        cols.update(game.enc.columns(p, np.asarray(D)[:, i], primed))
    return cols


def inside(game: Any, layer: Any, a, D) -> np.ndarray:
    """Is each state in ``layer`` (a BDD of ``game``, or a :class:`~reachavoid.teams.solve.rankset.RankSet`)?"""
    if isinstance(layer, RankSet):
        return layer.contains(a, D)
    return evaluate(game.bdd, layer, state_columns(game, a, D))


def rank_of(game: Any, layers: tuple, a, D) -> np.ndarray:
    """Index of the first (nested) layer holding each state; ``len(layers)`` if none."""
    a, D = np.asarray(a), np.asarray(D)
    lo = np.zeros(len(a), dtype=np.int64)
    hi = np.full(len(a), len(layers), dtype=np.int64)
    while (lo < hi).any():
        mid = (lo + hi) // 2
        todo = lo < hi
        hit = np.zeros(len(a), dtype=bool)
        for m in np.unique(mid[todo]):
            idx = np.nonzero(todo & (mid == m))[0]
            hit[idx] = inside(game, layers[m], a[idx], D[idx])
        hi = np.where(todo & hit, mid, hi)
        lo = np.where(todo & ~hit, mid + 1, lo)
    return lo


def _joint(cands: list[np.ndarray], rows: np.ndarray, combos: np.ndarray) -> np.ndarray:
    """``(len(rows) * len(combos), k)`` joint moves: candidate ``combos[j, i]`` of defender i."""
    cols = [c[rows][:, combos[:, i]].reshape(-1) for i, c in enumerate(cands)]
    return np.stack(cols, axis=1)


def _combos(cands: list[np.ndarray]) -> np.ndarray:
    return np.array(list(itertools.product(*(range(c.shape[1]) for c in cands))), dtype=np.int64)


@dataclass(frozen=True, eq=False)
class TeamStrategy:
    """The defenders' positional strategy: nested layers ``layers[-1] = W`` (BDDs of a
    :class:`JointGame`, or :class:`RankSet` of a :class:`~reachavoid.teams.solve.packed.PackedJoint`)."""

    game: Any
    layers: tuple

    def next_many(self, a, D, a_new) -> np.ndarray:
        """Joint replies ``(M, k)`` after the attacker moved to ``a_new``; rows of -1 where none."""
        g, mv = self.game, Moves(self.game.team)
        a, D, a_new = np.asarray(a, np.int64), np.asarray(D, np.int64), np.asarray(a_new, np.int64)
        out = np.full(D.shape, -1, dtype=np.int64)
        cap = mv.captured(a, D)
        out[cap] = D[cap]
        rank = rank_of(g, self.layers, a, D)
        goal = np.where(rank > 0, rank - 1, len(self.layers) - 1)
        todo = ~cap & (rank < len(self.layers))
        cands = [mv.defender(a, D, i) for i in range(g.k)]
        combos = _combos(cands)
        for lo in range(0, len(combos), _CHUNK):
            rows = np.nonzero(todo)[0]
            if rows.size == 0:
                break
            part = combos[lo : lo + _CHUNK]
            dn = _joint(cands, rows, part)
            rep = np.repeat(rows, len(part))
            ok = (dn >= 0).all(axis=1)
            good = np.zeros(len(rep), dtype=bool)
            sw = mv.swapped(a[rep], D[rep], a_new[rep], dn) & ok
            good |= sw
            for m in np.unique(goal[rep[ok & ~sw]]):
                sel = np.nonzero(ok & ~sw & (goal[rep] == m))[0]
                good[sel] = inside(g, self.layers[m], a_new[rep[sel]], dn[sel])
            hit = good.reshape(len(rows), len(part))
            found = hit.any(axis=1)
            first = np.argmax(hit, axis=1)
            pick = dn.reshape(len(rows), len(part), g.k)[np.arange(len(rows)), first]
            out[rows[found]] = pick[found]
            todo[rows[found]] = False
        return out

    def next(self, a: int, D: tuple[int, ...], a_new: int) -> tuple[int, ...]:
        """The joint reply at one state (raises ``KeyError`` where the strategy has none)."""
        out = self.next_many(np.array([a]), np.array([D]), np.array([a_new]))[0]
        if (out < 0).any():
            names = self.game.team.abstraction.partition.names
            raise KeyError(f"no joint move at attacker {names[a]} -> {names[a_new]}, defenders "
                           + ", ".join(names[x] for x in D))
        return tuple(int(x) for x in out)


@dataclass(frozen=True, eq=False)
class TeamCounter:
    """The attacker's positional strategy where the defenders lose.

    From a state of ring i the attacker picks a legal ``a'`` such that no legal
    joint reply lands in ``targets[i]`` (nor swaps with it).
    """

    game: Any
    rings: tuple
    targets: tuple

    def next_many(self, a, D) -> np.ndarray:
        """The attacker's next cell from each state (-1 outside its winning set)."""
        g, mv = self.game, Moves(self.game.team)
        a, D = np.asarray(a, np.int64), np.asarray(D, np.int64)
        ring = np.full(len(a), -1, dtype=np.int64)
        for i, r in enumerate(self.rings):
            idx = np.nonzero(ring < 0)[0]
            ring[idx[inside(g, r, a[idx], D[idx])]] = i
        out = np.full(len(a), -1, dtype=np.int64)
        stop = mv.frozen(a, D) & (ring >= 0)
        out[stop] = a[stop]  # the game is over: the attacker stands on the target
        att = mv.attacker(a, D)
        cands = [mv.defender(a, D, i) for i in range(g.k)]
        combos = _combos(cands)
        for c in range(att.shape[1]):
            rows = np.nonzero((out < 0) & (ring >= 0) & (att[:, c] >= 0))[0]
            if rows.size == 0:
                continue
            an = att[rows, c]
            bad = np.zeros(len(rows), dtype=bool)
            for lo in range(0, len(combos), _CHUNK):
                part = combos[lo : lo + _CHUNK]
                sub = np.nonzero(~bad)[0]
                dn = _joint(cands, rows[sub], part)
                rep = np.repeat(sub, len(part))
                ok = (dn >= 0).all(axis=1)
                hit = ok & mv.swapped(a[rows[rep]], D[rows[rep]], an[rep], dn)
                for i in np.unique(ring[rows[rep[ok & ~hit]]]):
                    sel = np.nonzero(ok & ~hit & (ring[rows[rep]] == i))[0]
                    hit[sel] = inside(g, self.targets[i], an[rep[sel]], dn[sel])
                bad[np.unique(rep[hit])] = True
            out[rows[~bad]] = an[~bad]
        return out

    def next(self, a: int, D: tuple[int, ...]) -> int:
        out = int(self.next_many(np.array([a]), np.array([D]))[0])
        if out < 0:
            raise KeyError("no winning attacker move at this state")
        return out


@dataclass(frozen=True, eq=False)
class TeamResult:
    """Outcome of joint synthesis (unrealizable is a result, with the attacker's strategy).

    Attributes
    ----------
    realizable
        For every attacker start some joint defender start wins (``\\A \\E``).
    winning
        BDD of the defenders' winning states (a, d1, ..., dk).
    witness
        Attacker start -> a winning joint defender start (or ``None``).
    """

    game: JointGame
    realizable: bool
    winning: Any
    strategy: TeamStrategy
    counter: TeamCounter
    witness: dict[int, tuple[int, ...] | None]
    iterates: tuple
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def team(self) -> Team:
        return self.game.team

    def winning_count(self) -> int:
        """Number of winning joint states (captured ones included)."""
        return int(self.game.enc.aut.count(self.winning, care_vars=list(self.game.players)))

    def contains(self, a, D) -> np.ndarray:
        """Is each joint state winning for the defenders?"""
        return evaluate(self.game.bdd, self.winning, state_columns(self.game, a, D))

    @property
    def iterations(self) -> int:
        return len(self.iterates)

    def states(self) -> int:
        return self.game.enc.part.size ** len(self.game.players)

    @property
    def engine(self) -> str:
        return "fixpoint (joint, " + self.game.default_form() + " CPre)"

    def bdd_nodes(self) -> dict[str, int] | None:
        return {"winning": len(self.winning), "manager": len(self.game.bdd)}

