"""Teams: joint plays drawn with one colour per robot (still and animated), and the matching.

Attackers are drawn in warm colours (circles), defenders in cool ones (squares).
A robot that is out of the game (captured or scored) is a cell of -1 from then on.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import animation
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from reachavoid.grid.model.partition import Partition
from reachavoid.viz._common import (
    PathLike,
    _atomic,
    _draw_cells,
    _draw_target,
    _figure,
    _labels,
    save,
)

__all__ = ["ATTACKER_COLOURS", "DEFENDER_COLOURS", "plot_play", "animate_play", "plot_matching",
           "save_play_png", "save_play_gif"]

ATTACKER_COLOURS = ("#d62728", "#ff7f0e", "#8c564b", "#e377c2", "#bcbd22", "#7f0000")
DEFENDER_COLOURS = ("#1f77b4", "#2ca02c", "#9467bd", "#17becf", "#393b79", "#006d2c")


def _colour(who: str, i: int) -> str:
    pal = ATTACKER_COLOURS if who == "a" else DEFENDER_COLOURS
    return pal[i % len(pal)]


def _xy(partition: Partition, cells: np.ndarray, offset: float) -> np.ndarray:
    """Centres of the cells (NaN where -1), nudged by ``offset`` so robots in one cell stay visible."""
    cells = np.asarray(cells)
    xy = np.full((len(cells), 2), np.nan)
    ok = cells >= 0
    xy[ok] = partition.centres[cells[ok]] + offset
    return xy


def _robots(attackers: np.ndarray, defenders: np.ndarray) -> list[tuple[str, int, np.ndarray]]:
    out = [("a", i, attackers[:, i]) for i in range(attackers.shape[1])]
    return out + [("d", i, defenders[:, i]) for i in range(defenders.shape[1])]


def _offset(j: int, total: int, scale: float) -> float:
    return (j - (total - 1) / 2) * scale / max(total, 1)


def plot_play(
    partition: Partition,
    target: str,
    attackers: np.ndarray,
    defenders: np.ndarray,
    title: str = "",
    ax: Axes | None = None,
) -> Figure:
    """Paths of every robot over the rounds of a play; ``attackers`` is ``(T, m)``, ``defenders`` ``(T, k)``."""
    attackers, defenders = np.atleast_2d(attackers), np.atleast_2d(defenders)
    fig = _figure(partition, width=5.5) if ax is None else ax.get_figure()
    assert isinstance(fig, Figure)
    ax = ax or fig.add_subplot()
    _draw_cells(ax, partition)
    _draw_target(ax, partition, target)
    _labels(ax, partition, corner=True)
    robots = _robots(attackers, defenders)
    for j, (who, i, cells) in enumerate(robots):
        xy = _xy(partition, cells, _offset(j, len(robots), 0.3))
        col = _colour(who, i)
        label = f"{'attacker' if who == 'a' else 'defender'} {i + 1}"
        ax.plot(xy[:, 0], xy[:, 1], "-" if who == "a" else ":", color=col, lw=2, zorder=6, label=label)
        ok = np.nonzero(~np.isnan(xy[:, 0]))[0]
        if ok.size:
            ax.plot(*xy[ok[0]], "o" if who == "a" else "s", color=col, mfc="white", mec=col, ms=9, zorder=7)
            ax.plot(*xy[ok[-1]], "o" if who == "a" else "s", color=col, mec="black", ms=10, zorder=8)
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    return fig


def animate_play(
    partition: Partition,
    target: str,
    attackers: np.ndarray,
    defenders: np.ndarray,
    gif_path: PathLike,
    title: str = "",
    steps: int = 3,
    fps: int = 6,
    dpi: int = 70,
) -> Path:
    """A GIF of the play, ``steps`` frames per round (positions interpolated between cell centres)."""
    attackers, defenders = np.atleast_2d(attackers), np.atleast_2d(defenders)
    robots = _robots(attackers, defenders)
    paths = [_xy(partition, cells, _offset(j, len(robots), 0.3)) for j, (_, _, cells) in enumerate(robots)]
    fig = _figure(partition, width=5.0)
    ax = fig.add_subplot()
    _draw_cells(ax, partition)
    _draw_target(ax, partition, target)
    _labels(ax, partition, corner=True)
    dots = []
    for who, i, _ in robots:
        col = _colour(who, i)
        (dot,) = ax.plot([], [], "o" if who == "a" else "s", color=col, mec="black", ms=11, zorder=8,
                         label=f"{'attacker' if who == 'a' else 'defender'} {i + 1}")
        dots.append(dot)
    clock = ax.set_title("", fontsize=10)
    fig.legend(loc="outside lower center", ncol=min(4, len(robots)), frameon=False, fontsize=8)
    rounds = len(attackers)
    frames = [(r, s) for r in range(max(rounds - 1, 1)) for s in range(steps)] + [(rounds - 1, 0)]

    def draw(frame: tuple[int, int]) -> None:
        r, s = frame
        f = s / steps
        for dot, xy in zip(dots, paths):
            p, q = xy[r], xy[min(r + 1, rounds - 1)]
            pos = p if np.isnan(q).any() else p + f * (q - p)
            dot.set_data([pos[0]], [pos[1]])
        clock.set_text(f"{title}  round {r}")

    draw(frames[-1])
    fig.canvas.draw()
    fig.set_layout_engine("none")

    def write(tmp: str) -> None:
        writer = animation.PillowWriter(fps=fps)
        with writer.saving(fig, tmp, dpi):
            for fr in frames:
                draw(fr)
                writer.grab_frame()
            for _ in range(fps):
                writer.grab_frame()

    return _atomic(gif_path, write)


def _play_arrays(play: Any) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(play.attacker)[:, None], np.asarray(play.defenders)


def save_play_png(team: Any, play: Any, path: PathLike) -> Path:
    """The still picture of a :class:`reachavoid.teams.control.play.JointPlay`."""
    a, d = _play_arrays(play)
    fig = plot_play(team.abstraction.partition, team.scenario.target, a, d,
                    title=f"{team.scenario.name}: {play.outcome}")
    return save(fig, path)


def save_play_gif(team: Any, play: Any, path: PathLike) -> Path:
    """The GIF of a :class:`reachavoid.teams.control.play.JointPlay`."""
    a, d = _play_arrays(play)
    return animate_play(team.abstraction.partition, team.scenario.target, a, d, path, title=team.scenario.name)


def plot_matching(
    defenders: Sequence[str],
    attackers: Sequence[str],
    edges: Sequence[tuple[int, int]],
    pincers: Sequence[tuple[int, int, int]] = (),
    chosen: Sequence[tuple[tuple[int, ...], int]] = (),
    title: str = "",
) -> Figure:
    """The assignment as a bipartite graph: defenders left, attackers right.

    ``edges`` are the 1v1 wins (defender j, attacker i), grey; ``pincers`` the
    2v1 wins (j1, j2, i), dashed; ``chosen`` the units of the assignment, bold.
    """
    fig = _figure(None, width=5.0)
    ax = fig.add_subplot()
    k, m = len(defenders), len(attackers)
    yd = np.linspace(1, 0, max(k, 1)) if k > 1 else np.array([0.5])
    ya = np.linspace(1, 0, max(m, 1)) if m > 1 else np.array([0.5])
    for j, i in edges:
        ax.plot([0, 1], [yd[j], ya[i]], "-", color="#bbbbbb", lw=1, zorder=1)
    for j1, j2, i in pincers:
        for j in (j1, j2):
            ax.plot([0, 1], [yd[j], ya[i]], "--", color="#cccccc", lw=0.8, zorder=1)
    for unit, i in chosen:
        for j in unit:
            ax.plot([0, 1], [yd[j], ya[i]], "-" if len(unit) == 1 else "--", color="black", lw=2.5, zorder=2)
    for j, name in enumerate(defenders):
        ax.plot(0, yd[j], "s", color=_colour("d", j), mec="black", ms=12, zorder=3)
        ax.text(-0.06, yd[j], name, ha="right", va="center", fontsize=8)
    for i, name in enumerate(attackers):
        ax.plot(1, ya[i], "o", color=_colour("a", i), mec="black", ms=12, zorder=3)
        ax.text(1.06, ya[i], name, ha="left", va="center", fontsize=8)
    ax.set_xlim(-0.5, 1.5)
    ax.set_ylim(-0.1, 1.1)
    ax.axis("off")
    ax.set_title(title or "assignment: defenders (left) to attackers (right)", fontsize=10)
    return fig
