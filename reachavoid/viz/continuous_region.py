"""The certified region of the continuous game drawn in the plane.

Two slices of the 4-D set of certified start pairs: the defender positions that
win against a fixed attacker start, and the attacker positions that the defender
beats from a fixed defender start. Only consumes a
:class:`reachavoid.continuous.result.ContinuousResult`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as MplPolygon

from reachavoid.viz._common import ATTACKER, DEFENDER, OBSTACLE, TARGET, TARGET_EDGE, save

__all__ = ["region_slice", "plot_region_slice", "SAMPLES"]

#: Sample points per axis of a slice.
SAMPLES = 240


def region_slice(res: Any, fixed: tuple[float, float], moving: str, samples: int = SAMPLES) -> tuple:
    """(xs, ys, certified) for ``moving`` in {"defender", "attacker"}; the other player at ``fixed``."""
    xmin, ymin = np.min(res.scenario.domain, axis=0)
    xmax, ymax = np.max(res.scenario.domain, axis=0)
    xs = np.linspace(xmin, xmax, samples)
    ys = np.linspace(ymin, ymax, samples)
    gx, gy = np.meshgrid(xs, ys)
    fx, fy = np.full_like(gx, fixed[0]), np.full_like(gy, fixed[1])
    if moving == "defender":
        win = res.defender_wins(fx, fy, gx, gy)
    else:
        win = res.defender_wins(gx, gy, fx, fy)
    free = res.in_free_space(gx, gy)
    return xs, ys, np.where(free, win.astype(float), np.nan)


def plot_region_slice(res: Any, fixed: tuple[float, float], moving: str,
                      path: str | Path | None = None, samples: int = SAMPLES) -> Figure:
    """Draw one slice: blue where the defender is certified to win, red elsewhere."""
    sc = res.scenario
    xs, ys, val = region_slice(res, fixed, moving, samples)
    fig = Figure(figsize=(6.0, 6.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    cmap = ListedColormap(["#f6c9c9", "#c6dcf2"])
    ax.imshow(val, origin="lower", extent=(xs[0], xs[-1], ys[0], ys[-1]), cmap=cmap, vmin=0, vmax=1,
              interpolation="nearest")
    ax.add_patch(MplPolygon(np.asarray(sc.domain), fill=False, edgecolor="black", lw=1.2))
    for ob in sc.obstacles:
        ax.add_patch(MplPolygon(np.asarray(ob), facecolor=OBSTACLE, edgecolor="black", hatch="//"))
    if sc.target_is_polygon:
        ax.add_patch(MplPolygon(np.asarray(sc.target), facecolor=TARGET, edgecolor=TARGET_EDGE))
    else:
        ax.add_patch(Circle(sc.target, max(sc.target_radius, 0.01 * float(np.ptp(xs))),
                            facecolor=TARGET, edgecolor=TARGET_EDGE))
    colour = ATTACKER if moving == "defender" else DEFENDER
    ax.plot([fixed[0]], [fixed[1]], "o", color=colour, ms=8, mec="black")
    who = "attacker" if moving == "defender" else "defender"
    ax.set_title(f"{sc.name}: {moving} starts that the defender wins from (blue)\n"
                 f"{who} at ({fixed[0]:.2f}, {fixed[1]:.2f}); v_a={sc.attacker_speed:g}, "
                 f"v_d={sc.defender_speed:g}, r={sc.capture_radius:g}", fontsize=9)
    ax.set_aspect("equal")
    if path is not None:
        save(fig, path)
    return fig
