"""Figures of a continuous play: the arena, both paths and the capture circle, still and animated.

Reads a :class:`reachavoid.continuous.control.simulate.Play` and its
:class:`reachavoid.continuous.model.arena.Arena`; computes nothing about the game.
:mod:`matplotlib` is imported inside the functions, so importing this module
is cheap. Colours as everywhere: the attacker red (solid), the defender blue
(dotted), the target gold, obstacles grey and hatched; the capture circle of
radius ``r`` is drawn around the defender's final position (and follows it in
the GIF).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from reachavoid.continuous.control.simulate import Play
    from reachavoid.continuous.model.arena import Arena
    from reachavoid.viz._common import PathLike

__all__ = ["plot_play", "animate_play", "write_play"]


def _outcome(play: Play) -> str:
    what = {"capture": "captured", "target": "reached the target", "timeout": "time out"}
    text = f"{play.winner} wins ({what.get(play.outcome, play.outcome)} at t = {play.end_time:.2f})"
    if play.violations:
        text += f", {len(play.violations)} violation{'s' * (len(play.violations) != 1)}"
    return text


def _figure(arena: Arena, width: float = 6.0) -> Figure:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    span = np.ptp(arena.domain, axis=0)
    aspect = float(span[1] / span[0]) if span[0] > 0 else 1.0
    fig = Figure(figsize=(width, float(np.clip(width * aspect, 3.0, 9.0)) + 0.8),
                 layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _draw_arena(ax: Axes, arena: Arena) -> list[Any]:
    """Domain, obstacles and target; returns legend handles."""
    from matplotlib.patches import Circle, Patch, Polygon

    from reachavoid.viz._common import EDGE, OBSTACLE, TARGET, TARGET_EDGE

    ax.add_patch(Polygon(arena.domain, closed=True, fill=False, ec=EDGE, lw=1.2))
    for ob in arena.obstacles:
        ax.add_patch(Polygon(ob, closed=True, fc=OBSTACLE, ec=EDGE, hatch="//", lw=1.0, zorder=2))
    if arena.target_polygon is not None:
        ax.add_patch(Polygon(arena.target_polygon, closed=True, fc=TARGET, ec=TARGET_EDGE,
                             zorder=3))
    else:
        c = arena.target_centre
        rad = max(arena.target_radius, 0.01 * float(np.max(np.ptp(arena.domain, axis=0))))
        ax.add_patch(Circle(tuple(c), rad, fc=TARGET, ec=TARGET_EDGE, zorder=3))
    lo, hi = arena.domain.min(axis=0), arena.domain.max(axis=0)
    pad = 0.02 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    handles: list[Any] = [Patch(fc=TARGET, ec=TARGET_EDGE, label="target")]
    if arena.obstacles:
        handles.append(Patch(fc=OBSTACLE, ec=EDGE, hatch="//", label="obstacle"))
    return handles


def plot_play(
    play: Play, arena: Arena, ax: Axes | None = None, path: PathLike | None = None,
    title: str | None = None,
) -> Figure:
    """Both robots' paths over the arena, the capture circle at the end, the outcome as title."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from reachavoid.viz._common import ATTACKER, DEFENDER, _maybe_save

    fig = _figure(arena) if ax is None else ax.get_figure(root=True)
    assert isinstance(fig, Figure)
    ax = fig.add_subplot() if ax is None else ax
    handles = _draw_arena(ax, arena)
    for who, xy, colour, style in (("attacker", play.attacker, ATTACKER, "-"),
                                   ("defender", play.defender, DEFENDER, ":")):
        ax.plot(xy[:, 0], xy[:, 1], ls=style, color=colour, lw=2.0, zorder=6)
        ax.plot(*xy[0], marker="o", ms=8, color=colour, mec="black", zorder=8)
        ax.plot(*xy[-1], marker="X", ms=10, color=colour, mec="black", zorder=8)
        handles.append(Line2D([], [], ls=style, lw=2, color=colour, label=who))
    ax.add_patch(Circle(tuple(play.defender[-1]), arena.capture_radius, fill=False, ec=DEFENDER,
                        ls="--", lw=1.2, zorder=7))
    handles.append(Line2D([], [], ls="--", lw=1.2, color=DEFENDER, label="capture radius"))
    head = f"{title}: " if title else ""
    ax.set_title(f"{head}{_outcome(play)}\nattacker policy {play.policy}", fontsize=10)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3,
              fontsize=8, frameon=False)
    return _maybe_save(fig, path)


