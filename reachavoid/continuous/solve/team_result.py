"""The answer for a several-defender continuous scenario: who wins from where, and how the team plays.

A start (x_a, x_d1, ..., x_dk) is a certified defender win when every point lies in
the free space and either some cells A, D1, ..., Dk whose boxes contain the points
have (A, D1..Dk) in W (docs/SEMANTICS.md, "Several defenders in the continuous
game"), or one defender alone has a start certificate (capture now, or the guard
lemma at its exact points with its own speed).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.aimguard import aimed_guard
from reachavoid.continuous.solve.certificates import point_guard
from reachavoid.continuous.solve.game import Solution
from reachavoid.continuous.solve.result import Action, ContinuousResult, _box
from reachavoid.continuous.solve.team import TeamAbstraction, build_team, proxy, solve_team

__all__ = ["TeamResult", "solve_team_continuous", "TEAM_GUARANTEE"]

TEAM_GUARANTEE = (
    "If defender_wins(x_a, x_d1, ..., x_dk) is 1, the defenders win the continuous game from those "
    "points against every attacker trajectory with speed <= v_a in the free space (capture by ANY "
    "defender, |x_a - x_di| <= r, before or at the instant the attacker enters the target), provided "
    "they observe all positions at the instants k*tau and each plays its entry of defender_moves as "
    "for one defender (a 'move' reaches the chosen box within the period on a straight segment; a "
    "'guard' goes straight to the aim at its full speed and stays). A 0 claims nothing. "
    "If winner(...) is 'attacker', the attacker wins by running its escape path "
    "(escape.best_team_escape) at full speed against every team with speeds <= v_di; 'unknown' claims nothing."
)


@dataclass(frozen=True)
class TeamResult:
    """The certified answer for a :class:`ContinuousScenario` with ``defenders``."""

    scenario: ContinuousScenario
    team: TeamAbstraction
    solution: Solution
    seconds: dict[str, float]

    @property
    def k(self) -> int:
        """The number of defenders."""
        return self.team.k

    def in_win(self, a: Any, *ds: Any) -> np.ndarray:
        """Whether (a, d1, ..., dk) is in W (any index -1: False); broadcast over arrays."""
        return self._bit(self.solution.win, a, *ds)

    def in_terminal(self, a: Any, *ds: Any) -> np.ndarray:
        """Whether (a, d1, ..., dk) is terminal (capture or guard by some defender)."""
        return self._bit(self.solution.terminal, a, *ds)

    def _bit(self, words: np.ndarray, a: Any, *ds: Any) -> np.ndarray:
        if len(ds) != self.k:
            raise ValueError(f"need {self.k} defender cells, got {len(ds)}")
        raw = np.broadcast_arrays(*(np.asarray(v, np.int64) for v in (a, *ds)))
        ok = np.all([v >= 0 for v in raw], axis=0)
        idx = [np.where(ok, v, 0) for v in raw]
        last = idx[-1]
        w = words[tuple(idx[:-1]) + (last // 64,)]
        return ok & (((w >> (last % 64).astype(np.uint64)) & np.uint64(1)) == 1)

    def winning_count(self) -> int:
        """The number of winning joint states (A, D1, ..., Dk)."""
        w = np.ascontiguousarray(self.solution.win)
        return int(np.unpackbits(w.view(np.uint8)).sum())

    def _single(self) -> ContinuousResult:
        """Defender 1's abstraction wrapped for cell look-ups (its W is not used)."""
        return ContinuousResult(proxy(self.scenario, 0, self.team.tau), self.team.parts[0], self.solution, {})

    def game_wins(self, xa: Any, ya: Any, *xy: Any) -> np.ndarray:
        """Certified by the joint game; ``xy`` = xd1, yd1, ..., xdk, ydk (arrays, broadcast)."""
        pts = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, *xy)))
        one = self._single()
        cells = [one.cells_of(pts[2 * j], pts[2 * j + 1], "attacker" if j == 0 else "defender")
                 for j in range(self.k + 1)]
        out = np.zeros(pts[0].shape, bool)
        for combo in itertools.product(*cells):
            out |= self.in_win(*combo)
        for j in range(self.k + 1):
            out &= one.in_free_space(pts[2 * j], pts[2 * j + 1])
        return out

    def start_certificate(self, xa: Any, ya: Any, *xy: Any) -> np.ndarray:
        """Some defender alone has a certificate at the exact points: capture now, its guard lemma or its aimed guard."""
        pts = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, *xy)))
        sc = self.scenario
        eps = geo.slack(sc)  # docs/SEMANTICS.md, "Slack"
        out = np.zeros(pts[0].shape, bool)
        for i in range(self.k):
            xd, yd = pts[2 + 2 * i], pts[3 + 2 * i]
            now = np.hypot(pts[0] - xd, pts[1] - yd) <= sc.capture_radius - eps
            out |= now | point_guard(proxy(sc, i, self.team.tau), pts[0], pts[1], xd, yd)
        for i in range(self.k):  # the aimed guard of one defender alone (Lemma 3'), where nothing else holds
            rest = np.nonzero(~out.ravel())[0]
            if rest.size:
                flat = out.ravel().copy()
                flat[rest] = aimed_guard(proxy(sc, i, self.team.tau), *(v.ravel()[rest] for v in
                                                                        (pts[0], pts[1], pts[2 + 2 * i], pts[3 + 2 * i])))[0]
                out = flat.reshape(out.shape)
        for j in range(self.k + 1):
            out &= geo.in_free_space(sc, pts[2 * j], pts[2 * j + 1])
        return out

    def defender_wins(self, xa: Any, ya: Any, *xy: Any) -> np.ndarray:
        """Certified defender-team wins (vectorized)."""
        return self.game_wins(xa, ya, *xy) | self.start_certificate(xa, ya, *xy)

    def winner(self, xa: Any, ya: Any, *xy: Any) -> Any:
        """Three-valued verdict (vectorized): a :class:`reachavoid.continuous.solve.verdict.Verdict`.

        DEFENDER (1): :meth:`defender_wins`; ATTACKER (2): one escape run beats every
        defender's reach with margin >= slack; UNKNOWN (0): no claim.
        """
        from reachavoid.continuous.solve.verdict import classify_team

        return classify_team(self, xa, ya, *xy)

    def defender_moves(self, a: int, ds: tuple[int, ...]) -> tuple[Action, ...]:
        """One action per defender at a winning joint state (ValueError if it is not winning)."""
        tab = self.team
        g = tab.grid
        if not bool(self.in_win(a, *ds)):
            raise ValueError(f"state (attacker cell {a}, defender cells {ds}) is not winning")
        stay = tuple(Action("move", d, _box(g.boxes[d]), None) for d in ds)
        for i, (ab, d) in enumerate(zip(tab.parts, ds)):
            if bool(ab.capture_rows(np.array([a]))[0, d]):
                return tuple(Action("captured", dd, _box(g.boxes[dd]), None) for dd in ds)
            if bool(ab.guard.holds(np.array(a), np.array(d))):
                return stay[:i] + (Action("guard", d, None, ab.guard.centre),) + stay[i + 1:]
        succ = self._single()._attacker_successors(a)
        z = np.bitwise_and.reduce(self.solution.win[succ], axis=0)
        options = []
        for ab, d in zip(tab.parts, ds):
            flat = ab.moves[:, 0] * g.nx + ab.moves[:, 1]
            options.append(d + flat[ab.move_mask[:, d]])
        for head in itertools.product(*options[:-1]):
            last = options[-1]
            w = z[tuple(head)][last // 64]
            hit = ((w >> (last % 64).astype(np.uint64)) & np.uint64(1)) == 1
            if hit.any():
                cells = (*head, int(last[np.argmax(hit)]))
                return tuple(Action("move", int(c), _box(g.boxes[c]), None) for c in cells)
        raise AssertionError("a winning non-terminal joint state has no winning move (solver bug)")

    def parameters(self) -> dict[str, Any]:
        """The abstraction's and the solve's parameters, JSON-ready."""
        p = dict(self.team.parts[0].parameters())
        n_a, n_d = p["attacker_cells"], p["defender_cells"]
        p.update({"defenders": self.k, "defender_speeds": list(self.scenario.speeds),
                  "defender_moves": [len(ab.moves) for ab in self.team.parts],
                  "defender_step_cells": [v * self.team.tau / self.team.grid.h for v in self.scenario.speeds],
                  "guard_centre": list(self.team.parts[0].guard.centre),
                  "states": n_a * n_d**self.k, "winning_states": self.winning_count(),
                  "iterations": self.solution.iterations,
                  "seconds": {k: round(v, 4) for k, v in self.seconds.items()}})
        return p


def solve_team_continuous(sc: ContinuousScenario) -> TeamResult:
    """Abstract (once per defender), solve the joint game, and wrap."""
    import time

    t0 = time.perf_counter()
    tab = build_team(sc)
    t1 = time.perf_counter()
    sol = solve_team(tab)
    return TeamResult(sc, tab, sol, {"abstraction": t1 - t0, "solve": sol.seconds})
