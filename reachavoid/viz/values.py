"""Value pictures: the guaranteed times, drawn over the region pictures' three verdicts.

- :func:`grid_values_png` (Pillow, as ``winning_region.png``): the attacker held at its
  first initial cell; each defender cell in the colour of its verdict and labelled with
  the winner's rounds (``3``: the defender captures within 3 rounds; ``A2``: the
  attacker is on the target within 2; ``∞``: holds forever).
- :func:`plot_value_slices` (matplotlib, as the continuous region pictures): the two
  slices of synth's region pictures, coloured by the guaranteed time (defender wins in
  blues, attacker wins in reds, "holds forever" in the certified defender's colour, no
  claim in grey).

Only reads values computed elsewhere (:mod:`reachavoid.grid.solve.values`,
:mod:`reachavoid.continuous.solve.values`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from reachavoid.viz._light import ATTACKER, CLASS_COLOURS, DEFENDER, PathLike, _atomic

__all__ = ["grid_values_png", "plot_value_slices"]


def _grid_label(who: str, t: float) -> str:
    text = "∞" if math.isinf(t) else str(int(t))
    return text if who == "defender" else f"A{text}"


def grid_values_png(result: Any, values: Any, path: PathLike) -> Path:
    """values.png of the grid game (module docstring). Returns the path."""
    from reachavoid.viz.raster import (
        _SS,
        _arena,
        _finish,
        _labels,
        _legend,
        _Map,
        _rgb,
        _target,
        _text,
        class_legend,
    )

    part = result.spec.abstraction.partition
    sc = result.scenario
    a = result.spec.abstraction.initial("attacker")[0]
    cells = [values.at(a, d) for d in range(part.size)]
    faces = [_rgb(CLASS_COLOURS[1] if who == "defender" else CLASS_COLOURS[2]) for who, _ in cells]
    s = _SS
    m = _Map(part, 40 * s, 130 * s, 840 * s, 1100 * s)
    img = Image.new("RGB", (int(m.left + m.width + 220 * s), int(m.top + m.height + 110 * s)), "white")
    _arena(img, m, part, faces)
    _labels(img, m, part, [f"{n}\n{_grid_label(w, t)}" for n, (w, t) in zip(part.names, cells)], corner=False)
    _target(img, m, part, sc.target, fill=False)
    d = ImageDraw.Draw(img)
    low = part.vertices[a][np.argmin(part.vertices[a][:, 1])]  # halfway to the lowest vertex: in the
    ac = m.xy(part.centres[a] + 0.55 * (low - part.centres[a]))[0]  # (convex) cell, below the label
    r = 11 * s
    d.polygon([(ac[0], ac[1] - r), (ac[0] - r, ac[1] + r * 0.8), (ac[0] + r, ac[1] + r * 0.8)],
              fill=_rgb(ATTACKER), outline=(0, 0, 0))
    title = (f"{sc.name}: guaranteed rounds, attacker in {part.names[a]} (triangle), defender in each cell\n"
             "n: the defender captures within n rounds; An: the attacker is on the target within n; "
             "∞: holds forever\n"
             f"objective={sc.objective}, defender_moves={sc.defender_moves}, stay={sc.stay}, capture={sc.capture}")
    _text(d, (img.width / 2, 60 * s), title, 17)
    _legend(img, m.top + m.height + 60 * s, class_legend(" (none: every grid pair is decided)"))
    out = _finish(img)
    return _atomic(path, lambda tmp: out.save(tmp, format="PNG", compress_level=3))


def _time_image(time: np.ndarray, code: np.ndarray, top: float) -> np.ndarray:
    """RGB image of one slice: time in blues (defender) / reds (attacker), inf in the defender's
    class colour, no claim in grey, outside the free space white."""
    from matplotlib import colormaps, colors

    rgb = np.ones(time.shape + (3,))
    norm = np.clip(np.nan_to_num(time, nan=0.0, posinf=0.0) / max(top, 1e-12), 0.0, 1.0)
    blues, reds = colormaps["Blues_r"], colormaps["Reds_r"]
    for c, cmap in ((1, blues), (2, reds)):
        sel = (code == c) & np.isfinite(time)
        rgb[sel] = cmap(0.15 + 0.7 * norm[sel])[:, :3]
    rgb[(code == 1) & np.isinf(time)] = colors.to_rgb(CLASS_COLOURS[1])
    rgb[code == 0] = colors.to_rgb(CLASS_COLOURS[0])
    return rgb


def plot_value_slices(res: Any, slices: list[dict[str, Any]], path: PathLike | None = None) -> Any:
    """One panel per slice (``xs``, ``ys``, ``code``, ``time``, ``fixed``, ``moving``): the
    guaranteed time at each start of the moving robot (module docstring)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    from reachavoid.viz._common import save
    from reachavoid.viz._light import CLASS_LABELS

    finite = [s["time"][np.isfinite(s["time"])] for s in slices]
    top = max([float(f.max()) for f in finite if f.size] + [1e-9])
    fig = Figure(figsize=(6.0 * len(slices), 6.4))
    FigureCanvasAgg(fig)
    for k, sl in enumerate(slices):
        ax = fig.add_subplot(1, len(slices), k + 1)
        code = np.nan_to_num(sl["code"], nan=-1).astype(int)
        ax.imshow(_time_image(sl["time"], code, top), origin="lower", interpolation="nearest",
                  extent=(sl["xs"][0], sl["xs"][-1], sl["ys"][0], sl["ys"][-1]))
        colour = ATTACKER if sl["moving"] == "defender" else DEFENDER
        ax.plot([sl["fixed"][0]], [sl["fixed"][1]], "o", color=colour, ms=8, mec="black")
        who = "attacker" if sl["moving"] == "defender" else "defender"
        ax.set_title(f"{res.scenario.name}: {sl['moving']} starts, {who} at "
                     f"({sl['fixed'][0]:.2f}, {sl['fixed'][1]:.2f})", fontsize=9)
        ax.set_aspect("equal")
    handles = [Patch(facecolor=CLASS_COLOURS[1], edgecolor="grey", label=CLASS_LABELS[1] + ": holds forever"),
               Patch(facecolor="#2171b5", edgecolor="grey", label=CLASS_LABELS[1] + ": captures by t (dark: soon)"),
               Patch(facecolor="#cb181d", edgecolor="grey", label=CLASS_LABELS[2] + ": arrives by t (dark: soon)"),
               Patch(facecolor=CLASS_COLOURS[0], edgecolor="grey", label=CLASS_LABELS[0])]
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle(f"guaranteed time (colour scale 0 to {top:.3g} s; white: outside the free space)", fontsize=10)
    if path is not None:
        save(fig, path)
    return fig
