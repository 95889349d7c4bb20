"""The pieces of the figures that need no matplotlib: colours, atomic files, trajectory captions.

:mod:`reachavoid.viz._common` re-exports them; the DOT automata
(:mod:`reachavoid.viz.automaton`) and the Pillow pictures
(:mod:`reachavoid.viz.raster`) import them from here, so drawing those never
loads matplotlib (0.5 s of a command's start).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from reachavoid.grid.model.scenario import Scenario

__all__ = ["ATTACKER", "DEFENDER", "TARGET", "TARGET_EDGE", "OBSTACLE", "CELL", "EDGE", "LABEL_LIMIT",
           "CLASS_COLOURS", "CLASS_LABELS",
           "PathLike", "_atomic", "_outcome_text", "_path_text", "_traj_scenario"]

#: Colour of the attacker (lines, markers, "attacker wins" cells).
ATTACKER = "#d62728"
#: Colour of the defender.
DEFENDER = "#1f77b4"
TARGET = "#ffcc33"
TARGET_EDGE = "#b8860b"
OBSTACLE = "#9e9e9e"
CELL = "#f4f4f4"
EDGE = "#606060"
#: The one legend of every region picture (grid, continuous, team): colour and label by verdict
#: code (0 no claim, 1 certified defender, 2 certified attacker). The grid's fraction map runs
#: from the attacker's colour to the defender's.
CLASS_COLOURS = ("#d9d9d9", "#67a9cf", "#ef8a62")
CLASS_LABELS = ("no claim", "certified defender", "certified attacker")
#: Partitions with more cells than this are drawn without per-cell labels.
LABEL_LIMIT = 400

PathLike = str | os.PathLike[str]


def _atomic(path: PathLike, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp)`` for a temporary file next to ``path``, then rename it to ``path``
    (:func:`reachavoid.common.staging.atomic_file`: an error names ``path``)."""
    from reachavoid.common.staging import atomic_file

    return atomic_file(path, lambda tmp: write(str(tmp)))


def _outcome_text(traj: Any) -> str:
    """A trajectory's outcome, with its count of plan violations."""
    out = getattr(traj, "outcome", None)
    text = str(getattr(out, "value", out))
    violations = getattr(traj, "plan_violations", None)
    n = len(violations) if isinstance(violations, (list, tuple)) else violations
    if n:
        text += f" ({n} plan violation{'s' * (n != 1)})"
    return text


def _traj_scenario(traj: Any, scenario: Scenario | None) -> tuple[Scenario | None, str]:
    """The scenario to draw (target) and the name for the title."""
    if scenario is None and isinstance(getattr(traj, "scenario", None), Scenario):
        scenario = traj.scenario
    raw = getattr(traj, "scenario", None)
    name = scenario.name if scenario is not None else (str(raw) if raw else "trajectory")
    return scenario, name


def _runs(cells: Sequence[str]) -> list[str]:
    """Consecutive repeats removed: the discrete path."""
    out: list[str] = []
    for c in cells:
        if not out or out[-1] != c:
            out.append(str(c))
    return out


def _path_text(cells: Sequence[str], most: int = 9) -> str:
    run = _runs(cells)
    if len(run) > most:
        run = run[: most - 2] + ["…", run[-1]]
    return " → ".join(run)
