"""simulate's pictures of a team play (several robots), still and animated, drawn with Pillow.

The arena is a grid partition (cells, hatched obstacles, the gold target cell, cell
names) or a continuous :class:`~reachavoid.continuous.model.arena.Arena` (domain outline,
hatched obstacles, the gold target disk or polygon); it is drawn once. The robots'
paths are sampled polylines on one clock: attackers solid in warm colours (circles),
defenders dotted in cool ones (squares), the palette of :mod:`reachavoid.viz.teams`;
starts are circles, ends crosses. The GIF copies the arena for each frame and draws the
trails so far, the robots (and, for a continuous arena, each defender's capture circle)
and the clock; the last frame, with the outcome, is held for half a second.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from reachavoid.viz._light import OBSTACLE, TARGET, TARGET_EDGE, PathLike, _atomic
from reachavoid.viz.raster import (
    _SS,
    _dotted,
    _finish,
    _font,
    _hatch,
    _legend,
    _Map,
    _px,
    _rgb,
    _text,
)

__all__ = ["Robot", "team_png", "team_gif", "grid_background", "arena_background"]

#: The palettes of reachavoid.viz.teams (attackers warm, defenders cool).
ATTACKERS = ("#d62728", "#ff7f0e", "#8c564b", "#e377c2", "#bcbd22", "#7f0000")
DEFENDERS = ("#1f77b4", "#2ca02c", "#9467bd", "#17becf", "#393b79", "#006d2c")

Background = Callable[[Image.Image, _Map], None]


@dataclass(frozen=True)
class Robot:
    """One robot's path: ``xy`` (T, 2) on the play's clock (NaN rows: out of the game)."""

    label: str
    attacker: bool
    index: int
    xy: np.ndarray

    @property
    def colour(self) -> tuple[int, int, int]:
        pal = ATTACKERS if self.attacker else DEFENDERS
        return _rgb(pal[self.index % len(pal)])


def grid_background(partition: Any, target: str) -> tuple[np.ndarray, Background]:
    """The domain and the drawer of a grid partition (cells, obstacles, target, names)."""
    from reachavoid.viz._light import CELL
    from reachavoid.viz.raster import _arena, _labels, _target

    def draw(img: Image.Image, m: _Map) -> None:
        _arena(img, m, partition, [_rgb(CELL)] * partition.size)
        _target(img, m, partition, target, fill=True)
        _labels(img, m, partition, None, corner=True, dpi=80 * m.width / (380 * _SS))

    return np.asarray(partition.domain, float), draw


def arena_background(arena: Any) -> tuple[np.ndarray, Background]:
    """The domain and the drawer of a continuous arena."""

    def draw(img: Image.Image, m: _Map) -> None:
        d = ImageDraw.Draw(img)
        dom = m.xy(arena.domain)
        d.polygon(dom, fill=(255, 255, 255))
        for ob in arena.obstacles:
            poly = m.xy(ob)
            d.polygon(poly, fill=_rgb(OBSTACLE), outline=_rgb("#424242"), width=_SS)
            _hatch(img, poly, 9 * _SS)
        if arena.target_polygon is not None:
            d.polygon(m.xy(arena.target_polygon), fill=_rgb(TARGET), outline=_rgb(TARGET_EDGE), width=2 * _SS)
        else:
            (x, y), r = m.xy(arena.target_centre)[0], max(arena.target_radius * m.scale, 3 * _SS)
            d.ellipse([x - r, y - r, x + r, y + r], fill=_rgb(TARGET), outline=_rgb(TARGET_EDGE), width=2 * _SS)
        d.line([*dom, dom[0]], fill=(0, 0, 0), width=3 * _SS, joint="curve")

    return np.asarray(arena.domain, float), draw


def _layout(domain: np.ndarray, draw: Background, robots: Sequence[Robot], u: float) -> tuple[Image.Image, _Map]:
    """The arena with the legend below, in supersampled pixels."""
    s = _SS
    m = _Map(SimpleNamespace(domain=domain), 12 * u * s, 40 * u * s, 376 * u * s, 420 * u * s)  # type: ignore[arg-type]
    rows = -(-len(robots) // 4)
    img = Image.new("RGB", (int(400 * u * s), int(m.top + m.height + (18 + 16 * rows) * u * s)), "white")
    draw(img, m)
    for r0 in range(rows):
        part = robots[4 * r0:4 * r0 + 4]
        _legend(img, m.top + m.height + (14 + 16 * r0) * u * s, dpi=80 * u,
                items=[(r.label, _key(r)) for r in part])
    return img, m


def _key(r: Robot) -> Callable[[ImageDraw.ImageDraw, tuple], None]:
    def key(d: ImageDraw.ImageDraw, b: tuple) -> None:
        mid = (b[1] + b[3]) / 2
        if r.attacker:
            d.line([(b[0], mid), (b[2], mid)], fill=r.colour, width=3 * _SS)
        else:
            _dotted(d, [(b[0], mid), (b[2], mid)], r.colour, 3 * _SS, 7 * _SS)
    return key


def _trail(g: ImageDraw.ImageDraw, m: _Map, r: Robot, upto: int, width: float) -> list[tuple[float, float]]:
    xy = r.xy[: upto + 1]
    xy = xy[~np.isnan(xy[:, 0])]
    pts = m.xy(xy) if len(xy) else []
    if len(pts) > 1:
        if r.attacker:
            g.line(pts, fill=r.colour, width=round(width), joint="curve")
        else:
            _dotted(g, pts, r.colour, width * 1.2, width * 2.4)
    return pts


def _marker(g: ImageDraw.ImageDraw, p: tuple[float, float], r: Robot, size: float) -> None:
    x, y = p
    box = [x - size, y - size, x + size, y + size]
    if r.attacker:
        g.ellipse(box, fill=r.colour, outline=(0, 0, 0), width=_SS)
    else:
        g.rectangle(box, fill=r.colour, outline=(0, 0, 0), width=_SS)


def team_png(path: PathLike, domain: np.ndarray, draw: Background, robots: Sequence[Robot], title: str,
             dpi: int = 120) -> Path:
    """The still picture: every path, starts (open markers) and ends (filled), the title; written atomically."""
    u = dpi / 80
    img, m = _layout(domain, draw, robots, u)
    g = ImageDraw.Draw(img)
    for r in robots:
        pts = _trail(g, m, r, len(r.xy) - 1, 2.2 * u * _SS)
        if pts:
            (x, y), s = pts[0], 4 * u * _SS
            g.ellipse([x - s, y - s, x + s, y + s], fill=(255, 255, 255), outline=r.colour, width=2 * _SS)
            _marker(g, pts[-1], r, 5 * u * _SS)
    _text(g, (img.width / 2, 20 * u * _SS), title, _px(10, 80 * u))
    out = _finish(img)
    return _atomic(path, lambda tmp: out.save(tmp, format="PNG", compress_level=3))


def team_gif(path: PathLike, domain: np.ndarray, draw: Background, robots: Sequence[Robot], times: np.ndarray,
             title: str, end_text: str, ring: float | None = None, max_frames: int = 80, dpi: int = 80) -> Path:
    """The animation (module docstring); ``ring``: the capture radius drawn around each defender."""
    u = dpi / 80
    big, m2 = _layout(domain, draw, robots, u)
    base = _finish(big)
    m = _Map(SimpleNamespace(domain=domain), m2.left / _SS, m2.top / _SS, m2.width / _SS, m2.height / _SS)  # type: ignore[arg-type]
    n = len(times)
    frames = np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))
    images = []
    for k in frames:
        img = base.copy()
        g = ImageDraw.Draw(img)
        for r in robots:
            pts = _trail(g, m, r, int(k), max(2.0, 2 * u))
            if not pts or np.isnan(r.xy[k, 0]):
                continue
            if ring is not None and not r.attacker:
                (x, y), rad = pts[-1], ring * m.scale
                g.ellipse([x - rad, y - rad, x + rad, y + rad], outline=r.colour, width=1)
            _marker(g, pts[-1], r, 5 * u)
        text = f"{title}: t = {times[k]:.1f}" + (f"  ({end_text})" if k == frames[-1] else "")
        g.text((img.width / 2, 17 * u), text, font=_font(_px(10, 80 * u)), fill=(0, 0, 0), anchor="mm")
        images.append(img)
    palette = images[-1].quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    frames_p = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    durations = [50] * len(frames_p)
    durations[-1] += 500
    return _atomic(path, lambda tmp: frames_p[0].save(tmp, format="GIF", save_all=True, append_images=frames_p[1:],
                                                      duration=durations, loop=0, optimize=False, disposal=1))
