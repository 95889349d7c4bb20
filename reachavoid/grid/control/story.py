"""What ``reachavoid synth`` tells beyond the verdict: the paper's story of Example 1.

Where the scenario is unrealizable under its own reading:

1. the attacker's counterstrategy, enumerated as an automaton
   (:mod:`reachavoid.grid.control.counter_automaton`) when it is small enough to draw
   (at most ``COUNTER_LIMIT`` states, arenas of up to ``NEAREST_LIMIT`` cells);
2. the readings under which the defender wins (:mod:`reachavoid.grid.solve.nearest`), and
   the nearest one solved, checked independently (:func:`reachavoid.grid.check.verify.check`)
   and its defender automaton enumerated (:mod:`reachavoid.grid.control.automaton`) when it
   is small enough to draw: Fig. 3 of the paper for Example 1.

This stage computes; :mod:`reachavoid.grid.report.outputs` writes. Every part that is not
computed carries the reason (``*_skip``), which the command prints.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from reachavoid.common.errors import SizeLimitError
from reachavoid.grid.check.verify import CheckReport, check
from reachavoid.grid.control.automaton import Automaton, enumerate_automaton
from reachavoid.grid.control.counter_automaton import (
    COUNTER_LIMIT,
    CounterAutomaton,
    enumerate_counter_automaton,
)
from reachavoid.grid.solve.explicit import verdict as explicit_verdict
from reachavoid.grid.solve.nearest import NEAREST_LIMIT, NearestReadings, nearest_readings
from reachavoid.grid.solve.synthesis import SynthesisResult, synthesize

__all__ = ["Story", "tell", "DRAW_STATES"]

#: Automata enumerated (and drawn) up to this many states.
DRAW_STATES = 400


@dataclass(frozen=True, eq=False)
class Story:
    """The counterstrategy automaton and the nearest realizable reading, or why not.

    Attributes
    ----------
    counter, counter_skip
        The attacker's automaton, or the reason it is not enumerated.
    nearest, nearest_skip
        The search of :func:`reachavoid.grid.solve.nearest.nearest_readings`, or why it was not run.
    nearest_check
        The independent check of the nearest reading's result.
    nearest_automaton, nearest_automaton_skip
        The nearest reading's defender automaton (Fig. 3), or why not.
    timings
        Seconds per part (``counter``, ``nearest``, ``nearest_check``, ``nearest_automaton``).
    """

    counter: CounterAutomaton | None = None
    counter_skip: str | None = None
    nearest: NearestReadings | None = None
    nearest_skip: str | None = None
    nearest_check: CheckReport | None = None
    nearest_automaton: Automaton | None = None
    nearest_automaton_skip: str | None = None
    timings: dict[str, float] = field(default_factory=dict)


def tell(res: SynthesisResult, search: bool | None = None, max_memory: int | None = None) -> Story:
    """The story of an unrealizable result (an empty :class:`Story` for a realizable one).

    Parameters
    ----------
    res
        The result under the scenario's own reading.
    search
        Search the nearest realizable reading: True always, False never, None
        (default) for arenas of up to :data:`~reachavoid.grid.solve.nearest.NEAREST_LIMIT` cells.
    max_memory
        Memory limit in bytes for the readings searched (default: the available
        memory); the search is refused (:class:`~reachavoid.estimate.resources.ResourceLimitError`)
        if its most expensive reading, the game-guided defender, would not fit.
    """
    if res.realizable:
        return Story()
    times: dict[str, float] = {}
    parts: dict = {}
    n = res.spec.abstraction.partition.size
    t = time.perf_counter()
    parts.update(_counter(res, n))
    times["counter"] = time.perf_counter() - t
    if search is False or (search is None and n > NEAREST_LIMIT):
        why = "not asked (--no-nearest)" if search is False else (
            f"{n} cells: searched up to {NEAREST_LIMIT} cells (pass --nearest to solve up to 23 "
            "readings, or run `reachavoid matrix`)")
        if res.scenario.defender_moves == "game" and not res.scenario.game_stay:
            why += ("; note: a game-guided defender never stays (staying is not a security move "
                    "unless --game-stay), so it rarely corners the attacker on large grids: "
                    "try --defender-moves free or --game-stay")
        return Story(nearest_skip=why, timings=times, **parts)
    from reachavoid.estimate.resources import require_memory

    require_memory(res.scenario.with_options(defender_moves="game"), max_memory,
                   source="--nearest (the game-guided readings)")
    t = time.perf_counter()
    near = nearest_readings(res.scenario, lambda sc: synthesize(sc, engine="auto", memory_limit=max_memory),
                            lambda sc: explicit_verdict(sc, max_memory))
    times["nearest"] = time.perf_counter() - t
    parts["nearest"] = near
    if near.result is None:
        return Story(timings=times, **parts)
    t = time.perf_counter()
    parts["nearest_check"] = check(near.result)
    times["nearest_check"] = time.perf_counter() - t
    t = time.perf_counter()
    try:
        parts["nearest_automaton"] = enumerate_automaton(near.result, DRAW_STATES)
    except SizeLimitError as exc:
        parts["nearest_automaton_skip"] = str(exc)
    times["nearest_automaton"] = time.perf_counter() - t
    return Story(timings=times, **parts)


def _counter(res: SynthesisResult, n: int) -> dict:
    """The attacker's counterstrategy automaton (``counter``), or why it is not drawn (``counter_skip``)."""
    if res.counter is None:
        return {"counter_skip": f"engine {res.engine!r} computes no counterstrategy"}
    if n > NEAREST_LIMIT:
        return {"counter_skip": (f"{n} cells: the counterstrategy automaton is enumerated for arenas "
                                 f"of up to {NEAREST_LIMIT} cells (each query walks its BDD layers)")}
    try:
        return {"counter": enumerate_counter_automaton(res, COUNTER_LIMIT)}
    except SizeLimitError as exc:
        return {"counter_skip": str(exc)}
