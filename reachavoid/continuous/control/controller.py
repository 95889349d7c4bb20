"""The defender's per-period controller of the continuous game: one small convex program a period.

Model
-----
The defender is a single integrator ``x' = u`` with ``|u| <= v`` (``|.|`` the
Euclidean norm, or ``|.|_inf`` with ``norm="box"``). At a sampling instant
``t0`` it is at the exact position ``p`` and commits to a motion over
``[t0, t0 + tau]``: it runs along a polyline at full speed ``v`` (in the chosen
norm) and then holds still until ``t0 + tau``. One period is one
:class:`Motion`; every leg of it is a straight segment. With ``R = v * tau``,
a motion whose legs have total length ``<= R`` in the norm respects the speed
bound and ends by ``t0 + tau``.

Cell move
---------
The finite abstraction moves the defender from its cell ``D`` to a cell ``C``
(convex polygons). The abstraction allows the move ``D -> C`` iff

    (M1)  max over p in D of dist(p, C) <= R,  and
    (M2)  conv(D ∪ C) meets no obstacle interior

(``dist`` in the norm of the speed bound); with an arena the controller also
checks that both cells lie in the (convex) domain, so that ``conv(D ∪ C)`` does
too. The program, for the exact position ``p``, is::

    minimise    |q - g|_2
    subject to  A_C q <= b_C,   |q - p| <= R

with ``g`` a goal (default: the centroid of ``C``; the caller may pass a point
toward the attacker). The defender then runs along ``[p, q]``.

**Lemma (cell move).** If (M1) and (M2) hold and ``p in D``, the program is
feasible, and for every feasible ``q`` the motion along ``[p, q]`` at speed
``v`` ends in ``C`` by ``t0 + tau``, respects the speed bound and meets no
obstacle interior.

*Proof.* ``dist(p, C) <= max_{p' in D} dist(p', C) <= R`` by (M1), and the
minimum of ``|q - p|`` over the closed convex set ``C`` is attained, so some
``q in C`` has ``|q - p| <= R``: the program is feasible. For any feasible
``q``, the motion takes ``|q - p| / v <= tau`` at speed ``v``. ``p in D`` and
``q in C`` lie in the convex set ``conv(D ∪ C)``, hence so does the segment
``[p, q]``, which by (M2) meets no obstacle interior. ∎

*Checking (M1) exactly.* ``x -> dist(x, C)`` is convex (the distance to a
convex set, in any norm), so its maximum over the polygon ``D`` is attained at
a vertex of ``D``: (M1) holds iff ``dist(w, C) <= R`` for every vertex ``w``
of ``D``. :meth:`DefenderController.check_cell_move` computes exactly this (in
closed form for the Euclidean norm, by a linear program for the box) and tests
(M2) on the hull of the vertices of ``D`` and ``C``.

Guard mode
----------
The terminal "guard" certificate needs the defender to run to an aim point
``a`` (the target's centre, or the next waypoint of a shortest path) at full
speed and hold there. Given a convex region ``K`` known to be obstacle-free
(``K`` defaults to the segment ``[p, a]``, which the controller checks), the
program is::

    minimise    (|q - a|_2 - hold)^+  +  w |q - p|_2
    subject to  q in K,   |q - p| <= R

with a tiny ``w`` so that, once within ``hold`` of ``a``, the defender does
not move. For ``K = [p, a]`` (written ``q = p + lam (a - p)``, ``lam in [0, 1]``),
the minimiser with ``hold = 0`` is the point of ``[p, a]`` at distance
``min(R, |a - p|)`` from ``p``: full speed toward ``a``, so the defender's
distance to ``a`` at time ``t0 + s`` is ``max(0, |a - p| - v s)`` in the norm,
exactly as the guard lemma assumes. ``[p, q] ⊂ K`` by convexity, so the leg is
obstacle-free.

Run-time checks
---------------
Every precondition is checked and its failure raises
:class:`~reachavoid.common.errors.ControlError` (never an assert): ``p in D`` (up to
``1e-9`` times the scale), (M1), (M2), the freeness of ``K``. The solver's
answer is then checked a posteriori: ``q in C`` (or ``K``) up to ``1e-9``
times the scale, ``|q - p| <= R (1 + 1e-9)`` and the leg obstacle-free. In the
tight case of (M1) (``dist(p, C) = R`` up to round-off) an interior-point
solver may return a point slightly outside the ball; the controller then uses
the exact nearest point of ``C`` (closed form, or a linear program for the
box), feasible by the lemma, and says so in :attr:`Motion.status`
(``"nearest"``). An abstraction that decides (M1) with a margin (a move is
allowed only if the worst vertex is within ``R - eps``) passes these checks
whenever it allows a move.

The programs are built once per process (per kind, norm and number of
half-planes, padded to a power of two by repeating a row) and shared by every
controller, with the cell, the position, the goal and the reach as
:class:`cvxpy.Parameter` s (DPP); a re-solve costs about 2 ms.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.common.errors import ControlError, SpecError
from reachavoid.continuous.model.arena import NORMS, Arena, halfspaces, speed_norm

__all__ = ["Motion", "DefenderController", "chain", "nearest_point", "position_tolerance"]

_REL = 1e-9  # relative tolerance of the a-posteriori checks
_SHRINK = 1e-7  # relative tightening of the ball in the programs
_HOLD_WEIGHT = 1e-4


def position_tolerance(scale: float) -> float:
    """The largest error the a-posteriori checks let through in a position, at ``scale``.

    An end point may lie ``_REL * scale`` outside its cell (or region), and a leg may
    exceed the reach by the factor ``1 + _REL`` (a reach is below the scale); the
    certificates' slack delta must be well above this (docs/SEMANTICS.md, "Slack").
    """
    return 2 * _REL * scale
_SOLVED = ("optimal", "optimal_inaccurate")


@dataclass(frozen=True)
class Motion:
    """The committed motion of one period: legs at full speed, then hold (arrays read-only).

    Attributes
    ----------
    times
        ``(k + 1,)`` increasing instants from ``t0`` to ``t0 + tau``.
    points
        ``(k + 1, 2)`` positions at those instants; linear in between.
    mode
        ``"cell"``, ``"guard"`` or ``"stay"``.
    status
        ``"optimal"``, ``"optimal_inaccurate"`` (checks passed), ``"nearest"``
        (the exact nearest point, see the module docstring) or ``"exact"``.
    solve_ms
        Wall-clock milliseconds of the program(s) and checks.
    """

    times: np.ndarray
    points: np.ndarray
    mode: str
    status: str
    solve_ms: float

    @property
    def start(self) -> np.ndarray:
        """Position at the start of the period."""
        return self.points[0]

    @property
    def end(self) -> np.ndarray:
        """Position at the end of the period."""
        return self.points[-1]

    def position(self, t: float) -> np.ndarray:
        """Position at time ``t`` (clamped to the period)."""
        t = min(max(t, float(self.times[0])), float(self.times[-1]))
        return np.array(
            [np.interp(t, self.times, self.points[:, 0]), np.interp(t, self.times, self.points[:, 1])]
        )

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "times": self.times.tolist(),
            "points": self.points.tolist(),
            "mode": self.mode,
            "status": self.status,
            "solve_ms": self.solve_ms,
        }


def _motion(
    legs: list[np.ndarray], t0: float, tau: float, speed: float, norm: str, mode: str,
    status: str, start: float,
) -> Motion:
    """Legs ``[p0, p1, ...]`` traversed at ``speed``, then hold until ``t0 + tau``.

    A leg shorter than ``1e-12`` times the scale is dropped (the robot stays),
    so that no leg has a duration below the time resolution; the end point
    moves by at most that much, far inside the ``1e-9`` tolerance of the checks.
    """
    pts = [legs[0]]
    times = [t0]
    for q in legs[1:]:
        d = float(speed_norm(q - pts[-1], norm))
        if d <= 1e-12 * (1.0 + float(np.max(np.abs(q)))) or times[-1] + d / speed == times[-1]:
            continue
        pts.append(q)
        times.append(times[-1] + d / speed)
    end = t0 + tau
    if times[-1] > end or end - times[-1] <= 1e-12 * max(1.0, abs(end)):
        times[-1] = end  # arrival at the end, up to the tolerance of the checks
    if times[-1] < end:
        pts.append(pts[-1])
        times.append(end)
    T = np.asarray(times, float)
    P = np.asarray(pts, float)
    T.setflags(write=False)
    P.setflags(write=False)
    return Motion(T, P, mode, status, (time.perf_counter() - start) * 1e3)


def chain(motions: list[Motion]) -> Motion:
    """One motion from consecutive ones (each starting where and when the previous ends)."""
    if not motions:
        raise ControlError("chain: no motions")
    times = [motions[0].times]
    points = [motions[0].points]
    for prev, m in zip(motions, motions[1:]):
        if not (np.array_equal(prev.end, m.start) and prev.times[-1] == m.times[0]):
            raise ControlError("chain: a motion does not start where the previous one ends")
        times.append(m.times[1:])
        points.append(m.points[1:])
    T, P = np.concatenate(times), np.vstack(points)
    T.setflags(write=False)
    P.setflags(write=False)
    status = ",".join(sorted({m.status for m in motions}))
    return Motion(T, P, motions[0].mode, status, float(sum(m.solve_ms for m in motions)))


@dataclass
class _Program:
    problem: Any
    params: dict[str, Any]
    q: Any


@dataclass(frozen=True)
class DefenderController:
    """Convex programs for the defender's motion over one sampling period.

    Parameters
    ----------
    speed
        ``v_d > 0``.
    tau
        Sampling period ``> 0``; the reach per period is ``R = speed * tau``.
    norm
        ``"disk"`` or ``"box"`` (the speed bound's norm).
    arena
        Optional :class:`~reachavoid.continuous.model.arena.Arena` whose obstacles
        and domain the legs are checked against (``None``: the open plane).

    Raises
    ------
    SpecError
        If a parameter is out of range.
    """

    speed: float
    tau: float
    norm: str = "disk"
    arena: Arena | None = None

    def __post_init__(self) -> None:
        for name in ("speed", "tau"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise SpecError(f"must be a finite number > 0, got {value!r}", field=name)
        if self.norm not in NORMS:
            raise SpecError(f"must be one of {NORMS}, got {self.norm!r}", field="norm")

    @property
    def reach(self) -> float:
        """``R = speed * tau``: the largest displacement in one period."""
        return self.speed * self.tau

    # ------------------------------------------------------------ cell move

    def check_cell_move(self, source: np.ndarray, dest: np.ndarray) -> None:
        """Raise :class:`ControlError` unless (M1) and (M2) hold for ``source -> dest``.

        ``source`` and ``dest`` are the vertices of convex polygons.
        """
        _hs(dest, "dest")
        V = np.asarray(source, float)
        _hs(V, "source")
        R = self.reach
        worst = max(_dist(w, dest, self.norm) for w in V)
        if worst > R * (1 + _REL):
            raise ControlError(
                f"cell move: (M1) fails: a vertex of the source is {worst:.6g} from the "
                f"destination, more than the reach v*tau = {R:.6g}"
            )
        if self.arena is not None:
            if not all(self.arena.in_domain(v) for v in np.vstack([V, dest])):
                raise ControlError("cell move: a vertex of the cells lies outside the domain")
            if not self.arena.polygon_free(np.vstack([V, dest])):
                raise ControlError("cell move: (M2) fails: conv(source ∪ dest) meets an obstacle")

    def move_to_cell(
        self,
        p: np.ndarray,
        source: np.ndarray,
        dest: np.ndarray,
        *,
        goal: np.ndarray | None = None,
        t0: float = 0.0,
    ) -> Motion:
        """Motion from ``p`` (in the polygon ``source``) into the polygon ``dest`` within ``tau``.

        Guarantees (checked): the end point is in ``dest`` (up to ``1e-9`` of
        the scale), the leg ``[p, q]`` is at most ``R`` long and, with an arena,
        obstacle-free. ``goal`` (default the centroid of ``dest``) is the point
        ``q`` is pulled toward.

        Raises
        ------
        ControlError
            If ``p`` is not in ``source``, (M1) or (M2) fails, or the solver fails.
        """
        start = time.perf_counter()
        p = np.asarray(p, float)
        As, bs = _hs(source, "source")
        scale = _scale(source, dest, p)
        if np.max(As @ p - bs) > _REL * scale:
            raise ControlError(f"cell move: position {p.tolist()} is not in the source cell")
        self.check_cell_move(source, dest)
        A, b = _hs(dest, "dest")
        g = np.asarray(dest, float).mean(axis=0) if goal is None else np.asarray(goal, float)
        Ap, bp = _padded(A, b - 100 * _REL * scale)
        prog = self._program("cell", len(bp))
        # Tightened by 1e-7 of the scale so that round-off keeps q inside C.
        prog.params["A"].value, prog.params["b"].value = Ap, bp
        prog.params["p"].value, prog.params["g"].value = p, g
        q, status = self._solve(prog)
        if q is None or not self._ok(q, p, A, b, scale):
            q, status = nearest_point(p, dest, self.norm), "nearest"
            if not self._ok(q, p, A, b, scale):
                raise ControlError(
                    f"cell move: the nearest point of the destination is "
                    f"{float(speed_norm(q - p, self.norm)):.6g} away, reach {self.reach:.6g}"
                )
        self._check_leg(p, q, "cell move")
        return _motion([p, q], t0, self.tau, self.speed, self.norm, "cell", status, start)

    # ------------------------------------------------------------ guard

    def guard(
        self,
        p: np.ndarray,
        aim: np.ndarray,
        *,
        hold: float = 0.0,
        region: np.ndarray | None = None,
        t0: float = 0.0,
        budget: float | None = None,
    ) -> Motion:
        """Full speed toward ``aim``, holding once within ``hold`` of it (module docstring).

        Parameters
        ----------
        p, aim
            Current position and aim point.
        hold
            Radius ``>= 0`` within which the defender stays put.
        region
            Vertices of a convex obstacle-free polygon containing ``p`` that the
            end point must stay in; default the segment ``[p, aim]``.
        budget
            Fraction of the period available (default 1): the leg is at most
            ``budget * R`` long and the motion lasts ``budget * tau``.

        Raises
        ------
        ControlError
            If the segment (or ``region``) meets an obstacle or does not contain
            ``p``, or the solver fails.
        """
        start = time.perf_counter()
        p, a = np.asarray(p, float), np.asarray(aim, float)
        frac = 1.0 if budget is None else float(budget)
        if not 0.0 < frac <= 1.0:
            raise ControlError(f"guard: budget must be in (0, 1], got {budget!r}")
        R = self.reach * frac
        prog, A, b, scale = self._guard_program(p, a, region)
        if float(np.hypot(*(a - p))) <= hold:  # within hold of the aim: the program's minimiser is p itself
            self._check_leg(p, p, "guard")  # (solved, the tiny weight on |q - p| leaves ~1e-4 of play)
            return _motion([p, p], t0, self.tau * frac, self.speed, self.norm, "guard", "hold", start)
        prog.params["p"].value, prog.params["g"].value = p, a
        # The segment's answer is clipped to the reach exactly; the region's is tightened.
        prog.params["hold"].value = float(hold)
        prog.params["R"].value = R if region is None else R * (1 - _SHRINK)
        q, status = self._solve(prog)
        if q is None:
            raise ControlError(f"guard: solver status {status}")
        if region is None:  # project onto the segment exactly
            q = _on_segment(p, a, q, R, self.norm)
        elif float(speed_norm(q - p, self.norm)) > R * (1 + _REL):
            raise ControlError("guard: the solution exceeds the reach")
        elif np.max(A @ q - b) > _REL * scale:
            raise ControlError("guard: the solution leaves the region")
        self._check_leg(p, q, "guard")
        return _motion([p, q], t0, self.tau * frac, self.speed, self.norm, "guard", status, start)

    # ------------------------------------------------------------ internals

    def _guard_program(self, p: np.ndarray, a: np.ndarray, region: np.ndarray | None) -> tuple:
        """The guard's program, on the free segment ``[p, a]`` or in the convex ``region``; the
        region's half-planes and scale (None on the segment)."""
        A = b = scale = None
        if region is None:
            if self.arena is not None and not self.arena.segment_free(p, a):
                raise ControlError(f"guard: the segment {p.tolist()} -> {a.tolist()} is not free")
            prog = self._program("segment", 0)
            prog.params["d"].value = a - p
        else:
            A, b = _hs(region, "region")
            scale = _scale(region, region, p)
            if np.max(A @ p - b) > _REL * scale:
                raise ControlError(f"guard: position {p.tolist()} is not in the region")
            if self.arena is not None and not self.arena.polygon_free(np.asarray(region)):
                raise ControlError("guard: the region meets an obstacle")
            # Tightened like the cell move; p itself stays feasible (the hold term).
            Ap, bp = _padded(A, np.maximum(b - 100 * _REL * scale, A @ p))
            prog = self._program("region", len(bp))
            prog.params["A"].value, prog.params["b"].value = Ap, bp
        return prog, A, b, scale


    def _ok(self, q: np.ndarray, p: np.ndarray, A: np.ndarray, b: np.ndarray, scale: float) -> bool:
        inside = np.max(A @ q - b) <= _REL * scale
        return bool(inside and float(speed_norm(q - p, self.norm)) <= self.reach * (1 + _REL))

    def _check_leg(self, p: np.ndarray, q: np.ndarray, what: str) -> None:
        if self.arena is not None and not self.arena.segment_free(p, q):
            raise ControlError(f"{what}: the leg {p.tolist()} -> {q.tolist()} is not free")

    def _program(self, kind: str, m: int) -> _Program:
        key = (kind, m, self.norm)
        if key not in _PROGRAMS:
            _PROGRAMS[key] = _build(kind, m, self.norm)
        prog = _PROGRAMS[key]
        if kind == "cell":
            prog.params["R"].value = self.reach * (1 - _SHRINK)
        return prog

    def _solve(self, prog: _Program) -> tuple[np.ndarray | None, str]:
        import cvxpy as cp

        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                prog.problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError as exc:
            return None, f"solver_error: {exc}"
        status = str(prog.problem.status)
        if status not in _SOLVED or prog.q.value is None:
            return None, status
        return np.asarray(prog.q.value, float).reshape(2), status


#: Programs shared by every controller, by (kind, half-planes, norm); all data are parameters.
_PROGRAMS: dict[tuple[str, int, str], _Program] = {}


def _build(kind: str, m: int, norm: str) -> _Program:
    """A DPP program of the given kind (module docstring) with ``m`` half-planes."""
    import cvxpy as cp

    ord_ = "inf" if norm == "box" else 2
    p, g = cp.Parameter(2, name="p"), cp.Parameter(2, name="g")
    params: dict[str, Any] = {"p": p, "g": g}
    if kind == "segment":
        d = cp.Parameter(2, name="d")
        lam = cp.Variable(name="lam")
        q = p + lam * d
        cons = [lam >= 0, lam <= 1]
        params["d"] = d
    else:
        q = cp.Variable(2, name="q")
        A, b = cp.Parameter((m, 2), name="A"), cp.Parameter(m, name="b")
        cons = [A @ q <= b]
        params.update(A=A, b=b)
    if kind == "cell":
        reach = cp.Parameter(nonneg=True, name="R")
        params["R"] = reach
        cons.append(cp.norm(q - p, ord_) <= reach)
        obj = cp.norm(q - g, 2)
    else:
        hold, reach = cp.Parameter(nonneg=True, name="hold"), cp.Parameter(nonneg=True, name="R")
        params.update(hold=hold, R=reach)
        cons.append(cp.norm(q - p, ord_) <= reach)
        obj = cp.pos(cp.norm(q - g, 2) - hold) + _HOLD_WEIGHT * cp.norm(q - p, 2)
    prob = cp.Problem(cp.Minimize(obj), cons)
    if not prob.is_dpp():  # pragma: no cover - a programming error
        raise ControlError(f"program {kind!r} is not DPP")
    if kind == "segment":
        return _Program(prob, params, _SegmentPoint(p, lam, d))
    return _Program(prob, params, q)


@dataclass
class _SegmentPoint:
    """``q = p + lam d`` with a ``.value`` like a cvxpy variable."""

    p: Any
    lam: Any
    d: Any

    @property
    def value(self) -> np.ndarray | None:
        if self.lam.value is None:
            return None
        return np.asarray(self.p.value) + float(self.lam.value) * np.asarray(self.d.value)


def _on_segment(p: np.ndarray, a: np.ndarray, q: np.ndarray, R: float, norm: str) -> np.ndarray:
    """``q`` moved onto ``[p, a]`` (it is there up to round-off) and within the reach ``R``."""
    d = a - p
    dd = float(d @ d)
    if dd == 0.0:
        return p.copy()
    lam = min(1.0, max(0.0, float((q - p) @ d) / dd))
    length = float(speed_norm(d, norm))
    lam = min(lam, R / length)
    return a.copy() if lam == 1.0 else p + lam * d


def _padded(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The half-planes with the last one repeated up to a power of two >= 4 rows.

    A repeated row leaves the polygon unchanged and lets polygons with 3..4,
    5..8, ... sides share one compiled program.
    """
    m = max(4, 1 << (len(b) - 1).bit_length())
    extra = m - len(b)
    return np.vstack([A, np.repeat(A[-1:], extra, axis=0)]), np.concatenate([b, [b[-1]] * extra])


def _hs(vertices: Any, name: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        return halfspaces(np.asarray(vertices, float))
    except SpecError as exc:
        raise ControlError(f"{name}: {exc.detail}") from None


def _scale(a: Any, b: Any, p: np.ndarray) -> float:
    return 1.0 + max(float(np.max(np.abs(a))), float(np.max(np.abs(b))), float(np.max(np.abs(p))))


def _dist(x: np.ndarray, vertices: np.ndarray, norm: str) -> float:
    return float(speed_norm(nearest_point(x, vertices, norm) - x, norm))


def nearest_point(x: np.ndarray, vertices: np.ndarray, norm: str = "disk") -> np.ndarray:
    """A nearest point to ``x`` of the convex polygon with these vertices, in the norm.

    Euclidean: ``x`` itself if inside, else the nearest point over the edges
    (closed form). Box: a linear program (``min t`` s.t. ``|y - x|_inf <= t``).
    """
    x = np.asarray(x, float)
    A, b = _hs(vertices, "polygon")
    if np.max(A @ x - b) <= 0.0:
        return x.copy()
    if norm == "box":
        from scipy.optimize import linprog

        m = len(b)
        # variables (y1, y2, t): y - x <= t, x - y <= t, A y <= b
        A_ub = np.vstack([
            np.hstack([np.eye(2), -np.ones((2, 1))]),
            np.hstack([-np.eye(2), -np.ones((2, 1))]),
            np.hstack([A, np.zeros((m, 1))]),
        ])
        b_ub = np.concatenate([x, -x, b])
        res = linprog([0, 0, 1], A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * 3, method="highs")
        if res.status != 0:
            raise ControlError(f"nearest point (box): linprog: {res.message}")
        return np.asarray(res.x[:2], float)
    V = np.asarray(vertices, float)
    best, best_d = x, math.inf
    for i in range(len(V)):
        u, w = V[i], V[(i + 1) % len(V)]
        e = w - u
        ee = float(e @ e)
        s = 0.0 if ee == 0.0 else min(1.0, max(0.0, float((x - u) @ e) / ee))
        y = u + s * e
        dy = float(np.linalg.norm(y - x))
        if dy < best_d:
            best, best_d = y, dy
    return best
