"""Shared pieces of every figure: colours, atomic files, figure set-up, cells, labels, legends.

Figures are :class:`matplotlib.figure.Figure` objects on the Agg canvas, made
without :mod:`matplotlib.pyplot`. :func:`save` (and every ``path=`` argument of
the figures) writes atomically: a temporary file in the same directory, then
:func:`os.replace`, so an interrupted run never leaves a half-written image.

Colours are fixed across figures: the attacker is red, the defender blue, the
target gold, obstacles grey and hatched.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon

from reachavoid.grid.model.partition import Partition
from reachavoid.grid.model.scenario import Scenario
from reachavoid.viz._light import (  # noqa: F401  (re-exported: the figures import them from here)
    ATTACKER,
    CELL,
    DEFENDER,
    EDGE,
    LABEL_LIMIT,
    OBSTACLE,
    TARGET,
    TARGET_EDGE,
    PathLike,
    _atomic,
)

# ---------------------------------------------------------------- files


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
