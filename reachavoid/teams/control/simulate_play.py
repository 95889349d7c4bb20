"""The discrete joint plays that ``reachavoid simulate`` drives on a grid team spec
(:mod:`reachavoid.teams.control.simulate`), and the driving of their rounds.

A play is an array of attacker cells ``(T, m)`` (-1 once out of the game; a captured or
scoring attacker is recorded in its last cell, then -1) and of defender cells ``(T, k)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError, VerificationError
from reachavoid.teams.control.simulate import TeamTrajectory, _start_robots, controller_of, drive

__all__ = ["play_one", "play_many", "drive_play"]

_CLI = "<command line>"


def _start_one(res: Any, policy: str, path: list[int] | None) -> int:
    team = res.team
    starts = [int(x) for x in team.initial("attackers", 0)]
    names = team.abstraction.partition.names
    if path is not None:
        if path[0] not in starts:
            raise SpecError(f"the path starts in {names[path[0]]}, not one of the spec's attacker cells "
                            f"({', '.join(names[x] for x in starts)})", source=_CLI, field="--attacker-path")
        return path[0]
    if policy == "counter":
        lost = [x for x in starts if res.witness.get(x) is None]
        if not lost:
            raise SpecError('policy "counter": the team wins from every attacker start; the counterstrategy '
                            "has no move there", source=_CLI, field="--attacker-policy")
        return lost[0]
    return starts[0]


def _choose(res: Any, mv: Any, policy: str, a: int, D: tuple, r: int, path: list[int] | None, rng: Any) -> int:
    from reachavoid.teams.control.play import _evader, _greedy_attacker

    legal = sorted({int(c) for c in mv.attacker(np.array([a]), np.array([D]))[0] if c >= 0})
    if policy == "path":
        assert path is not None
        if path[r + 1] not in legal:
            names = res.team.abstraction.partition.names
            raise SpecError(f"step {r + 1} ({names[a]} -> {names[path[r + 1]]}) is not a legal attacker move",
                            source=_CLI, field="--attacker-path")
        return path[r + 1]
    if policy == "counter":
        return int(res.counter.next(a, D))
    if policy == "random":
        return int(legal[int(rng.integers(len(legal)))])
    return _evader(mv, a, D) if policy == "greedy" else _greedy_attacker(mv, a, D)


def play_one(res: Any, policy: str, path: list[int] | None, seed: int, allow_fallback: bool,
             rounds: int = 60) -> tuple[np.ndarray, np.ndarray, str, str]:
    """One attacker against the team: cells, outcome and the defenders' label (module docstring of simulate)."""
    from reachavoid.teams.control.play import _chasers
    from reachavoid.teams.solve.defenders import Moves

    team, mv = res.team, Moves(res.team)
    names = team.abstraction.partition.names
    a = _start_one(res, policy, path)
    D = res.witness.get(a)
    win = D is not None
    if not win and policy != "counter" and not allow_fallback:
        raise SpecError(f"the defenders lose from attacker {names[a]} (no joint start of theirs wins), so the "
                        "team strategy has no moves there; pass --allow-fallback to watch chasing defenders "
                        "instead (labelled)", source=_CLI, field="defenders")
    if policy == "counter" and win:
        raise SpecError(f'policy "counter": the team wins from {names[a]}', source=_CLI, field="--attacker-policy")
    D = tuple(D) if win else tuple(int(team.initial("defenders", i)[0]) for i in range(team.k))
    rng, att, dfd, outcome = np.random.default_rng(seed), [a], [D], "time-limit"
    for r in range(rounds):
        if mv.captured(np.array([a]), np.array([D]))[0]:
            outcome = "captured"
            break
        if a == mv.t and not mv.paper:
            outcome = "target-reached"
            break
        if path is not None and r == len(path) - 1:
            outcome = "path-ended"
            break
        an = _choose(res, mv, policy, a, D, r, path, rng)
        Dn = res.strategy.next(a, D, an) if win else _chasers(mv, a, D, an, team.k)
        if Dn is None:
            outcome = "defender-stuck"
            break
        swapped = mv.swapped(np.array([a]), np.array([D]), np.array([an]), np.array([Dn]))[0]
        a, D = an, tuple(Dn)
        att.append(a)
        dfd.append(D)
        if swapped:
            outcome = "captured"
            break
    label = "strategy" if win else "chasers (NOT the team strategy: the defenders lose from this start)"
    return np.array(att)[:, None], np.array(dfd), outcome, label


