"""A continuous team's saved strategy: every defender's command for each period.

``reachavoid.load_strategy(folder)`` on the ``synth`` output of a continuous spec with
``defenders=(...)`` returns a :class:`SavedTeamStrategy` (the arrays of
:mod:`reachavoid.continuous.control.team_saved`, nothing solved again). At each sampling
instant ``t = k tau`` the robots call::

    cmd = strategy.next(xa, ya, [(x1, y1), ..., (xk, yk)], t=t, state=state)
    state = cmd.state

with all exact positions; defender ``i`` follows ``cmd.defenders[i]`` until ``t + tau``
(straight legs at constant velocity, ``legs()``; ``end`` is where it must be by then).
``cmd.mode`` is the team's (``move``, ``guard``, ``captured``), each defender's own
``mode`` is ``move``, ``guard`` or ``hold``; ``cmd.verdict`` and ``cmd.margin`` are the
current points' three-valued verdict as a start (:meth:`TeamResult.winner`).

The team's memory (the tracked cells, the guards' aims, the capture latch) is the JSON
object ``cmd.state``, passed back at the next instant (``None``: the start of a play).
``next`` runs the decision code of the in-tool
:class:`~reachavoid.continuous.control.team_loop.CertifiedTeam` from that state, so a play driven
this way is the certified one (the theorem of docs/SEMANTICS.md, "Several defenders in the
continuous game") as long as each defender follows its command and the attacker keeps its
speed bound. A query it cannot answer raises :class:`reachavoid.common.errors.QueryError`: a point
outside the free space, an uncertified start, a malformed state, or positions that do not
continue the state's play (a defender not in its tracked cell, the attacker in no winning cell).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError, VerificationError
from reachavoid.continuous.control.strategy import Legs

__all__ = ["DefenderCommand", "TeamCommand", "SavedTeamStrategy"]

_MODES = {"cell": "move", "guard": "guard", "stay": "hold"}


def _error(msg: str, field: str) -> SpecError:
    from reachavoid.common.errors import QueryError

    return QueryError(msg, field=field)


@dataclass(frozen=True)
class DefenderCommand(Legs):
    """One defender's motion for the period: breakpoints ``times`` and ``points``, straight in between."""

    mode: str
    times: tuple[float, ...]
    points: tuple[tuple[float, float], ...]

    def to_json(self) -> dict[str, Any]:
        legs = self.legs()
        return {"mode": self.mode, "velocity": list(self.velocity),
                "velocity_until": legs[0][1] if legs else self.times[0], "end": list(self.end),
                "until": self.times[-1], "path": [[t, x, y] for t, (x, y) in zip(self.times, self.points)]}


@dataclass(frozen=True)
class TeamCommand:
    """The team's command for ``[t, t + tau]`` (module docstring)."""

    mode: str
    t: float
    defenders: tuple[DefenderCommand, ...]
    cells: tuple[int, ...] | None
    verdict: str
    margin: float
    state: dict[str, Any]

    def to_json(self) -> dict[str, Any]:
        return {"mode": self.mode, "t": self.t, "defenders": [d.to_json() for d in self.defenders],
                "cells": None if self.cells is None else list(self.cells), "verdict": self.verdict,
                "margin": self.margin, "state": self.state}


