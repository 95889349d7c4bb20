"""Closed-loop trajectories of both robots over the cells (Fig. 4), still and animated."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from reachavoid.grid.model.partition import Partition
from reachavoid.grid.model.scenario import Scenario
from reachavoid.viz._common import (
    ATTACKER,
    DEFENDER,
    PathLike,
    _axes,
    _draw_cells,
    _draw_target,
    _labels,
    _legend,
    _legend_patches,
    _maybe_save,
)
from reachavoid.viz._light import _outcome_text, _path_text, _traj_scenario

__all__ = ["TrajectoryLike", "animate_trajectory", "plot_trajectory"]


class TrajectoryLike(Protocol):
    """What the trajectory figures read from :class:`reachavoid.grid.control.simulate.Trajectory`.

    ``scenario`` is the scenario's name (or the :class:`Scenario`); ``outcome`` a
    string; optional attributes read when present: ``policy``, ``plan_violations``.
    """

    @property
    def scenario(self) -> Any: ...
    @property
    def times(self) -> np.ndarray: ...
    @property
    def attacker_xy(self) -> np.ndarray: ...
    @property
    def defender_xy(self) -> np.ndarray: ...
    @property
    def attacker_cells(self) -> Sequence[str]: ...
    @property
    def defender_cells(self) -> Sequence[str]: ...
    @property
    def outcome(self) -> Any: ...


# ---------------------------------------------------------------- trajectories (Fig. 4)


def _arrows(ax: Axes, xy: np.ndarray, colour: str, count: int = 6) -> None:
    """A few arrow heads along a polyline, pointing in the direction of travel."""
    if len(xy) < 2:
        return
    seg = np.diff(xy, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(length)])
    total = float(cum[-1])
    if total <= 0:
        return
    for s in np.linspace(0, total, count + 2)[1:-1]:
        k = int(np.searchsorted(cum, s, side="right") - 1)
        k = min(max(k, 0), len(seg) - 1)
        if length[k] <= 0:
            continue
        p = xy[k] + seg[k] * (s - cum[k]) / length[k]
        q = p + seg[k] / length[k] * 1e-3 * max(total, 1.0)
        ax.annotate(
            "",
            xy=q,
            xytext=p,
            arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 0, "mutation_scale": 16},
            zorder=7,
        )


def plot_trajectory(
    traj: TrajectoryLike,
    partition: Partition,
    scenario: Scenario | None = None,
    ax: Axes | None = None,
    path: PathLike | None = None,
) -> Figure:
    """Both robots' continuous trajectories over the cells, as in the paper's Fig. 4.

    The attacker is a solid red line, the defender a dotted blue one, with arrow
    heads along the paths, circles at the starts and crosses at the ends. The
    legend spells out the discrete paths; the title gives the outcome.
    """
    sc, name = _traj_scenario(traj, scenario)
    own = ax is None
    fig, ax = _axes(ax, partition)
    _draw_cells(ax, partition)
    handles: list[Any] = []
    if sc is not None:
        _draw_target(ax, partition, sc.target)
        handles += _legend_patches(partition, sc.target)
    _labels(ax, partition, corner=True)
    for who, xy, cells, colour, style in (
        ("attacker", np.asarray(traj.attacker_xy, float), traj.attacker_cells, ATTACKER, "-"),
        ("defender", np.asarray(traj.defender_xy, float), traj.defender_cells, DEFENDER, ":"),
    ):
        if len(xy) == 0:
            continue
        ax.plot(xy[:, 0], xy[:, 1], ls=style, color=colour, lw=2.2, zorder=6)
        _arrows(ax, xy, colour)
        ax.plot(*xy[0], marker="o", ms=9, color=colour, mec="black", zorder=8)
        ax.plot(*xy[-1], marker="X", ms=11, color=colour, mec="black", zorder=8)
        handles.append(
            Line2D([], [], ls=style, lw=2.2, color=colour, label=f"{who}: {_path_text(cells)}")
        )
    handles += [
        Line2D([], [], ls="none", marker="o", ms=8, color="#777777", mec="black", label="start"),
        Line2D([], [], ls="none", marker="X", ms=9, color="#777777", mec="black", label="end"),
    ]
    policy = getattr(traj, "policy", None)
    times = np.asarray(getattr(traj, "times", []), float)
    span = f", t = {times[-1]:.1f} s" if times.size else ""
    ax.set_title(
        f"{name}: {_outcome_text(traj)}\n"
        f"{'attacker policy ' + str(policy) + span if policy is not None else span.lstrip(', ')}",
        fontsize=11,
    )
    _legend(ax, handles, ncol=2, own=own)
    return _maybe_save(fig, path)


def animate_trajectory(
    traj: TrajectoryLike,
    partition: Partition,
    gif_path: PathLike,
    scenario: Scenario | None = None,
    fps: int = 20,
    max_frames: int = 80,
    dpi: int = 80,
) -> Path:
    """An animated GIF of both robots, written atomically (drawn with Pillow:
    :func:`reachavoid.viz.gif.trajectory_gif`, the arena once and the robots per frame).

    At most ``max_frames`` frames are drawn (samples are skipped evenly; the last
    one is always shown, and held for half a second). ``dpi`` scales the picture
    (80: 400 pixels wide). Returns the path of the GIF.
    """
    from reachavoid.viz.gif import trajectory_gif

    return trajectory_gif(traj, partition, gif_path, scenario, fps=fps, max_frames=max_frames, dpi=dpi)
