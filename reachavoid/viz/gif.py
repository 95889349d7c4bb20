"""simulate's animated GIF of both robots, drawn with Pillow directly.

The arena (cells, hatched obstacles, the gold target, cell names towards the
top-left corners, the legend) is drawn once, smoothed
(:mod:`reachavoid.viz.raster`); every frame copies it and draws only what
moves: both trails so far (the attacker's solid red, the defender's dotted
blue), both robots (red circle, blue square) and the clock, with the outcome on
the last frame, which is held for half a second. matplotlib's animation
re-laid out every label of every frame (about 0.15 s a frame).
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
    PathLike,
    _atomic,
    _outcome_text,
    _traj_scenario,
)
from reachavoid.viz.raster import (
    _SS,
    _arena,
    _dotted,
    _finish,
    _font,
    _labels,
    _legend,
    _Map,
    _px,
    _rgb,
    _target,
)

__all__ = ["trajectory_gif"]


def _base(partition: Partition, sc: Scenario | None, u: float) -> tuple[Image.Image, _Map]:
    """The still arena with the legend and room for the clock; its map in final pixels."""
    s = _SS
    m = _Map(partition, 12 * u * s, 34 * u * s, 376 * u * s, 420 * u * s)
    img = Image.new("RGB", (int(400 * u * s), int(m.top + m.height + 40 * u * s)), "white")
    _arena(img, m, partition, [_rgb(CELL)] * partition.size)
    if sc is not None:
        _target(img, m, partition, sc.target, fill=True)
    _labels(img, m, partition, None, corner=True, dpi=80 * u)
    red, blue = _rgb(ATTACKER), _rgb(DEFENDER)
    _legend(img, m.top + m.height + 22 * u * s, dpi=80 * u, items=[
        ("attacker", lambda d, b: d.line([(b[0], (b[1] + b[3]) / 2), (b[2], (b[1] + b[3]) / 2)], fill=red,
                                         width=int(3 * s))),
        ("defender", lambda d, b: _dotted(d, [(b[0], (b[1] + b[3]) / 2), (b[2], (b[1] + b[3]) / 2)], blue,
                                          3 * s, 7 * s)),
    ])
    small = _finish(img)
    final = _Map(partition, m.left / s, m.top / s, m.width / s, m.height / s)
    return small, final


def _frame(base: Image.Image, m: _Map, a: np.ndarray, d: np.ndarray, title: str, u: float) -> Image.Image:
    """The arena with both trails up to now, both robots and the caption."""
    img = base.copy()
    g = ImageDraw.Draw(img)
    red, blue = _rgb(ATTACKER), _rgb(DEFENDER)
    if len(a):
        g.line(m.xy(a), fill=red, width=max(2, round(2 * u)), joint="curve")
    if len(d):
        _dotted(g, m.xy(d), blue, max(2, round(2 * u)), 5 * u)
    if len(a):
        (x, y), r = m.xy(a[-1])[0], 6 * u
        g.ellipse([x - r, y - r, x + r, y + r], fill=red, outline=(0, 0, 0), width=1)
    if len(d):
        (x, y), r = m.xy(d[-1])[0], 5.5 * u
        g.rectangle([x - r, y - r, x + r, y + r], fill=blue, outline=(0, 0, 0), width=1)
    g.text((img.width / 2, 17 * u), title, font=_font(_px(11, 80 * u)), fill=(0, 0, 0), anchor="mm")
    return img


def trajectory_gif(traj: Any, partition: Partition, gif_path: PathLike, scenario: Scenario | None = None,
                   fps: int = 20, max_frames: int = 80, dpi: int = 80) -> Path:
    """The animated GIF of :func:`reachavoid.viz.animate_trajectory`, written atomically; its path.

    At most ``max_frames`` frames (samples skipped evenly, the last always shown and held for
    half a second); ``dpi`` scales the picture (80: 400 pixels wide).
    """
    a_xy = np.asarray(traj.attacker_xy, float).reshape(-1, 2)
    d_xy = np.asarray(traj.defender_xy, float).reshape(-1, 2)
    n = max(len(a_xy), len(d_xy))
    if n == 0:
        raise ValueError("the trajectory has no samples")
    times = np.asarray(getattr(traj, "times", np.arange(n)), float)
    frames = np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int), return_counts=True)[0]
    sc, name = _traj_scenario(traj, scenario)
    u = dpi / 80
    base, m = _base(partition, sc, u)
    images = []
    for k in frames:
        t = times[min(k, len(times) - 1)] if times.size else float(k)
        title = f"{name}: t = {t:.1f} s" + (f"  ({_outcome_text(traj)})" if k == frames[-1] else "")
        images.append(_frame(base, m, a_xy[: k + 1], d_xy[: k + 1], title, u))
    palette = images[-1].quantize(colors=64, method=Image.Quantize.MEDIANCUT)
    frames_p = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    step = max(20, round(1000 / fps / 10) * 10)  # GIF delays are in hundredths of a second
    durations = [step] * len(frames_p)
    durations[-1] += 500
    return _atomic(gif_path, lambda tmp: frames_p[0].save(
        tmp, format="GIF", save_all=True, append_images=frames_p[1:], duration=durations, loop=0,
        optimize=False, disposal=1))
