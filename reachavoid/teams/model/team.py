"""A team scenario read as robots: initial sets per robot and the one-robot scenario they share.

Every robot of a team moves on the same graph as the one attacker and the one
defender of :mod:`reachavoid.grid.model.scenario` (the options keep their meaning per
robot), so the moves and matrix games are built once, from :func:`base`: the
scenario with the first attacker and the first defender.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from reachavoid.common.errors import SpecError
from reachavoid.grid.model.abstraction import Abstraction, build_abstraction
from reachavoid.grid.model.games import GameTable, build_games
from reachavoid.grid.model.scenario import Scenario

__all__ = ["Team", "team_of", "is_team", "MAX_DEFENDERS", "MAX_ATTACKERS"]

#: Most defenders of the joint game against one attacker (its state space is N ** (k + 1)).
MAX_DEFENDERS = 6
#: Most robots per side in a scenario (the assignment bound scales to many).
MAX_ATTACKERS = 64


def is_team(sc: Scenario) -> bool:
    """Does the scenario use ``defenders=`` or ``attackers=``?"""
    return sc.defenders is not None or sc.attackers is not None


@dataclass(frozen=True, eq=False)
class Team:
    """The robots of a scenario and the shared moves.

    Attributes
    ----------
    scenario
        The scenario as written.
    attackers, defenders
        One tuple of initial cell names per robot.
    """

    scenario: Scenario
    attackers: tuple[tuple[str, ...], ...]
    defenders: tuple[tuple[str, ...], ...]

    @property
    def k(self) -> int:
        """Number of defenders."""
        return len(self.defenders)

    @property
    def m(self) -> int:
        """Number of attackers."""
        return len(self.attackers)

    @cached_property
    def base(self) -> Scenario:
        """The one-attacker, one-defender scenario with the same arena and options."""
        return replace(
            self.scenario, attackers=None, defenders=None,
            attacker=self.attackers[0], defender=self.defenders[0],
        )

    @cached_property
    def abstraction(self) -> Abstraction:
        return build_abstraction(self.base)

    @cached_property
    def games(self) -> GameTable | None:
        """The matrix games (``defender_moves="game"``), shared by every defender."""
        return build_games(self.abstraction) if self.scenario.defender_moves == "game" else None

    def initial(self, who: str, i: int) -> np.ndarray:
        """Cell indices of robot ``i``'s initial set (``who``: 'attackers' or 'defenders')."""
        part = self.abstraction.partition
        return np.array([part.cell(n, f"{who}[{i}]") for n in getattr(self, who)[i]], dtype=np.int64)


def team_of(sc: Scenario) -> Team:
    """The robots of a scenario (a plain scenario is a team of one and one)."""
    att = sc.attackers if sc.attackers is not None else (sc.attacker,)
    dfd = sc.defenders if sc.defenders is not None else (sc.defender,)
    if len(att) == 1 and len(dfd) > MAX_DEFENDERS:
        raise SpecError(f"{len(dfd)} defenders; the joint engine takes 1 to {MAX_DEFENDERS}", field="defenders")
    for who, robots in (("attackers", att), ("defenders", dfd)):
        if len(robots) > MAX_ATTACKERS:
            raise SpecError(f"{len(robots)} robots; teams take 1 to {MAX_ATTACKERS}", field=who)
    if sc.encoding != "integer":
        raise SpecError(
            f"{sc.encoding!r}: teams are solved with the integer encoding only; use encoding='integer'",
            field="encoding",
        )
    return Team(sc, tuple(att), tuple(dfd))
