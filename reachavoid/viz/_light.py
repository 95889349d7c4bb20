"""The pieces of the figures that need no matplotlib: colours and atomic files.

:mod:`reachavoid.viz._common` re-exports them; the DOT automata
(:mod:`reachavoid.viz.automaton`) and the Pillow pictures
(:mod:`reachavoid.viz.raster`) import them from here, so drawing those never
loads matplotlib (0.5 s of a command's start).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

__all__ = ["ATTACKER", "DEFENDER", "TARGET", "TARGET_EDGE", "OBSTACLE", "CELL", "EDGE", "LABEL_LIMIT",
           "PathLike", "_atomic"]

#: Colour of the attacker (lines, markers, "attacker wins" cells).
ATTACKER = "#d62728"
#: Colour of the defender.
DEFENDER = "#1f77b4"
TARGET = "#ffcc33"
TARGET_EDGE = "#b8860b"
OBSTACLE = "#9e9e9e"
CELL = "#f4f4f4"
EDGE = "#606060"
#: Partitions with more cells than this are drawn without per-cell labels.
LABEL_LIMIT = 400

PathLike = str | os.PathLike[str]


def _atomic(path: PathLike, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp)`` for a temporary file next to ``path``, then rename it to ``path``
    (:func:`reachavoid.staging.atomic_file`: an error names ``path``)."""
    from reachavoid.staging import atomic_file

    return atomic_file(path, lambda tmp: write(str(tmp)))
