"""Closed-loop simulation: attacker policies, the synthesized defender, continuous control.

The simulation plays the discrete game of ``docs/SEMANTICS.md`` round by round
and drives both robots continuously with one
:class:`~reachavoid.grid.control.controller.TransitionController` (section 4 of the paper:
the defender's discrete plan is turned into continuous signals).

Round structure
---------------
A round starts at sample ``s`` with the attacker at rest in cell ``a`` and the
defender at rest in cell ``d`` (state ``(a, d, k)``).

1. The attacker's policy picks ``a'``, a legal move: in ``abstraction.moves[a]``,
   or ``a' = a`` when the attacker is on the target under the ``paper``
   objective (eq. (12)). The attacker's transition program ``a -> a'`` runs from
   sample ``s`` (its ``H`` samples are ``s + 1 .. s + H``).
2. The defender observes the attacker's cell (the paper's asynchronous
   reaction): at sample ``s + j + 1``, the first sample of the attacker in
   ``a'`` (``j`` the attacker's entry step; for a stay, at ``s + H``, when the
   attacker's program ends), it asks ``strategy.next(a, d, a', k)`` for its next
   cell ``d'`` and its transition program ``d -> d'`` runs from there. Until
   then it holds still; the attacker holds still once its own program ended.
3. The round ends when the defender's program ends; both robots are at rest.
   The new state is ``(a', d', k')`` with ``k'`` by the scenario's capture rule
   (``same-cell``: ``a' == d'``; ``swap``: also ``a' == d and d' == a``).

The play ends with ``"captured"`` (``k'``; capture takes precedence within the
round), ``"target-reached"`` (the attacker entered the target uncaptured, under
the objectives ``reach-avoid`` and ``capture``; under ``paper`` the play goes on
and the attacker stays on the target), ``"path-ended"`` (a scripted path ran
out), or ``"time-limit"`` (``max_rounds`` rounds). Two rare outcomes follow the
semantics' dead ends: ``"attacker-stuck"`` (no legal attacker move: the
attacker violates its assumptions) and ``"defender-stuck"`` (the defender's
allowed set is empty).

Off the winning set (an unrealizable scenario, or a ``defender_start`` that
loses) the strategy has no move; the defender then takes, among the moves its
transition relation allows (eq. (17) or free moves), the one whose centre is
closest to the attacker's new cell (pursuit), and ``Trajectory.fallback_moves``
counts such rounds.

Plan check
----------
Every controller sample of either robot is mapped to the cells containing it
(``A x <= b + 1e-9`` with the partition's H-representation). Along a transition
``P -> Q`` the samples must lie in ``P`` and then in ``Q`` (in that order, once),
the segment between the last sample in ``P`` and the first in ``Q`` must lie in
``P`` union ``Q`` (the continuous trajectory is piecewise linear), and the last
sample must be in ``Q``; for a stay all samples must be in ``P``. Each maximal
run of samples outside the allowed cell, each bad crossing segment and each
wrong final cell counts as one *plan violation* (``Trajectory.plan_violations``;
0 when the continuous motion refines the discrete plan).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError, VerificationError
from reachavoid.grid.control.automaton import Chaser
from reachavoid.grid.control.controller import ControlSettings, TransitionController
from reachavoid.grid.solve.synthesis import SynthesisResult

__all__ = [
    "Trajectory",
    "simulate",
    "ATTACKER_POLICIES",
    "OUTCOMES",
    "controller_for",
    "AttackerPolicy",
    "DefenderPolicy",
    "RoundMotion",
    "attacker_moves",
    "captured",
    "drive_round",
    "game_over",
]

#: Attacker policies accepted by :func:`simulate`.
ATTACKER_POLICIES = ("path", "straight", "random", "greedy", "counter")
#: Outcomes of a simulation (the last two only at dead ends of the semantics).
OUTCOMES = (
    "captured",
    "target-reached",
    "path-ended",
    "time-limit",
    "attacker-stuck",
    "defender-stuck",
)

_TOL = 1e-9  # boundary tolerance of point-in-cell tests (distance units, unit-norm rows)
_FAR = 1 << 30  # BFS distance of an unreachable cell
_OUTSIDE = "<outside>"  # cell name of a point in no free cell


@dataclass(frozen=True)
class Trajectory:
    """A simulated play: discrete cells, continuous samples and the plan check.

    Attributes
    ----------
    scenario
        Name of the scenario.
    policy
        Attacker policy (one of :data:`ATTACKER_POLICIES`).
    times
        ``(T,)`` sample times (``dt`` apart, from 0).
    attacker_xy, defender_xy
        ``(T, 2)`` positions of the robots at those times.
    attacker_cells, defender_cells
        The cells the robots are in at the start (first entry) and at the end of
        every round, located from the continuous positions (so they show what the
        robots did; with no plan violation they equal the discrete play).
    plan
        The defender cells commanded by the symbolic strategy, in order,
        starting with the defender's initial cell (the discrete plan).
    outcome
        One of :data:`OUTCOMES`.
    plan_violations
        Number of times the continuous cell sequence of either robot left its
        discrete plan (see the module docstring); 0 for a correct controller.
    step_solve_ms
        Milliseconds of every controller solve, in order (attacker, then
        defender, per round).
    round_starts
        Sample index at which each round starts, plus the index of the last
        sample (length ``rounds + 1``).
    fallback_moves
        Rounds in which the defender was outside its winning set and moved by
        the pursuit fallback instead of the strategy.
    attacker_plan
        The attacker's discrete cells (its start, then its choice per round).
    """

    scenario: str
    policy: str
    times: np.ndarray
    attacker_xy: np.ndarray
    defender_xy: np.ndarray
    attacker_cells: tuple[str, ...]
    defender_cells: tuple[str, ...]
    plan: tuple[str, ...]
    outcome: str
    plan_violations: int
    step_solve_ms: tuple[float, ...]
    round_starts: tuple[int, ...] = ()
    fallback_moves: int = 0
    attacker_plan: tuple[str, ...] = ()

    @property
    def rounds(self) -> int:
        """Number of discrete rounds played."""
        return len(self.attacker_cells) - 1

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (lists, floats and strings only)."""
        return {
            "scenario": self.scenario,
            "policy": self.policy,
            "outcome": self.outcome,
            "rounds": self.rounds,
            "attacker_cells": list(self.attacker_cells),
            "defender_cells": list(self.defender_cells),
            "plan": list(self.plan),
            "attacker_plan": list(self.attacker_plan),
            "plan_violations": int(self.plan_violations),
            "fallback_moves": int(self.fallback_moves),
            "step_solve_ms": [float(x) for x in self.step_solve_ms],
            "round_starts": [int(x) for x in self.round_starts],
            "times": [float(x) for x in self.times],
            "attacker_xy": np.asarray(self.attacker_xy, dtype=float).tolist(),
            "defender_xy": np.asarray(self.defender_xy, dtype=float).tolist(),
        }


