"""The sweep's plots drawn with Pillow directly (what ``reachavoid sweep`` writes into plots/).

The same two heatmap panels as :func:`reachavoid.viz.sweep.plot_sweep`, in the
same colours, with each cell's value and number of cases, tick labels, axis
labels, panel titles and one colour bar per panel, without matplotlib: its
import and text layout cost 0.3-0.5 s a plot (several seconds of a sweep's
end). The aggregation (:func:`grid`) is shared with the matplotlib figure.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from reachavoid.viz._light import ATTACKER, DEFENDER, PathLike, _atomic
from reachavoid.viz.raster import _SS, _finish, _font, _rgb, _text

__all__ = ["sweep_png", "grid", "levels", "PANELS"]

#: (record column, panel title) of the two panels.
PANELS = (("realizable", "defender wins (share of cases)"),
          ("winning_share", "winning pairs (mean share)"))
_STOPS = (ATTACKER, "#f7f7f7", DEFENDER)
_MISSING = "#cccccc"
_CELL_W, _CELL_H, _PX, _BAR = 150 * _SS, 80 * _SS, 17, 140 * _SS


def text(value: Any) -> str:
    """A swept value as a label (strings as they are, anything else as JSON)."""
    return value if isinstance(value, str) else json.dumps(value)


def levels(rows: Sequence[dict[str, Any]], field: str | None) -> list[str]:
    """The values of a field in the order of the rows (one ``(all)`` level for none)."""
    if field is None:
        return ["(all)"]
    return list(dict.fromkeys(text(r.get(field)) for r in rows))


def grid(rows: Sequence[dict[str, Any]], x: str, y: str | None, column: str,
         xs: list[str], ys: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Mean of ``column`` over the ok rows per (y, x) level (NaN where none), and the counts."""
    total = np.zeros((len(ys), len(xs)))
    count = np.zeros((len(ys), len(xs)), dtype=int)
    for r in rows:
        value = r.get(column)
        if r.get("status") != "ok" or value is None:
            continue
        i = ys.index(text(r.get(y))) if y is not None else 0
        j = xs.index(text(r.get(x)))
        total[i, j] += float(value)
        count[i, j] += 1
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan), count


def _colour(v: float) -> tuple[int, int, int]:
    """Linear in RGB through the three stops (attacker red, white, defender blue), grey for NaN."""
    if not np.isfinite(v):
        return _rgb(_MISSING)
    v = min(max(float(v), 0.0), 1.0) * (len(_STOPS) - 1)
    k = min(int(v), len(_STOPS) - 2)
    lo, hi, f = _rgb(_STOPS[k]), _rgb(_STOPS[k + 1]), v - k
    return tuple(round(a + f * (b - a)) for a, b in zip(lo, hi))  # type: ignore[return-value]


def _width(d: ImageDraw.ImageDraw, labels: Sequence[str], px: int) -> float:
    return max((d.textbbox((0, 0), t, font=_font(px * _SS))[2] for t in labels), default=0)


def _vertical(img: Image.Image, xy: tuple[float, float], caption: str, px: int) -> None:
    """``caption`` rotated a quarter turn, centred at ``xy``."""
    font = _font(px * _SS)
    box = ImageDraw.Draw(img).textbbox((0, 0), caption, font=font)
    label = Image.new("RGBA", (int(box[2]) + 4, int(box[3]) + 4), (255, 255, 255, 0))
    ImageDraw.Draw(label).text((2, 2), caption, font=font, fill=(0, 0, 0))
    label = label.rotate(90, expand=True)
    img.paste(label, (int(xy[0] - label.width / 2), int(xy[1] - label.height / 2)), label)


def _bar(img: Image.Image, x: float, top: float, height: float) -> None:
    d = ImageDraw.Draw(img)
    w = 24 * _SS
    for j in range(int(height)):
        d.line([(x, top + j), (x + w, top + j)], fill=_colour(1.0 - j / max(height - 1, 1)))
    d.rectangle([x, top, x + w, top + height], outline=(0, 0, 0), width=_SS)
    for t in range(6):
        yy = top + height * (1 - t / 5)
        d.line([(x + w, yy), (x + w + 6 * _SS, yy)], fill=(0, 0, 0), width=_SS)
        _text(d, (x + w + 10 * _SS, yy), f"{t / 5:.1f}", _PX, anchor="lm")


def _panel(img: Image.Image, left: float, top: float, cells: tuple[np.ndarray, np.ndarray],
           axes: tuple[list[str], list[str], str, str], title: str) -> None:
    """One heatmap with its top-left corner at (left, top); rows go upwards (the first at the bottom)."""
    mean, count = cells
    xs, ys, xlabel, ylabel = axes
    d = ImageDraw.Draw(img)
    h = len(ys) * _CELL_H
    for (i, j), v in np.ndenumerate(mean):
        x0, y0 = left + j * _CELL_W, top + h - (i + 1) * _CELL_H
        d.rectangle([x0, y0, x0 + _CELL_W, y0 + _CELL_H], fill=_colour(v))
        label = "-" if count[i, j] == 0 else f"{v:.2f}\n({count[i, j]})"
        _text(d, (x0 + _CELL_W / 2, y0 + _CELL_H / 2), label, _PX - 3)
    d.rectangle([left, top, left + len(xs) * _CELL_W, top + h], outline=(0, 0, 0), width=_SS)
    for j, t in enumerate(xs):
        _text(d, (left + (j + 0.5) * _CELL_W, top + h + 16 * _SS), t, _PX)
    for i, t in enumerate(ys):
        _text(d, (left - 10 * _SS, top + h - (i + 0.5) * _CELL_H), t, _PX, anchor="rm")
    _text(d, (left + len(xs) * _CELL_W / 2, top + h + 46 * _SS), xlabel, _PX)
    _text(d, (left + len(xs) * _CELL_W / 2, top - 20 * _SS), title, _PX - 2)
    if ylabel:
        _vertical(img, (left - _width(d, ys, _PX) - 34 * _SS, top + h / 2), ylabel, _PX)
    bar = max(0.8 * h, _BAR)
    _bar(img, left + len(xs) * _CELL_W + 24 * _SS, top + (h - bar) / 2, bar)


def sweep_png(rows: Sequence[dict[str, Any]], x: str, y: str | None, title: str, path: PathLike) -> Path:
    """The two panels of a sweep over fields ``x`` and ``y`` (``None``: one row) as a PNG at ``path``."""
    xs, ys = levels(rows, x), levels(rows, y)
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    margin = _width(probe, ys, _PX) + (70 if y else 30) * _SS
    panel_w = margin + len(xs) * _CELL_W + 110 * _SS
    h = len(ys) * _CELL_H
    img = Image.new("RGB", (int(2 * panel_w + 20 * _SS), int(max(h, _BAR) + 190 * _SS)), "white")
    for k, (column, label) in enumerate(PANELS):
        _panel(img, 10 * _SS + k * panel_w + margin, 90 * _SS + max(0, _BAR - h) / 2, grid(rows, x, y, column, xs, ys),
               (xs, ys, x, y or ""), label)
    failed = sum(r.get("status") != "ok" for r in rows)
    note = f"{len(rows) - failed} cases" + (f", {failed} failed (left out)" if failed else "")
    _text(ImageDraw.Draw(img), (img.width / 2, 30 * _SS), f"{title}: {note}" if title else note, _PX + 3)
    out = _finish(img)
    return _atomic(path, lambda tmp: out.save(tmp, format="PNG", compress_level=3))
