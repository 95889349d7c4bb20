"""The commands' fixed pictures drawn with Pillow directly: synth's winning_region.png, and the
arena pieces of simulate's GIF (:mod:`reachavoid.viz.gif`).

They show what :func:`reachavoid.viz.plot_winning_region` (its default view) and
:func:`reachavoid.viz.animate_trajectory` show, in the same colours, without
matplotlib: importing it costs 0.5 s of a command's start, and its text layout
about 0.15 s a GIF frame. The arena (cells, obstacles, target, labels, legend)
is drawn once; a GIF frame copies it and draws only the moving robots.
Shapes and text are drawn at twice the size and reduced, for smooth edges.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from reachavoid.grid.model.partition import Partition
from reachavoid.viz._light import (
    CLASS_COLOURS,
    CLASS_LABELS,
    EDGE,
    LABEL_LIMIT,
    OBSTACLE,
    TARGET,
    TARGET_EDGE,
    PathLike,
    _atomic,
)

__all__ = ["winning_region_png", "class_legend"]

_SS = 2  # supersampling factor
#: The colour map of the winning-region figures: red (the attacker wins) to blue (the defender).
_STOPS = (CLASS_COLOURS[2], "#f7f7f7", CLASS_COLOURS[1])


@cache
def _font_file() -> str | None:
    """DejaVu Sans, the font of the matplotlib figures (matplotlib's copy, else the system's)."""
    spec = importlib.util.find_spec("matplotlib")  # finds the package without importing it
    places = [Path(p) / "mpl-data/fonts/ttf/DejaVuSans.ttf" for p in (spec.submodule_search_locations or [])] \
        if spec is not None else []
    places.append(Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"))
    return next((str(p) for p in places if p.is_file()), None)


@cache
def _font(px: int) -> Any:
    where = _font_file()
    return ImageFont.truetype(where, px) if where else ImageFont.load_default(px)


def _rgb(colour: str) -> tuple[int, int, int]:
    c = colour.lstrip("#")
    return int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)


def _cmap(v: float) -> tuple[int, int, int]:
    """Linear in RGB through the three stops, as matplotlib's LinearSegmentedColormap."""
    v = min(max(float(v), 0.0), 1.0) * (len(_STOPS) - 1)
    k = min(int(v), len(_STOPS) - 2)
    lo, hi, f = _rgb(_STOPS[k]), _rgb(_STOPS[k + 1]), v - k
    return tuple(round(a + f * (b - a)) for a, b in zip(lo, hi))  # type: ignore[return-value]


def _fontsize(n: int) -> float:
    """Label size in points, as the matplotlib figures'."""
    return 11.0 if n <= 16 else 9.0 if n <= 49 else 7.0 if n <= 144 else 5.0


def _px(pt: float, dpi: float) -> int:
    """Points in pixels of the final picture."""
    return max(1, round(pt * dpi / 72))


class _Map:
    """The partition's domain mapped onto a pixel box (y upwards), in supersampled pixels."""

    def __init__(self, partition: Partition, left: float, top: float, width: float, max_height: float):
        lo, hi = partition.domain.min(axis=0), partition.domain.max(axis=0)
        span = np.maximum(hi - lo, 1e-12)
        self.scale = min(width / span[0], max_height / span[1])
        self.lo, self.hi = lo, hi
        self.left, self.top = left, top
        self.width, self.height = span[0] * self.scale, span[1] * self.scale

    def xy(self, pts: np.ndarray) -> list[tuple[float, float]]:
        p = np.asarray(pts, float).reshape(-1, 2)
        x = self.left + (p[:, 0] - self.lo[0]) * self.scale
        y = self.top + (self.hi[1] - p[:, 1]) * self.scale
        return list(zip(x.tolist(), y.tolist()))


def _hatch(img: Image.Image, poly: list[tuple[float, float]], step: int) -> None:
    """Diagonal lines (///) inside a polygon."""
    xs, ys = [p[0] for p in poly], [p[1] for p in poly]
    x0, y0, x1, y1 = int(min(xs)), int(min(ys)), int(max(xs)) + 1, int(max(ys)) + 1
    mask = Image.new("L", (x1 - x0, y1 - y0), 0)
    ImageDraw.Draw(mask).polygon([(x - x0, y - y0) for x, y in poly], fill=255)
    lines = Image.new("L", mask.size, 0)
    d = ImageDraw.Draw(lines)
    for c in range(-mask.size[1], mask.size[0], step):
        d.line([(c, mask.size[1]), (c + mask.size[1], 0)], fill=255, width=max(1, _SS))
    ink = Image.new("RGB", mask.size, _rgb("#424242"))
    img.paste(ink, (x0, y0), Image.composite(lines, Image.new("L", mask.size, 0), mask))