# ---------------------------------------------------------------------- geometry


class _Locator:
    """Point-in-cell tests for all free cells at once (padded H-representations)."""

    def __init__(self, hreps: Sequence[tuple[np.ndarray, np.ndarray]]) -> None:
        m = max(len(b) for _, b in hreps)
        n = len(hreps)
        self.A = np.zeros((n, m, 2))
        self.b = np.ones((n, m))  # padding rows 0 . x <= 1 always hold
        for k, (A, b) in enumerate(hreps):
            self.A[k, : len(b)] = A
            self.b[k, : len(b)] = b
        self.hreps = list(hreps)

    def inside(self, points: np.ndarray) -> np.ndarray:
        """``(T, N)`` Boolean: sample t is in cell n (boundary within 1e-9)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        lhs = np.einsum("nmi,ti->tnm", self.A, p)
        return np.all(lhs <= self.b[None] + _TOL, axis=2)

    def segment(self, k: int, p: np.ndarray, q: np.ndarray) -> tuple[float, float]:
        """Parameter interval ``[lo, hi]`` of ``p + t (q - p)``, t in [0, 1], in cell k."""
        A, b = self.hreps[k]
        slope = A @ (q - p)
        slack = b + _TOL - A @ p
        lo, hi = 0.0, 1.0
        for s, r in zip(slope, slack):
            if s > 0:
                hi = min(hi, r / s)
            elif s < 0:
                lo = max(lo, r / s)
            elif r < 0:
                return 1.0, 0.0
        return lo, hi


def _violations(loc: _Locator, positions: np.ndarray, src: int, dst: int) -> int:
    """Plan violations of one transition ``src -> dst`` (module docstring, Plan check)."""
    ins = loc.inside(positions)
    labels = np.empty(len(positions), dtype=np.int64)
    phase = src  # the cell the samples are expected in: src, then dst once entered
    for i in range(len(positions)):
        if not ins[i, phase] and phase == src and ins[i, dst]:
            phase = dst
        labels[i] = phase if ins[i, phase] else -1
    bad = labels < 0
    count = int(bad[0]) + int(np.count_nonzero(bad[1:] & ~bad[:-1]))  # runs outside the plan
    for c in np.nonzero((labels[:-1] == src) & (labels[1:] == dst) & (src != dst))[0]:
        # the crossing segment must lie in src union dst
        _, hi_p = loc.segment(src, positions[c], positions[c + 1])
        lo_q, _ = loc.segment(dst, positions[c], positions[c + 1])
        count += int(lo_q > hi_p + _TOL)
    count += int(labels[-1] == src != dst)  # never entered the destination
    return count


def _locate(loc: _Locator, point: np.ndarray, expected: int, names: Sequence[str]) -> str:
    """Name of the cell containing ``point`` (the expected one if it does)."""
    ins = loc.inside(point)[0]
    if ins[expected]:
        return names[expected]
    hits = np.nonzero(ins)[0]
    return names[int(hits[0])] if hits.size else _OUTSIDE


def controller_for(result: SynthesisResult) -> TransitionController:
    """The transition controller of a scenario: its free cells and control settings."""
    sc = result.scenario
    part = result.spec.abstraction.partition
    settings = ControlSettings(
        dt=sc.dt, horizon=sc.horizon, umax=sc.umax, input_set=sc.input_set, margin=sc.margin
    )
    cells = {name: part.hrep(k) for k, name in enumerate(part.names)}
    return TransitionController(cells, settings, lazy=True)  # the partition checked its cells


def _rows_sorted(v: np.ndarray) -> np.ndarray:
    """Vertices in lexicographic order (rounded keys, so round-off does not reorder them)."""
    r = np.round(v, 7)
    return v[np.lexsort((r[:, 1], r[:, 0]))]


def _checked(ctrl: TransitionController, result: SynthesisResult) -> TransitionController:
    """``ctrl`` if it has the scenario's control settings and every free cell's geometry."""
    sc = result.scenario
    part = result.spec.abstraction.partition
    s = ctrl.settings
    mine = (sc.dt, sc.horizon, sc.umax, sc.input_set, sc.margin)
    if (s.dt, s.horizon, s.umax, s.input_set, s.margin) != mine:
        raise SpecError(
            "the controller's settings differ from the scenario's (dt, horizon, umax, "
            "input_set, margin); build it with controller_for(result)",
            field="controller",
        )
    known = set(ctrl.cell_names)
    for k, name in enumerate(part.names):
        ok = name in known
        if ok:
            mine_v, theirs = np.asarray(part.vertices[k], float), ctrl.vertices(name)
            ok = mine_v.shape == theirs.shape and np.allclose(
                _rows_sorted(mine_v), _rows_sorted(theirs), rtol=0.0, atol=1e-9
            )
        if not ok:
            raise SpecError(
                f"the controller has no cell {name} of the scenario's geometry; "
                "build it with controller_for(result)",
                field="controller",
            )
    return ctrl


# ---------------------------------------------------------------------- graph helpers


def _bfs(moves: np.ndarray, source: int) -> np.ndarray:
    """Number of moves from ``source`` to every cell (``_FAR`` when unreachable).

    The move graphs are symmetric (shared facets / corners), so this is also the
    distance from every cell to ``source``.
    """
    dist = np.full(len(moves), _FAR, dtype=np.int64)
    dist[source] = 0
    queue = deque([source])
    while queue:
        c = queue.popleft()
        for nb in moves[c]:
            if nb >= 0 and dist[nb] == _FAR:
                dist[nb] = dist[c] + 1
                queue.append(int(nb))
    return dist


# ---------------------------------------------------------------------- simulation


def simulate(
    result: SynthesisResult,
    *,
    policy: str = "straight",
    attacker_path: Sequence[str] | None = None,
    seed: int = 0,
    max_rounds: int = 100,
    defender_start: str | None = None,
    attacker_start: str | None = None,
    controller: TransitionController | None = None,
) -> Trajectory:
    """Play the synthesized defender against an attacker policy, in continuous space: a
    :class:`Trajectory` (the module docstring: rounds, outcomes, ``plan_violations``).

    Parameters
    ----------
    result
        A synthesis result with a strategy (engine ``fixpoint``).
    policy
        The attacker's policy, one of :data:`ATTACKER_POLICIES` (:class:`AttackerPolicy`).
    attacker_path
        Cell names for ``policy="path"``; every step must be a legal move.
    seed
        Seed of the random policy.
    max_rounds
        Rounds played at most (outcome ``"time-limit"``).
    defender_start, attacker_start
        Start cells. Default attacker start: the first attacker initial cell
        (``attacker_path[0]`` for ``"path"``; for ``"counter"`` the first
        initial cell from which the defender loses). Default defender start: the
        winning start ``result.witness[a0]`` if there is one, else the first
        defender initial cell.
    controller
        A controller built by :func:`controller_for` for the same scenario, to
        share its program cache between simulations; default a new one.

    Raises
    ------
    SpecError
        Unknown policy (field ``attacker_policy``), an illegal or missing path
        (field ``attacker_path``, naming the step), ``"counter"`` on a
        realizable scenario or from a start the defender wins, unknown start
        cells, corner moves (``neighbours=8``) the controller cannot drive.
    ControlError
        A transition program is infeasible (horizon, ``umax`` too small).
    VerificationError
        The strategy or counterstrategy has no move where it must have one.
    """
    _validate(result, policy, max_rounds)
    sc = result.scenario
    ab = result.spec.abstraction
    part = ab.partition
    path, a0, d0 = _starts(result, policy, attacker_path, attacker_start, defender_start)
    ctrl = controller_for(result) if controller is None else _checked(controller, result)
    loc = _Locator([part.hrep(k) for k in range(part.size)])
    attacker = AttackerPolicy(result, policy, path, seed)
    defender = DefenderPolicy(result)
    rec = _Recorder(part, loc, a0, d0)
    outcome = _play(result, ctrl, loc, attacker, defender, rec, (a0, d0), path, max_rounds)
    return rec.trajectory(sc.name, policy, outcome, float(ctrl.settings.dt), defender.fallbacks)


def _play(result: SynthesisResult, ctrl: TransitionController, loc: Any, attacker: AttackerPolicy,
          defender: DefenderPolicy, rec: Any, start: tuple[int, int], path: list[int] | None,
          max_rounds: int) -> str:
    """Rounds from ``start`` until the game is over; each driven round is recorded; the outcome."""
    sc, ab, part = result.scenario, result.spec.abstraction, result.spec.abstraction.partition
    a, d = start
    k = a == d
    while True:
        outcome = game_over(result, a, k, rec.rounds, max_rounds, path)
        if outcome:
            return outcome
        legal = attacker_moves(ab, a)
        if not legal:
            return "attacker-stuck"
        a_new = attacker.choose(a, d, k, legal, rec.rounds)
        d_new = defender.reply(a, d, k, a_new)
        if d_new < 0:
            return "defender-stuck"
        rec.record(drive_round(ctrl, loc, part.names, rec.xa, rec.xd, (a, a_new), (d, d_new)))
        k = captured(sc.capture, a, d, a_new, d_new)
        a, d = a_new, d_new
        rec.locate(a, d)


def _validate(result: SynthesisResult, policy: str, max_rounds: Any) -> None:
    """The arguments :func:`simulate` checks before anything else (raises SpecError)."""
    if policy not in ATTACKER_POLICIES:
        raise SpecError(
            f"unknown policy {policy!r}; choose one of {', '.join(map(repr, ATTACKER_POLICIES))}",
            field="attacker_policy",
        )
    if (
        not isinstance(max_rounds, (int, np.integer))
        or isinstance(max_rounds, bool)
        or max_rounds < 0
    ):
        raise SpecError(f"must be an integer >= 0, got {max_rounds!r}", field="max_rounds")
    if result.strategy is None:
        raise SpecError(
            "simulation needs a synthesis result with a strategy (engine 'fixpoint')",
            field="engine",
        )
    part = result.spec.abstraction.partition
    if result.scenario.neighbours == 8 and (part.corner >= 0).any():
        raise SpecError(
            "corner moves (neighbours=8) cannot be driven: the controller moves through "
            "shared facets only; use neighbours=4",
            field="neighbours",
        )


def _starts(
    result: SynthesisResult,
    policy: str,
    attacker_path: Sequence[str] | None,
    attacker_start: str | None,
    defender_start: str | None,
) -> tuple[list[int] | None, int, int]:
    """The scripted path (cell indices, checked) and the two start cells (see :func:`simulate`)."""
    sc = result.scenario
    ab = result.spec.abstraction
    part = ab.partition
    names = part.names
    path: list[int] | None = None
    if policy == "path":
        if attacker_path is None or isinstance(attacker_path, str) or len(attacker_path) == 0:
            raise SpecError(
                "policy 'path' needs a non-empty sequence of cell names", field="attacker_path"
            )
        path = [part.cell(str(n), "attacker_path") for n in attacker_path]
        if attacker_start is not None and part.cell(attacker_start, "attacker_start") != path[0]:
            raise SpecError(
                f"the path starts in {names[path[0]]}, not in attacker_start {attacker_start}",
                field="attacker_path",
            )
        _check_path(path, ab.moves, names, ab.target, sc.objective)
    elif attacker_path is not None:
        raise SpecError(
            f"attacker_path is only used by policy 'path', not {policy!r}", field="attacker_path"
        )
    if policy == "counter" and result.counter is None:
        raise SpecError(
            'policy "counter" needs an unrealizable scenario (the synthesized counterstrategy); '
            f"{sc.name} is realizable",
            field="attacker_policy",
        )
    if path is not None:
        a0 = path[0]
    elif attacker_start is not None:
        a0 = part.cell(attacker_start, "attacker_start")
    else:
        starts = ab.initial("attacker")
        a0 = starts[0]
        if policy == "counter":
            a0 = next((s for s in starts if result.witness.get(s, -1) < 0), a0)
    if defender_start is not None:
        d0 = part.cell(defender_start, "defender_start")
    else:
        w = result.witness.get(a0, -1)
        d0 = w if w >= 0 else ab.initial("defender")[0]
    if policy == "counter" and bool(result.contains(np.array([a0]), np.array([d0]))[0]):
        raise SpecError(
            f'policy "counter": the defender wins from attacker {names[a0]}, defender '
            f"{names[d0]}; the counterstrategy has no move there",
            field="attacker_policy",
        )
    return path, a0, d0


# ---------------------------------------------------------------------- the steps of a round


def game_over(
    result: SynthesisResult, a: int, k: bool, rounds: int, max_rounds: int, path: list[int] | None
) -> str:
    """The outcome if the play ends before this round, else ``""`` (module docstring, outcomes)."""
    if k:
        return "captured"
    if a == result.spec.abstraction.target and result.scenario.objective != "paper":
        return "target-reached"
    if path is not None and rounds == len(path) - 1:
        return "path-ended"
    if rounds >= max_rounds:
        return "time-limit"
    return ""


def attacker_moves(ab: Any, a: int) -> list[int]:
    """Step 1: the attacker's legal next cells (only ``a`` itself on the target, eq. (12))."""
    if a == ab.target:
        return [a]
    return [int(c) for c in ab.moves[a] if c >= 0]


