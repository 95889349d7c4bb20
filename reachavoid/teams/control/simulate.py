"""``reachavoid simulate`` on a grid team spec: the joint plays driven in continuous space.

The rounds are those of :mod:`reachavoid.grid.control.simulate`, for every robot at once: the
active attackers choose their cells (policy below) and run their transition programs;
once the last of them entered its new cell (for a stay: when its program ends) the
defenders, who then know every attacker's cell, run theirs to the cells of the team's
strategy. Every robot is driven by the one :class:`~reachavoid.grid.control.controller.TransitionController`
of the arena (cvxpy, the scenario's ``dt``, ``horizon``, ``umax``), and every transition
gets the plan check of :mod:`reachavoid.grid.control.simulate` (each sample in the source, then in the
destination, the crossing segment in their union, the last sample in the destination):
``plan_violations`` counts the breaches over all robots (0: the motion refines the plan).

Strategies. One attacker: the defenders play the joint strategy
(:class:`reachavoid.teams.solve.defenders.TeamStrategy`) from the winning start the solver found;
the attacker walks a shortest path to the target (``straight``, the default), evades
the nearest defender (``greedy``), moves at random (``random``, seeded), follows
``--attacker-path``, or plays the counterstrategy (``counter``, from a start the team
loses). Several attackers: every active attacker walks a shortest path to the target and
the defenders play the exact value's optimal reply (:meth:`AttackersValue.reply`).
From a start the team does not win (one attacker: no winning joint start; several:
the value is above 0) the command refuses unless ``allow_fallback``: then the defenders
chase (one attacker) or keep the optimal reply that lets at most ``value`` score, labelled.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError

__all__ = ["TeamTrajectory", "drive", "controller_of", "POLICIES"]

#: Attacker policies of one attacker against a team.
POLICIES = ("straight", "greedy", "random", "path", "counter")


@dataclass
class TeamTrajectory:
    """Samples of every robot (``(T, 2)`` each, on the clock ``dt``), cells per round, the plan check."""

    scenario: str
    policy: str
    attackers: list[list[np.ndarray]]
    defenders: list[list[np.ndarray]]
    attacker_cells: list[list[str]] = field(default_factory=list)
    defender_cells: list[list[str]] = field(default_factory=list)
    outcome: str = ""
    plan_violations: int = 0
    solve_ms: list[float] = field(default_factory=list)

    def xy(self, who: str) -> list[np.ndarray]:
        return [np.vstack(s) for s in (self.attackers if who == "a" else self.defenders)]

    def to_json(self, dt: float) -> dict[str, Any]:
        a, d = self.xy("a"), self.xy("d")
        return {"scenario": self.scenario, "policy": self.policy, "outcome": self.outcome,
                "rounds": len(self.attacker_cells) - 1, "attacker_cells": self.attacker_cells,
                "defender_cells": self.defender_cells, "plan_violations": int(self.plan_violations),
                "step_solve_ms": [float(x) for x in self.solve_ms],
                "times": (np.arange(len(a[0])) * dt).tolist(),
                "attackers_xy": [x.tolist() for x in a], "defenders_xy": [x.tolist() for x in d]}


def controller_of(team: Any) -> Any:
    """The transition controller of a team's arena (as :func:`reachavoid.grid.control.simulate.controller_for`)."""
    from reachavoid.grid.control.controller import ControlSettings, TransitionController

    sc, part = team.base, team.abstraction.partition
    settings = ControlSettings(dt=sc.dt, horizon=sc.horizon, umax=sc.umax, input_set=sc.input_set, margin=sc.margin)
    return TransitionController({n: part.hrep(k) for k, n in enumerate(part.names)}, settings, lazy=True)


def drive(ctrl: Any, loc: Any, names: list[str], traj: TeamTrajectory, att: list[tuple[int, int]],
          dfd: list[tuple[int, int]]) -> None:
    """One round in continuous space (module docstring); ``(c, c')`` per robot, ``c = -1``: out (holds)."""
    from reachavoid.grid.control.simulate import _violations

    H = ctrl.settings.horizon
    runs: list[Any] = []
    trigger = 0
    for (a, an), sam in zip(att, traj.attackers):
        if a < 0:
            runs.append(None)
            continue
        r = ctrl.solve(names[a], names[an], sam[-1][-1])
        traj.solve_ms.append(r.solve_ms)
        traj.plan_violations += _violations(loc, r.positions, a, an)
        trigger = max(trigger, r.entry_step + 1 if an != a else H)
        runs.append(r)
    for r, sam in zip(runs, traj.attackers):
        last = sam[-1][-1:]
        sam.append(np.concatenate([r.positions[1:], np.repeat(r.positions[-1:], trigger, axis=0)])
                   if r is not None else np.repeat(last, H + trigger, axis=0))
    for (d, dn), sam in zip(dfd, traj.defenders):
        r = ctrl.solve(names[d], names[dn], sam[-1][-1])
        traj.solve_ms.append(r.solve_ms)
        traj.plan_violations += _violations(loc, r.positions, d, dn)
        sam.append(np.concatenate([np.repeat(sam[-1][-1:], trigger, axis=0), r.positions[1:]]))


def _start_robots(part: Any, a0: list[int], d0: list[int], sc: str, policy: str) -> TeamTrajectory:
    cen = part.centres
    return TeamTrajectory(sc, policy, [[cen[a][None].astype(float)] for a in a0],
                          [[cen[d][None].astype(float)] for d in d0],
                          [[part.names[a] for a in a0]], [[part.names[d] for d in d0]])


def check_policy(team: Any, policy: str, path: list[int] | None) -> None:
    """The policy and path a team spec takes (SpecError otherwise)."""
    if team.m > 1 and (path or policy not in ("straight",)):
        raise SpecError("several attackers walk a shortest path to the target; --attacker-path and "
                        "--attacker-policy are for one attacker", source="<command line>", field="--attacker-policy")
    if policy not in POLICIES:
        raise SpecError(f"a grid team spec takes one of {', '.join(POLICIES)}, got {policy!r}",
                        source="<command line>", field="--attacker-policy")
