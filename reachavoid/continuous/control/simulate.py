"""Closed-loop simulation of the continuous reach-avoid game, checked in continuous time.

The round of period ``k`` (instants ``t_k = k tau``):

1. *observe*: both exact positions at ``t_k``;
2. *defender*: the defender policy maps the observation to a committed
   :class:`~reachavoid.continuous.control.controller.Motion` over ``[t_k, t_k + tau]``;
3. *attacker*: the attacker policy, which sees that motion (it knows the
   defender's strategy), returns a polyline ``(times, points)`` over the period;
4. *check*: both motions are merged on the union of their breakpoints, so that
   on each interval both robots move linearly; on each interval the first
   capture instant, the first target entry and the minimum distance are
   computed in closed form (:func:`first_disk_entry` on the relative position,
   the Cyrus-Beck parameter for a polygon target); every leg's speed (in the
   arena's norm) and obstacle-freeness are checked;
5. *resolve*: the attacker wins iff it enters the target at a time ``t`` with no
   capture on ``[0, t]``; a capture at the same instant counts for the
   defender. The game stops at the first event, or at the horizon
   (``"timeout"``, a defender win on the simulated span).

Why closed form: for two points moving linearly on ``[t_i, t_{i+1}]``, the
relative position ``w(s) = w_i + s (w_{i+1} - w_i)`` is linear, so
``|w(s)| <= r`` is a quadratic inequality in ``s``; its smallest root in
``[0, 1]`` is the exact first capture time of the interval, which sampling
could miss between samples.

Violations (speed above the bound by more than a relative ``1e-9``, plus a
displacement of ``1e-12`` times the arena's scale, a leg
meeting an obstacle interior or leaving the domain, a policy returning a
malformed plan) are recorded in :attr:`Play.violations` with the step and the
robot; the outcome is still computed, so a test can assert on both.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from reachavoid.common.errors import SpecError
from reachavoid.continuous.control.controller import Motion
from reachavoid.continuous.model.arena import Arena, first_disk_entry, speed_norm

__all__ = [
    "Observation",
    "AttackerView",
    "AttackerPolicy",
    "DefenderPolicy",
    "SimSettings",
    "PeriodCheck",
    "Play",
    "simulate",
    "check_period",
    "first_capture",
]

OUTCOMES = ("capture", "target", "timeout")
_SPEED_TOL = 1e-9


@dataclass(frozen=True)
class Observation:
    """What the defender sees at a sampling instant."""

    step: int
    time: float
    attacker: np.ndarray
    defender: np.ndarray


@dataclass(frozen=True)
class AttackerView:
    """What the attacker sees for one period: positions and the defender's committed motion.

    ``times`` are the sub-step instants of the period (from ``t0`` to ``t0 + tau``);
    the attacker may use them or return its own breakpoints.
    """

    step: int
    times: np.ndarray
    attacker: np.ndarray
    defender: Motion
    arena: Arena


DefenderPolicy = Callable[[Observation], Motion]


class AttackerPolicy(Protocol):
    """An attacker: ``plan(view)`` returns ``(times, points)`` of a polyline over the period."""

    name: str

    def plan(self, view: AttackerView) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class SimSettings:
    """Sampling period, attacker sub-steps and horizon of a simulation.

    Parameters
    ----------
    tau
        Sampling period ``> 0`` (the defender's).
    substeps
        Attacker sub-steps per period (integer ``>= 1``).
    horizon
        Simulated span ``> 0``; the game stops at the first period boundary at
        or after it.
    check_radius
        A capture counts only at distance ``<= check_radius`` (default ``None``:
        the arena's capture radius r). A strict check ``r - delta / 2`` tests that
        a certified defender keeps its slack (docs/SEMANTICS.md, "Slack").
    """

    tau: float = 0.25
    substeps: int = 5
    horizon: float = 40.0
    check_radius: float | None = None

    def __post_init__(self) -> None:
        for name in ("tau", "horizon"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SpecError(f"must be a finite number > 0, got {v!r}", field=name)
        if not isinstance(self.substeps, int) or isinstance(self.substeps, bool) or self.substeps < 1:
            raise SpecError(f"must be an integer >= 1, got {self.substeps!r}", field="substeps")
        c = self.check_radius
        if c is not None and not (isinstance(c, (int, float)) and math.isfinite(c) and c > 0):
            raise SpecError(f"must be a finite number > 0, got {c!r}", field="check_radius")


@dataclass(frozen=True)
class PeriodCheck:
    """Continuous-time checks of one period (see the module docstring).

    ``times``, ``attacker`` and ``defender`` are both robots on the merged
    breakpoints; ``capture`` and ``entry`` the first instants (or ``None``);
    ``min_distance`` the exact minimum distance over the period.
    """

    times: np.ndarray
    attacker: np.ndarray
    defender: np.ndarray
    capture: float | None
    entry: float | None
    min_distance: float
    violations: tuple[str, ...]


@dataclass(frozen=True)
class Play:
    """A simulated game (arrays read-only); :meth:`to_json` serializes it.

    Attributes
    ----------
    times, attacker, defender
        Merged breakpoints up to the end of the game and both robots there
        (linear in between).
    outcome
        ``"capture"``, ``"target"`` or ``"timeout"``.
    winner
        ``"attacker"`` iff the outcome is ``"target"``.
    end_time
        Instant of the event (or the horizon).
    min_distance
        Exact minimum distance between the robots over the play.
    violations
        Speed, obstacle, domain and plan violations, ``"step k: robot: what"``.
    solve_ms
        Per period, the defender policy's wall-clock milliseconds.
    modes
        Per period, the defender motion's mode.
    policy
        The attacker policy's name.
    """

    times: np.ndarray
    attacker: np.ndarray
    defender: np.ndarray
    outcome: str
    winner: str
    end_time: float
    min_distance: float
    violations: tuple[str, ...]
    solve_ms: tuple[float, ...]
    modes: tuple[str, ...]
    policy: str
    settings: SimSettings
    capture_radius: float = math.nan
    target_gap: float = math.nan

    @property
    def end_distance(self) -> float:
        """The robots' distance at the end of the play."""
        return float(np.linalg.norm(self.attacker[-1] - self.defender[-1]))

    @property
    def slack(self) -> float:
        """How far the play stayed from an attacker win (docs/SEMANTICS.md, "Slack").

        Capture or target entry: ``r - end_distance`` (a capture under a strict
        check radius has slack >= r - check_radius; an entry with slack > 0 means
        the defender was within r but lost the certificate's slack). Timeout: the
        attacker's closest approach to the target.
        """
        if self.outcome == "timeout":
            return self.target_gap
        return self.capture_radius - self.end_distance

    @property
    def checks(self) -> dict[str, bool]:
        """Which continuous checks passed."""
        v = self.violations
        return {
            "attacker_speed": not any("attacker: speed" in s for s in v),
            "defender_speed": not any("defender: speed" in s for s in v),
            "attacker_free": not any("attacker: leg" in s for s in v),
            "defender_free": not any("defender: leg" in s for s in v),
            "plans": not any("plan" in s for s in v),
        }

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict (lists of floats)."""
        return {
            "outcome": self.outcome,
            "winner": self.winner,
            "end_time": self.end_time,
            "min_distance": self.min_distance,
            "end_distance": self.end_distance,
            "slack": self.slack,
            "slack_kind": "target_gap" if self.outcome == "timeout" else "r - end_distance",
            "check_radius": self.settings.check_radius,
            "policy": self.policy,
            "tau": self.settings.tau,
            "substeps": self.settings.substeps,
            "horizon": self.settings.horizon,
            "checks": self.checks,
            "violations": list(self.violations),
            "solve_ms": list(self.solve_ms),
            "modes": list(self.modes),
            "times": self.times.tolist(),
            "attacker": self.attacker.tolist(),
            "defender": self.defender.tolist(),
        }


# ---------------------------------------------------------------- one period


def _interp(times: np.ndarray, points: np.ndarray, at: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(at, times, points[:, 0]), np.interp(at, times, points[:, 1])])


def _leg_violations(
    arena: Arena, times: np.ndarray, points: np.ndarray, speed: float, who: str, step: int
) -> list[str]:
    """Speed and freeness of every leg of a polyline."""
    out: list[str] = []
    for i in range(len(times) - 1):
        a, b = points[i], points[i + 1]
        dt = float(times[i + 1] - times[i])
        d = float(speed_norm(b - a, arena.norm))
        if d > speed * dt * (1 + _SPEED_TOL) + 1e-12 * arena.scale:
            out.append(f"step {step}: {who}: speed {d / dt if dt > 0 else math.inf:.6g} > {speed:.6g}"
                       f" at t = {times[i]:.6g}")
        if not arena.segment_free(a, b):
            out.append(f"step {step}: {who}: leg {a.tolist()} -> {b.tolist()} meets an obstacle "
                       f"or leaves the domain at t = {times[i]:.6g}")
    return out


def _plan_violations(
    times: np.ndarray, points: np.ndarray, t0: float, t1: float, start: np.ndarray, who: str,
    step: int,
) -> list[str]:
    if times.ndim != 1 or points.shape != (len(times), 2) or len(times) < 2:
        return [f"step {step}: {who}: plan has shapes {times.shape}, {points.shape}"]
    bad = []
    if times[0] != t0 or times[-1] != t1 or np.any(np.diff(times) < 0):
        bad.append(f"step {step}: {who}: plan times must increase from {t0} to {t1}")
    if not np.allclose(points[0], start, rtol=0, atol=1e-12):
        bad.append(f"step {step}: {who}: plan starts at {points[0].tolist()}, not {start.tolist()}")
    if not np.all(np.isfinite(points)):
        bad.append(f"step {step}: {who}: plan has non-finite points")
    return bad


def first_capture(wa: np.ndarray, wb: np.ndarray, r: float) -> tuple[float | None, float]:
    """First ``s in [0, 1]`` with ``|wa + s (wb - wa)| <= r`` (or ``None``) and the minimum norm."""
    s = first_disk_entry(wa, wb, np.zeros(2), r)
    d = wb - wa
    dd = float(d @ d)
    smin = 0.0 if dd == 0.0 else min(1.0, max(0.0, -float(wa @ d) / dd))
    return s, float(np.linalg.norm(wa + smin * d))


def check_period(
    arena: Arena,
    step: int,
    a_times: np.ndarray,
    a_points: np.ndarray,
    motion: Motion,
    period: tuple[float, float] | None = None,
    starts: tuple[np.ndarray, np.ndarray] | None = None,
    radius: float | None = None,
) -> PeriodCheck:
    """Continuous-time checks of one period (module docstring, step 4).

    ``period`` is ``(t0, t0 + tau)`` (default: the motion's own span) and
    ``starts`` the robots' positions at ``t0`` (default: the plans' first
    points); both plans must span the period from those positions.
    """
    t0, t1 = period if period is not None else (float(motion.times[0]), float(motion.times[-1]))
    xa, xd = starts if starts is not None else (a_points[0], motion.start)
    bad = _plan_violations(a_times, a_points, t0, t1, xa, "attacker plan", step)
    bad += _plan_violations(motion.times, motion.points, t0, t1, xd, "defender plan", step)
    if any("shapes" in b for b in bad):
        return PeriodCheck(np.array([t0]), motion.start[None], motion.start[None], None, None,
                           math.inf, tuple(bad))
    bad += _leg_violations(arena, a_times, a_points, arena.attacker_speed, "attacker", step)
    bad += _leg_violations(arena, motion.times, motion.points, arena.defender_speed, "defender",
                           step)
    T = np.unique(np.concatenate([a_times, motion.times]))
    A = _interp(a_times, a_points, T)
    D = _interp(motion.times, motion.points, T)
    capture = entry = None
    dmin = math.inf
    for i in range(len(T) - 1):
        s, m = first_capture(A[i] - D[i], A[i + 1] - D[i + 1],
                             arena.capture_radius if radius is None else radius)
        dmin = min(dmin, m)
        if s is not None and capture is None:
            capture = float(T[i] + s * (T[i + 1] - T[i]))
        e = arena.first_target_entry(A[i], A[i + 1])
        if e is not None and entry is None:
            entry = float(T[i] + e * (T[i + 1] - T[i]))
        if capture is not None or entry is not None:
            break
    if len(T) == 1:
        dmin = float(np.linalg.norm(A[0] - D[0]))
    return PeriodCheck(T, A, D, capture, entry, dmin, tuple(bad))


# ---------------------------------------------------------------- the loop


def _observe(step: int, t: float, xa: np.ndarray, xd: np.ndarray) -> Observation:
    return Observation(step, t, xa.copy(), xd.copy())


def _defender_step(policy: DefenderPolicy, obs: Observation) -> tuple[Motion, float]:
    start = time.perf_counter()
    motion = policy(obs)
    return motion, (time.perf_counter() - start) * 1e3


def _attacker_step(
    policy: AttackerPolicy, arena: Arena, step: int, t0: float, xa: np.ndarray, motion: Motion,
    settings: SimSettings,
) -> tuple[np.ndarray, np.ndarray]:
    times = np.linspace(t0, t0 + settings.tau, settings.substeps + 1)
    T, P = policy.plan(AttackerView(step, times, xa.copy(), motion, arena))
    return np.asarray(T, float), np.asarray(P, float)


def _resolve(chk: PeriodCheck) -> tuple[str | None, float | None]:
    """The period's event: capture wins ties (module docstring, step 5)."""
    if chk.capture is not None and (chk.entry is None or chk.capture <= chk.entry):
        return "capture", chk.capture
    if chk.entry is not None:
        return "target", chk.entry
    return None, None


def _cut(chk: PeriodCheck, t_end: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The period's samples up to ``t_end`` (with the point at ``t_end``)."""
    keep = chk.times < t_end
    T = np.append(chk.times[keep], t_end)
    return T, _interp(chk.times, chk.attacker, T), _interp(chk.times, chk.defender, T)


def simulate(
    arena: Arena,
    attacker_start: np.ndarray,
    defender_start: np.ndarray,
    defender: DefenderPolicy,
    attacker: AttackerPolicy,
    settings: SimSettings = SimSettings(),
) -> Play:
    """Play the game in closed loop until the first event or the horizon (module docstring).

    The defender policy's motion must span exactly one period ``settings.tau``
    from the observation's time.
    """
    xa = np.asarray(attacker_start, float).copy()
    xd = np.asarray(defender_start, float).copy()
    TT, AA, DD = [np.array([0.0])], [xa[None]], [xd[None]]
    violations: list[str] = []
    solve_ms: list[float] = []
    modes: list[str] = []
    dmin = float(np.linalg.norm(xa - xd))
    radius = arena.capture_radius if settings.check_radius is None else settings.check_radius
    outcome, t_event = ("capture", 0.0) if dmin <= radius else (None, None)
    if outcome is None and arena.in_target(xa):
        outcome, t_event = "target", 0.0
    steps = math.ceil(settings.horizon / settings.tau - 1e-12)
    for k in range(steps if outcome is None else 0):
        t0 = k * settings.tau
        motion, ms = _defender_step(defender, _observe(k, t0, xa, xd))
        solve_ms.append(ms)
        modes.append(motion.mode)
        a_t, a_p = _attacker_step(attacker, arena, k, t0, xa, motion, settings)
        chk = check_period(arena, k, a_t, a_p, motion, (t0, t0 + settings.tau), (xa, xd), radius)
        violations += chk.violations
        dmin = min(dmin, chk.min_distance)
        outcome, t_event = _resolve(chk)
        T, A, D = _cut(chk, t_event if t_event is not None else float(chk.times[-1]))
        TT.append(T[1:])
        AA.append(A[1:])
        DD.append(D[1:])
        if outcome is not None or len(chk.times) == 1:
            break
        xa, xd = A[-1].copy(), D[-1].copy()
    times, a_xy, d_xy = np.concatenate(TT), np.vstack(AA), np.vstack(DD)
    for arr in (times, a_xy, d_xy):
        arr.setflags(write=False)
    outcome = outcome or "timeout"
    return Play(
        times=times, attacker=a_xy, defender=d_xy, outcome=outcome,
        winner="attacker" if outcome == "target" else "defender",
        end_time=float(t_event if t_event is not None else times[-1]),
        min_distance=dmin, violations=tuple(violations), solve_ms=tuple(solve_ms),
        modes=tuple(modes), policy=str(getattr(attacker, "name", type(attacker).__name__)),
        settings=settings, capture_radius=arena.capture_radius,
        target_gap=min(arena.target_gap(p) for p in a_xy),
    )