def animate_play(
    play: Play, arena: Arena, gif_path: PathLike, fps: int = 15, max_frames: int = 90,
    dpi: int = 80,
) -> Path:
    """An animated GIF of the play (PillowWriter), written atomically; returns its path.

    Frames are evenly spaced in time (at most ``max_frames``), the last one held
    for half a second.
    """
    from matplotlib import animation
    from matplotlib.patches import Circle

    from reachavoid.viz._common import ATTACKER, DEFENDER, _atomic

    T = np.asarray(play.times, float)
    frames = np.linspace(float(T[0]), float(T[-1]), max(2, min(max_frames, len(T))))

    def at(xy: np.ndarray, t: float) -> np.ndarray:
        return np.array([np.interp(t, T, xy[:, 0]), np.interp(t, T, xy[:, 1])])

    fig = _figure(arena, width=5.0)
    ax = fig.add_subplot()
    _draw_arena(ax, arena)
    (a_line,) = ax.plot([], [], "-", color=ATTACKER, lw=2, zorder=6)
    (d_line,) = ax.plot([], [], ":", color=DEFENDER, lw=2, zorder=6)
    (a_dot,) = ax.plot([], [], "o", color=ATTACKER, mec="black", ms=9, zorder=8)
    (d_dot,) = ax.plot([], [], "s", color=DEFENDER, mec="black", ms=8, zorder=8)
    ring = Circle(tuple(play.defender[0]), arena.capture_radius, fill=False, ec=DEFENDER, ls="--")
    ax.add_patch(ring)
    clock = ax.set_title("", fontsize=10)

    def draw(t: float, last: bool) -> None:
        keep = T <= t
        for line, dot, xy in ((a_line, a_dot, play.attacker), (d_line, d_dot, play.defender)):
            pts = np.vstack([xy[keep], at(xy, t)[None]])
            line.set_data(pts[:, 0], pts[:, 1])
            dot.set_data([pts[-1, 0]], [pts[-1, 1]])
        ring.center = tuple(at(play.defender, t))
        clock.set_text(f"t = {t:.2f}" + (f"  ({_outcome(play)})" if last else ""))

    draw(float(frames[-1]), True)  # lay out once with the longest title, then freeze it
    fig.canvas.draw()
    fig.set_layout_engine("none")

    def write(tmp: str) -> None:
        writer = animation.PillowWriter(fps=fps)
        with writer.saving(fig, tmp, dpi):
            for k, t in enumerate(frames):
                draw(float(t), k == len(frames) - 1)
                writer.grab_frame()
            for _ in range(max(1, fps // 2)):
                writer.grab_frame()

    return _atomic(gif_path, write)


def write_play(
    play: Play, arena: Arena, out_dir: PathLike, stem: str = "play", gif: bool = True,
    title: str | None = None, extra: dict[str, Any] | None = None,
) -> dict[str, Path]:
    """Write ``<stem>.json`` (``extra`` then :meth:`Play.to_json`), ``.png`` and ``.gif`` atomically.

    Returns the paths by kind (``"json"``, ``"png"``, ``"gif"``).
    """
    import json

    from reachavoid.viz._common import _atomic

    out = Path(out_dir)
    paths = {"json": out / f"{stem}.json", "png": out / f"{stem}.png"}
    text = json.dumps({**(extra or {}), **play.to_json()}, indent=1)

    def dump(tmp: str) -> None:
        Path(tmp).write_text(text)

    _atomic(paths["json"], dump)
    plot_play(play, arena, path=paths["png"], title=title)
    if gif:
        paths["gif"] = animate_play(play, arena, out / f"{stem}.gif")
    return paths
