"""Figures of the arena and of winning regions: the partition (Fig. 2) and the set W.

W is the defender's winning set of attacker-defender cell pairs computed by
:mod:`reachavoid.grid.solve.synthesis`; these figures only read it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib import colors
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from reachavoid.grid.model.partition import Partition
from reachavoid.grid.model.scenario import Scenario
from reachavoid.grid.solve.synthesis import SynthesisResult
from reachavoid.viz._common import (
    ATTACKER,
    DEFENDER,
    EDGE,
    TARGET_EDGE,
    PathLike,
    _axes,
    _draw_cells,
    _draw_target,
    _figure,
    _labels,
    _legend,
    _legend_patches,
    _maybe_save,
    _semantics,
    _starts,
    _toward,
)
from reachavoid.viz._light import CLASS_COLOURS, CLASS_LABELS

__all__ = ["compare_regions", "plot_partition", "plot_winning_region"]


# ---------------------------------------------------------------- partition (Fig. 2)


def plot_partition(
    partition: Partition,
    scenario: Scenario | None = None,
    ax: Axes | None = None,
    path: PathLike | None = None,
) -> Figure:
    """The cells of an arena with their names, the target, obstacles and initial cells (Fig. 2).

    Parameters
    ----------
    partition
        From :func:`reachavoid.grid.model.partition.build_partition`.
    scenario
        Adds the target and both players' initial cells; without it only cells are drawn.
    ax
        Draw into these axes instead of a new figure.
    path
        Also write the figure there (atomically).
    """
    own = ax is None
    fig, ax = _axes(ax, partition)
    _draw_cells(ax, partition)
    handles: list[Any] = []
    if scenario is not None:
        _draw_target(ax, partition, scenario.target)
        handles = _legend_patches(partition, scenario.target) + _starts(ax, partition, scenario)
        title = f"{scenario.name}: {partition.size} cells, target {scenario.target}"
    else:
        handles = _legend_patches(partition, None)
        title = f"Partition: {partition.size} free cells"
    if partition.obstacles:
        title += f", {len(partition.obstacles)} obstacle{'s' * (len(partition.obstacles) > 1)}"
    _labels(ax, partition, dy=0.12 if scenario is not None else 0.0)
    ax.set_title(title)
    _legend(ax, handles, own=own)
    return _maybe_save(fig, path)


# ---------------------------------------------------------------- winning regions


def _mask(result: SynthesisResult) -> tuple[Partition, np.ndarray]:
    return result.spec.abstraction.partition, result.winning_mask()


def _region_values(
    part: Partition, win: np.ndarray, defender_cell: str | None, attacker_cell: str | None
) -> tuple[np.ndarray, str, str | None, int | None]:
    """Per-cell values, a caption, and the fixed player and its cell (if any)."""
    if defender_cell is not None and attacker_cell is not None:
        raise ValueError("give at most one of defender_cell and attacker_cell")
    if defender_cell is not None:
        d = part.cell(defender_cell, "defender_cell")
        return (
            win[:, d].astype(float),
            f"defender in {part.names[d]}: does it win with the attacker in each cell?",
            "defender",
            d,
        )
    if attacker_cell is not None:
        a = part.cell(attacker_cell, "attacker_cell")
        return (
            win[a, :].astype(float),
            f"attacker in {part.names[a]}: does the defender win starting in each cell?",
            "attacker",
            a,
        )
    return (
        win.mean(axis=1),
        "each attacker cell: fraction of defender cells from which the defender wins",
        None,
        None,
    )


def plot_winning_region(
    result: SynthesisResult,
    defender_cell: str | None = None,
    attacker_cell: str | None = None,
    ax: Axes | None = None,
    path: PathLike | None = None,
) -> Figure:
    """The defender's winning set W drawn over the partition.

    - ``defender_cell`` given: each cell a is blue when the defender in
      ``defender_cell`` wins from (a, defender_cell), red when the attacker wins.
    - ``attacker_cell`` given: each cell d is blue when the defender starting in d
      wins against the attacker in ``attacker_cell``.
    - neither: each attacker cell a is coloured by the fraction of defender cells d
      with (a, d) in W (blue 1: the defender wins from everywhere; red 0: nowhere).
    """
    part, win = _mask(result)
    sc = result.scenario
    values, caption, fixed, cell = _region_values(part, win, defender_cell, attacker_cell)
    own = ax is None
    fig, ax = _axes(ax, part, extra=1.2 if fixed is None else 0.0)
    cmap = colors.LinearSegmentedColormap.from_list(
        "attacker_defender", [CLASS_COLOURS[2], "#f7f7f7", CLASS_COLOURS[1]]
    )
    handles: list[Any] = []
    if fixed is None:
        _draw_cells(ax, part, facecolors=cmap(values))
        counts = win.sum(axis=1)
        _labels(ax, part, [f"{n}\n{c}/{part.size}" for n, c in zip(part.names, counts)])
        sm = _scalar_mappable(cmap, 0.0, 1.0)
        cbar = fig.colorbar(sm, ax=ax, shrink=0.8, pad=0.02)
        cbar.set_label("fraction of defender cells that win")
        handles += _class_patches()
    else:
        _draw_cells(ax, part, facecolors=[cmap(1.0) if v else cmap(0.0) for v in values])
        _labels(ax, part, dy=0.12)
        handles += _class_patches()
        assert cell is not None
        handles.append(_fixed_marker(ax, part, fixed, cell))
    _draw_target(ax, part, sc.target, fill=False)
    handles = _legend_patches(part, sc.target) + handles
    handles[0] = Patch(facecolor="none", edgecolor=TARGET_EDGE, lw=2.5, label=f"target {sc.target}")
    n = part.size
    ax.set_title(
        f"{sc.name}: winning region, |W| = {result.winning_count()} of {n * n} pairs\n"
        f"{caption}\n{_semantics(sc)}",
        fontsize=10,
    )
    _legend(ax, handles, ncol=min(len(handles), 4), own=own)
    return _maybe_save(fig, path)


def _fixed_marker(ax: Axes, part: Partition, fixed: str, cell: int) -> Line2D:
    """Mark the fixed player's cell (towards its bottom); its legend entry."""
    marker, colour = ("s", DEFENDER) if fixed == "defender" else ("^", ATTACKER)
    ((x, y),) = _toward(part, [cell], lambda v: -v[:, 1], 0.5)
    ax.plot(x, y, marker=marker, ms=12, color=colour, mec="black", ls="none", zorder=6)
    return Line2D([], [], ls="none", marker=marker, ms=9, color=colour, mec="black",
                  label=f"{fixed} in {part.names[cell]}")


