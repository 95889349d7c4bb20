"""The readings of a scenario under which the defender wins, and the nearest one.

``reachavoid matrix`` solves a scenario under every combination of the four
options the paper leaves open (objective, defender moves, stay, capture rule).
When the scenario as written is unrealizable, :func:`nearest_readings` solves
only what is needed to answer two questions:

- *which changes make it realizable?* The **minimal change sets**: readings in
  which the defender wins such that undoing any one of their changes gives a
  reading in which it does not win (as found by the search below);
- *which is the nearest?* The minimal change set that changes the **fewest
  options**; ties are broken by the tie order :data:`TIE_ORDER`.

Definition of "nearest"
-----------------------
A *reading* is the scenario with some of the options in :data:`VARIED` set to
other valid values (``stay=False`` also sets ``game_stay=False``, as the
``matrix`` table does). Its *distance* is the number of options changed. The
nearest reading is the realizable reading of least distance; among readings
of equal distance, the one whose changed options are cheapest in
:data:`TIE_ORDER` (compare the costs of the changed options sorted from the
most to the least expensive, lexicographically; a cheaper most-expensive change
wins); between two values of the same option, the first in
:data:`reachavoid.grid.model.scenario.OPTIONS` wins (``reach-avoid`` before ``capture``).

The tie order keeps what defines the paper's method longest: its defender
(the security moves of eq. (17)) is the most expensive change, then the capture
rule (the robots' physics), then stay (which the paper itself uses both ways:
its 2x2 game has no stay, formula (11) has one), and the objective is the
cheapest (the paper's liveness goal (20) is not what "reach-avoid" means).
For the paper's Example 1 this gives reach-avoid without stay, the reading
the shipped Fig. 4 uses.

Search
------
Readings are solved in order of distance. A reading that contains every
change of an already realizable reading (a superset) is not solved: it is not
minimal. The search solves at most 23 readings (``3 * 2 * 2 * 2 - 1``) and is
done only for arenas of up to :data:`NEAREST_LIMIT` cells, because a
game-guided reading of a 40x40 grid takes about 2 s to solve.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from reachavoid.grid.model.scenario import OPTIONS, Scenario
from reachavoid.grid.solve.synthesis import SynthesisResult, synthesize

__all__ = [
    "VARIED",
    "TIE_ORDER",
    "NEAREST_LIMIT",
    "Reading",
    "NearestReadings",
    "readings",
    "nearest_readings",
    "describe",
]

#: The options varied, as in the ``matrix`` table.
VARIED = ("objective", "defender_moves", "stay", "capture")
#: Cost of changing each option, cheapest first (see the module docstring).
TIE_ORDER = ("objective", "stay", "capture", "defender_moves")
#: Largest arena (cells) for which the nearest readings are searched.
NEAREST_LIMIT = 400


@dataclass(frozen=True)
class Reading:
    """One reading of a scenario: the options changed and the outcome.

    Attributes
    ----------
    changes
        ``(option, new value)`` pairs, in :data:`TIE_ORDER` order.
    realizable
        Whether the defender wins under this reading.
    winning_count
        Winning (attacker, defender) pairs under this reading.
    """

    changes: tuple[tuple[str, Any], ...]
    realizable: bool
    winning_count: int

    @property
    def distance(self) -> int:
        return len(self.changes)

    def options(self) -> dict[str, Any]:
        """The changes as keyword arguments of :meth:`Scenario.with_options`."""
        return dict(self.changes)

    def to_json(self) -> dict[str, Any]:
        return {"changes": self.options(), "realizable": self.realizable,
                "winning_count": self.winning_count, "reading": describe(self.changes)}


@dataclass(frozen=True, eq=False)
class NearestReadings:
    """The result of :func:`nearest_readings`.

    Attributes
    ----------
    minimal
        The minimal change sets under which the defender wins, nearest first.
    solved
        Every reading solved, in search order.
    nearest
        ``minimal[0]``, or None when no reading is realizable.
    result
        The synthesis result of the nearest reading (None if there is none).
    """

    minimal: tuple[Reading, ...]
    solved: tuple[Reading, ...]
    result: SynthesisResult | None

    @property
    def nearest(self) -> Reading | None:
        return self.minimal[0] if self.minimal else None

    def to_json(self) -> dict[str, Any]:
        return {
            "nearest": None if self.nearest is None else self.nearest.to_json(),
            "minimal": [r.to_json() for r in self.minimal],
            "solved": len(self.solved),
            "definition": "fewest options changed; ties: cheapest change first in the order "
                          + " < ".join(TIE_ORDER),
        }


def describe(changes: tuple[tuple[str, Any], ...] | dict[str, Any]) -> str:
    """``objective=reach-avoid, stay=False`` (``as written`` for no change)."""
    items = changes.items() if isinstance(changes, dict) else changes
    return ", ".join(f"{k}={v}" for k, v in items) or "as written"


def _key(changes: tuple[tuple[str, Any], ...]) -> tuple:
    cost = sorted((TIE_ORDER.index(k) for k, _ in changes), reverse=True)
    values = [OPTIONS[k].index(v) for k, v in changes]
    return (len(changes), cost, values)


def readings(scenario: Scenario) -> list[tuple[tuple[str, Any], ...]]:
    """Every change set of the options in :data:`VARIED`, nearest first (module docstring)."""
    alternatives = [[(opt, v) for v in OPTIONS[opt] if v != getattr(scenario, opt)] for opt in TIE_ORDER]
    out = []
    for r in range(1, len(TIE_ORDER) + 1):
        for opts in itertools.combinations(range(len(TIE_ORDER)), r):
            out += [tuple(c) for c in itertools.product(*(alternatives[i] for i in opts))]
    return sorted(out, key=_key)


def apply(scenario: Scenario, changes: tuple[tuple[str, Any], ...] | dict[str, Any]) -> Scenario:
    """The scenario under a reading (``stay=False`` also turns ``game_stay`` off)."""
    opts = dict(changes)
    if opts.get("stay") is False:
        opts["game_stay"] = False
    return scenario.with_options(**opts)


def nearest_readings(
    scenario: Scenario,
    solve: Callable[[Scenario], SynthesisResult] = synthesize,
    verdict: Callable[[Scenario], tuple[bool, int]] | None = None,
) -> NearestReadings:
    """Search the readings under which the defender wins (module docstring).

    Parameters
    ----------
    scenario
        The scenario as written (normally unrealizable).
    solve
        How a reading is solved (default :func:`~reachavoid.grid.solve.synthesis.synthesize`).
    verdict
        If given, ``(realizable, winning pairs)`` of a reading: used for the
        search, and ``solve`` only for the nearest reading.

    Returns
    -------
    NearestReadings
        The minimal change sets, nearest first, and the nearest reading's result.
    """
    minimal: list[Reading] = []
    solved: list[Reading] = []
    best: SynthesisResult | None = None
    for changes in readings(scenario):
        if any(set(m.changes) <= set(changes) for m in minimal):
            continue
        if verdict is None:
            res = solve(apply(scenario, changes))
            reading = Reading(changes, res.realizable, res.winning_count())
            best = best or (res if res.realizable else None)
        else:
            reading = Reading(changes, *verdict(apply(scenario, changes)))
        solved.append(reading)
        if reading.realizable:
            minimal.append(reading)
    if verdict is not None and minimal:
        best = solve(apply(scenario, minimal[0].changes))
    return NearestReadings(tuple(minimal), tuple(solved), best)
