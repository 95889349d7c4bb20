"""A saved strategy of the robots' game (one defender): the defender's command for each period.

``reachavoid.load_strategy(folder)`` on a continuous ``synth`` output returns a
:class:`SavedContinuousStrategy` (the arrays of :mod:`reachavoid.continuous.control.saved`,
nothing solved again). At each sampling instant ``t = k tau`` the robot calls::

    cmd = strategy.next(xa, ya, xd, yd, t=t, state=state)
    state = cmd.state

with both exact positions, and follows ``cmd`` until ``t + tau``: the legs of
``cmd.path`` (points ``(t_i, x_i, y_i)``, straight at constant velocity between
them; ``cmd.legs()`` gives the velocities), then holds.

**The state.** The certified defender has memory across periods: its tracked cell
in the finite game, the guard's latch (once "guard", it runs to the aim and stays,
for good) and the interception's latch (the line of sight, its length and the
attacker's position one period ago). The strategy itself is stateless: the memory
is the small JSON object ``cmd.state``, which the caller passes back on the next
call (``state=None``: the start of a play). ``next`` runs the same decision code as
the in-tool :class:`reachavoid.continuous.control.closed_loop.CertifiedDefender` from that
state, so a play driven this way is the certified play (GUARANTEE of
:mod:`reachavoid.continuous.solve.result`), provided the robots keep the game's model
(speeds, the free space) and the defender follows each command exactly.

**The verdict** of each answer (``cmd.verdict``, ``cmd.margin``) is
:meth:`ContinuousResult.winner` at the current points as a *start* pair. At a start
(``state=None``) a pair that is not ``defender`` gets no command: :class:`QueryError`
says the verdict. After a guard or an interception latched, the command continues
the plan certified at the latching instant, whatever the verdict of the current pair.

A query the strategy cannot answer raises :class:`reachavoid.common.errors.QueryError`
(a :class:`~reachavoid.common.errors.SpecError`): a point outside the free space, an
uncertified start, a malformed state, or positions that do not continue the play
of the state (the defender not in its tracked cell or not where the interception
put it, the attacker in no winning cell with it, or too far for the interception's
dash or its promised capture). A controller failure past these checks is a
:class:`~reachavoid.common.errors.ControlError`, as in the tool. Once the interception's
promised capture is due, ``next`` at a captured pair answers ``"captured"`` (hold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError, VerificationError

__all__ = ["Command", "SavedContinuousStrategy"]

_PHASES = ("approach", "dash", "capture due")


def _query_error(msg: str, field: str | None = None) -> SpecError:
    from reachavoid.common.errors import QueryError

    return QueryError(msg, field=field)


class Legs:
    """The motion of a command as straight legs: ``times`` and ``points`` of its corners."""

    times: tuple[float, ...]
    points: tuple[tuple[float, float], ...]

    def legs(self) -> list[tuple[float, float, float, float]]:
        """``(t0, t1, vx, vy)`` for each leg of the motion (zero velocity where the robot holds)."""
        out = []
        for k in range(len(self.times) - 1):
            (t0, t1), (p, q) = self.times[k:k + 2], self.points[k:k + 2]
            dt = t1 - t0
            out.append((t0, t1, (q[0] - p[0]) / dt if dt > 0 else 0.0, (q[1] - p[1]) / dt if dt > 0 else 0.0))
        return out

    @property
    def velocity(self) -> tuple[float, float]:
        """The velocity of the first leg (valid until ``times[1]``)."""
        legs = self.legs()
        return (legs[0][2], legs[0][3]) if legs else (0.0, 0.0)

    @property
    def end(self) -> tuple[float, float]:
        """Where the defender is at ``t + tau``."""
        return self.points[-1]


@dataclass(frozen=True)
class Command(Legs):
    """The defender's command for one period ``[t, t + tau]`` (module docstring).

    ``mode``: ``"move"`` (the finite game's cell move into ``cell``), ``"guard"``,
    ``"intercept"`` or ``"captured"``; ``times``/``points``: the committed motion's
    breakpoints (straight legs at constant velocity, the last one at ``t + tau``);
    ``verdict``/``margin``: the current pair's three-valued verdict; ``state``: pass
    it to the next call.
    """

    mode: str
    t: float
    times: tuple[float, ...]
    points: tuple[tuple[float, float], ...]
    cell: int | None
    verdict: str
    margin: float
    state: dict[str, Any]

    def to_json(self) -> dict[str, Any]:
        """JSON-ready: the command, its path as ``[t, x, y]`` rows, the first leg's velocity, the state."""
        legs = self.legs()
        return {"mode": self.mode, "t": self.t, "until": self.times[-1], "cell": self.cell,
                "velocity": list(self.velocity), "velocity_until": legs[0][1] if legs else self.t,
                "end": list(self.end), "path": [[t, x, y] for t, (x, y) in zip(self.times, self.points)],
                "verdict": self.verdict, "margin": self.margin, "state": self.state}


@dataclass(frozen=True, eq=False)
class SavedContinuousStrategy:
    """A continuous strategy loaded from disk: ``meta`` (strategy.json) and the rebuilt ``result``."""

    meta: dict[str, Any]
    result: Any

    @property
    def scenario(self) -> Any:
        return self.result.scenario

    @property
    def tau(self) -> float:
        """The sampling period."""
        return float(self.result.abstraction.tau)

    def winner(self, xa: Any, ya: Any, xd: Any, yd: Any) -> Any:
        """:meth:`ContinuousResult.winner` on the saved arrays (vectorized)."""
        return self.result.winner(xa, ya, xd, yd)

    def defender_action(self, xa: float, ya: float, xd: float, yd: float) -> Any:
        """:meth:`ContinuousResult.defender_action` on the saved arrays."""
        return self.result.defender_action(xa, ya, xd, yd)

    def next(self, xa: float, ya: float, xd: float, yd: float, *, t: float = 0.0,
             state: dict[str, Any] | None = None) -> Command:
        """The defender's command for the period starting at ``t`` (module docstring)."""
        pts = self._points(xa, ya, xd, yd, t)
        ver = self.result.winner(*pts)
        verdict, margin = str(ver.names()), float(ver.margin)
        if state is None and verdict != "defender":
            raise _query_error(f"the pair ({pts[0]:g}, {pts[1]:g}) / ({pts[2]:g}, {pts[3]:g}) is not "
                               f"certified for the defender (verdict: {verdict}, margin {margin:.6g}): "
                               "there is no defender strategy there", "defender")
        defender = self._defender(state, pts)
        if defender.intercept is not None and defender.intercept.phase == "capture due":
            xd, yd, end = pts[2], pts[3], float(t) + self.tau  # the promised capture happened: hold
            return Command("captured", float(t), (float(t), end), ((xd, yd), (xd, yd)), defender.cell,
                           verdict, margin, _state_of(defender))
        from reachavoid.continuous.control.simulate import Observation

        obs = Observation(0, float(t), np.array(pts[:2]), np.array(pts[2:]))
        try:
            motion = defender(obs)
        except VerificationError as exc:  # no attacker cell containing x_a is winning with the tracked cell
            raise _query_error(f"the positions do not continue the certified play of this state: {exc}",
                               "state") from None
        return Command(defender.actions[-1], float(t), tuple(float(v) for v in motion.times),
                       tuple((float(p[0]), float(p[1])) for p in motion.points), defender.cell,
                       verdict, margin, _state_of(defender))

    def _points(self, xa: Any, ya: Any, xd: Any, yd: Any, t: Any) -> tuple[float, float, float, float]:
        vals = []
        for name, v in (("xa", xa), ("ya", ya), ("xd", xd), ("yd", yd), ("t", t)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(v):
                raise _query_error(f"must be a finite number, got {v!r}", name)
            vals.append(float(v))
        for who, (x, y) in (("attacker", vals[:2]), ("defender", vals[2:4])):
            if not bool(self.result.in_free_space(x, y)):
                raise _query_error(f"the {who} point ({x:g}, {y:g}) is not in the free space (inside the "
                                   "domain, outside every obstacle)", who)
        return vals[0], vals[1], vals[2], vals[3]

    def _defender(self, state: dict[str, Any] | None, pts: tuple[float, ...]) -> Any:
        """A CertifiedDefender holding ``state`` (checked against the positions)."""
        from reachavoid.continuous.control.closed_loop import CertifiedDefender, arena_from_scenario
        from reachavoid.continuous.control.controller import DefenderController

        arena = arena_from_scenario(self.scenario)
        ctrl = DefenderController(arena.defender_speed, self.tau, norm=arena.norm, arena=arena)
        cell, aim, icpt = _parse_state(state, self.result)
        if cell is not None and aim is None and icpt is None:  # the cell game (a latch keeps the last cell)
            self._check_in_cell(cell, pts[2], pts[3])
        if icpt is not None:
            icpt = self._intercept(icpt, pts)
        return CertifiedDefender(self.result, ctrl, arena, cell=cell, aim=aim, intercept=icpt)

    def _check_in_cell(self, cell: int, x: float, y: float) -> None:
        g = self.result.abstraction.grid
        b, tol = g.boxes[cell], 1e-9 * (1.0 + float(np.max(np.abs(g.boxes[cell]))) + abs(x) + abs(y))
        if not (b[0] - tol <= x <= b[2] + tol and b[1] - tol <= y <= b[3] + tol):
            raise _query_error(f"the defender ({x:g}, {y:g}) is not in its tracked cell {cell} "
                               f"(box {[float(v) for v in b]}): the state belongs to another position", "state")

    def _intercept(self, s: dict[str, Any], pts: tuple[float, ...]) -> Any:
        from reachavoid.continuous.control.intercept import InterceptDefender, project_convex
        from reachavoid.continuous.solve.dominance import intercept_data

        e, prev = np.array(s["e"], float), np.array(s["prev"], float)
        d = InterceptDefender(self.scenario, self.tau, data=intercept_data(self.scenario, self.tau, s["mode"]),
                              e=e, ell=float(s["ell"]), prev=prev, phase=s["phase"])
        gap, r = math.hypot(pts[0] - pts[2], pts[1] - pts[3]), float(self.scenario.capture_radius)
        if d.phase == "capture due" and gap > r:
            raise _query_error(f"the interception promised a capture by now, but the robots are {gap:.6g} > "
                               f"r = {r:g} apart (did the attacker exceed its speed?)", "state")
        if d.phase == "dash" and gap > self.scenario.defender_speed * self.tau:
            raise _query_error(f"the interception's dash needs the attacker within v_d tau = "
                               f"{self.scenario.defender_speed * self.tau:.6g}, it is {gap:.6g} away "
                               "(did the attacker exceed its speed?)", "state")
        if d.phase == "approach":
            here = project_convex(prev - d.ell * e, np.asarray(self.scenario.domain, float))
            tol = 1e-9 * (1.0 + float(np.max(np.abs(np.asarray(self.scenario.domain, float)))))
            if math.hypot(here[0] - pts[2], here[1] - pts[3]) > tol:
                raise _query_error(f"the interception put the defender at ({here[0]!r}, {here[1]!r}) "
                                   "(the previous command's end), not where it is", "state")
        return d


def _state_of(defender: Any) -> dict[str, Any]:
    icpt = defender.intercept
    out: dict[str, Any] = {"cell": defender.cell,
                           "aim": None if defender.aim is None else [float(v) for v in defender.aim],
                           "intercept": None}
    if icpt is not None:
        out["intercept"] = {"mode": icpt.data.mode, "e": [float(v) for v in icpt.e], "ell": float(icpt.ell),
                            "prev": [float(v) for v in icpt.prev], "phase": icpt.phase}
    return out


def _pair(v: Any, what: str) -> list[float]:
    ok = isinstance(v, (list, tuple)) and len(v) == 2 and all(
        isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in v)
    if not ok:
        raise _query_error(f"{what} must be two finite numbers [x, y], got {v!r}", "state")
    return [float(v[0]), float(v[1])]


def _parse_state(state: Any, res: Any) -> tuple[int | None, np.ndarray | None, dict[str, Any] | None]:
    """``(cell, aim, intercept)`` of a state object (None: the start), checked."""
    if state is None:
        return None, None, None
    if not isinstance(state, dict) or set(state) != {"cell", "aim", "intercept"}:
        raise _query_error('must be the "state" object of the previous answer: {"cell": ..., "aim": ..., '
                           f'"intercept": ...}}, got {state!r}', "state")
    cell, aim, icpt = state["cell"], state["aim"], state["intercept"]
    g = res.abstraction.grid
    if cell is not None and (isinstance(cell, bool) or not isinstance(cell, int)
                             or not 0 <= cell < g.size or not g.defender[cell]):
        raise _query_error(f"cell must be null or a defender cell of this strategy, got {cell!r}", "state")
    aim = None if aim is None else np.array(_pair(aim, "aim"))
    if icpt is None:
        return cell, aim, None
    if not isinstance(icpt, dict) or set(icpt) != {"mode", "e", "ell", "prev", "phase"} \
            or icpt["mode"] not in ("direct", "dash") or icpt["phase"] not in _PHASES:
        raise _query_error(f"intercept must be null or the previous answer's object, got {icpt!r}", "state")
    e, prev, ell = _pair(icpt["e"], "intercept.e"), _pair(icpt["prev"], "intercept.prev"), icpt["ell"]
    if not (isinstance(ell, (int, float)) and not isinstance(ell, bool) and math.isfinite(ell) and ell >= 0) \
            or abs(math.hypot(*e) - 1.0) > 1e-9:
        raise _query_error("intercept.ell must be a number >= 0 and intercept.e a unit vector", "state")
    return cell, aim, {**icpt, "e": e, "prev": prev, "ell": float(ell)}