def _class_patches() -> list[Patch]:
    """The three verdicts of every region picture (:data:`reachavoid.viz._light.CLASS_COLOURS`);
    the grid game has no "no claim" pairs: every pair is decided."""
    return [Patch(facecolor=CLASS_COLOURS[1], edgecolor=EDGE, label=CLASS_LABELS[1]),
            Patch(facecolor=CLASS_COLOURS[2], edgecolor=EDGE, label=CLASS_LABELS[2]),
            Patch(facecolor=CLASS_COLOURS[0], edgecolor=EDGE, label=CLASS_LABELS[0] + " (none on a grid)")]


def _scalar_mappable(cmap: Any, lo: float, hi: float) -> ScalarMappable:
    return ScalarMappable(norm=colors.Normalize(lo, hi), cmap=cmap)


def compare_regions(
    result_game: SynthesisResult, result_free: SynthesisResult, path: PathLike | None = None
) -> Figure:
    """Game-guided and free winning regions side by side.

    Each attacker cell a shows how many defender cells d win from (a, d); both
    panels share one colour scale. Titles give |W| and realizability.
    """
    part = result_game.spec.abstraction.partition
    if result_free.spec.abstraction.partition.names != part.names:
        raise ValueError("compare_regions needs two results on the same arena")
    fig = _figure(part, ncols=2, width=5.0, extra=1.2)
    axes = fig.subplots(1, 2)
    n = part.size
    cmap = colors.LinearSegmentedColormap.from_list(
        "attacker_defender", [CLASS_COLOURS[2], "#f7f7f7", CLASS_COLOURS[1]]
    )
    for ax, res in zip(axes, (result_game, result_free)):
        counts = res.winning_mask().sum(axis=1)
        _draw_cells(ax, part, facecolors=cmap(counts / n))
        _labels(ax, part, [f"{name}\n{c}" for name, c in zip(part.names, counts)])
        _draw_target(ax, part, res.scenario.target, fill=False)
        verdict = "realizable" if res.realizable else "unrealizable"
        ax.set_title(
            f"defender_moves={res.scenario.defender_moves}: |W| = {res.winning_count()} pairs\n"
            f"({verdict})",
            fontsize=11,
        )
    cbar = fig.colorbar(_scalar_mappable(cmap, 0, n), ax=list(axes), shrink=0.8, pad=0.02)
    cbar.set_label("defender cells that win against an attacker here")
    sc = result_game.scenario
    fig.suptitle(
        f"{sc.name}: winning regions, game-guided vs free defender moves\n"
        f"objective={sc.objective}, stay={sc.stay}, capture={sc.capture}; "
        f"gold outline: target {sc.target}",
        fontsize=11,
    )
    return _maybe_save(fig, path)
