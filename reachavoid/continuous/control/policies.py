"""Attacker and reference defender policies of the continuous game.

Attackers (each ``plan(view)`` returns a polyline ``(times, points)`` over the
period, at speed ``<= v_a`` in the arena's norm, every leg in the free space):

* :class:`StraightAttacker` - full speed along a shortest free path to the
  target (the straight segment in the open plane; a visibility-graph path
  around obstacles);
* :class:`EvasiveAttacker` - per sub-step, the heading that maximises progress
  toward the target plus the *reach margin* ``|x_a - x_d(t)| - r`` against the
  defender's committed motion, capped so that it runs straight when safe;
* :class:`RandomAttacker` - a random walk of headings (seeded);
* :class:`DiagonalAttacker` - both axes at full speed toward the next
  waypoint (the worst case under the box bound: Euclidean speed ``v sqrt(2)``);
* :class:`PathAttacker` - full Euclidean speed along a given polyline (the run of
  the attacker's certificate, :func:`reachavoid.continuous.solve.escape.escape_paths`);
* :class:`CornerAttacker` - at every sampling instant on a corner of the grid of
  cells (a point of four cell boxes): the reachable corner with the best escape
  margin against the defender's committed end point;
* :class:`AdversarialAttacker` - per period, ``n`` headings (and standing
  still) scored against the defender's committed segment in closed form
  (capture during the period: rejected; target entered first: taken), then by
  the *escape margin* of the straight run from the end point against the
  defender's reach from its end point: ``min_s |p(s) - x_d| - r - v_d s / v_a``
  along the path (positive means the analytic sure-escape criterion holds).

Reference defenders (no synthesis; they drive the simulator's tests):

* :class:`GuardDefender` - the analytic guard: full speed along a shortest path
  to the aim (the target's centre), holding there;
* :class:`ChaserDefender` - full speed toward the attacker's current position;
* :class:`StrategyDefender` - the adaptor for a synthesized strategy: a
  callable maps the observation to a :class:`CellMove` (source and destination
  cell polygons) or a :class:`Guard` (an aim point), and the controller makes
  it a motion (a guard follows a shortest free path to its aim);
* :class:`CellChaserDefender` - on a grid of square cells of side ``h``, moves
  to the admissible cell (conditions (M1), (M2) of
  :mod:`reachavoid.continuous.control.controller`) nearest the attacker, with the cell
  move program: it exercises that program in closed loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reachavoid.common.errors import ControlError
from reachavoid.continuous.control.controller import DefenderController, Motion, chain
from reachavoid.continuous.control.simulate import AttackerView, Observation, first_capture
from reachavoid.continuous.model.arena import Arena, speed_norm

__all__ = [
    "StraightAttacker",
    "EvasiveAttacker",
    "RandomAttacker",
    "AdversarialAttacker",
    "DiagonalAttacker",
    "PathAttacker",
    "CornerAttacker",
    "GuardDefender",
    "ChaserDefender",
    "CellChaserDefender",
    "CellMove",
    "Guard",
    "StrategyDefender",
    "ATTACKERS",
    "escape_margin",
    "escape_margins",
]


# ---------------------------------------------------------------- helpers


def _unit_headings(n: int, norm: str) -> np.ndarray:
    """``n`` unit vectors in the norm (full speed in the box norm reaches its corners)."""
    ang = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    H = np.column_stack([np.cos(ang), np.sin(ang)])
    return H / speed_norm(H, norm)[:, None]


def _walk(path: np.ndarray, dist: float, norm: str) -> np.ndarray:
    """The points of ``path`` within arc length ``dist`` (in the norm), ending at that length."""
    out = [path[0]]
    left = dist
    for q in path[1:]:
        seg = float(speed_norm(q - out[-1], norm))
        if seg <= left:
            out.append(q)
            left -= seg
            if left <= 0:
                break
        else:
            out.append(out[-1] + (q - out[-1]) * (left / seg))
            break
    return np.array(out)


def _timed(points: np.ndarray, t0: float, t1: float, speed: float, norm: str) -> tuple[
        np.ndarray, np.ndarray]:
    """Polyline traversed at ``speed`` from ``t0``, holding until ``t1``."""
    times = [t0]
    pts = [points[0]]
    for q in points[1:]:
        d = float(speed_norm(q - pts[-1], norm))
        if d == 0.0:
            continue
        times.append(min(t1, times[-1] + d / speed))
        pts.append(q)
    if times[-1] < t1:
        times.append(t1)
        pts.append(pts[-1])
    times[-1] = t1
    return np.array(times), np.array(pts)


def _goal(arena: Arena) -> np.ndarray:
    return np.asarray(arena.target_centre, float)


def escape_margin(
    arena: Arena, start: np.ndarray, defender: np.ndarray, samples: int = 64
) -> float:
    """``min_s |p(s) - x_d| - r - v_d s / v_a`` along a shortest path from ``start`` to the target.

    ``s`` is the arc length travelled (Euclidean), sampled at ``samples``
    points per leg up to where the target is reached. Positive: the straight
    run from ``start`` stays out of every defender reach from ``defender``.
    """
    path = arena.shortest_path(start, _goal(arena))
    best, s0 = math.inf, 0.0
    for a, b in zip(path[:-1], path[1:]):
        L = float(np.linalg.norm(b - a))
        u = np.linspace(0.0, 1.0, samples)
        P = a + u[:, None] * (b - a)
        gap = np.array([arena.target_gap(x) for x in P]) if arena.target_polygon is not None else (
            np.linalg.norm(P - arena.target_centre, axis=1) - arena.target_radius)
        inside = np.nonzero(gap <= 0)[0]
        stop = inside[0] + 1 if inside.size else samples
        m = (np.linalg.norm(P[:stop] - defender, axis=1) - arena.capture_radius
             - arena.defender_speed * (s0 + u[:stop] * L) / arena.attacker_speed)
        best = min(best, float(np.min(m)))
        if inside.size:
            break
        s0 += L
    return best


def escape_margins(
    arena: Arena, starts: np.ndarray, defender: np.ndarray, samples: int = 64
) -> np.ndarray:
    """:func:`escape_margin` for each row of ``starts`` (vectorised without obstacles)."""
    starts = np.asarray(starts, float)
    if arena.obstacles or arena.target_polygon is not None:
        return np.array([escape_margin(arena, e, defender, samples) for e in starts])
    c = arena.target_centre
    L = np.maximum(np.linalg.norm(c - starts, axis=1) - arena.target_radius, 0.0)
    u = (c - starts) / np.maximum(np.linalg.norm(c - starts, axis=1), 1e-300)[:, None]
    s = np.linspace(0.0, 1.0, samples)[None, :] * L[:, None]  # arc length, (n, samples)
    P = starts[:, None, :] + s[..., None] * u[:, None, :]
    m = (np.linalg.norm(P - defender, axis=2) - arena.capture_radius
         - arena.defender_speed * s / arena.attacker_speed)
    return np.asarray(np.min(m, axis=1))


# ---------------------------------------------------------------- attackers


@dataclass
class StraightAttacker:
    """Full speed along a shortest free path to the target's centre."""

    name: str = "straight"

    def plan(self, view: AttackerView) -> tuple[np.ndarray, np.ndarray]:
        ar = view.arena
        t0, t1 = float(view.times[0]), float(view.times[-1])
        path = ar.shortest_path(view.attacker, _goal(ar))
        pts = _walk(path, ar.attacker_speed * (t1 - t0), ar.norm)
        return _timed(pts, t0, t1, ar.attacker_speed, ar.norm)


