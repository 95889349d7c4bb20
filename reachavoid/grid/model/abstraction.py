"""Abstraction: the players' finite transition systems over the partition.

Section 3.2 of the paper: a player in cell P_ij may move to a neighbouring cell
(eq. (11) for the attacker), and stay when the scenario allows it. Here the
moves are numpy arrays (for the vectorized games and the BDD relations), and
each player also gets a TuLiP ``transys.FTS`` whose states are the cells,
labelled with the paper's propositions (``a23`` for the attacker in P23,
``d31`` for the defender in P31).
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

import numpy as np

from reachavoid.common import quiet as _quiet  # noqa: F401
from reachavoid.common.errors import SizeLimitError, SpecError
from reachavoid.grid.model.partition import Partition, build_partition
from reachavoid.grid.model.scenario import Scenario

__all__ = ["Abstraction", "build_abstraction", "proposition", "FTS_LIMIT"]

#: Largest arena for which TuLiP transition systems are built (networkx graphs).
FTS_LIMIT = 20_000

_GRIDLIKE = re.compile(r"^P(\d+(_\d+)?)$")


def proposition(player: str, name: str) -> str:
    """The paper's atomic proposition for a player ('a' or 'd') in a cell: ``a23``."""
    m = _GRIDLIKE.match(name)
    body = m.group(1) if m else "_" + re.sub(r"\W", "_", name)
    return f"{player}{body}"


def _moves(part: Partition, neighbours: int, stay: bool) -> np.ndarray:
    """Destinations per cell: neighbours counter-clockwise from east, then the cell itself.

    On a grid this is Right, Up, Left, Down (with 8 neighbours, E, NE, N, NW, W,
    SW, S, SE), the order of the paper's matrix in Example 1.
    """
    nb = part.facet if neighbours == 4 else np.concatenate([part.facet, part.corner], axis=1)
    valid = nb >= 0
    delta = part.centres[np.where(valid, nb, 0)] - part.centres[:, None, :]
    angle = np.mod(np.arctan2(delta[..., 1], delta[..., 0]), 2 * np.pi)
    order = np.argsort(np.where(valid, angle, np.inf), axis=1, kind="stable")
    nb = np.take_along_axis(nb, order, axis=1)  # each row's valid destinations first
    width = max(int(valid.sum(axis=1).max()), 1)
    nb = np.where(np.take_along_axis(valid, order, axis=1)[:, :width], nb[:, :width], -1)
    if stay:
        nb = np.concatenate([nb, np.full((part.size, 1), -1, dtype=nb.dtype)], axis=1)
        first_free = (nb >= 0).sum(axis=1)
        nb[np.arange(part.size), first_free] = np.arange(part.size)
    return nb.astype(np.int32)


@dataclass(frozen=True, eq=False)
class Abstraction:
    """The discrete moves of both players (the same graph for both in this tool).

    Attributes
    ----------
    moves
        ``(N, K)`` destinations M(c) of a player in cell c, counter-clockwise from
        east, then c itself when ``stay``; padded with -1.
    game_moves
        ``(N, Kg)`` destinations G(c) used as rows and columns of the matrix
        games (without c unless ``game_stay``).
    """

    partition: Partition
    scenario: Scenario
    moves: np.ndarray
    game_moves: np.ndarray

    @property
    def target(self) -> int:
        """Index of the target cell."""
        return self.partition.cell(self.scenario.target, "target")

    def initial(self, player: str) -> list[int]:
        """Indices of a player's initial cells ('attacker' or 'defender')."""
        return [self.partition.cell(n, player) for n in getattr(self.scenario, player)]

    @functools.cached_property
    def attacker_fts(self):  # -> tulip.transys.FTS
        """TuLiP transition system of the attacker (propositions ``a..``)."""
        return self._fts("a", self.initial("attacker"))

    @functools.cached_property
    def defender_fts(self):  # -> tulip.transys.FTS
        """TuLiP transition system of the defender (propositions ``d..``)."""
        return self._fts("d", self.initial("defender"))

    def _fts(self, player: str, init: list[int]):
        from tulip import transys

        part = self.partition
        if part.size > FTS_LIMIT:
            raise SizeLimitError(
                f"{part.size} cells: TuLiP transition systems are built up to {FTS_LIMIT} cells"
            )
        fts = transys.FTS()
        props = [proposition(player, n) for n in part.names]
        fts.atomic_propositions.add_from(props)
        for k, name in enumerate(part.names):
            fts.states.add(name, ap={props[k]})
        for k, name in enumerate(part.names):
            fts.transitions.add_comb({name}, {part.names[j] for j in self.moves[k] if j >= 0})
        fts.states.initial.add_from(part.names[k] for k in init)
        return fts


def build_abstraction(scenario: Scenario, partition: Partition | None = None) -> Abstraction:
    """Moves of both players for a scenario (its partition is built if not given)."""
    for who in ("defenders", "attackers"):
        if getattr(scenario, who, None) is not None:
            raise SpecError(
                "a scenario with several robots is solved by reachavoid.teams (`reachavoid synth` "
                "dispatches to it); this stage takes attacker=... and defender=...",
                field=who,
            )
    part = partition if partition is not None else build_partition(scenario)
    return Abstraction(
        partition=part,
        scenario=scenario,
        moves=_moves(part, scenario.neighbours, scenario.stay),
        game_moves=_moves(part, scenario.neighbours, scenario.game_stay),
    )
