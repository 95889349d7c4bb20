"""The matrix game of one cell pair (section 3.1, eq. (7)) drawn as an annotated table."""

from __future__ import annotations

import math

import numpy as np
from matplotlib import colors
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from reachavoid.grid.model.games import Game
from reachavoid.grid.model.partition import Partition
from reachavoid.viz._common import ATTACKER, DEFENDER, PathLike, _axes, _maybe_save

__all__ = ["plot_game"]


# ---------------------------------------------------------------- matrix game (section 3.1)


_DIRECTIONS = ("Right", "Up-right", "Up", "Up-left", "Left", "Down-left", "Down", "Down-right")


def _direction(partition: Partition | None, src: str, dst: str) -> str:
    if partition is None:
        return ""
    if src == dst:
        return "Stay"
    d = partition.centres[partition.cell(dst)] - partition.centres[partition.cell(src)]
    sector = int(round(math.atan2(d[1], d[0]) / (math.pi / 4))) % 8
    return _DIRECTIONS[sector]


def _num(x: float) -> str:
    if x == math.inf:
        return "∞"
    if x == -math.inf:
        return "-∞"
    return f"{x:.3f}"


def _margin(ax: Axes, x: int, y: int, value: float, bold: bool) -> None:
    """A grey margin cell (row minimum or column maximum), bold where it is the game's value."""
    ax.add_patch(Rectangle((x, y), 1, 1, facecolor="#eeeeee", edgecolor="#808080", lw=1))
    ax.text(x + 0.5, y + 0.5, _num(value), ha="center", va="center", fontsize=11,
            fontweight="bold" if bold else "normal")


def _cells(ax: Axes, game: Game, m: np.ndarray) -> None:
    """The payoffs (coloured by value, ∞ for capture), the margins, the framed security rows."""
    nr, nc = m.shape
    finite = m[np.isfinite(m)]
    hi = float(finite.max()) if finite.size else 1.0
    cmap = colors.LinearSegmentedColormap.from_list("payoff", ["#fde0dd", "#ffffff", "#c6dbef"])
    norm = colors.Normalize(0.0, hi if hi > 0 else 1.0)
    rmin = m.min(axis=1) if nc else np.full(nr, math.inf)
    cmax = m.max(axis=0) if nr else np.full(nc, -math.inf)
    secure = set(game.security_moves)
    for i in range(nr):
        for j in range(nc):
            v = m[i, j]
            face = "#9ecae1" if v == math.inf else cmap(norm(v))
            ax.add_patch(Rectangle((j, i), 1, 1, facecolor=face, edgecolor="#808080", lw=1))
            ax.text(
                j + 0.5,
                i + 0.5,
                _num(v),
                ha="center",
                va="center",
                fontsize=13 if v == math.inf else 11,
            )
        best = game.rows[i] in secure
        _margin(ax, nc, i, rmin[i], bold=best)
        if best:
            ax.add_patch(
                Rectangle((0, i), nc + 1, 1, facecolor="none", edgecolor=DEFENDER, lw=3, zorder=4)
            )
    for j in range(nc):
        _margin(ax, j, nr, cmax[j], bold=nr > 0 and cmax[j] == game.minimax)


def _labels(ax: Axes, game: Game, partition: Partition | None, nr: int, nc: int) -> None:
    """The moves on both axes (by direction with a partition), the axis titles and the title."""
    ax.set_xlim(0, nc + 1)
    ax.set_ylim(nr + 1, 0)
    ax.set_aspect("auto")

    def move(src: str, dst: str) -> str:
        word = _direction(partition, src, dst)
        return f"{word} ({dst})" if word else f"→ {dst}"

    ax.set_xticks(
        np.arange(nc + 1) + 0.5, [move(game.attacker, c) for c in game.cols] + ["row min"]
    )
    ax.set_yticks(
        np.arange(nr + 1) + 0.5,
        [("★ " if r in game.security_moves else "") + move(game.defender, r) for r in game.rows] + ["col max"],
    )
    ax.xaxis.tick_top()
    ax.xaxis.set_label_position("top")
    ax.tick_params(length=0, labelsize=10)
    for side in ax.spines.values():
        side.set_visible(False)
    ax.set_xlabel(f"attacker in {game.attacker}: moves (minimises)", color=ATTACKER, fontsize=10)
    ax.set_ylabel(f"defender in {game.defender}: moves (maximises)", color=DEFENDER, fontsize=10)
    saddle = "saddle point" if game.saddle_point else "no saddle point"
    ax.set_title(
        f"Matrix game (7): defender {game.defender}, attacker {game.attacker}\n"
        f"maximin = {_num(game.maximin)}, minimax = {_num(game.minimax)} ({saddle}); "
        f"★ security move: {', '.join(game.security_moves) or 'none'}",
        fontsize=10,
    )


def plot_game(
    game: Game,
    partition: Partition | None = None,
    ax: Axes | None = None,
    path: PathLike | None = None,
) -> Figure:
    """A matrix game of eq. (7) as an annotated table.

    Rows are the defender's moves (it maximises), columns the attacker's (it
    minimises); +inf (capture) is shown as ∞. The margin column holds the row
    minima (their maximum is the maximin), the margin row the column maxima
    (their minimum is the minimax). Security rows are starred and framed. With
    ``partition`` the moves are also named by direction (Right, Up, ...).
    """
    m = np.asarray(game.matrix, dtype=float)
    nr, nc = m.shape
    if ax is None:
        fig = Figure(figsize=(2.2 + 1.35 * (nc + 1), 1.9 + 0.65 * (nr + 1)), layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
    else:
        fig, ax = _axes(ax)
    _cells(ax, game, m)
    _labels(ax, game, partition, nr, nc)
    return _maybe_save(fig, path)
