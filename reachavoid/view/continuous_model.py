"""The robots' game (one defender or a team) for the viewer.

The region slice is :meth:`ContinuousResult.winner` (or the team's) at sample points of
the defender's position with the attacker fixed: the three-valued verdict of
:mod:`reachavoid.continuous.solve.verdict`, points outside the free space marked -1. One step
of a play is one sampling period: the defender's command comes from
:meth:`reachavoid.continuous.control.strategy.SavedContinuousStrategy.next` on the in-memory
result (the code that answers ``reachavoid next``), and the attacker goes straight
toward where the user points at its top speed for the period (less, if the segment
would cross an obstacle). A team has no saved strategy yet: its regions are shown, its
plays are not.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from reachavoid.view.common import RequestError, number, point, toward

__all__ = ["ContinuousModel", "SAMPLES", "TEAM_SAMPLES"]

#: Sample points along the longer side of the domain for one defender's slice (a team's: fewer).
SAMPLES = 96
TEAM_SAMPLES = 64


def _start(v: Any) -> list[float]:
    """A start point, or the centroid of a start region."""
    if len(v) == 2 and not isinstance(v[0], (list, tuple)):
        return [float(v[0]), float(v[1])]
    from shapely.geometry import Polygon

    c = Polygon(v).representative_point()
    return [float(c.x), float(c.y)]


def _scene(sc: Any, tau: float) -> dict[str, Any]:
    dom = np.asarray(sc.domain, float)
    target = ({"poly": [list(p) for p in sc.target]} if sc.target_is_polygon
              else {"centre": list(sc.target), "radius": float(sc.target_radius)})
    defs = sc.defenders if sc.team else (sc.defender,)
    return {"domain": dom.tolist(), "obstacles": [[list(p) for p in o] for o in sc.obstacles],
            "target": target, "bounds": [*dom.min(axis=0).tolist(), *dom.max(axis=0).tolist()],
            "attacker": _start(sc.attacker), "defenders": [_start(d) for d in defs],
            "capture_radius": sc.capture_radius, "speeds": {"attacker": sc.attacker_speed,
                                                           "defenders": list(sc.speeds)},
            "speed_bound": sc.speed_bound, "tau": tau, "step": sc.attacker_speed * tau}


class ContinuousModel:
    """A :class:`reachavoid.continuous.model.scenario.ContinuousScenario`, solved."""

    def __init__(self, sc: Any) -> None:
        self.sc = sc
        self.res: Any
        self.strategy: Any
        if sc.team:
            from reachavoid.continuous.solve.team_result import solve_team_continuous

            self.kind, self.res, self.strategy = "continuous-team", solve_team_continuous(sc), None
            self.tau = float(self.res.team.tau)
        else:
            from reachavoid.continuous.control.strategy import SavedContinuousStrategy
            from reachavoid.continuous.solve.result import solve_continuous

            self.kind, self.res = "continuous", solve_continuous(sc)
            self.strategy = SavedContinuousStrategy(meta={}, result=self.res)
            self.tau = float(self.res.abstraction.tau)

    def warm(self) -> None:
        """Import the controller's modules (cvxpy) now, not in the first step (about 1 s)."""
        import importlib

        if self.strategy is not None:
            for name in ("cvxpy", "reachavoid.continuous.control.closed_loop"):
                importlib.import_module(name)

    def describe(self) -> dict[str, Any]:
        why = None if self.strategy is not None else (
            "a team of defenders has no saved strategy yet: its regions are shown, plays are not")
        return {**_scene(self.sc, self.tau), "kind": self.kind, "playable": self.strategy is not None,
                "not_playable": why, "winning_count": int(self.res.winning_count()), "automaton": False}

    def _free(self, x: Any, y: Any) -> np.ndarray:
        from reachavoid.continuous.model.geometry import in_free_space

        return np.asarray(in_free_space(self.sc, x, y), bool)

    def _defenders(self, req: dict[str, Any]) -> list[tuple[float, float]]:
        ds = req.get("defenders")
        k = len(self.sc.speeds)
        if not isinstance(ds, list) or len(ds) != k:
            raise RequestError(f"must be a list of {k} points [x, y]", field="defenders")
        return [point(v, "defenders") for v in ds]

    def region(self, req: dict[str, Any]) -> dict[str, Any]:
        xa, ya = point(req.get("attacker"), "attacker")
        ds = self._defenders(req)
        i = req.get("moving", 0)
        i = i if isinstance(i, int) and not isinstance(i, bool) and 0 <= i < len(ds) else 0
        x0, y0, x1, y1 = _scene(self.sc, self.tau)["bounds"]
        n = TEAM_SAMPLES if self.sc.team else SAMPLES
        h = max(x1 - x0, y1 - y0) / n
        nx, ny = max(1, round((x1 - x0) / h)), max(1, round((y1 - y0) / h))
        X, Y = np.meshgrid(x0 + (np.arange(nx) + 0.5) * h, y0 + (np.arange(ny) + 0.5) * h)
        xy: list[Any] = [c for p in ds for c in p]
        xy[2 * i], xy[2 * i + 1] = X, Y
        code = np.asarray(self.res.winner(xa, ya, *xy).code, np.int64)
        code = np.where(self._free(X, Y) & bool(self._free(xa, ya)), code, -1)
        return {"attacker": [xa, ya], "moving": i, "grid": {"x0": x0, "y0": y0, "h": h, "nx": nx, "ny": ny},
                "codes": code.ravel().tolist()}

    def _attacker_move(self, src: tuple[float, float], aim: tuple[float, float]) -> tuple[float, float]:
        """Straight toward ``aim`` for one period at top speed, cut before the first blocked sample."""
        end = toward(src, aim, self.sc.attacker_speed * self.tau, self.sc.speed_bound == "box")
        s = np.linspace(0.0, 1.0, 33)
        xs, ys = src[0] + s * (end[0] - src[0]), src[1] + s * (end[1] - src[1])
        ok = self._free(xs, ys)
        last = int(np.argmin(ok)) - 1 if not ok.all() else len(s) - 1
        return (float(xs[max(last, 0)]), float(ys[max(last, 0)]))

    def step(self, req: dict[str, Any]) -> dict[str, Any]:
        if self.strategy is None:
            raise RequestError("a team of defenders has no saved strategy yet: plays are not available",
                               field="step")
        (xa, ya), ((xd, yd),) = point(req.get("attacker"), "attacker"), self._defenders(req)
        t, state = number(req.get("t", 0.0), "t"), req.get("state")
        cmd = self.strategy.next(xa, ya, xd, yd, t=t, state=state)
        an = self._attacker_move((xa, ya), point(req.get("toward"), "toward"))
        cap = cmd.mode == "captured" or self._gap(cmd, (xa, ya), an) <= self.sc.capture_radius
        out = "captured" if cap else ("target-reached" if self._in_target(an) else "")
        return {"attacker": [xa, ya], "defenders": [[xd, yd]], "t": t, "state": state,
                "command": cmd.to_json(), "attacker_to": list(an), "defenders_to": [list(cmd.end)],
                "t_to": t + self.tau, "state_to": cmd.state, "captured": bool(cap), "outcome": out}

    def _gap(self, cmd: Any, a0: tuple[float, float], a1: tuple[float, float]) -> float:
        """The least distance of the robots over the period, at 65 instants (straight attacker)."""
        ts = np.linspace(cmd.t, cmd.t + self.tau, 65)
        s = (ts - cmd.t) / self.tau
        ax, ay = a0[0] + s * (a1[0] - a0[0]), a0[1] + s * (a1[1] - a0[1])
        px, py = np.asarray([p[0] for p in cmd.points]), np.asarray([p[1] for p in cmd.points])
        tt = np.asarray(cmd.times, float)
        dx, dy = np.interp(ts, tt, px), np.interp(ts, tt, py)
        return float(np.min(np.hypot(ax - dx, ay - dy)))

    def _in_target(self, p: tuple[float, float]) -> bool:
        from reachavoid.continuous.model import geometry as geo
        from reachavoid.continuous.solve.certificates import point_target_distance

        d = point_target_distance(np.array([p[0]]), np.array([p[1]]), geo.target_shape(self.sc))
        return bool(math.isclose(float(np.asarray(d).ravel()[0]), 0.0, abs_tol=1e-12))