def captured(capture: str, a: int, d: int, a_new: int, d_new: int) -> bool:
    """Step 3: ``k'`` by the capture rule (``same-cell``; ``swap`` also on an exchange)."""
    return bool(a_new == d_new or (capture == "swap" and a_new == d and d_new == a))


class AttackerPolicy:
    """Step 1: the attacker's choice of ``a'`` under one of :data:`ATTACKER_POLICIES`:

    - ``"path"``: the cells of ``attacker_path``, in order (its first cell is
      the attacker's start);
    - ``"straight"``: a shortest path to the target in the cell graph (BFS;
      ties broken by the order of ``abstraction.moves``, counter-clockwise
      from east, then stay);
    - ``"random"``: a uniformly random legal move (``numpy`` Generator of
      ``seed``);
    - ``"greedy"``: never into the defender's cell if another move exists,
      then the smallest BFS distance to the target, then the largest BFS
      distance to the defender, then the order of ``abstraction.moves``;
    - ``"counter"``: the synthesized counterstrategy (unrealizable scenarios
      only).
    """

    def __init__(self, result: SynthesisResult, policy: str, path: list[int] | None, seed: int) -> None:
        self.result = result
        self.policy = policy
        self.path = path
        self.moves = result.spec.abstraction.moves
        self.rng = np.random.default_rng(seed)
        self.dist_t = _bfs(self.moves, result.spec.abstraction.target)

    def choose(self, a: int, d: int, k: bool, legal: list[int], r: int) -> int:
        """The attacker's next cell in round ``r`` (raises VerificationError if illegal)."""
        a_new = self._pick(a, d, k, legal, r)
        if a_new not in legal:  # path steps are checked before; policies must be legal
            names = self.result.spec.abstraction.partition.names
            raise VerificationError(
                f"policy {self.policy!r} chose the illegal move {names[a]} -> {names[a_new]}"
            )
        return a_new

    def _pick(self, a: int, d: int, k: bool, legal: list[int], r: int) -> int:
        if self.policy == "path":
            assert self.path is not None
            return self.path[r + 1]
        if self.policy == "straight":
            return min(legal, key=lambda c: self.dist_t[c])  # min keeps the first of ties
        if self.policy == "random":
            return int(legal[int(self.rng.integers(len(legal)))])
        if self.policy == "greedy":
            dist_d = _bfs(self.moves, d)
            return min(legal, key=lambda c: (c == d, self.dist_t[c], -dist_d[c]))
        assert self.result.counter is not None
        try:
            return int(self.result.counter.next(a, d, k))
        except KeyError as exc:
            raise VerificationError(f"counterstrategy: {exc.args[0]}") from None


