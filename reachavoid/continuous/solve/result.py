"""The answer for a continuous scenario: who wins from where, and how the defender plays.

:class:`ContinuousResult` wraps the abstraction and the winning set W of the finite
game (:mod:`reachavoid.continuous.solve.game`). A start pair (x_a, x_d) is a certified
defender win when both points lie in the free space and either

* some attacker cell A with x_a in B_A and some defender cell D with x_d in B_D have
  (A, D) in W (the theorem of docs/SEMANTICS.md, "The continuous game"), or
* the guard lemma holds at the exact points (:func:`certificates.point_guard`), or the
  aimed guard does (:func:`aimguard.aimed_guard`, docs/SEMANTICS.md, "Lemma 3'"), or
* the interception certificate holds at the exact points
  (:func:`dominance.point_intercept`, docs/SEMANTICS.md, "Interception (dominance
  regions)"); the defender then plays
  :class:`reachavoid.continuous.control.intercept.InterceptDefender` for good.

The defender then plays :meth:`ContinuousResult.defender_move` each period.

How a closed loop uses it (the theorem's strategy):

1. at t = 0, ``defender_action(xa, ya, xd, yd)`` (or ``defender_move(a, d)`` for
   cells ``a`` in ``cells_of(xa, ya, "attacker")``, ``d`` in
   ``cells_of(xd, yd, "defender")`` with ``in_win(a, d)``);
2. keep the defender's cell ``d`` as the cell the last "move" chose (do not
   re-locate the robot); at each k * tau take any attacker cell ``a`` whose box
   contains x_a (every one is winning) and call ``defender_move(a, d)``;
3. "move": reach ``box`` within tau at speed <= v_d in the free space (e.g. the
   segment to its nearest point; ``geometry.defender_move_ok(boxes[d], box, ...)``
   holds); "guard": go straight to ``aim`` at full speed and stay, for good;
   "captured": the game is over.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.abstraction import Abstraction, build_abstraction
from reachavoid.continuous.solve.aimguard import aimed_guard, aimed_guard_aim
from reachavoid.continuous.solve.certificates import point_guard
from reachavoid.continuous.solve.dominance import point_intercept
from reachavoid.continuous.solve.game import Solution, solve

__all__ = ["Action", "ContinuousResult", "solve_continuous", "GUARANTEE"]

GUARANTEE = (
    "If defender_wins(x_a, x_d) is 1, the defender wins the continuous game from (x_a, x_d) "
    "against every attacker trajectory with speed <= v_a that stays in the free space "
    "(speed in the norm of speed_bound: Euclidean for 'disk', per axis for 'box') "
    "(capture |x_a - x_d| <= r before or at the instant the attacker enters the target), "
    "provided it observes both positions at the instants k*tau, plays defender_move on the "
    "cells and, for a 'move', goes within the period from its exact position to the nearest "
    "point of the chosen cell's box (a straight segment of length <= v_d*tau in that norm, in free space), "
    "and once the action is 'guard' keeps moving straight to the aim point at full speed and "
    "stays there, and once the action is 'intercept' plays the parallel approach of "
    "reachavoid.continuous.control.intercept.InterceptDefender from then on. A 0 claims nothing. "
    "Every such capture is certified at distance <= r - slack. "
    "If winner(x_a, x_d) is 'attacker', the attacker wins by running its escape path "
    "(escape.escape_paths) at full speed against every defender with speed <= v_d; "
    "'unknown' claims nothing."
)


@dataclass(frozen=True)
class Action:
    """The defender's plan for one period.

    ``mode``: ``"move"`` (go to the box ``box`` of cell ``cell`` within tau),
    ``"guard"`` (go straight to ``aim`` at full speed, stay there, from now on),
    ``"intercept"`` (the interception controller from now on) or
    ``"captured"`` (capture is certain now: the game is over).
    """

    mode: str
    cell: int
    box: tuple[float, float, float, float] | None
    aim: tuple[float, float] | None

    def to_json(self) -> dict[str, Any]:
        """JSON-ready."""
        return {"mode": self.mode, "cell": self.cell, "box": self.box, "aim": self.aim}


@dataclass(frozen=True)
class ContinuousResult:
    """The certified answer for a :class:`ContinuousScenario`."""

    scenario: ContinuousScenario
    abstraction: Abstraction
    solution: Solution
    seconds: dict[str, float]

    # -- sets ---------------------------------------------------------------
    def in_win(self, a: Any, d: Any) -> np.ndarray:
        """Whether (attacker cell a, defender cell d) is in W (-1 means no cell: False)."""
        return self._bit(self.solution.win, a, d)

    def in_terminal(self, a: Any, d: Any) -> np.ndarray:
        """Whether (a, d) is terminal (certain capture or guard certificate)."""
        return self._bit(self.solution.terminal, a, d)

    @staticmethod
    def _bit(words: np.ndarray, a: Any, d: Any) -> np.ndarray:
        a, d = np.broadcast_arrays(np.asarray(a, np.int64), np.asarray(d, np.int64))
        ok = (a >= 0) & (d >= 0)
        aa, dd = np.where(ok, a, 0), np.where(ok, d, 0)
        w = words[aa, dd // 64]
        return ok & (((w >> (dd % 64).astype(np.uint64)) & np.uint64(1)) == 1)

    def winning_count(self) -> int:
        """The number of winning states of the finite game."""
        w = np.ascontiguousarray(self.solution.win)
        return int(np.unpackbits(w.view(np.uint8)).sum())

    # -- points -------------------------------------------------------------
    def cells_of(self, x: Any, y: Any, who: str) -> np.ndarray:
        """Candidate cells (4, ...) of points for ``who`` in {"attacker", "defender"}; -1: none."""
        g = self.abstraction.grid
        mask = g.attacker if who == "attacker" else g.defender
        out = []
        for c in g.cells_containing(np.asarray(x, float), np.asarray(y, float)):
            out.append(np.where((c >= 0) & mask[np.maximum(c, 0)], c, -1))
        return np.array(out)

    def in_free_space(self, x: Any, y: Any) -> np.ndarray:
        """Whether points lie in the free space (closed)."""
        return geo.in_free_space(self.scenario, x, y)

    def game_wins(self, xa: Any, ya: Any, xd: Any, yd: Any) -> np.ndarray:
        """Certified by the finite game: (A, D) in W for some cells containing the points."""
        xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
        ca = self.cells_of(xa, ya, "attacker")
        cd = self.cells_of(xd, yd, "defender")
        out = np.zeros(xa.shape, bool)
        for a in ca:
            for d in cd:
                out |= self.in_win(a, d)
        return out & self.in_free_space(xa, ya) & self.in_free_space(xd, yd)

    def start_certificate(self, xa: Any, ya: Any, xd: Any, yd: Any) -> np.ndarray:
        """A terminal certificate at the exact points: captured at t = 0, the guard lemma or interception."""
        xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
        now = np.hypot(xa - xd, ya - yd) <= self.scenario.capture_radius - geo.slack(self.scenario)
        ok = now | point_guard(self.scenario, xa, ya, xd, yd) | self.intercept_certificate(xa, ya, xd, yd)
        rest = np.nonzero(~ok.ravel())[0]
        if rest.size:  # the aimed guard (Lemma 3') where nothing cheaper holds
            flat = ok.ravel().copy()
            flat[rest] = aimed_guard(self.scenario, *(v.ravel()[rest] for v in (xa, ya, xd, yd)))[0]
            ok = flat.reshape(ok.shape)
        return ok & self.in_free_space(xa, ya) & self.in_free_space(xd, yd)

    def intercept_certificate(self, xa: Any, ya: Any, xd: Any, yd: Any) -> np.ndarray:
        """The interception certificate at exact points, with the abstraction's period (free space not checked)."""
        return point_intercept(self.scenario, self.abstraction.tau, xa, ya, xd, yd)

    def defender_wins(self, xa: Any, ya: Any, xd: Any, yd: Any) -> np.ndarray:
        """Certified defender wins (vectorized over numpy arrays of coordinates)."""
        return self.game_wins(xa, ya, xd, yd) | self.start_certificate(xa, ya, xd, yd)

    def winner(self, xa: Any, ya: Any, xd: Any, yd: Any) -> Any:
        """Three-valued verdict (vectorized): a :class:`reachavoid.continuous.solve.verdict.Verdict`.

        ``.code`` is DEFENDER (1, certified), ATTACKER (2, the sure escape) or UNKNOWN
        (0, no claim); ``.names()`` the strings; ``.margin`` what decides it.
        """
        from reachavoid.continuous.solve.verdict import classify

        return classify(self, xa, ya, xd, yd)

    # -- strategy -----------------------------------------------------------
    def defender_move(self, a_cell: int, d_cell: int) -> Action:
        """The defender's action at the state (attacker cell, defender cell) of W.

        Raises ValueError when the state is not winning (the caller broke the
        theorem's assumptions, for example by using a cell that does not contain
        the robot).
        """
        ab = self.abstraction
        g = ab.grid
        if not bool(self.in_win(a_cell, d_cell)):
            raise ValueError(f"state (attacker cell {a_cell}, defender cell {d_cell}) is not winning")
        if bool(ab.capture_rows(np.array([a_cell]))[0, d_cell]):
            return Action("captured", d_cell, _box(g.boxes[d_cell]), None)
        if bool(ab.guard.holds(np.array(a_cell), np.array(d_cell))):
            return Action("guard", d_cell, None, ab.guard.centre)
        cands = self._winning_moves(a_cell, d_cell)
        # any winning move is sound; prefer the one after which the most attacker
        # successors are terminal (capture or guard), then the one nearest the attacker
        succ = self._attacker_successors(a_cell)
        ends = self.in_terminal(succ[:, None], cands[None, :]).sum(axis=0)
        centres = (g.boxes[cands, :2] + g.boxes[cands, 2:]) / 2
        ac = (g.boxes[a_cell, :2] + g.boxes[a_cell, 2:]) / 2
        best = int(cands[np.lexsort((np.hypot(*(centres - ac).T), -ends))[0]])
        return Action("move", best, _box(g.boxes[best]), None)

    def _attacker_successors(self, a: int) -> np.ndarray:
        """PostA(a): the attacker cells of the stencil around a."""
        g = self.abstraction.grid
        ai, aj = divmod(a, g.nx)
        i, j = ai + self.abstraction.stencil[:, 0], aj + self.abstraction.stencil[:, 1]
        ok = (i >= 0) & (i < g.ny) & (j >= 0) & (j < g.nx)
        c = i[ok] * g.nx + j[ok]
        return c[g.attacker[c]]

    def _winning_moves(self, a: int, d: int) -> np.ndarray:
        """Defender cells D' in PostD(d) with (A', D') in W for every A' in PostA(a)."""
        ab = self.abstraction
        g = ab.grid
        z = np.bitwise_and.reduce(self.solution.win[self._attacker_successors(a)], axis=0)
        flat = ab.moves[:, 0] * g.nx + ab.moves[:, 1]
        tgt = d + flat[ab.move_mask[:, d]]
        ok = self._bit(z[None, :], np.zeros_like(tgt), tgt)
        if not ok.any():
            raise AssertionError("a winning non-terminal state has no winning move (solver bug)")
        return tgt[ok]

    def defender_action(self, xa: float, ya: float, xd: float, yd: float) -> Action:
        """The first action from start points (raises ValueError if not certified)."""
        if np.hypot(xa - xd, ya - yd) <= self.scenario.capture_radius - geo.slack(self.scenario):
            return Action("captured", -1, None, None)
        if bool(self.start_certificate(xa, ya, xd, yd)):
            # interception first: its every condition has a positive slack (the guard's capture at
            # the target's edge is a tie when rho = r)
            if bool(self.intercept_certificate(xa, ya, xd, yd)):
                return Action("intercept", -1, None, None)
            if bool(point_guard(self.scenario, *(np.array([v], float) for v in (xa, ya, xd, yd)))[0]):
                return Action("guard", -1, None, self.abstraction.guard.centre)
            aim = aimed_guard_aim(self.scenario, xa, ya, xd, yd)  # the aimed guard (Lemma 3')
            if aim is None:  # pragma: no cover - start_certificate is the union of the four
                from reachavoid.common.errors import VerificationError

                raise VerificationError("a start certificate holds but none of its parts does")
            return Action("guard", -1, None, (float(aim[0]), float(aim[1])))
        for a in self.cells_of(xa, ya, "attacker").ravel():
            for d in self.cells_of(xd, yd, "defender").ravel():
                if a >= 0 and d >= 0 and bool(self.in_win(a, d)):
                    return self.defender_move(int(a), int(d))
        raise ValueError("the start pair is not a certified defender win")

    # -- report -------------------------------------------------------------
    def parameters(self) -> dict[str, Any]:
        """The abstraction's and the solve's parameters, JSON-ready."""
        return {**self.abstraction.parameters(), "winning_states": self.winning_count(),
                "iterations": self.solution.iterations,
                "seconds": {k: round(v, 4) for k, v in self.seconds.items()}}


def _box(b: np.ndarray) -> tuple[float, float, float, float]:
    return (float(b[0]), float(b[1]), float(b[2]), float(b[3]))


def solve_continuous(sc: ContinuousScenario) -> ContinuousResult:
    """Abstract, solve and wrap: the certified answer for a continuous scenario."""
    import time

    if sc.team:
        from reachavoid.common.errors import SpecError

        raise SpecError("has several defenders: solve_team_continuous (reachavoid.continuous.solve.team_result) "
                        "solves the joint game", field="defenders")
    t0 = time.perf_counter()
    ab = build_abstraction(sc)
    t1 = time.perf_counter()
    sol = solve(ab)
    return ContinuousResult(sc, ab, sol, {"abstraction": t1 - t0, "solve": sol.seconds})
