"""Figures of a parameter sweep: two swept fields against the verdict and the winning share.

Each panel is a heatmap over the values of field ``x`` (columns) and field
``y`` (rows), in the order the sweep lists them. A cell aggregates the
finished cases with those two values, over every other swept field: the
left panel is the share of those cases the defender wins (realizable), the
right one the mean share of (attacker, defender) cell pairs from which the
defender wins. Each cell is labelled with its value and the number of cases;
failed cases are left out and counted in the title. ``reachavoid sweep`` writes
the same panels with Pillow (:func:`reachavoid.viz.sweep_raster.sweep_png`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from reachavoid.viz._common import ATTACKER, DEFENDER, PathLike, _maybe_save
from reachavoid.viz.sweep_raster import PANELS, grid, levels

__all__ = ["plot_sweep", "PANELS"]

def plot_sweep(rows: Sequence[dict[str, Any]], x: str, y: str | None = None,
               title: str = "", path: PathLike | None = None) -> Figure:
    """Heatmaps of the verdict and the winning share over swept fields ``x`` and ``y``.

    Parameters
    ----------
    rows
        The sweep's table rows (``status``, the swept fields, ``realizable``, ``winning_share``).
    x, y
        Swept fields on the horizontal and vertical axes; ``y=None`` gives one row.
    path
        If given, the figure is also written there (atomically).
    """
    from matplotlib.colors import LinearSegmentedColormap

    xs, ys = levels(rows, x), levels(rows, y)
    cmap = LinearSegmentedColormap.from_list("who", [ATTACKER, "#f7f7f7", DEFENDER]).with_extremes(
        bad="#cccccc")
    width = max(4.0, 0.9 * len(xs) + 2.0)
    fig = Figure(figsize=(2 * width + 1.0, max(2.5, 0.6 * len(ys) + 1.8)), layout="constrained")
    FigureCanvasAgg(fig)
    failed = sum(r.get("status") != "ok" for r in rows)
    for k, (column, label) in enumerate(PANELS):
        ax = fig.add_subplot(1, 2, k + 1)
        mean, count = grid(rows, x, y, column, xs, ys)
        im = ax.imshow(np.ma.masked_invalid(mean), cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto",
                       origin="lower")
        for (i, j), v in np.ndenumerate(mean):
            text = "-" if count[i, j] == 0 else f"{v:.2f}\n({count[i, j]})"
            ax.text(j, i, text, ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(xs)), xs)
        ax.set_yticks(range(len(ys)), ys)
        ax.set_xlabel(x)
        ax.set_ylabel(y or "")
        ax.set_title(label, fontsize=10)
        fig.colorbar(im, ax=ax, shrink=0.8)
    note = f"{len(rows) - failed} cases" + (f", {failed} failed (left out)" if failed else "")
    fig.suptitle(f"{title}: {note}" if title else note)
    return _maybe_save(fig, path)