class DefenderPolicy:
    """Step 2: the defender's reply: the strategy, or off the winning set the pursuit fallback.

    ``fallbacks`` counts the replies made by the fallback (:class:`~reachavoid.grid.control.automaton.Chaser`).
    """

    def __init__(self, result: SynthesisResult) -> None:
        self.result = result
        self.chaser = Chaser(result.spec)
        self.fallbacks = 0

    def reply(self, a: int, d: int, k: bool, a_new: int) -> int:
        """The defender's next cell, or -1 when it has no legal move (``defender-stuck``)."""
        res = self.result
        assert res.strategy is not None
        d_new = int(res.strategy.next_many(np.array([a]), np.array([d]), np.array([a_new]),
                                           np.array([k]))[0])
        if d_new >= 0:
            return d_new
        if bool(res.contains(np.array([a]), np.array([d]), np.array([k]))[0]):
            names = res.spec.abstraction.partition.names
            raise VerificationError(
                f"the strategy has no move in its winning set: attacker {names[a]} -> "
                f"{names[a_new]}, defender {names[d]}"
            )
        d_new = self.chaser.move(a, d, k, a_new)
        if d_new >= 0:
            self.fallbacks += 1
        return d_new


@dataclass(frozen=True)
class RoundMotion:
    """The continuous part of one round (module docstring, round structure).

    ``attacker_xy`` and ``defender_xy`` are the new samples of the round (equal
    lengths), ``solve_ms`` the two controller solves, ``violations`` the plan
    violations of both transitions.
    """

    attacker_xy: np.ndarray
    defender_xy: np.ndarray
    solve_ms: tuple[float, float]
    violations: int


