"""The certified defender in closed loop: the finite game's strategy, the controller, the simulator.

Bridges the core's result (a :class:`reachavoid.continuous.solve.result.ContinuousResult`,
used through its public methods only: ``cells_of``, ``in_win``,
``defender_move``, ``defender_action``, ``abstraction.grid.boxes``) and the
robots' modules. :class:`CertifiedDefender` keeps the invariant of the
soundness theorem (docs/SEMANTICS.md, "The continuous game"):

* it tracks the defender's cell ``d`` explicitly - the cell it was sent to by
  the last cell move - rather than re-locating the robot (a point on a shared
  edge lies in several cells, and the controller lands in the chosen cell only
  up to round-off);
* at each sampling instant it takes an attacker cell ``a`` containing
  ``x_a`` with ``(a, d)`` winning (one exists by the theorem; if none does, a
  :class:`~reachavoid.common.errors.VerificationError` is raised: the certificate is
  refuted) and plays ``defender_move(a, d)``;
* a ``"move"`` goes through :meth:`DefenderController.move_to_cell` (which
  checks the move's contract (M1), (M2) and that the robot is in ``d``), a
  ``"guard"`` latches: from then on the defender runs straight to the aim at
  full speed and holds there (the guard lemma's strategy), a ``"captured"``
  holds still;
* an ``"intercept"`` latches too: from then on the interception controller
  (:class:`reachavoid.continuous.control.intercept.InterceptDefender`, docs/SEMANTICS.md,
  "Interception (dominance regions)") plays. Besides the start, it latches at any
  sampling instant of the cell game at which the interception certificate holds at the
  exact positions (the theorem applies from any instant).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError, VerificationError
from reachavoid.continuous.control.controller import DefenderController, Motion
from reachavoid.continuous.control.policies import ATTACKERS, CellMove, Guard, StrategyDefender
from reachavoid.continuous.control.simulate import Observation, Play, SimSettings, simulate
from reachavoid.continuous.model.arena import Arena, make_arena

__all__ = ["arena_from_scenario", "CertifiedDefender", "simulate_certified", "box_polygon"]


def _vertices(geom: Any) -> np.ndarray:
    if hasattr(geom, "exterior"):
        return np.asarray(geom.exterior.coords, float)[:-1]
    return np.asarray(geom, float)


def arena_from_scenario(sc: Any) -> Arena:
    """The :class:`Arena` of a continuous scenario (domain, obstacles, target, radii, speeds, speed bound)."""
    target = np.asarray(sc.target, float) if not sc.target_is_polygon else _vertices(sc.target)
    return make_arena(
        _vertices(sc.domain),
        target,
        target_radius=float(sc.target_radius),
        obstacles=[_vertices(o) for o in sc.obstacles],
        capture_radius=float(sc.capture_radius),
        attacker_speed=float(sc.attacker_speed),
        defender_speed=float(sc.defender_speed),
        norm=getattr(sc, "speed_bound", "disk"),
    )


def box_polygon(box: Any) -> np.ndarray:
    """Vertices of the box ``(x0, y0, x1, y1)``, counter-clockwise."""
    x0, y0, x1, y1 = (float(v) for v in box)
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


@dataclass
class CertifiedDefender:
    """The synthesized strategy as a defender policy (module docstring).

    Parameters
    ----------
    result
        The core's result for the scenario.
    controller
        Per-period controller; its ``tau`` must be the abstraction's period.
    arena
        The scenario's arena.
    """

    result: Any
    controller: DefenderController
    arena: Arena
    cell: int | None = None
    aim: np.ndarray | None = None
    actions: list[str] = field(default_factory=list)
    intercept: Any = None

    def __call__(self, obs: Observation) -> Motion:
        if self.intercept is None and self.aim is None:
            self._latch_intercept(obs)
        if self.intercept is not None:
            self.actions.append("intercept")
            return self.intercept(obs)
        return StrategyDefender(self.controller, self.arena, self._decide)(obs)

    def _latch_intercept(self, obs: Observation) -> None:
        """Switch to the interception controller when its certificate holds at the exact positions."""
        (xa, ya), (xd, yd) = (float(v) for v in obs.attacker), (float(v) for v in obs.defender)
        if self.cell is None:  # the start: the action the result chooses
            try:
                mode = self.result.defender_action(xa, ya, xd, yd).mode
            except ValueError:
                return  # not certified: _decide reports it
            if mode == "intercept":
                self._start_intercept()
            return
        free = self.result.in_free_space(np.array([xa, xd]), np.array([ya, yd]))
        if bool(free.all()) and bool(self.result.intercept_certificate(xa, ya, xd, yd)):
            self._start_intercept()

    def _start_intercept(self) -> None:
        from reachavoid.continuous.control.intercept import InterceptDefender

        self.intercept = InterceptDefender(self.result.scenario, float(self.result.abstraction.tau))

    def _decide(self, obs: Observation) -> CellMove | Guard:
        if self.aim is not None:
            self.actions.append("guard")
            return Guard(self.aim)
        xa, xd = obs.attacker, obs.defender
        if self.cell is None:
            try:
                act = self.result.defender_action(xa[0], xa[1], xd[0], xd[1])
            except ValueError as exc:
                raise SpecError(f"start pair is not certified: {exc}", field="starts") from None
            if act.mode == "move":  # the start's own cell: the one defender_action used
                self.cell = self._start_cell(xa, xd)
        else:
            act = self.result.defender_move(self._attacker_cell(xa), self.cell)
        self.actions.append(act.mode)
        if act.mode == "guard":
            self.aim = np.asarray(act.aim, float)
            return Guard(self.aim)
        boxes = self.result.abstraction.grid.boxes
        if act.mode == "captured":
            here = box_polygon(boxes[self.cell]) if self.cell is not None else None
            return CellMove(here, here, goal=xd) if here is not None else Guard(xd)
        assert self.cell is not None
        source, self.cell = box_polygon(boxes[self.cell]), int(act.cell)
        return CellMove(source, box_polygon(act.box))

    def _start_cell(self, xa: np.ndarray, xd: np.ndarray) -> int:
        for a in self.result.cells_of(xa[0], xa[1], "attacker").ravel():
            for d in self.result.cells_of(xd[0], xd[1], "defender").ravel():
                if a >= 0 and d >= 0 and bool(self.result.in_win(a, d)):
                    return int(d)
        raise VerificationError("no winning cell pair contains the start")  # pragma: no cover

    def _attacker_cell(self, xa: np.ndarray) -> int:
        for a in self.result.cells_of(xa[0], xa[1], "attacker").ravel():
            if a >= 0 and bool(self.result.in_win(a, self.cell)):
                return int(a)
        raise VerificationError(
            f"certificate refuted: no attacker cell containing {xa.tolist()} is winning "
            f"with the defender's cell {self.cell}"
        )


def simulate_certified(
    result: Any,
    attacker: str,
    attacker_start: np.ndarray,
    defender_start: np.ndarray,
    *,
    seed: int = 0,
    substeps: int = 5,
    horizon: float | None = None,
    strict: bool = True,
    policy: Any = None,
) -> Play:
    """One closed-loop play of the certified defender against a named attacker policy.

    ``attacker`` is a key of :data:`reachavoid.continuous.control.policies.ATTACKERS`
    (or pass an attacker object as ``policy``, then ``attacker`` is only its label);
    the period is the abstraction's ``tau``; ``horizon`` defaults to four times
    the domain's diameter over the attacker's speed. With ``strict`` (default) a
    capture counts only at distance <= r - delta / 2, with delta the scenario's
    slack: the play checks that the defender keeps the certificate's slack
    (docs/SEMANTICS.md, "Slack"); the controller's checked tolerance must be below
    delta / 10 (else :class:`VerificationError`).
    """
    from reachavoid.continuous.control.controller import position_tolerance
    from reachavoid.continuous.model import geometry as geo

    sc = result.scenario
    arena = arena_from_scenario(sc)
    tau = float(result.abstraction.parameters()["tau"])
    if policy is None and attacker not in ATTACKERS:
        raise SpecError(f"must be one of {', '.join(ATTACKERS)}, got {attacker!r}",
                        field="attacker")
    if policy is None:
        policy = ATTACKERS[attacker](seed=seed) if attacker == "random" else ATTACKERS[attacker]()
    delta = geo.slack(sc)
    if position_tolerance(arena.scale) >= delta / 10:
        raise VerificationError(f"the controller's tolerance {position_tolerance(arena.scale):.3g} is not "
                                f"below slack / 10 = {delta / 10:.3g}: raise slack")
    if horizon is None:
        horizon = 4 * float(np.linalg.norm(np.ptp(arena.domain, axis=0))) / arena.attacker_speed
    ctrl = DefenderController(arena.defender_speed, tau, norm=arena.norm, arena=arena)
    defender = CertifiedDefender(result, ctrl, arena)
    settings = SimSettings(tau=tau, substeps=substeps, horizon=horizon,
                           check_radius=arena.capture_radius - delta / 2 if strict else None)
    return simulate(arena, np.asarray(attacker_start, float), np.asarray(defender_start, float),
                    defender, policy, settings)
