"""Figures of every stage: partition (Fig. 2), matrix games (section 3.1), winning regions,
the synthesized automaton (Fig. 3) and closed-loop trajectories (Fig. 4).

This is the only package of reachavoid that imports :mod:`matplotlib`,
:mod:`PIL` and :mod:`graphviz`. It only *consumes* results: nothing here
computes a game, a strategy or a trajectory. Figures are
:class:`matplotlib.figure.Figure` objects on the Agg canvas, made without
:mod:`matplotlib.pyplot` (no global figure registry, no interactive backend,
nothing is ever shown); every function returns its figure (or DOT source) and,
given ``path``, also writes it there atomically (a temporary file in the same
directory, then :func:`os.replace`), so an interrupted run never leaves a
half-written image. The commands' fixed pictures (synth's winning_region.png,
simulate's PNG and GIF) are drawn with Pillow directly (:mod:`reachavoid.viz.raster`,
:mod:`reachavoid.viz.still`, :mod:`reachavoid.viz.gif`).

The names below are loaded on first use (importing matplotlib costs 0.5 s,
which the DOT automata and the Pillow pictures do not need).

Colours are fixed across figures: the attacker is red, the defender blue, the
target gold, obstacles grey and hatched.

Submodules, by topic:

- :mod:`reachavoid.viz._light`: colours and atomic files (no matplotlib);
- :mod:`reachavoid.viz._common`: figure and axes set-up, cells, labels and
  legends shared by the matplotlib figures;
- :mod:`reachavoid.viz.regions`: :func:`plot_partition`, :func:`plot_winning_region`,
  :func:`compare_regions`;
- :mod:`reachavoid.viz.games`: :func:`plot_game`;
- :mod:`reachavoid.viz.automaton`: :func:`automaton_dot` (with the SCC summary),
  :func:`render_dot`, :func:`render_dots` and :class:`DotBatch` (several at once);
- :mod:`reachavoid.viz.trajectory`: :func:`plot_trajectory`, :func:`animate_trajectory`;
- :mod:`reachavoid.viz.raster`: :func:`winning_region_png` (Pillow);
- :mod:`reachavoid.viz.gif`: :func:`trajectory_gif` (Pillow; :func:`animate_trajectory` calls it);
- :mod:`reachavoid.viz.still`: :func:`trajectory_png` (Pillow; simulate's still picture).
"""

from __future__ import annotations

import importlib
from typing import Any

from reachavoid.common.errors import RenderError as RenderError

_WHERE = {
    "ATTACKER": "_light",
    "DEFENDER": "_light",
    "LABEL_LIMIT": "_light",
    "_atomic": "_light",
    "save": "_common",
    "SUMMARY_LIMIT": "automaton",
    "automaton_dot": "automaton",
    "render_dot": "automaton",
    "render_dots": "automaton",
    "DotBatch": "automaton",
    "plot_game": "games",
    "compare_regions": "regions",
    "plot_partition": "regions",
    "plot_winning_region": "regions",
    "TrajectoryLike": "trajectory",
    "animate_trajectory": "trajectory",
    "plot_trajectory": "trajectory",
    "trajectory_gif": "gif",
    "trajectory_png": "still",
    "winning_region_png": "raster",
}

__all__ = sorted([*(k for k in _WHERE if not k.startswith("_")), "RenderError"])


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_WHERE})