@dataclass(frozen=True, eq=False)
class SavedTeamStrategy:
    """A continuous team strategy loaded from disk: ``meta`` (strategy.json) and the rebuilt ``result``."""

    meta: dict[str, Any]
    result: Any

    @property
    def scenario(self) -> Any:
        return self.result.scenario

    @property
    def tau(self) -> float:
        """The sampling period."""
        return float(self.result.team.tau)

    @property
    def k(self) -> int:
        return int(self.result.k)

    def winner(self, xa: Any, ya: Any, *xy: Any) -> Any:
        """:meth:`TeamResult.winner` on the saved arrays (vectorized; ``xy`` = xd1, yd1, ...)."""
        return self.result.winner(xa, ya, *xy)

    def next(self, xa: float, ya: float, defenders: Any, *, t: float = 0.0,
             state: dict[str, Any] | None = None) -> TeamCommand:
        """Every defender's command for the period starting at ``t`` (module docstring)."""
        from reachavoid.continuous.control.team_loop import CertifiedTeam

        pts = self._points(xa, ya, defenders, t)
        ver = self.result.winner(*pts)
        verdict, margin = str(ver.names()), float(ver.margin)
        if state is None and verdict != "defender":
            raise _error(f"the start {_show(pts)} is not certified for the defenders (verdict: {verdict}, margin "
                         f"{margin:.6g}): there is no team strategy there", "defenders")
        cells, aims, captured = self._state(state, pts)
        team = CertifiedTeam(self.result, cells=cells, aims=aims, captured=captured)
        xds = np.array(pts[2:]).reshape(self.k, 2)
        try:
            motions = team(float(t), np.array(pts[:2]), xds)
        except VerificationError as exc:
            raise _error(f"the positions do not continue the certified play of this state: {exc}", "state") from None
        cmds = tuple(DefenderCommand(_MODES[m.mode], tuple(float(v) for v in m.times),
                                     tuple((float(p[0]), float(p[1])) for p in m.points)) for m in motions)
        return TeamCommand(team.modes[-1], float(t), cmds, team.cells, verdict, margin, team.state())

    def _points(self, xa: Any, ya: Any, defenders: Any, t: Any) -> list[float]:
        try:
            ds = [tuple(p) for p in defenders]
        except TypeError:
            ds = []
        if len(ds) != self.k or any(len(p) != 2 for p in ds):
            raise _error(f"needs {self.k} points (x, y), one per defender in the spec's order, got {defenders!r}",
                         "defenders")
        vals = []
        for name, v in (("xa", xa), ("ya", ya), *((f"defender {i // 2 + 1}", c) for i, c in
                                                    enumerate(x for p in ds for x in p)), ("t", t)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
                raise _error(f"must be a finite number, got {v!r}", name)
            vals.append(float(v))
        from reachavoid.continuous.model.geometry import in_free_space

        for j in range(self.k + 1):
            if not bool(in_free_space(self.scenario, vals[2 * j], vals[2 * j + 1])):
                who = "attacker" if j == 0 else f"defender {j}"
                raise _error(f"the {who} point ({vals[2 * j]:g}, {vals[2 * j + 1]:g}) is not in the free space "
                             "(inside the domain, outside every obstacle)", who)
        return vals[:-1]

    def _state(self, state: Any, pts: list[float]) -> tuple[tuple[int, ...] | None, list[Any], bool]:
        """``(cells, aims, captured)`` of a state object (None: the start), checked against the points."""
        if state is None:
            return None, [None] * self.k, False
        want = '{"cells": [...] or null, "aims": [...], "captured": false}'
        if not isinstance(state, dict) or set(state) != {"cells", "aims", "captured"} \
                or not isinstance(state["captured"], bool) or not isinstance(state["aims"], list) \
                or len(state["aims"]) != self.k:
            raise _error(f"must be the \"state\" object of the previous answer: {want}, got {state!r}", "state")
        aims = [None if a is None else np.array(_pair(a)) for a in state["aims"]]
        cells = state["cells"]
        if cells is not None:
            g = self.result.team.grid
            ok = isinstance(cells, list) and len(cells) == self.k and all(
                isinstance(c, int) and not isinstance(c, bool) and 0 <= c < g.size and g.defender[c] for c in cells)
            if not ok:
                raise _error(f"cells must be null or {self.k} defender cells of this strategy, got {cells!r}", "state")
            if not state["captured"] and all(a is None for a in aims):
                for i, c in enumerate(cells):
                    _in_box(g.boxes[c], pts[2 + 2 * i], pts[3 + 2 * i], i, c)
            cells = tuple(cells)
        return cells, aims, state["captured"]


def _in_box(b: np.ndarray, x: float, y: float, i: int, cell: int) -> None:
    tol = 1e-9 * (1.0 + float(np.max(np.abs(b))) + abs(x) + abs(y))
    if not (b[0] - tol <= x <= b[2] + tol and b[1] - tol <= y <= b[3] + tol):
        raise _error(f"defender {i + 1} ({x:g}, {y:g}) is not in its tracked cell {cell} (box "
                     f"{[float(v) for v in b]}): the state belongs to other positions", "state")


def _pair(v: Any) -> list[float]:
    ok = isinstance(v, (list, tuple)) and len(v) == 2 and all(
        isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in v)
    if not ok:
        raise _error(f"an aim must be null or two finite numbers [x, y], got {v!r}", "state")
    return [float(v[0]), float(v[1])]


def _show(pts: list[float]) -> str:
    return f"({pts[0]:g}, {pts[1]:g}) / " + ", ".join(f"({pts[j]:g}, {pts[j + 1]:g})" for j in range(2, len(pts), 2))
