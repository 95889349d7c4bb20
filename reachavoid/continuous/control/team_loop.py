"""The certified team of defenders in closed loop (docs/SEMANTICS.md, "Several defenders in the
continuous game", the theorem's strategy), one decision per sampling instant.

:class:`CertifiedTeam` keeps the theorem's invariant as the single
:class:`~reachavoid.continuous.control.closed_loop.CertifiedDefender` does, for k defenders:

* it tracks every defender's cell ``D_i`` (the cell the last move sent it to), and at
  each instant takes an attacker cell ``A`` containing ``x_a`` with ``(A, D_1..D_k)``
  winning (none: :class:`~reachavoid.common.errors.VerificationError`, the certificate is
  refuted) and plays :meth:`TeamResult.defender_moves`;
* ``"move"``: each defender moves into its chosen box through its own
  :class:`~reachavoid.continuous.control.controller.DefenderController` (speed ``v_i``), which
  checks (M1), (M2) and that the robot is in its tracked cell;
* ``"guard"`` latches for the defender whose certificate holds (Lemma 3 concerns it
  alone): from then on it runs to its aim at full speed and holds, the others hold;
* ``"captured"``: every defender holds.

At the start (no tracked cells) a capture now, then one defender's guard lemma at the
exact points, then the joint game decide, as :meth:`TeamResult.defender_wins` certifies.
The memory (tracked cells, the guards' aims, the capture latch) is :meth:`state`, the
JSON object that :mod:`reachavoid.continuous.control.team_strategy` hands back to the caller.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError, VerificationError
from reachavoid.continuous.control.controller import DefenderController, Motion

__all__ = ["CertifiedTeam", "hold", "team_arenas"]


def hold(p: np.ndarray, t0: float, tau: float) -> Motion:
    """Stay at ``p`` for the period ``[t0, t0 + tau]``."""
    T = np.array([t0, t0 + tau], float)
    P = np.array([p, p], float)
    T.setflags(write=False)
    P.setflags(write=False)
    return Motion(T, P, "stay", "exact", 0.0)


def team_arenas(res: Any) -> tuple[Any, ...]:
    """One :class:`~reachavoid.continuous.model.arena.Arena` per defender (its own speed; the common rest)."""
    from reachavoid.continuous.control.closed_loop import arena_from_scenario
    from reachavoid.continuous.solve.team import proxy

    return tuple(arena_from_scenario(proxy(res.scenario, i, res.team.tau)) for i in range(res.k))


@dataclass
class CertifiedTeam:
    """The team's certified strategy as a policy: ``team(t, xa, xds)`` -> one Motion per defender."""

    result: Any  # a reachavoid.continuous.solve.team_result.TeamResult
    cells: tuple[int, ...] | None = None
    aims: list[np.ndarray | None] = field(default_factory=list)
    captured: bool = False
    modes: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.aims:
            self.aims = [None] * self.result.k
        self.arenas = team_arenas(self.result)
        self.controllers = tuple(DefenderController(a.defender_speed, self.result.team.tau, norm=a.norm, arena=a)
                                 for a in self.arenas)

    def state(self) -> dict[str, Any]:
        """The memory as a JSON-ready object (module docstring)."""
        return {"cells": None if self.cells is None else [int(c) for c in self.cells],
                "aims": [None if a is None else [float(v) for v in a] for a in self.aims],
                "captured": bool(self.captured)}

    def __call__(self, t: float, xa: np.ndarray, xds: np.ndarray) -> list[Motion]:
        """The motions of the period ``[t, t + tau]`` from the exact positions at ``t``."""
        xa, xds = np.asarray(xa, float), np.asarray(xds, float).reshape(self.result.k, 2)
        if self.cells is None and not self.captured and not any(a is not None for a in self.aims):
            self._start(xa, xds)
        if not self.captured and not any(a is not None for a in self.aims):
            return self._game(t, xa, xds)
        mode = "captured" if self.captured else "guard"
        self.modes.append(mode)
        return [self._guard(i, t, xa, xd) if self.aims[i] is not None else hold(xd, t, self.result.team.tau)
                for i, xd in enumerate(xds)]

    def _start(self, xa: np.ndarray, xds: np.ndarray) -> None:
        from reachavoid.continuous.model import geometry as geo
        from reachavoid.continuous.solve.certificates import point_guard
        from reachavoid.continuous.solve.team import proxy

        res = self.result
        sc = res.scenario
        if any(np.hypot(*(xa - xd)) <= sc.capture_radius - geo.slack(sc) for xd in xds):
            self.captured = True
            return
        for i, xd in enumerate(xds):
            if bool(point_guard(proxy(sc, i, res.team.tau), xa[0], xa[1], xd[0], xd[1])):
                self.aims[i] = np.asarray(res.team.parts[i].guard.centre, float)
                return
        one = res._single()
        cells = [[int(c) for c in one.cells_of(xa[0], xa[1], "attacker").ravel() if c >= 0]]
        cells += [[int(c) for c in one.cells_of(x[0], x[1], "defender").ravel() if c >= 0] for x in xds]
        for combo in itertools.product(*cells):
            if bool(res.in_win(*combo)):
                self.cells = tuple(combo[1:])
                return
        raise SpecError("the start is not certified for the defenders (no capture now, no guard "
                        "certificate, no winning joint cell state contains it)", field="starts")

    def _game(self, t: float, xa: np.ndarray, xds: np.ndarray) -> list[Motion]:
        from reachavoid.continuous.control.closed_loop import box_polygon

        res, tau = self.result, self.result.team.tau
        assert self.cells is not None
        a = self._attacker_cell(xa)
        acts = res.defender_moves(a, self.cells)
        mode = "guard" if any(x.mode == "guard" for x in acts) else acts[0].mode
        self.modes.append(mode)
        if mode == "captured":
            self.captured = True
            return [hold(xd, t, tau) for xd in xds]
        if mode == "guard":
            i = next(j for j, x in enumerate(acts) if x.mode == "guard")
            self.aims[i] = np.asarray(acts[i].aim, float)
            return [self._guard(i, t, xa, xd) if j == i else hold(xd, t, tau) for j, xd in enumerate(xds)]
        boxes = res.team.grid.boxes
        out = [ctrl.move_to_cell(xd, box_polygon(boxes[d]), box_polygon(act.box), t0=t)
               for ctrl, xd, d, act in zip(self.controllers, xds, self.cells, acts)]
        self.cells = tuple(int(x.cell) for x in acts)
        return out

    def _guard(self, i: int, t: float, xa: np.ndarray, xd: np.ndarray) -> Motion:
        from reachavoid.continuous.control.policies import GuardDefender
        from reachavoid.continuous.control.simulate import Observation

        g = GuardDefender(self.controllers[i], self.arenas[i], aim=self.aims[i])
        return g(Observation(0, float(t), xa.copy(), np.asarray(xd, float).copy()))

    def _attacker_cell(self, xa: np.ndarray) -> int:
        assert self.cells is not None
        for a in self.result._single().cells_of(xa[0], xa[1], "attacker").ravel():
            if a >= 0 and bool(self.result.in_win(int(a), *self.cells)):
                return int(a)
        raise VerificationError(f"certificate refuted: no attacker cell containing {xa.tolist()} is winning "
                                f"with the defenders' cells {list(self.cells)}")