def _many_strategy(team: Any) -> tuple[Any, Any, int, str, dict[str, Any]]:
    """(starts, reply, guaranteed score, label, info): the exact value, or where it is too large the
    assignment bound (its units play their 1v1 and 2v1 strategies; at most ``bound`` score)."""
    from reachavoid.common.errors import SizeLimitError
    from reachavoid.teams.check.attackers import check_attackers
    from reachavoid.teams.solve.attackers import solve_attackers

    try:
        sol = solve_attackers(team)
    except SizeLimitError as exc:
        from reachavoid.teams.solve.assignment import assign

        asg = assign(team)
        return ((asg.starts_a, asg.starts_d), asg.reply, asg.bound, "assignment (units play their 1v1 and 2v1 "
                "strategies)", {"bound": asg.bound, "exact": f"not computed ({exc})"})
    check = check_attackers(sol)
    return sol.starts, sol.reply, sol.start_value, "exact optimal reply", {"value": sol.start_value,
                                                                          "check": check["method"]}


def play_many(team: Any, allow_fallback: bool) -> tuple[np.ndarray, np.ndarray, str, str, dict[str, Any]]:
    """Several attackers, each greedy toward the target, against the exact value's optimal reply
    (the assignment's where the exact value is too large)."""
    from reachavoid.teams.control.attackers_play import multi_play

    starts, reply, score, label, info = _many_strategy(team)
    if score > 0 and not allow_fallback:
        raise SpecError(f"the defenders do not win: up to {score} of {team.m} attackers score ({label}); pass "
                        "--allow-fallback to watch that reply anyway (labelled)", source=_CLI, field="defenders")
    play = multi_play(team, starts, reply, label, rounds=60)
    label += "" if score == 0 else f" (the defenders do not win: up to {score} score)"
    outcome = "all out" if play.scored + play.captured == team.m else "time-limit"
    info = {**info, "scored": play.scored, "captured": play.captured}
    first = np.array(starts[0])
    att = play.attackers.copy()
    att[0] = np.where(att[0] < 0, first, att[0])  # an attacker out at the start is drawn where it began
    return att, play.defenders, outcome, label, info


def drive_play(team: Any, att: np.ndarray, dfd: np.ndarray, policy: str) -> TeamTrajectory:
    """Drive every round of a discrete play (:func:`reachavoid.teams.control.simulate.drive`)."""
    from reachavoid.grid.control.simulate import _Locator

    part = team.abstraction.partition
    names = list(part.names)
    ctrl = controller_of(team)
    loc = _Locator([part.hrep(k) for k in range(part.size)])
    traj = _start_robots(part, [int(x) for x in att[0]], [int(x) for x in dfd[0]], team.scenario.name, policy)
    for r in range(len(att) - 1):
        moves = [(int(x), int(y)) if x >= 0 and y >= 0 else (-1, -1) for x, y in zip(att[r], att[r + 1])]
        drive(ctrl, loc, names, traj, moves, [(int(x), int(y)) for x, y in zip(dfd[r], dfd[r + 1])])
        traj.attacker_cells.append([names[y] if y >= 0 else "out" for y in att[r + 1]])
        traj.defender_cells.append([names[y] for y in dfd[r + 1]])
    if any(len(s) != len(traj.attackers[0]) for s in traj.attackers + traj.defenders):
        raise VerificationError("the robots' sample counts differ (a bug of the round driver)")
    return traj
