"""Figures of every stage: partition (Fig. 2), matrix games (section 3.1), winning regions,
the synthesized automaton (Fig. 3) and closed-loop trajectories (Fig. 4).

This is the only module of reachavoid that imports :mod:`matplotlib` and
:mod:`graphviz`. It only *consumes* results: nothing here computes a game, a
strategy or a trajectory. Figures are :class:`matplotlib.figure.Figure` objects
on the Agg canvas, made without :mod:`matplotlib.pyplot` (no global figure
registry, no interactive backend, nothing is ever shown); every function
returns its figure (or DOT source) and, given ``path``, also writes it there
atomically (a temporary file in the same directory, then :func:`os.replace`),
so an interrupted run never leaves a half-written image.

Colours are fixed across figures: the attacker is red, the defender blue, the
target gold, obstacles grey and hatched.
"""

from __future__ import annotations

import html
import math
import os
import subprocess
import tempfile
from collections import defaultdict
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol

import graphviz
import networkx as nx
import numpy as np
from matplotlib import animation, colors
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon, Rectangle

from reachavoid.automaton import Automaton
from reachavoid.errors import ReachAvoidError
from reachavoid.games import Game
from reachavoid.partition import Partition
from reachavoid.scenario import Scenario
from reachavoid.synthesis import SynthesisResult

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
#: Automata with more states than this are drawn as a summary (condensed SCCs).
SUMMARY_LIMIT = 60
#: Most nodes of a summary graph; smaller SCCs beyond that are merged into one node.
SUMMARY_NODES = 40

PathLike = str | os.PathLike[str]


class RenderError(ReachAvoidError, RuntimeError):
    """An external renderer (graphviz ``dot``) is missing or failed."""


class TrajectoryLike(Protocol):
    """What the trajectory figures read from :class:`reachavoid.simulate.Trajectory`.

    ``scenario`` is the scenario's name (or the :class:`Scenario`); ``outcome`` a
    string; optional attributes read when present: ``policy``, ``plan_violations``.
    """

    @property
    def scenario(self) -> Any: ...
    @property
    def times(self) -> np.ndarray: ...
    @property
    def attacker_xy(self) -> np.ndarray: ...
    @property
    def defender_xy(self) -> np.ndarray: ...
    @property
    def attacker_cells(self) -> Sequence[str]: ...
    @property
    def defender_cells(self) -> Sequence[str]: ...
    @property
    def outcome(self) -> Any: ...


# ---------------------------------------------------------------- files