def _arena(img: Image.Image, m: _Map, part: Partition, faces: Sequence[Any]) -> None:
    """Cells in ``faces``, hatched obstacles and the domain outline."""
    d = ImageDraw.Draw(img)
    lw = (2 if part.size <= LABEL_LIMIT else 1) * _SS // 2 * (1 if part.size <= 2500 else 0)
    for v, face in zip(part.vertices, faces):
        d.polygon(m.xy(v), fill=face, outline=_rgb(EDGE) if lw else None, width=max(lw, 1))
    for v in part.obstacle_vertices:
        poly = m.xy(v)
        d.polygon(poly, fill=_rgb(OBSTACLE), outline=_rgb("#424242"), width=max(lw, 1))
        _hatch(img, poly, 9 * _SS)
    dom = m.xy(part.domain)
    d.line([*dom, dom[0]], fill=(0, 0, 0), width=3 * _SS, joint="curve")


def _target(img: Image.Image, m: _Map, part: Partition, target: str, fill: bool) -> None:
    d = ImageDraw.Draw(img)
    width = (6 if part.size <= LABEL_LIMIT else 3) * _SS
    poly = m.xy(part.vertices[part.cell(target)])
    if fill:
        d.polygon(poly, fill=_rgb(TARGET))
    d.line([*poly, poly[0]], fill=_rgb(TARGET_EDGE), width=width, joint="curve")


