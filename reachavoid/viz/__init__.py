"""Figures of every stage: partition (Fig. 2), matrix games (section 3.1), winning regions,
the synthesized automaton (Fig. 3) and closed-loop trajectories (Fig. 4).

This is the only package of reachavoid that imports :mod:`matplotlib` and
:mod:`graphviz`. It only *consumes* results: nothing here computes a game, a
strategy or a trajectory. Figures are :class:`matplotlib.figure.Figure` objects
on the Agg canvas, made without :mod:`matplotlib.pyplot` (no global figure
registry, no interactive backend, nothing is ever shown); every function
returns its figure (or DOT source) and, given ``path``, also writes it there
atomically (a temporary file in the same directory, then :func:`os.replace`),
so an interrupted run never leaves a half-written image.

Colours are fixed across figures: the attacker is red, the defender blue, the
target gold, obstacles grey and hatched.

Submodules, by topic:

- :mod:`reachavoid.viz._common`: colours, atomic saving, figure and axes set-up,
  cells, labels and legends shared by the figures;
- :mod:`reachavoid.viz.regions`: :func:`plot_partition`, :func:`plot_winning_region`,
  :func:`compare_regions`;
- :mod:`reachavoid.viz.games`: :func:`plot_game`;
- :mod:`reachavoid.viz.automaton`: :func:`automaton_dot` (with the SCC summary),
  :func:`render_dot`;
- :mod:`reachavoid.viz.trajectory`: :func:`plot_trajectory`, :func:`animate_trajectory`.
"""

from __future__ import annotations

from reachavoid.errors import RenderError
from reachavoid.viz._common import ATTACKER, DEFENDER, LABEL_LIMIT, save
from reachavoid.viz._common import _atomic as _atomic
from reachavoid.viz.automaton import SUMMARY_LIMIT, automaton_dot, render_dot
from reachavoid.viz.games import plot_game
from reachavoid.viz.regions import compare_regions, plot_partition, plot_winning_region
from reachavoid.viz.trajectory import TrajectoryLike, animate_trajectory, plot_trajectory

__all__ = [
    "ATTACKER",
    "DEFENDER",
    "LABEL_LIMIT",
    "SUMMARY_LIMIT",
    "RenderError",
    "TrajectoryLike",
    "animate_trajectory",
    "automaton_dot",
    "compare_regions",
    "plot_game",
    "plot_partition",
    "plot_trajectory",
    "plot_winning_region",
    "render_dot",
    "save",
]