def _atomic(path: PathLike, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp)`` for a temporary file next to ``path``, then rename it to ``path``."""
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=dest.parent, prefix=f".{dest.stem}.", suffix=dest.suffix)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, dest)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return dest


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def save(fig: Figure, path: PathLike, dpi: int = 150) -> Path:
    """Write a figure atomically; the format follows the suffix of ``path`` (png, svg, pdf)."""
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    return _atomic(
        path,
        lambda tmp: fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches="tight", pad_inches=0.15),
    )


def _maybe_save(fig: Figure, path: PathLike | None) -> Figure:
    if path is not None:
        save(fig, path)
    return fig


# ---------------------------------------------------------------- figure set-up


def _figure(
    partition: Partition | None = None, ncols: int = 1, width: float = 6.0, extra: float = 0.0
) -> Figure:
    """A constrained-layout figure on the Agg canvas, sized to the domain's aspect.

    ``width`` is per panel; ``extra`` inches are added for a colour bar.
    """
    aspect = 1.0
    if partition is not None:
        span = np.ptp(partition.domain, axis=0)
        aspect = float(span[1] / span[0]) if span[0] > 0 else 1.0
    height = float(np.clip(width * aspect, 3.0, 9.0)) + 0.8
    fig = Figure(figsize=(width * ncols + extra, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _axes(
    ax: Axes | None, partition: Partition | None = None, extra: float = 0.0
) -> tuple[Figure, Axes]:
    if ax is not None:
        fig = ax.get_figure()
        if not isinstance(fig, Figure):  # a SubFigure: draw into it, return its root figure
            fig = ax.get_figure(root=True)
        assert isinstance(fig, Figure)
        return fig, ax
    fig = _figure(partition, extra=extra)
    return fig, fig.add_subplot()


def _cell_scale(partition: Partition) -> np.ndarray:
    """A typical length of each free cell: the square root of its area."""
    out = np.empty(partition.size)
    for k, v in enumerate(partition.vertices):
        x, y = v[:, 0], v[:, 1]
        out[k] = math.sqrt(abs(0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))))
    return out


def _fontsize(n: int) -> float:
    return 11.0 if n <= 16 else 9.0 if n <= 49 else 7.0 if n <= 144 else 5.0


def _draw_cells(
    ax: Axes,
    partition: Partition,
    facecolors: Sequence[Any] | np.ndarray | None = None,
    alpha: float = 1.0,
) -> None:
    """Free cells (optionally coloured), hatched obstacles and the domain outline."""
    faces = CELL if facecolors is None else facecolors
    lw = 0.8 if partition.size <= LABEL_LIMIT else 0.2 if partition.size <= 2500 else 0.0
    ax.add_collection(
        PolyCollection(
            list(partition.vertices), facecolors=faces, edgecolors=EDGE, linewidths=lw, alpha=alpha
        )
    )
    if partition.obstacle_vertices:
        ax.add_collection(
            PolyCollection(
                list(partition.obstacle_vertices),
                facecolors=OBSTACLE,
                edgecolors="#424242",
                hatch="///",
                linewidths=lw,
            )
        )
    dom = np.vstack([partition.domain, partition.domain[:1]])
    ax.plot(dom[:, 0], dom[:, 1], color="black", lw=1.5)
    lo, hi = partition.domain.min(axis=0), partition.domain.max(axis=0)
    pad = 0.03 * float(max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for side in ax.spines.values():
        side.set_visible(False)


def _draw_target(ax: Axes, partition: Partition, target: str, fill: bool = True) -> None:
    t = partition.cell(target)
    ax.add_patch(
        _polygon(
            partition.vertices[t],
            facecolor=TARGET if fill else "none",
            edgecolor=TARGET_EDGE,
            lw=3.0 if partition.size <= LABEL_LIMIT else 1.5,
            zorder=3,
        )
    )


def _polygon(verts: np.ndarray, **kw: Any) -> Polygon:
    return Polygon(verts, closed=True, **kw)


def _corner_points(partition: Partition, pull: float = 0.62) -> np.ndarray:
    """A point inside each cell towards its top-left vertex (off the paths through the centres)."""
    out = np.empty((partition.size, 2))
    for k, v in enumerate(partition.vertices):
        c = partition.centres[k]
        corner = v[np.argmax(v[:, 1] - v[:, 0])]
        out[k] = c + pull * (corner - c)
    return out


def _labels(
    ax: Axes,
    partition: Partition,
    text: Sequence[str] | None = None,
    dy: float = 0.0,
    corner: bool = False,
) -> None:
    """Cell names (or ``text``) at the centres (shifted by ``dy`` cell sizes) or towards the
    top-left corners; nothing on large partitions."""
    n = partition.size
    if n > LABEL_LIMIT:
        return
    if corner:
        points = _corner_points(partition)
    else:
        points = partition.centres + np.stack([np.zeros(n), dy * _cell_scale(partition)], axis=1)
    fs = _fontsize(n)
    for name, v in zip(partition.obstacles, partition.obstacle_vertices):
        x, y = v.mean(axis=0)
        ax.text(
            x,
            y,
            name,
            ha="center",
            va="center",
            fontsize=fs * 0.85,
            color="white",
            zorder=5,
            bbox={"boxstyle": "round,pad=0.15", "facecolor": "#616161", "edgecolor": "none"},
        )
    for k, (x, y) in enumerate(points):
        ax.text(
            x,
            y,
            partition.names[k] if text is None else text[k],
            ha="center",
            va="center",
            fontsize=fs * (0.85 if corner else 1.0),
            color="#333333" if corner else "black",
            zorder=5,
        )


def _toward(
    partition: Partition, idx: Sequence[int], key: Callable[[np.ndarray], np.ndarray], pull: float
) -> np.ndarray:
    """Points inside cells ``idx``: from the centre towards the vertex maximising ``key``."""
    out = np.empty((len(idx), 2))
    for j, k in enumerate(idx):
        v, c = partition.vertices[k], partition.centres[k]
        out[j] = c + pull * (v[np.argmax(key(v))] - c)
    return out


def _starts(ax: Axes, partition: Partition, scenario: Scenario) -> list[Any]:
    """Markers on the initial cells of both players; returns the legend handles.

    The attacker's marker sits towards the bottom-left vertex of its cells, the
    defender's towards the bottom-right one (both inside, as cells are convex);
    on large partitions both sit at the centre.
    """
    small = partition.size <= LABEL_LIMIT
    ms = 11.0 if partition.size <= 49 else 7.0 if small else 6.0
    handles = []
    for who, names, marker, colour, key in (
        ("attacker", scenario.attacker, "^", ATTACKER, lambda v: -v[:, 0] - v[:, 1]),
        ("defender", scenario.defender, "s", DEFENDER, lambda v: v[:, 0] - v[:, 1]),
    ):
        idx = [partition.cell(n) for n in names]
        xy = _toward(partition, idx, key, 0.5) if small else partition.centres[idx]
        ax.plot(
            xy[:, 0], xy[:, 1], ls="none", marker=marker, ms=ms, color=colour, mec="black", zorder=6
        )
        label = (
            f"{who} start: {', '.join(names)}"
            if len(names) <= 4
            else f"{who} start ({len(names)} cells)"
        )
        handles.append(
            Line2D([], [], ls="none", marker=marker, ms=9, color=colour, mec="black", label=label)
        )
    return handles


def _legend_patches(partition: Partition, target: str | None) -> list[Any]:
    out: list[Any] = []
    if target is not None:
        out.append(Patch(facecolor=TARGET, edgecolor=TARGET_EDGE, lw=2, label=f"target {target}"))
    if partition.obstacles:
        out.append(Patch(facecolor=OBSTACLE, edgecolor="#424242", hatch="///", label="obstacle"))
    return out


def _legend(ax: Axes, handles: list[Any], ncol: int | None = None, own: bool = True) -> None:
    """The legend below the drawing: a figure legend on our own figures, else on the axes."""
    if not handles:
        return
    kw: dict[str, Any] = {
        "handles": handles,
        "ncol": ncol or min(len(handles), 2),
        "fontsize": 9,
        "frameon": False,
    }
    if own:
        fig = ax.get_figure(root=True)
        assert isinstance(fig, Figure)
        fig.legend(loc="outside lower center", **kw)
    else:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.01), **kw)


def _semantics(sc: Scenario) -> str:
    return (
        f"objective={sc.objective}, defender_moves={sc.defender_moves}, "
        f"stay={sc.stay}, capture={sc.capture}"
    )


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
        From :func:`reachavoid.partition.build_partition`.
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
        "attacker_defender", ["#ef8a62", "#f7f7f7", "#67a9cf"]
    )
    handles: list[Any] = []
    if fixed is None:
        _draw_cells(ax, part, facecolors=cmap(values))
        counts = win.sum(axis=1)
        _labels(ax, part, [f"{n}\n{c}/{part.size}" for n, c in zip(part.names, counts)])
        sm = _scalar_mappable(cmap, 0.0, 1.0)
        cbar = fig.colorbar(sm, ax=ax, shrink=0.8, pad=0.02)
        cbar.set_label("fraction of defender cells that win")
    else:
        _draw_cells(ax, part, facecolors=[cmap(1.0) if v else cmap(0.0) for v in values])
        _labels(ax, part, dy=0.12)
        handles += [
            Patch(facecolor=cmap(1.0), edgecolor=EDGE, label="defender wins"),
            Patch(facecolor=cmap(0.0), edgecolor=EDGE, label="attacker wins"),
        ]
        assert cell is not None
        marker, colour = ("s", DEFENDER) if fixed == "defender" else ("^", ATTACKER)
        ((x, y),) = _toward(part, [cell], lambda v: -v[:, 1], 0.5)  # towards the bottom
        ax.plot(x, y, marker=marker, ms=12, color=colour, mec="black", ls="none", zorder=6)
        handles.append(
            Line2D(
                [],
                [],
                ls="none",
                marker=marker,
                ms=9,
                color=colour,
                mec="black",
                label=f"{fixed} in {part.names[cell]}",
            )
        )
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
        "attacker_defender", ["#ef8a62", "#f7f7f7", "#67a9cf"]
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
        ax.add_patch(Rectangle((nc, i), 1, 1, facecolor="#eeeeee", edgecolor="#808080", lw=1))
        ax.text(
            nc + 0.5,
            i + 0.5,
            _num(rmin[i]),
            ha="center",
            va="center",
            fontsize=11,
            fontweight="bold" if best else "normal",
        )
        if best:
            ax.add_patch(
                Rectangle((0, i), nc + 1, 1, facecolor="none", edgecolor=DEFENDER, lw=3, zorder=4)
            )
    for j in range(nc):
        low = nr > 0 and cmax[j] == game.minimax
        ax.add_patch(Rectangle((j, nr), 1, 1, facecolor="#eeeeee", edgecolor="#808080", lw=1))
        ax.text(
            j + 0.5,
            nr + 0.5,
            _num(cmax[j]),
            ha="center",
            va="center",
            fontsize=11,
            fontweight="bold" if low else "normal",
        )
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
        [("★ " if r in secure else "") + move(game.defender, r) for r in game.rows] + ["col max"],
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
    return _maybe_save(fig, path)


# ---------------------------------------------------------------- automaton (Fig. 3)


def _digraph(title: str | None, note: str, rankdir: str = "LR") -> graphviz.Digraph:
    """A digraph with the house style; the label is ``title`` over a smaller ``note``."""
    g = graphviz.Digraph("automaton")
    g.attr(rankdir=rankdir, fontname="Helvetica", fontsize="14", labelloc="t", nodesep="0.3")
    lines = [html.escape(x) for x in (title or "").splitlines()]
    small = "<BR/>".join(html.escape(x) for x in note.splitlines())
    g.attr(label=f"<{'<BR/>'.join(lines + [''])}<FONT POINT-SIZE='10'>{small}</FONT>>")
    g.attr(
        "node",
        fontname="Helvetica",
        fontsize="12",
        shape="circle",
        style="filled",
        fillcolor="#e8f0fb",
        color=DEFENDER,
        width="0.6",
        fixedsize="false",
    )
    g.attr(
        "edge",
        fontname="Helvetica",
        fontsize="9",
        color="#555555",
        fontcolor=ATTACKER,
        arrowsize="0.6",
    )
    g.node("__start", label="", shape="point", width="0.12", color="black", fillcolor="black")
    return g


def automaton_dot(
    automaton: Automaton, title: str | None = None, limit: int = SUMMARY_LIMIT
) -> str:
    """Graphviz DOT source of the defender's automaton, drawn like the paper's Fig. 3.

    Each state r is labelled with its output h(r), the defender's cell (and
    ``r<k>`` below); each edge with the input, the attacker's new cell (parallel
    edges are merged, their labels joined). The initial states are entered
    from a black dot; captured states are double circles.

    Automata with more than ``limit`` states are summarised: the strongly
    connected components (networkx) are condensed into one node each, labelled
    with their size; edges give the number of transitions between components.
    """
    if automaton.size > limit:
        return _summary_dot(automaton, title)
    g = _digraph(
        title,
        f"{automaton.size} states. Node: the defender's cell h(r) (state r below it); "
        "edge: the attacker's new cell (input);\ndouble circle: captured (absorbing); "
        "black dot: initial",
    )
    for k, (a, d, captured) in enumerate(automaton.states):
        label = f"<<B>{d}</B><BR/><FONT POINT-SIZE='8'>r{k}</FONT>>"
        extra = (
            {"shape": "doublecircle", "fillcolor": "#d9f0d3", "color": "#1b7837"}
            if captured
            else {}
        )
        g.node(
            f"s{k}",
            label=label,
            tooltip=f"attacker {a}, defender {d}, captured={captured}",
            **extra,
        )
    for k in automaton.initial:
        g.edge("__start", f"s{k}", color="black")
    merged: dict[tuple[int, int], list[str]] = defaultdict(list)
    for src, cell, dst in automaton.edges:
        merged[(src, dst)].append(cell)
    for (src, dst), cells in merged.items():
        g.edge(f"s{src}", f"s{dst}", label=_join(cells))
    return g.source


def _join(cells: list[str], most: int = 4) -> str:
    cells = sorted(set(cells))
    shown = ", ".join(cells[:most])
    return shown + (f", +{len(cells) - most}" if len(cells) > most else "")


def _summary_groups(automaton: Automaton) -> tuple[dict[int, str], dict[str, list[int]], list[int]]:
    """Group states for the summary: cyclic SCCs, captured states, transient states by step.

    Returns the group of every state, the members of every group, and the BFS
    depth (steps from an initial state) of every state.
    """
    graph = nx.DiGraph()
    graph.add_nodes_from(range(automaton.size))
    graph.add_edges_from((s, t) for s, _, t in automaton.edges)
    depth = [0] * automaton.size
    seen = dict(nx.multi_source_dijkstra_path_length(graph, set(automaton.initial)))
    for k, v in seen.items():
        depth[k] = int(v)
    cond = nx.condensation(graph)
    cyclic = []
    group: dict[int, str] = {}
    for c in cond.nodes:
        members = sorted(cond.nodes[c]["members"])
        if all(automaton.states[k][2] for k in members):
            for k in members:
                group[k] = "captured"
        elif len(members) == 1 and not graph.has_edge(members[0], members[0]):
            group[members[0]] = f"step{depth[members[0]]}"
        else:
            cyclic.append(members)
    cyclic.sort(key=lambda m: (-len(m), m[0]))
    for rank, members in enumerate(cyclic):
        name = f"scc{rank}" if rank < SUMMARY_NODES else "cycles"
        for k in members:
            group[k] = name
    groups: dict[str, list[int]] = defaultdict(list)
    for k in range(automaton.size):
        groups[group[k]].append(k)
    return group, dict(groups), depth


def _summary_dot(automaton: Automaton, title: str | None) -> str:
    """A large automaton summarised: its strongly connected components condensed.

    Components with a cycle are one node each (labelled with their size and the
    defender's cells); the captured states, all absorbing, are one node; the
    remaining (transient, one-state) components are grouped by the number of
    steps from the initial states. Edges give the number of transitions.
    """
    group, groups, depth = _summary_groups(automaton)
    n_scc = sum(1 for g in groups if g.startswith("scc"))
    g = _digraph(
        title,
        f"summary of {automaton.size} states and {len(automaton.edges)} transitions: "
        f"strongly connected components condensed ({n_scc} with cycles);\n"
        "edge labels: number of transitions",
        rankdir="TB",
    )
    g.attr("node", shape="box", style="rounded,filled")
    init = {group[k] for k in automaton.initial}

    def order(name: str) -> tuple[int, int]:
        members = groups[name]
        return (min(depth[k] for k in members), min(members))

    for name in sorted(groups, key=order):
        members = groups[name]
        cells = _join(sorted({automaton.states[k][1] for k in members}), 6)
        n = len(members)
        plural = "s" * (n > 1)
        extra: dict[str, str] = {}
        if name == "captured":
            label = f"captured: {n} absorbing state{plural}\ndefender in {cells}"
            extra = {"peripheries": "2", "fillcolor": "#d9f0d3", "color": "#1b7837"}
        elif name.startswith("step"):
            label = f"{n} transient state{plural}, step {name[4:]}\ndefender in {cells}"
            extra = {"fillcolor": "#f4f4f4", "color": "#777777"}
        elif name == "cycles":
            label = f"{n} states in smaller cyclic components\ndefender in {cells}"
        else:
            label = f"SCC of {n} state{plural} (cycles)\ndefender in {cells}"
        if name in init:
            label = "initial\n" + label
        g.node(name, label=label, **extra)
    for name in sorted(init):
        g.edge("__start", name, color="black")
    weight: dict[tuple[str, str], int] = defaultdict(int)
    for s, _, t in automaton.edges:
        if group[s] != group[t]:
            weight[(group[s], group[t])] += 1
    for (src, dst), w in weight.items():
        g.edge(src, dst, label=str(w), fontcolor="#555555")
    return g.source


def render_dot(dot_source: str, png_path: PathLike, fmt: str | None = None) -> Path:
    """Render DOT source with the graphviz ``dot`` binary, atomically; returns the path.

    The output format follows the suffix of ``png_path`` (png, svg, pdf) unless ``fmt`` is given.
    """
    out_fmt = fmt or Path(png_path).suffix.lstrip(".").lower() or "png"

    def write(tmp: str) -> None:
        try:
            proc = subprocess.run(
                ["dot", f"-T{out_fmt}", "-o", tmp],
                input=dot_source.encode(),
                capture_output=True,
                timeout=120,
                check=False,
            )
        except FileNotFoundError:
            raise RenderError(
                "the graphviz `dot` binary is not on PATH (Debian: apt-get install graphviz)"
            ) from None
        if proc.returncode != 0:
            msg = proc.stderr.decode(errors="replace").strip().splitlines()
            raise RenderError(
                f"dot -T{out_fmt} failed: {msg[0] if msg else f'exit {proc.returncode}'}"
            )

    return _atomic(png_path, write)


# ---------------------------------------------------------------- trajectories (Fig. 4)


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


def _outcome_text(traj: Any) -> str:
    out = getattr(traj, "outcome", None)
    text = str(getattr(out, "value", out))
    violations = getattr(traj, "plan_violations", None)
    n = len(violations) if isinstance(violations, (list, tuple)) else violations
    if n:
        text += f" ({n} plan violation{'s' * (n != 1)})"
    return text


def _arrows(ax: Axes, xy: np.ndarray, colour: str, count: int = 6) -> None:
    """A few arrow heads along a polyline, pointing in the direction of travel."""
    if len(xy) < 2:
        return
    seg = np.diff(xy, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(length)])
    total = float(cum[-1])
    if total <= 0:
        return
    for s in np.linspace(0, total, count + 2)[1:-1]:
        k = int(np.searchsorted(cum, s, side="right") - 1)
        k = min(max(k, 0), len(seg) - 1)
        if length[k] <= 0:
            continue
        p = xy[k] + seg[k] * (s - cum[k]) / length[k]
        q = p + seg[k] / length[k] * 1e-3 * max(total, 1.0)
        ax.annotate(
            "",
            xy=q,
            xytext=p,
            arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 0, "mutation_scale": 16},
            zorder=7,
        )


def _traj_scenario(traj: Any, scenario: Scenario | None) -> tuple[Scenario | None, str]:
    """The scenario to draw (target) and the name for the title."""
    if scenario is None and isinstance(getattr(traj, "scenario", None), Scenario):
        scenario = traj.scenario
    raw = getattr(traj, "scenario", None)
    name = scenario.name if scenario is not None else (str(raw) if raw else "trajectory")
    return scenario, name


def plot_trajectory(
    traj: TrajectoryLike,
    partition: Partition,
    scenario: Scenario | None = None,
    ax: Axes | None = None,
    path: PathLike | None = None,
) -> Figure:
    """Both robots' continuous trajectories over the cells, as in the paper's Fig. 4.

    The attacker is a solid red line, the defender a dotted blue one, with arrow
    heads along the paths, circles at the starts and crosses at the ends. The
    legend spells out the discrete paths; the title gives the outcome.
    """
    sc, name = _traj_scenario(traj, scenario)
    own = ax is None
    fig, ax = _axes(ax, partition)
    _draw_cells(ax, partition)
    handles: list[Any] = []
    if sc is not None:
        _draw_target(ax, partition, sc.target)
        handles += _legend_patches(partition, sc.target)
    _labels(ax, partition, corner=True)
    for who, xy, cells, colour, style in (
        ("attacker", np.asarray(traj.attacker_xy, float), traj.attacker_cells, ATTACKER, "-"),
        ("defender", np.asarray(traj.defender_xy, float), traj.defender_cells, DEFENDER, ":"),
    ):
        if len(xy) == 0:
            continue
        ax.plot(xy[:, 0], xy[:, 1], ls=style, color=colour, lw=2.2, zorder=6)
        _arrows(ax, xy, colour)
        ax.plot(*xy[0], marker="o", ms=9, color=colour, mec="black", zorder=8)
        ax.plot(*xy[-1], marker="X", ms=11, color=colour, mec="black", zorder=8)
        handles.append(
            Line2D([], [], ls=style, lw=2.2, color=colour, label=f"{who}: {_path_text(cells)}")
        )
    handles += [
        Line2D([], [], ls="none", marker="o", ms=8, color="#777777", mec="black", label="start"),
        Line2D([], [], ls="none", marker="X", ms=9, color="#777777", mec="black", label="end"),
    ]
    policy = getattr(traj, "policy", None)
    times = np.asarray(getattr(traj, "times", []), float)
    span = f", t = {times[-1]:.1f} s" if times.size else ""
    ax.set_title(
        f"{name}: {_outcome_text(traj)}\n"
        f"{'attacker policy ' + str(policy) + span if policy is not None else span.lstrip(', ')}",
        fontsize=11,
    )
    _legend(ax, handles, ncol=2, own=own)
    return _maybe_save(fig, path)


def animate_trajectory(
    traj: TrajectoryLike,
    partition: Partition,
    gif_path: PathLike,
    scenario: Scenario | None = None,
    fps: int = 20,
    max_frames: int = 80,
    dpi: int = 80,
) -> Path:
    """An animated GIF of both robots (matplotlib.animation's PillowWriter), written atomically.

    At most ``max_frames`` frames are drawn (samples are skipped evenly; the last
    one is always shown). Returns the path of the GIF.
    """
    a_xy = np.asarray(traj.attacker_xy, float)
    d_xy = np.asarray(traj.defender_xy, float)
    n = max(len(a_xy), len(d_xy))
    if n == 0:
        raise ValueError("the trajectory has no samples")
    times = np.asarray(getattr(traj, "times", np.arange(n)), float)
    frames = np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))
    sc, name = _traj_scenario(traj, scenario)
    fig = _figure(partition, width=5.0)
    ax = fig.add_subplot()
    _draw_cells(ax, partition)
    if sc is not None:
        _draw_target(ax, partition, sc.target)
    _labels(ax, partition, corner=True)
    (a_line,) = ax.plot([], [], "-", color=ATTACKER, lw=2, zorder=6, label="attacker")
    (d_line,) = ax.plot([], [], ":", color=DEFENDER, lw=2, zorder=6, label="defender")
    (a_dot,) = ax.plot([], [], "o", color=ATTACKER, mec="black", ms=11, zorder=8)
    (d_dot,) = ax.plot([], [], "s", color=DEFENDER, mec="black", ms=10, zorder=8)
    clock = ax.set_title("", fontsize=11)
    fig.legend(loc="outside lower center", ncol=2, frameon=False)

    def draw(k: int) -> None:
        for line, dot, xy in ((a_line, a_dot, a_xy), (d_line, d_dot, d_xy)):
            j = min(k, len(xy) - 1)
            if j < 0:
                continue
            line.set_data(xy[: j + 1, 0], xy[: j + 1, 1])
            dot.set_data([xy[j, 0]], [xy[j, 1]])
        t = times[min(k, len(times) - 1)] if times.size else k
        last = k == frames[-1]
        clock.set_text(f"{name}: t = {t:.1f} s" + (f"  ({_outcome_text(traj)})" if last else ""))

    draw(int(frames[-1]))  # lay out once with the longest title, then freeze the layout
    fig.canvas.draw()
    fig.set_layout_engine("none")

    def write(tmp: str) -> None:
        writer = animation.PillowWriter(fps=fps)
        with writer.saving(fig, tmp, dpi):
            for k in frames:
                draw(int(k))
                writer.grab_frame()
            for _ in range(max(1, fps // 2)):  # hold the last frame for half a second
                writer.grab_frame()

    return _atomic(gif_path, write)