def _text(d: ImageDraw.ImageDraw, xy: tuple[float, float], text: str, px: int, fill: Any = (0, 0, 0),
          anchor: str = "mm") -> None:
    d.multiline_text(xy, text, font=_font(px * _SS), fill=fill, anchor=anchor, align="center",
                     spacing=px * _SS // 5)


def _labels(img: Image.Image, m: _Map, part: Partition, text: Sequence[str] | None, corner: bool,
            dpi: float = 150) -> None:
    """Cell names (or ``text``) at the centres or towards the top-left corners; obstacle names
    (white on grey); nothing on large partitions."""
    if part.size > LABEL_LIMIT:
        return
    d = ImageDraw.Draw(img)
    pt = _fontsize(part.size)
    for name, v in zip(part.obstacles, part.obstacle_vertices):
        xy, px = m.xy(v.mean(axis=0))[0], _px(pt * 0.85, dpi)
        box = d.textbbox(xy, name, font=_font(px * _SS), anchor="mm")
        pad = 0.3 * px * _SS
        d.rounded_rectangle([box[0] - pad, box[1] - pad, box[2] + pad, box[3] + pad], radius=pad,
                            fill=(97, 97, 97))
        _text(d, xy, name, px, fill=(255, 255, 255))
    for k, v in enumerate(part.vertices):
        c = part.centres[k]
        if corner:
            c = c + 0.62 * (v[np.argmax(v[:, 1] - v[:, 0])] - c)
        label = part.names[k] if text is None else text[k]
        _text(d, m.xy(c)[0], label, _px(pt * (0.85 if corner else 1.0), dpi),
              fill=(51, 51, 51) if corner else (0, 0, 0))


def _legend(img: Image.Image, y: float, items: list[tuple[str, Any]], dpi: float = 150) -> None:
    """One row of legend entries (9 pt) centred at height ``y``: (label, draw-the-key function)."""
    d = ImageDraw.Draw(img)
    px = _px(9, dpi) * _SS
    font = _font(px)
    widths = [2.6 * px + d.textlength(label, font=font) for label, _ in items]
    x = (img.width - sum(widths) - 1.6 * px * (len(items) - 1)) / 2
    for (label, key), w in zip(items, widths):
        key(d, (x, y - 0.4 * px, x + 2 * px, y + 0.4 * px))
        d.text((x + 2.5 * px, y), label, font=font, fill=(0, 0, 0), anchor="lm")
        x += w + 1.6 * px


def _arclength(pts: list[tuple[float, float]]) -> tuple[np.ndarray, ...] | None:
    """A polyline's points, legs, leg lengths and cumulative length (None below two points)."""
    xy = np.asarray(pts, float)
    if len(xy) < 2:
        return None
    seg = np.diff(xy, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    return xy, seg, length, np.concatenate([[0.0], np.cumsum(length)])


def _dotted(d: ImageDraw.ImageDraw, pts: list[tuple[float, float]], colour: Any, width: float,
            gap: float) -> None:
    """Round dots every ``gap`` pixels along a polyline."""
    line = _arclength(pts)
    if line is None:
        return
    xy, seg, length, cum = line
    r = width / 2
    for t in np.arange(0.0, cum[-1] + 1e-9, gap):
        k = min(int(np.searchsorted(cum, t, side="right") - 1), len(seg) - 1)
        p = xy[k] + (seg[k] * (t - cum[k]) / length[k] if length[k] > 0 else 0)
        d.ellipse([p[0] - r, p[1] - r, p[0] + r, p[1] + r], fill=colour)


def _finish(img: Image.Image) -> Image.Image:
    return img.reduce(_SS)  # the mean of each block: smooth edges, and 10x faster than a resize


def _colourbar(img: Image.Image, x: float, top: float, height: float, caption: str) -> None:
    d = ImageDraw.Draw(img)
    w = 36 * _SS
    for j in range(int(height)):
        d.line([(x, top + j), (x + w, top + j)], fill=_cmap(1.0 - j / max(height - 1, 1)))
    d.rectangle([x, top, x + w, top + height], outline=(0, 0, 0), width=_SS)
    for t in range(6):
        yy = top + height * (1 - t / 5)
        d.line([(x + w, yy), (x + w + 7 * _SS, yy)], fill=(0, 0, 0), width=_SS)
        _text(d, (x + w + 12 * _SS, yy), f"{t / 5:.1f}", 19, anchor="lm")
    font = _font(19 * _SS)
    box = d.textbbox((0, 0), caption, font=font)
    label = Image.new("RGBA", (int(box[2]) + 4, int(box[3]) + 4), (255, 255, 255, 0))
    ImageDraw.Draw(label).text((2, 2), caption, font=font, fill=(0, 0, 0))
    label = label.rotate(90, expand=True)
    img.paste(label, (int(x + w + 70 * _SS), int(top + (height - label.height) / 2)), label)


def class_legend(no_claim: str = "") -> list[tuple[str, Any]]:
    """The legend entries of the three verdicts, as in every region picture (``no_claim``: a note
    after "no claim", e.g. that the grid game has none)."""
    def key(colour: str) -> Any:
        return lambda d, b: d.rectangle(b, fill=_rgb(colour), outline=_rgb("#808080"))

    return [(CLASS_LABELS[k] + (no_claim if k == 0 else ""), key(CLASS_COLOURS[k])) for k in (1, 2, 0)]


def _region_legend(part: Partition, target: str) -> list[tuple[str, Any]]:
    items: list[tuple[str, Any]] = [
        (f"target {target}", lambda d, b: d.rectangle(b, outline=_rgb(TARGET_EDGE), width=5 * _SS))]
    if part.obstacles:
        items.append(("obstacle", lambda d, b: d.rectangle(b, fill=_rgb(OBSTACLE), outline=_rgb("#424242"))))
    return items


def winning_region_png(result: Any, path: PathLike) -> Path:
    """winning_region.png: each attacker cell coloured by the fraction of defender cells that win
    from it (blue 1: from every defender cell; red 0: from none), with its count; the target
    outlined; as :func:`reachavoid.viz.plot_winning_region` with no cell fixed. Returns the path."""
    part, win = result.spec.abstraction.partition, result.winning_mask()
    sc = result.scenario
    values, counts = win.mean(axis=1), win.sum(axis=1)
    s = _SS
    title = (f"{sc.name}: winning region, |W| = {result.winning_count()} of {part.size ** 2} pairs\n"
             "each attacker cell: fraction of defender cells from which the defender wins\n"
             f"objective={sc.objective}, defender_moves={sc.defender_moves}, stay={sc.stay}, "
             f"capture={sc.capture}")
    m = _Map(part, 40 * s, 130 * s, 840 * s, 1100 * s)
    img = Image.new("RGB", (int(m.left + m.width + 220 * s), int(m.top + m.height + 110 * s)), "white")
    _arena(img, m, part, [_cmap(v) for v in values])
    _labels(img, m, part, [f"{n}\n{c}/{part.size}" for n, c in zip(part.names, counts)], corner=False)
    _target(img, m, part, sc.target, fill=False)
    _text(ImageDraw.Draw(img), (img.width / 2, 60 * s), title, 19)
    bar_h = 0.8 * m.height
    _colourbar(img, m.left + m.width + 50 * s, m.top + (m.height - bar_h) / 2, bar_h,
               "fraction of defender cells that win")
    _legend(img, m.top + m.height + 45 * s, class_legend(" (none: every grid pair is decided)"))
    _legend(img, m.top + m.height + 80 * s, _region_legend(part, sc.target))
    out = _finish(img)
    return _atomic(path, lambda tmp: out.save(tmp, format="PNG", compress_level=3))
