"""Closed-loop simulation of k defenders against one attacker, checked in continuous time.

The round of :mod:`reachavoid.continuous.control.simulate`, for a team: at each instant
``t_k = k tau`` the team policy commits one :class:`~reachavoid.continuous.control.controller.Motion`
per defender; the attacker policy (one of
:data:`reachavoid.continuous.control.policies.ATTACKERS`, written for one defender) sees the
motion of the defender nearest to it and plans its polyline; then
:func:`~reachavoid.continuous.control.simulate.check_period` checks the period once per
defender, in closed form, against that defender's own arena (its speed): every leg's
speed and obstacle-freeness, the first capture instant by that defender, the first
target entry. A capture by *any* defender counts; a capture at the same instant as the
entry counts for the defenders. The play stops at the first event or the horizon.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.continuous.control.simulate import AttackerView, SimSettings, check_period

__all__ = ["TeamPlay", "simulate_team"]


@dataclass(frozen=True)
class TeamPlay:
    """A simulated team play: ``defenders`` is ``(k, T, 2)`` on the common ``times``."""

    times: np.ndarray
    attacker: np.ndarray
    defenders: np.ndarray
    outcome: str
    winner: str
    end_time: float
    captured_by: int | None
    min_distance: float
    violations: tuple[str, ...]
    solve_ms: tuple[float, ...]
    modes: tuple[str, ...]
    policy: str
    settings: SimSettings
    capture_radius: float
    target_gap: float

    @property
    def checks(self) -> dict[str, bool]:
        """Which continuous checks passed (speeds, free legs, plans; per robot kind)."""
        v = self.violations
        return {"attacker_speed": not any("attacker: speed" in s for s in v),
                "defender_speed": not any("defender" in s and ": speed" in s for s in v),
                "attacker_free": not any("attacker: leg" in s for s in v),
                "defender_free": not any("defender" in s and ": leg" in s for s in v),
                "plans": not any("plan" in s for s in v)}

    @property
    def slack(self) -> float:
        """``r`` minus the capturing defender's distance at the end; the target gap on a timeout."""
        if self.outcome == "timeout":
            return self.target_gap
        ends = np.linalg.norm(self.defenders[:, -1] - self.attacker[-1], axis=1)
        return float(self.capture_radius - ends.min())

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict (lists of floats)."""
        return {"outcome": self.outcome, "winner": self.winner, "end_time": self.end_time,
                "captured_by": None if self.captured_by is None else self.captured_by + 1,
                "min_distance": self.min_distance, "slack": self.slack,
                "slack_kind": "target_gap" if self.outcome == "timeout" else "r - end_distance",
                "check_radius": self.settings.check_radius, "policy": self.policy, "tau": self.settings.tau,
                "substeps": self.settings.substeps, "horizon": self.settings.horizon, "checks": self.checks,
                "violations": list(self.violations), "solve_ms": list(self.solve_ms), "modes": list(self.modes),
                "times": self.times.tolist(), "attacker": self.attacker.tolist(),
                "defenders": [d.tolist() for d in self.defenders]}


def _interp(T: np.ndarray, times: np.ndarray, points: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(T, times, points[:, 0]), np.interp(T, times, points[:, 1])])


def _period(arenas: tuple, step: int, a_t: np.ndarray, a_p: np.ndarray, motions: list, t0: float,
            xa: np.ndarray, xds: np.ndarray, settings: SimSettings, radius: float) -> tuple:
    """Every defender's check of one period: (event, instant, who, violations, min distance)."""
    bad: list[str] = []
    caps, entries, dmin = [], [], math.inf
    for i, (arena, motion) in enumerate(zip(arenas, motions)):
        chk = check_period(arena, step, a_t, a_p, motion, (t0, t0 + settings.tau), (xa, xds[i]), radius)
        bad += [v.replace("defender", f"defender {i + 1}") for v in chk.violations
                if i == 0 or "attacker" not in v]
        dmin = min(dmin, chk.min_distance)
        caps.append(chk.capture)
        entries.append(chk.entry)
    found = [(c, i) for i, c in enumerate(caps) if c is not None]
    cap = min(found) if found else None
    entry = min((e for e in entries if e is not None), default=None)
    if cap is not None and (entry is None or cap[0] <= entry):
        return "capture", cap[0], cap[1], bad, dmin
    if entry is not None:
        return "target", entry, None, bad, dmin
    return None, None, None, bad, dmin


def simulate_team(arenas: tuple, xa: Any, xds: Any, team: Any, attacker: Any, settings: SimSettings) -> TeamPlay:
    """Play until the first event or the horizon (module docstring).

    ``arenas``: one per defender (:func:`reachavoid.continuous.control.team_loop.team_arenas`);
    ``team(t, xa, xds)`` returns one Motion per defender spanning ``[t, t + tau]``.
    """
    xa, xds = np.asarray(xa, float).copy(), np.asarray(xds, float).copy()
    ar = arenas[0]
    radius = ar.capture_radius if settings.check_radius is None else settings.check_radius
    TT, AA, DD = [np.array([0.0])], [xa[None]], [xds[:, None]]
    bad: list[str] = []
    ms: list[float] = []
    dist0 = np.linalg.norm(xds - xa, axis=1)
    dmin = float(dist0.min())
    outcome, t_ev, who = ("capture", 0.0, int(np.argmin(dist0))) if dmin <= radius else (None, None, None)
    if outcome is None and ar.in_target(xa):
        outcome, t_ev = "target", 0.0
    modes: list[str] = []
    for step in range(math.ceil(settings.horizon / settings.tau - 1e-12) if outcome is None else 0):
        t0 = step * settings.tau
        start = time.perf_counter()
        motions = team(t0, xa, xds)
        ms.append((time.perf_counter() - start) * 1e3)
        modes.append(team.modes[-1] if getattr(team, "modes", None) else motions[0].mode)
        near = int(np.argmin(np.linalg.norm(xds - xa, axis=1)))
        times = np.linspace(t0, t0 + settings.tau, settings.substeps + 1)
        a_t, a_p = (np.asarray(v, float) for v in attacker.plan(AttackerView(step, times, xa.copy(), motions[near], ar)))
        outcome, t_ev, who, more, m = _period(arenas, step, a_t, a_p, motions, t0, xa, xds, settings, radius)
        bad += more
        dmin = min(dmin, m)
        T = np.unique(np.concatenate([a_t, *(mo.times for mo in motions)]))
        T = np.append(T[T < t_ev], t_ev) if t_ev is not None else T
        TT.append(T[1:])
        AA.append(_interp(T, a_t, a_p)[1:])
        DD.append(np.stack([_interp(T, mo.times, mo.points)[1:] for mo in motions]))
        if outcome is not None:
            break
        xa, xds = AA[-1][-1].copy(), DD[-1][:, -1].copy()
    times, axy, dxy = np.concatenate(TT), np.vstack(AA), np.concatenate(DD, axis=1)
    outcome = outcome or "timeout"
    return TeamPlay(times, axy, dxy, outcome, "attacker" if outcome == "target" else "defender",
                    float(t_ev if t_ev is not None else times[-1]), who, dmin, tuple(bad), tuple(ms),
                    tuple(modes), str(getattr(attacker, "name", type(attacker).__name__)), settings,
                    ar.capture_radius, min(ar.target_gap(p) for p in axy))