def _step_candidates(
    ar: Arena, x: np.ndarray, headings: np.ndarray, reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """End points of the free legs among ``x + reach * heading`` (and standing still)."""
    ends = np.vstack([x + reach * headings, x[None]])
    ok = ar.segments_free(x, ends)
    return ends[ok], np.nonzero(ok)[0]


@dataclass
class EvasiveAttacker:
    """Per sub-step: progress to the target plus a capped margin against the defender's motion.

    Parameters
    ----------
    headings
        Number of headings tried per sub-step (plus the shortest-path heading).
    cap
        The margin ``|x_a - x_d| - r`` counts up to ``cap`` times the capture radius.
    weight
        Weight of the margin against progress (both in distance units).
    """

    headings: int = 24
    cap: float = 2.0
    weight: float = 1.5
    name: str = "evasive"

    def plan(self, view: AttackerView) -> tuple[np.ndarray, np.ndarray]:
        ar = view.arena
        H = _unit_headings(self.headings, ar.norm)
        x = view.attacker.copy()
        pts = [x]
        for t, t_next in zip(view.times[:-1], view.times[1:]):
            reach = ar.attacker_speed * float(t_next - t)
            path = ar.shortest_path(x, _goal(ar))
            direct = _walk(path, reach, ar.norm)
            cand = np.vstack([H, ((direct[1] - x) / reach)[None]]) if len(direct) > 1 else H
            ends, _ = _step_candidates(ar, x, cand, reach)
            d_next = view.defender.position(float(t_next))
            progress = -np.array([ar.target_gap(e) for e in ends])
            margin = np.linalg.norm(ends - d_next, axis=1) - ar.capture_radius
            score = progress + self.weight * np.minimum(margin, self.cap * ar.capture_radius)
            x = ends[int(np.argmax(score))]
            pts.append(x)
        return np.asarray(view.times, float), np.array(pts)


@dataclass
class RandomAttacker:
    """A random walk of headings: each sub-step turns by a normal angle (std ``turn``)."""

    seed: int = 0
    turn: float = 0.8
    name: str = "random"
    _rng: Any = field(default=None, repr=False)
    _heading: float | None = field(default=None, repr=False)

    def plan(self, view: AttackerView) -> tuple[np.ndarray, np.ndarray]:
        ar = view.arena
        if self._rng is None:
            self._rng = np.random.default_rng(self.seed)
        x = view.attacker.copy()
        if self._heading is None:
            g = _goal(ar) - x
            self._heading = math.atan2(g[1], g[0])
        pts = [x]
        for t, t_next in zip(view.times[:-1], view.times[1:]):
            reach = ar.attacker_speed * float(t_next - t) * float(self._rng.uniform(0.5, 1.0))
            for _ in range(8):
                self._heading += float(self._rng.normal(0.0, self.turn))
                h = np.array([math.cos(self._heading), math.sin(self._heading)])
                e = x + reach * h / float(speed_norm(h, ar.norm))
                if ar.segment_free(x, e):
                    x = e
                    break
            pts.append(x)
        return np.asarray(view.times, float), np.array(pts)


@dataclass
class AdversarialAttacker:
    """``headings`` headings per period against the committed motion, then the escape margin.

    The attacker knows the defender's committed motion for the period; each
    candidate (a straight leg at full speed, or standing still) is checked for
    capture in closed form against it, then scored by :func:`escape_margin`
    from its end point against the defender's end point, minus the remaining
    distance to the target (a tie-break toward progress).

    With ``bend=True`` (opt-in; open arenas with a disk target) it also looks one more
    period ahead: after each candidate, ``bend_headings`` second legs of one
    period, each kept only as far as it provably stays out of the defender's
    reach from its end point, ``|p(t) - x_d| > r + v_d (t - t_1)``, then the
    straight run. The score of the candidate is the best of its straight and
    bent runs' escape margins, so a positive score is a sure escape with at
    most one bend. (Measured against the chaser from 25 random open-square
    starts: the same 18 attacker wins with and without it, at 4x the time; so
    it is off by default.)
    """

    headings: int = 48
    bend: bool = False
    bend_headings: int = 16
    name: str = "adversarial"

    def plan(self, view: AttackerView) -> tuple[np.ndarray, np.ndarray]:
        ar = view.arena
        t0, t1 = float(view.times[0]), float(view.times[-1])
        reach = ar.attacker_speed * (t1 - t0)
        x = view.attacker
        path = ar.shortest_path(x, _goal(ar))
        direct = _walk(path, reach, ar.norm)
        H = _unit_headings(self.headings, ar.norm)
        if len(direct) > 1:
            H = np.vstack([H, ((direct[-1] - x) / reach)[None]])
        ends, _ = _step_candidates(ar, x, H, reach)
        score = self._scores(view, ends, t0, t1)
        best = ends[int(np.argmax(score))]
        return _timed(np.array([x, best]), t0, t1, ar.attacker_speed, ar.norm)

    def _scores(self, view: AttackerView, ends: np.ndarray, t0: float, t1: float) -> np.ndarray:
        """``-inf`` if captured first, ``+inf`` if in the target first, else the escape margin."""
        ar, M, x = view.arena, view.defender, view.attacker
        # Every candidate is one straight leg over the whole period (or a stay),
        # so on the defender's breakpoints both robots move linearly.
        frac = (M.times - t0) / (t1 - t0)
        A = x[None, None, :] + frac[None, :, None] * (ends - x)[:, None, :]  # (n, k, 2)
        W = A - M.points[None]
        dW = W[:, 1:] - W[:, :-1]
        dd = np.maximum(np.einsum("nki,nki->nk", dW, dW), 1e-300)
        smin = np.clip(-np.einsum("nki,nki->nk", W[:, :-1], dW) / dd, 0.0, 1.0)
        dmin = np.min(np.linalg.norm(W[:, :-1] + smin[..., None] * dW, axis=2), axis=1)
        score = escape_margins(ar, ends, M.end)
        if self.bend and not ar.obstacles and ar.target_polygon is None:
            score = np.maximum(score, self._bent(ar, ends, M.end, t1 - t0))
        score -= 1e-3 * np.array([ar.target_gap(e) for e in ends])
        for i, e in enumerate(ends):
            hit = ar.first_target_entry(x, e)
            if dmin[i] > ar.capture_radius:
                if hit is not None:
                    score[i] = math.inf
                continue
            cap = self._first_capture(A[i], M, ar.capture_radius)
            t_hit = None if hit is None else t0 + hit * (t1 - t0)
            if t_hit is not None and (cap is None or t_hit < cap):
                score[i] = math.inf
            elif cap is not None:
                score[i] = -math.inf
        return score

    def _bent(self, ar: Arena, ends: np.ndarray, d: np.ndarray, tau: float) -> np.ndarray:
        """Best escape margin over one more leg of one period from each end point (docstring)."""
        H = _unit_headings(self.bend_headings, ar.norm)
        leg = ar.attacker_speed * tau
        E2 = ends[:, None, :] + leg * H[None, :, :]  # (n, m, 2)
        u = np.linspace(0.0, 1.0, 9)
        P = ends[:, None, None, :] + u[None, None, :, None] * (E2 - ends[:, None, :])[:, :, None, :]
        reach = np.linalg.norm(P - d, axis=3) - ar.capture_radius - ar.defender_speed * tau * u
        safe = np.min(reach, axis=2)  # (n, m): the second leg's margin against the reach
        inside = ar.in_domain_many(E2.reshape(-1, 2)).reshape(E2.shape[:2])
        n, m = E2.shape[:2]
        # Straight run from the second end point, the defender's reach grown by one period.
        esc = escape_margins(ar, E2.reshape(-1, 2), d).reshape(n, m) - ar.defender_speed * tau
        best = np.where(inside, np.minimum(safe, esc), -np.inf)
        return np.asarray(np.max(best, axis=1))

    @staticmethod
    def _first_capture(A: np.ndarray, M: Motion, r: float) -> float | None:
        for i in range(len(M.times) - 1):
            s, _ = first_capture(A[i] - M.points[i], A[i + 1] - M.points[i + 1], r)
            if s is not None:
                return float(M.times[i] + s * (M.times[i + 1] - M.times[i]))
        return None


@dataclass
class DiagonalAttacker:
    """Per sub-step, both axes at once toward the next waypoint of a shortest free path.

    The step is ``sign(w - x)`` per axis (an axis stops once its gap closes),
    scaled to full speed in the arena's norm: under the box bound (|u|_inf <= v)
    it moves at Euclidean speed ``v sqrt(2)`` while both gaps are open, the
    fastest the bound allows, and reaches the waypoint in the L-inf time
    ``|w - x|_inf / v``. If the step would meet an obstacle it takes the
    straight step along the path instead.
    """

    name: str = "diagonal"

    def plan(self, view: AttackerView) -> tuple[np.ndarray, np.ndarray]:
        ar = view.arena
        x = view.attacker.copy()
        pts = [x]
        for t, t_next in zip(view.times[:-1], view.times[1:]):
            reach = ar.attacker_speed * float(t_next - t)
            path = ar.shortest_path(x, _goal(ar))
            gap = path[1] - x if len(path) > 1 else np.zeros(2)
            step = np.sign(gap)
            n = float(speed_norm(step, ar.norm))
            if n > 0:
                step = np.clip(step * reach / n, -np.abs(gap), np.abs(gap))
            e = x + step
            if not ar.segment_free(x, e):
                e = _walk(path, reach, ar.norm)[-1]
            x = e
            pts.append(x)
        return np.asarray(view.times, float), np.array(pts)


@dataclass
class PathAttacker:
    """Full Euclidean speed along ``path`` (its first point is the start), then hold at its end.

    Euclidean speed v_a is also within the box bound (|u|_inf <= |u|_2).
    """

    path: np.ndarray
    name: str = "path"
    _rest: np.ndarray | None = None

    def plan(self, view: AttackerView) -> tuple[np.ndarray, np.ndarray]:
        ar = view.arena
        t0, t1 = float(view.times[0]), float(view.times[-1])
        rest = np.asarray(self.path, float) if self._rest is None else self._rest
        pts = _walk(rest, ar.attacker_speed * (t1 - t0), "disk")
        self._rest = np.vstack([pts[-1:], rest[len(pts) - 1:]])
        return _timed(pts, t0, t1, ar.attacker_speed, "disk")


@dataclass
class CornerAttacker:
    """Sits on a grid corner ``(x0 + j h, y0 + i h)`` at every sampling instant (module docstring)."""

    x0: float
    y0: float
    h: float
    name: str = "corner"

    def plan(self, view: AttackerView) -> tuple[np.ndarray, np.ndarray]:
        ar = view.arena
        t0, t1 = float(view.times[0]), float(view.times[-1])
        x, reach = view.attacker, ar.attacker_speed * (t1 - t0) * (1 - 1e-9)
        k = int(reach / self.h) + 1
        i0, j0 = round((x[1] - self.y0) / self.h), round((x[0] - self.x0) / self.h)
        di, dj = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
        C = np.column_stack([self.x0 + (j0 + dj.ravel()) * self.h, self.y0 + (i0 + di.ravel()) * self.h])
        C = C[speed_norm(C - x, ar.norm) <= reach]
        C = np.array([c for c in C if ar.segment_free(x, c)]).reshape(-1, 2)
        if len(C) == 0:
            return _timed(np.array([x]), t0, t1, ar.attacker_speed, ar.norm)
        best = C[int(np.argmax(escape_margins(ar, C, view.defender.end, 16)))]
        return _timed(np.array([x, best]), t0, t1, ar.attacker_speed, ar.norm)


#: Attacker policy classes by name.
ATTACKERS: dict[str, type] = {
    "straight": StraightAttacker,
    "evasive": EvasiveAttacker,
    "random": RandomAttacker,
    "adversarial": AdversarialAttacker,
    "diagonal": DiagonalAttacker,
}


# ---------------------------------------------------------------- reference defenders


def _follow(
    ctrl: DefenderController, path: np.ndarray, t0: float, hold: float
) -> Motion:
    """Full speed along the waypoints of ``path`` with successive guard programs."""
    motions: list[Motion] = []
    p, frac, t = path[0], 1.0, t0
    for k, w in enumerate(path[1:], start=1):
        last = k == len(path) - 1
        m = ctrl.guard(p, w, hold=hold if last else 0.0, t0=t, budget=frac)
        reached = float(speed_norm(m.end - w, ctrl.norm)) <= 1e-12 * (1 + float(np.max(np.abs(w))))
        if last or not reached:
            motions.append(m)
            break
        # Reached a waypoint early: keep the arrival and continue with the rest of the period.
        arrive = float(m.times[np.argmax(np.all(m.points == m.end, axis=1))])
        motions.append(_truncate(m, arrive))
        frac -= (arrive - t) / ctrl.tau
        p, t = m.end, arrive
        if frac <= 1e-12:
            break
    out = chain(motions)
    end = t0 + ctrl.tau
    if out.times[-1] < end * (1 - 1e-12) - 1e-12:
        out = chain([out, ctrl.guard(out.end, out.end, t0=float(out.times[-1]),
                                     budget=(end - float(out.times[-1])) / ctrl.tau)])
    T = out.times.copy()
    T[-1] = end  # the budgets add up to the period up to round-off
    if np.any(np.diff(T) < 0):
        raise ControlError(f"guard path: the legs overrun the period ({out.times[-1]} > {end})")
    T.setflags(write=False)
    return Motion(T, out.points, out.mode, out.status, out.solve_ms)


def _truncate(m: Motion, t_end: float) -> Motion:
    keep = m.times <= t_end
    T, P = m.times[keep].copy(), m.points[keep].copy()
    T.setflags(write=False)
    P.setflags(write=False)
    return Motion(T, P, m.mode, m.status, m.solve_ms)


@dataclass
class GuardDefender:
    """The analytic guard: full speed along a shortest path to ``aim`` (default the target centre).

    ``hold`` is the radius around ``aim`` within which it stays put.
    """

    controller: DefenderController
    arena: Arena
    aim: np.ndarray | None = None
    hold: float = 0.0

    def __call__(self, obs: Observation) -> Motion:
        aim = _goal(self.arena) if self.aim is None else np.asarray(self.aim, float)
        path = self.arena.shortest_path(obs.defender, aim)
        return _follow(self.controller, path, obs.time, self.hold)


@dataclass
class ChaserDefender:
    """Full speed toward the attacker's position at the sampling instant."""

    controller: DefenderController
    arena: Arena

    def __call__(self, obs: Observation) -> Motion:
        path = self.arena.shortest_path(obs.defender, obs.attacker)
        return _follow(self.controller, path, obs.time, 0.0)


@dataclass
class CellChaserDefender:
    """Cell moves on a grid of squares of side ``h``: the admissible cell nearest the attacker.

    The grid is anchored at the domain's lower-left corner. A cell is
    admissible if it lies in the domain and (M1), (M2) hold; the defender's
    own cell always is (``dist = 0``), so a move always exists.
    """

    controller: DefenderController
    arena: Arena
    h: float

    def _cell(self, i: int, j: int) -> np.ndarray:
        x0, y0 = np.min(self.arena.domain, axis=0)
        x, y = x0 + i * self.h, y0 + j * self.h
        return np.array([[x, y], [x + self.h, y], [x + self.h, y + self.h], [x, y + self.h]])

    def __call__(self, obs: Observation) -> Motion:
        lo = np.min(self.arena.domain, axis=0)
        i, j = (int(v) for v in np.floor((obs.defender - lo) / self.h))
        source = self._cell(i, j)
        k = int(math.ceil(self.controller.reach / self.h)) + 1
        cells = [self._cell(i + di, j + dj) for di in range(-k, k + 1) for dj in range(-k, k + 1)]
        cells.sort(key=lambda C: float(np.linalg.norm(C.mean(axis=0) - obs.attacker)))
        for C in cells:  # the nearest admissible one; the own cell always is
            if not all(self.arena.in_domain(v) for v in C):
                continue
            try:
                self.controller.check_cell_move(source, C)
            except ControlError:
                continue
            return self.controller.move_to_cell(obs.defender, source, C, goal=obs.attacker,
                                                t0=obs.time)
        raise ControlError(f"cell chaser: no admissible cell from {source.tolist()}")


@dataclass(frozen=True)
class CellMove:
    """Decision of a strategy: move from the cell ``source`` into ``dest`` (vertex arrays).

    ``goal`` is the point the controller pulls the end point toward (default
    the centroid of ``dest``).
    """

    source: np.ndarray
    dest: np.ndarray
    goal: np.ndarray | None = None


@dataclass(frozen=True)
class Guard:
    """Decision of a strategy: run to ``aim`` (along a shortest free path) and hold within ``hold``."""

    aim: np.ndarray
    hold: float = 0.0


@dataclass
class StrategyDefender:
    """A defender policy from a decision function (the synthesized strategy's per-state choice).

    ``decide(obs)`` returns a :class:`CellMove` or a :class:`Guard`; a cell move
    goes through :meth:`DefenderController.move_to_cell` (which checks (M1),
    (M2) and the position), a guard through :meth:`DefenderController.guard`
    along :meth:`Arena.shortest_path`.

    Raises
    ------
    ControlError
        If the decision is neither, or the controller refuses it.
    """

    controller: DefenderController
    arena: Arena
    decide: Callable[[Observation], CellMove | Guard]

    def __call__(self, obs: Observation) -> Motion:
        d = self.decide(obs)
        if isinstance(d, CellMove):
            return self.controller.move_to_cell(obs.defender, d.source, d.dest, goal=d.goal,
                                                t0=obs.time)
        if isinstance(d, Guard):
            path = self.arena.shortest_path(obs.defender, np.asarray(d.aim, float))
            return _follow(self.controller, path, obs.time, d.hold)
        raise ControlError(f"strategy decision must be a CellMove or a Guard, got {d!r}")
