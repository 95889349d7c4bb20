"""summary.json (and pictures) of ``reachavoid synth`` for a team of defenders."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from reachavoid.teams.check.result import TeamCheck
from reachavoid.teams.control.play import JointPlay, joint_play
from reachavoid.teams.solve.defenders import TeamResult

__all__ = ["team_summary", "write_team_outputs", "SOLVED"]

SOLVED = {
    "reach-avoid": "safety: the attacker never stands on the target uncaptured",
    "paper": "the paper's (20): eventually some defender captures (the attacker stays once on the target)",
    "capture": "both: never on the target uncaptured, and eventually capture",
}


def team_summary(res: TeamResult, check: TeamCheck, play: JointPlay | None = None) -> dict[str, Any]:
    """The content of summary.json for k defenders against one attacker."""
    team = res.team
    sc = team.scenario
    part = team.abstraction.partition
    names = part.names
    out: dict[str, Any] = {
        "scenario": sc.name,
        "cells": part.size,
        "obstacles": list(part.obstacles),
        "target": sc.target,
        "attacker": list(team.attackers[0]),
        "defenders": team.k,
        "defender_starts": [list(d) for d in team.defenders],
        "semantics": sc.semantics(),
        "engine": res.engine,
        "realizable": res.realizable,
        "solved": SOLVED[sc.objective],
        "initial": {names[a]: (None if w is None else [names[x] for x in w]) for a, w in res.witness.items()},
        "winning_count": res.winning_count(),
        "states": res.states(),
        "iterations": res.iterations,
        "timings": {k: round(v, 6) for k, v in res.timings.items()},
        "check": {
            "method": check.method,
            "states": check.states,
            "transitions": check.transitions,
            "strategy": check.strategy_checked,
            "counterstrategy": check.counter_checked,
        },
    }
    if res.bdd_nodes() is not None:
        out["bdd_nodes"] = res.bdd_nodes()
    if play is not None:
        out["play"] = {"cells": play.named(names), "outcome": play.outcome, "policy": play.policy}
    return out


def write_team_outputs(res: TeamResult, check: TeamCheck, st: Any, pictures: bool = True) -> dict:
    """Write, into the staged folder ``st`` (:class:`reachavoid.common.staging.Staged`), the joint play
    as play.png and play.gif when asked, then summary.json (last, listing the files)."""
    out: Path = st.dir
    play = joint_play(res)
    data = team_summary(res, check, play)
    outputs: dict[str, str] = {}
    if pictures:
        from reachavoid.viz.teams import save_play_gif, save_play_png

        save_play_png(res.team, play, out / "play.png")
        outputs["play_png"] = "play.png"
        save_play_gif(res.team, play, out / "play.gif")
        outputs["play_gif"] = "play.gif"
    data["outputs"] = outputs
    return st.write_last("summary.json", data)
