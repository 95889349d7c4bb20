"""Several attackers: ``reachavoid synth``'s files (the play and the check come from control and check)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.common.errors import SizeLimitError, SpecError
from reachavoid.teams.check.attackers import check_attackers
from reachavoid.teams.control.attackers_play import MultiPlay, multi_play
from reachavoid.teams.model.team import Team
from reachavoid.teams.solve.attackers import (
    AttackersValue,
    solve_attackers,
    validate_attackers,
)

__all__ = ["synth_attackers"]


def _exact(team: Team) -> tuple[AttackersValue | None, str]:
    try:
        return solve_attackers(team), ""
    except SizeLimitError as exc:
        return None, str(exc)


def synth_attackers(team: Team, st: Any, pictures: bool = True) -> dict[str, Any]:
    """Exact value (where it fits), assignment bound (one start cell per robot), files and summary lines.

    ``st`` is the staged output folder (:class:`reachavoid.common.staging.Staged`);
    summary.json is written last and lists the files.
    """
    from reachavoid.teams.solve.assignment import assign

    validate_attackers(team)
    sc = team.scenario
    sol, why = _exact(team)
    try:
        asg, why_asg = assign(team), ""
    except SpecError as exc:
        if sol is None:
            raise
        asg, why_asg = None, exc.detail
    data: dict[str, Any] = {
        "scenario": sc.name, "cells": team.abstraction.partition.size, "target": sc.target,
        "attackers": team.m, "defenders": team.k, "semantics": sc.semantics(),
        "attacker_starts": [list(x) for x in team.attackers], "defender_starts": [list(x) for x in team.defenders],
    }
    lines = [f"{sc.name}: {team.m} attackers against {team.k} defenders (reach-avoid scoring)"]
    lines.append(_exact_part(team, sol, why, data))
    line = _assignment_part(team, asg, why_asg, data)
    lines += [line] if line else []
    data["outputs"] = _outputs(team, sol, asg, st.dir, data, pictures)
    st.write_last("summary.json", data)
    lines.append(f"  files: {st.out}/ (" + ", ".join(data["files"]) + ")")
    return {**data, "_lines": lines}


def _exact_part(team: Team, sol: AttackersValue | None, why: str, data: dict[str, Any]) -> str:
    """summary.json's ``exact`` (the value from the starts and its sampled check) and its line."""
    names = team.abstraction.partition.names
    if sol is None:
        data["exact"] = {"value": None, "why": why}
        return f"  exact value: not computed ({why})"
    chk = check_attackers(sol)
    a0, d0 = sol.starts
    data["exact"] = {"value": sol.start_value, "iterations": sol.iterations, "check": chk,
                     "starts": {"attackers": [names[x] for x in a0], "defenders": [names[x] for x in d0]},
                     "timings": sol.timings}
    return (f"  exact value: at most {sol.start_value} of {team.m} attackers score "
            f"(defenders start in {', '.join(names[x] for x in d0)}; checked: {chk['method']})")


def _assignment_part(team: Team, asg: Any, why: str, data: dict[str, Any]) -> str | None:
    """summary.json's ``assignment`` (the matching bound and its units) and its line."""
    if asg is None:
        data["assignment"] = {"bound": None, "why": why}
        return None
    data["assignment"] = {
        "bound": asg.bound, "bound_1v1": asg.bound_1v1,
        "units": [{"defenders": [_robot(team, "defenders", j) for j in u], "attacker": _robot(team, "attackers", i)}
                  for u, i in asg.units],
        "beats_1v1": [[int(j) for j in np.nonzero(asg.beats[i])[0]] for i in range(team.m)],
        "pincers": [list(p) for p in asg.pincers], "timings": asg.timings,
    }
    return (f"  assignment bound: at most {asg.bound} score ({len(asg.units)} attackers covered; "
            f"1v1 matching alone: {asg.bound_1v1}; pincers found: {len(asg.pincers)})")


def _outputs(team: Team, sol: AttackersValue | None, asg: Any, out: Path, data: dict[str, Any],
             pictures: bool) -> dict[str, str]:
    """The saved strategy (the exact value's, else the assignment's), the play and its pictures."""
    from reachavoid.teams.control.saved import save_assignment, save_attackers

    files: dict[str, str] = {}
    if sol is None and asg is None:
        return files
    if sol is not None:  # the exact value's strategy: `reachavoid next`, load_strategy
        save_attackers(sol, out)
    else:  # beyond the exact value: the assignment's units
        save_assignment(asg, out)
    files["strategy"] = "strategy.json"
    starts = sol.starts if sol is not None else (asg.starts_a, asg.starts_d)
    play = multi_play(team, starts, sol.reply if sol is not None else asg.reply,
                      "defenders: exact optimal strategy" if sol is not None else "defenders: assignment")
    data["play"] = {"policy": play.policy + "; attackers: greedy toward the target",
                    "scored": play.scored, "captured": play.captured, "rounds": len(play.attackers) - 1}
    if pictures:
        files.update(_pictures(team, play, asg, out))
    return files


def _robot(team: Team, who: str, i: int) -> str:
    """A robot by its initial cells (joined by |)."""
    return "|".join(getattr(team, who)[i])


def _pictures(team: Team, play: MultiPlay, asg, out: Path) -> dict[str, str]:
    from reachavoid.viz import save
    from reachavoid.viz.teams import animate_play, plot_matching, plot_play

    part = team.abstraction.partition
    files = {}
    p = out / "play.png"
    save(plot_play(part, team.scenario.target, play.attackers, play.defenders,
                   title=f"{team.scenario.name}: {play.scored} scored, {play.captured} captured"), p)
    files["play_png"] = p.name
    p = out / "play.gif"
    animate_play(part, team.scenario.target, play.attackers, play.defenders, p, title=team.scenario.name)
    files["play_gif"] = p.name
    if asg is not None:
        edges = [(int(j), int(i)) for i, j in zip(*np.nonzero(asg.beats))]
        fig = plot_matching([f"d{j + 1} {part.names[x]}" for j, x in enumerate(asg.starts_d)],
                            [f"a{i + 1} {part.names[x]}" for i, x in enumerate(asg.starts_a)],
                            edges, asg.pincers, asg.units, title=f"assignment: at most {asg.bound} score")
        p = out / "matching.png"
        save(fig, p)
        files["matching_png"] = p.name
    return files
