"""The certified regions of the continuous game drawn in the plane.

Two slices of the 4-D set of start pairs: the defender positions against a fixed
attacker start, and the attacker positions against a fixed defender start, each
coloured by the three-valued verdict (``ContinuousResult.winner``): certified
defender (blue), certified attacker (red), no claim (grey), in the colours and with the
legend of every region picture (:data:`reachavoid.viz._light.CLASS_COLOURS`). A result without
``winner`` has only the first and the last. Only consumes a
:class:`reachavoid.continuous.solve.result.ContinuousResult`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from reachavoid.viz._light import (
    ATTACKER,
    CLASS_COLOURS,
    CLASS_LABELS,
    DEFENDER,
    OBSTACLE,
    TARGET,
    TARGET_EDGE,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["region_slice", "plot_region_slice", "SAMPLES", "CLASS_COLOURS", "CLASS_LABELS"]

#: Sample points per axis of a slice.
SAMPLES = 240



def region_slice(res: Any, fixed: tuple[float, float], moving: str, samples: int = SAMPLES) -> tuple:
    """(xs, ys, code) for ``moving`` in {"defender", "attacker"}; the other player at ``fixed``.

    ``code``: the verdict code (0 no claim, 1 certified defender, 2 certified
    attacker; only 0 and 1 without ``res.winner``), NaN outside the free space.
    """
    xmin, ymin = np.min(res.scenario.domain, axis=0)
    xmax, ymax = np.max(res.scenario.domain, axis=0)
    xs = np.linspace(xmin, xmax, samples)
    ys = np.linspace(ymin, ymax, samples)
    gx, gy = np.meshgrid(xs, ys)
    fx, fy = np.full_like(gx, fixed[0]), np.full_like(gy, fixed[1])
    args = (fx, fy, gx, gy) if moving == "defender" else (gx, gy, fx, fy)
    if hasattr(res, "winner"):
        code = res.winner(*args).code.astype(float)
    else:
        code = res.defender_wins(*args).astype(float)
    free = res.in_free_space(gx, gy)
    return xs, ys, np.where(free, code, np.nan)


def plot_region_slice(res: Any, fixed: tuple[float, float], moving: str,
                      path: str | Path | None = None, samples: int = SAMPLES,
                      values: tuple | None = None, title: str | None = None,
                      others: tuple = ()) -> Figure:
    """Draw one slice in the three colours of :data:`CLASS_COLOURS`, with a legend.

    ``values``: the slice of :func:`region_slice` if already computed; ``title``
    replaces the first title line; ``others``: further robots held fixed, drawn as
    defender markers (a team's other defenders). (matplotlib is imported here:
    :func:`region_slice` alone, for the counts of ``--no-figures``, needs none.)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Patch
    from matplotlib.patches import Polygon as MplPolygon

    from reachavoid.viz._common import save

    sc = res.scenario
    xs, ys, val = values if values is not None else region_slice(res, fixed, moving, samples)
    fig = Figure(figsize=(6.0, 6.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.imshow(val, origin="lower", extent=(xs[0], xs[-1], ys[0], ys[-1]),
              cmap=ListedColormap(list(CLASS_COLOURS)), vmin=0, vmax=2, interpolation="nearest")
    shown = (1, 2, 0) if hasattr(res, "winner") else (1, 0)
    ax.legend(handles=[Patch(facecolor=CLASS_COLOURS[k], edgecolor="grey", label=CLASS_LABELS[k]) for k in shown],
              loc="upper left", fontsize=7, framealpha=0.9)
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
    for pt in others:
        ax.plot([pt[0]], [pt[1]], "s", color=DEFENDER, ms=8, mec="black")
    who = "attacker" if moving == "defender" else "defender"
    speeds = "v_d=" + "/".join(f"{v:g}" for v in getattr(sc, "speeds", (sc.defender_speed,)))
    ax.set_title((title or f"{sc.name}: {moving} starts by verdict") + "\n"
                 + (f"{who} at ({fixed[0]:.2f}, {fixed[1]:.2f}); " if title is None else "")
                 + f"v_a={sc.attacker_speed:g}, {speeds}, r={sc.capture_radius:g}", fontsize=9)
    ax.set_aspect("equal")
    if path is not None:
        save(fig, path)
    return fig
