"""simulate's still picture of a closed loop (Fig. 4), drawn with Pillow directly.

What :func:`reachavoid.viz.plot_trajectory` shows, in the same colours: the
cells with their names, obstacles and the gold target; the attacker's path as a
solid red line and the defender's as a dotted blue one, with arrow heads along
them, circles at the starts and crosses at the ends; the title gives the
outcome, the policy and the duration; the legend spells out both discrete
paths. Without matplotlib (0.5 s to import, and as long to lay out the labels
of a 12x12 arena).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from reachavoid.grid.model.partition import Partition
from reachavoid.grid.model.scenario import Scenario
from reachavoid.viz._light import (
    ATTACKER,
    CELL,
    DEFENDER,
    OBSTACLE,
    TARGET,
    TARGET_EDGE,
    PathLike,
    _atomic,
    _outcome_text,
    _path_text,
    _traj_scenario,
)
from reachavoid.viz.raster import (
    _SS,
    _arclength,
    _arena,
    _dotted,
    _finish,
    _font,
    _labels,
    _Map,
    _px,
    _rgb,
    _target,
    _text,
)

__all__ = ["trajectory_png"]

_DPI = 150


def _cross(d: ImageDraw.ImageDraw, x: float, y: float, r: float, colour: Any) -> None:
    """The "end" marker: a thick cross outlined in black."""
    for fill, w in (((0, 0, 0), 0.9 * r), (colour, 0.55 * r)):
        d.line([(x - r, y - r), (x + r, y + r)], fill=fill, width=round(w))
        d.line([(x - r, y + r), (x + r, y - r)], fill=fill, width=round(w))


def _arrows(d: ImageDraw.ImageDraw, pts: list[tuple[float, float]], colour: Any, size: float,
            count: int = 6) -> None:
    """A few arrow heads along a polyline, pointing in the direction of travel."""
    line = _arclength(pts)
    if line is None or line[3][-1] <= 0:
        return
    xy, seg, length, cum = line
    for s in np.linspace(0, cum[-1], count + 2)[1:-1]:
        k = min(max(int(np.searchsorted(cum, s, side="right") - 1), 0), len(seg) - 1)
        if length[k] <= 0:
            continue
        u = seg[k] / length[k]
        p = xy[k] + seg[k] * (s - cum[k]) / length[k]
        n = np.array([-u[1], u[0]])
        tip, back = p + u * size * 0.6, p - u * size * 0.6
        d.polygon([tuple(tip), tuple(back + n * size * 0.45), tuple(back - n * size * 0.45)], fill=colour)


def _paths(img: Image.Image, m: _Map, traj: Any) -> None:
    d = ImageDraw.Draw(img)
    w = _px(2.2, _DPI) * _SS
    for xy, colour, dotted in ((traj.attacker_xy, ATTACKER, False), (traj.defender_xy, DEFENDER, True)):
        xy = np.asarray(xy, float).reshape(-1, 2)
        if len(xy) == 0:
            continue
        pts, rgb = m.xy(xy), _rgb(colour)
        if dotted:
            _dotted(d, pts, rgb, w * 1.2, w * 2.2)
        else:
            d.line(pts, fill=rgb, width=w, joint="curve")
        _arrows(d, pts, rgb, 3.2 * w)
        (x, y), r = pts[0], _px(5, _DPI) * _SS
        d.ellipse([x - r, y - r, x + r, y + r], fill=rgb, outline=(0, 0, 0), width=_SS)
        _cross(d, *pts[-1], _px(5.5, _DPI) * _SS, rgb)


def _legend_keys(traj: Any, sc: Scenario | None, part: Partition) -> list[tuple[str, Any]]:
    line = lambda colour, dotted: lambda d, b: (  # noqa: E731
        _dotted(d, [(b[0], (b[1] + b[3]) / 2), (b[2], (b[1] + b[3]) / 2)], _rgb(colour), 5 * _SS, 10 * _SS)
        if dotted else d.line([(b[0], (b[1] + b[3]) / 2), (b[2], (b[1] + b[3]) / 2)], fill=_rgb(colour),
                              width=5 * _SS))
    items: list[tuple[str, Any]] = []
    if sc is not None:
        items.append((f"target {sc.target}", lambda d, b: d.rectangle(b, fill=_rgb(TARGET), outline=_rgb(TARGET_EDGE),
                                                                   width=3 * _SS)))
    if part.obstacles:
        items.append(("obstacle", lambda d, b: d.rectangle(b, fill=_rgb(OBSTACLE), outline=_rgb("#424242"))))
    items.append((f"attacker: {_path_text(traj.attacker_cells)}", line(ATTACKER, False)))
    items.append((f"defender: {_path_text(traj.defender_cells)}", line(DEFENDER, True)))
    grey = _rgb("#777777")
    items.append(("start", lambda d, b: d.ellipse([(b[0] + b[2]) / 2 - (b[3] - b[1]) / 2, b[1],
                                                    (b[0] + b[2]) / 2 + (b[3] - b[1]) / 2, b[3]],
                                                   fill=grey, outline=(0, 0, 0), width=_SS)))
    items.append(("end", lambda d, b: _cross(d, (b[0] + b[2]) / 2, (b[1] + b[3]) / 2, (b[3] - b[1]) / 2, grey)))
    return items


def _legend_grid(img: Image.Image, top: float, items: list[tuple[str, Any]], ncol: int = 2) -> None:
    """Legend entries in ``ncol`` columns (filled column by column), from height ``top``."""
    d = ImageDraw.Draw(img)
    px = _px(9, _DPI) * _SS
    font = _font(px)
    rows = -(-len(items) // ncol)
    cols = [items[c * rows:(c + 1) * rows] for c in range(ncol)]
    widths = [max((2.8 * px + d.textlength(label, font=font) for label, _ in col), default=0) for col in cols]
    x = max((img.width - sum(widths) - 2 * px * (ncol - 1)) / 2, 0)
    for col, w in zip(cols, widths):
        for r, (label, key) in enumerate(col):
            y = top + r * 1.5 * px
            key(d, (x, y - 0.35 * px, x + 2 * px, y + 0.35 * px))
            d.text((x + 2.5 * px, y), label, font=font, fill=(0, 0, 0), anchor="lm")
        x += w + 2 * px


def trajectory_png(traj: Any, partition: Partition, path: PathLike, scenario: Scenario | None = None) -> Path:
    """The still picture of :func:`reachavoid.viz.plot_trajectory`, written atomically; its path."""
    sc, name = _traj_scenario(traj, scenario)
    s = _SS
    items = _legend_keys(traj, sc, partition)
    m = _Map(partition, 0, 110 * s, 900 * s, 900 * s)
    rows = -(-len(items) // 2)
    width = max(int(m.width + 80 * s), 1300 * s)
    m.left = (width - m.width) / 2
    img = Image.new("RGB", (int(width), int(m.top + m.height + (50 + 29 * rows) * s)), "white")
    _arena(img, m, partition, [_rgb(CELL)] * partition.size)
    if sc is not None:
        _target(img, m, partition, sc.target, fill=True)
    _labels(img, m, partition, None, corner=True, dpi=_DPI)
    _paths(img, m, traj)
    policy = getattr(traj, "policy", None)
    times = np.asarray(getattr(traj, "times", []), float)
    span = f", t = {times[-1]:.1f} s" if times.size else ""
    second = f"attacker policy {policy}{span}" if policy is not None else span.lstrip(", ")
    _text(ImageDraw.Draw(img), (img.width / 2, 55 * s), f"{name}: {_outcome_text(traj)}\n{second}", _px(11, _DPI))
    _legend_grid(img, m.top + m.height + 45 * s, items)
    out = _finish(img)
    return _atomic(path, lambda tmp: out.save(tmp, format="PNG", compress_level=3))