def drive_round(
    ctrl: TransitionController,
    loc: _Locator,
    names: Sequence[str],
    xa: np.ndarray,
    xd: np.ndarray,
    att: tuple[int, int],
    dfd: tuple[int, int],
) -> RoundMotion:
    """Drive the attacker's transition ``att = (a, a')`` and the defender's reaction ``dfd``.

    The defender starts on the attacker's first sample in ``a'`` (for a stay,
    when the attacker's program ends) and holds still until then.
    """
    (a, a_new), (d, d_new) = att, dfd
    H = ctrl.settings.horizon
    ra = ctrl.solve(names[a], names[a_new], xa)
    trigger = ra.entry_step + 1 if a_new != a else H
    rd = ctrl.solve(names[d], names[d_new], xd)
    violations = _violations(loc, ra.positions, a, a_new) + _violations(loc, rd.positions, d, d_new)
    axy = np.concatenate([ra.positions[1:], np.repeat(ra.positions[-1:], trigger, axis=0)])
    dxy = np.concatenate([np.repeat(np.asarray(xd)[None], trigger, axis=0), rd.positions[1:]])
    return RoundMotion(axy, dxy, (ra.solve_ms, rd.solve_ms), violations)


class _Recorder:
    """Accumulates the rounds of a play into a :class:`Trajectory`."""

    def __init__(self, part: Any, loc: _Locator, a0: int, d0: int) -> None:
        self.part, self.loc = part, loc
        names = part.names
        self.xa = part.centres[a0].astype(float)
        self.xd = part.centres[d0].astype(float)
        self.att_xy: list[np.ndarray] = [self.xa[None]]
        self.def_xy: list[np.ndarray] = [self.xd[None]]
        self.att_plan, self.plan = [names[a0]], [names[d0]]
        self.att_cells = [_locate(loc, self.xa, a0, names)]
        self.def_cells = [_locate(loc, self.xd, d0, names)]
        self.solve_ms: list[float] = []
        self.starts = [0]
        self.violations = 0
        self.rounds = 0

    def record(self, m: RoundMotion) -> None:
        self.att_xy.append(m.attacker_xy)
        self.def_xy.append(m.defender_xy)
        self.xa, self.xd = np.array(m.attacker_xy[-1]), np.array(m.defender_xy[-1])
        self.solve_ms += list(m.solve_ms)
        self.violations += m.violations
        self.starts.append(self.starts[-1] + len(m.attacker_xy))
        self.rounds += 1

    def locate(self, a: int, d: int) -> None:
        names = self.part.names
        self.att_plan.append(names[a])
        self.plan.append(names[d])
        self.att_cells.append(_locate(self.loc, self.xa, a, names))
        self.def_cells.append(_locate(self.loc, self.xd, d, names))

    def trajectory(self, scenario: str, policy: str, outcome: str, dt: float, fallbacks: int) -> Trajectory:
        axy = np.concatenate(self.att_xy)
        dxy = np.concatenate(self.def_xy)
        times = np.arange(len(axy)) * dt
        for arr in (times, axy, dxy):
            arr.setflags(write=False)
        return Trajectory(
            scenario=scenario,
            policy=policy,
            times=times,
            attacker_xy=axy,
            defender_xy=dxy,
            attacker_cells=tuple(self.att_cells),
            defender_cells=tuple(self.def_cells),
            plan=tuple(self.plan),
            outcome=outcome,
            plan_violations=self.violations,
            step_solve_ms=tuple(self.solve_ms),
            round_starts=tuple(self.starts),
            fallback_moves=fallbacks,
            attacker_plan=tuple(self.att_plan),
        )


def _check_path(
    path: list[int], moves: np.ndarray, names: Sequence[str], target: int, objective: str
) -> None:
    """Every step of a scripted path is a legal attacker move (raises SpecError)."""
    on_target = False
    for i, (src, dst) in enumerate(zip(path, path[1:]), start=1):
        on_target = on_target or (src == target and objective == "paper")
        if on_target:
            if dst != src:
                raise SpecError(
                    f"step {i} ({names[src]} -> {names[dst]}): the attacker stays on the "
                    "target once there (objective 'paper', eq. (12))",
                    field="attacker_path",
                )
            continue
        legal = [int(c) for c in moves[src] if c >= 0]
        if dst not in legal:
            shown = ", ".join(names[c] for c in legal) or "none"
            raise SpecError(
                f"step {i} ({names[src]} -> {names[dst]}) is not a legal move "
                f"(legal from {names[src]}: {shown})",
                field="attacker_path",
            )
