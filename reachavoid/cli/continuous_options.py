"""The command-line overrides of a continuous spec's abstraction (argparse only).

A module of its own so that building the command line's parser loads nothing
of the continuous solver (:mod:`reachavoid.cli.continuous` re-exports it).
"""

from __future__ import annotations

import argparse

__all__ = ["add_options"]


def add_options(p: argparse.ArgumentParser) -> None:
    """The overrides of a continuous spec's abstraction."""
    g = p.add_argument_group("continuous game (specs binding ContinuousScenario)")
    g.add_argument("--resolution", type=int, help="cells along the longer side of the domain")
    g.add_argument("--tau", type=float, help="the sampling period (default: chosen by the tool)")
    g.add_argument("--cells-per-period", dest="cells_per_period", type=float,
                   help="the automatic period: cell sides the faster robot covers per period")
