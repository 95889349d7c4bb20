"""``reachavoid simulate SPEC`` on a grid team spec: solve, check, play, drive, write.

One run (``sim``, or ``sim_<policy>`` with ``--attacker-policy``): ``<name>.json`` (the
discrete cells per round, every robot's samples, the plan check), ``<name>.png`` and,
unless ``--no-gif``, ``<name>.gif`` (:mod:`reachavoid.viz.team_scene`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError

__all__ = ["simulate_grid_team"]


def _path(args: argparse.Namespace, team: Any) -> list[int] | None:
    if not args.attacker_path:
        return None
    part = team.abstraction.partition
    try:
        return [part.cell(x.strip(), "attacker_path") for x in args.attacker_path.split(",") if x.strip()]
    except SpecError as exc:
        raise exc.located("<command line>") from None


def _play(args: argparse.Namespace, team: Any) -> tuple[Any, str, dict[str, Any]]:
    from reachavoid.teams.control.simulate import check_policy
    from reachavoid.teams.control.simulate_play import drive_play, play_many, play_one

    path = _path(args, team)
    policy = "path" if path else (args.attacker_policy or "straight")
    check_policy(team, policy, path)
    if team.m > 1:
        att, dfd, outcome, label, info = play_many(team, args.allow_fallback)
    else:
        from reachavoid.teams.check.verify import check_team
        from reachavoid.teams.solve.engine import solve_team

        res = solve_team(team)
        check = check_team(res)
        att, dfd, outcome, label = play_one(res, policy, path, args.seed, args.allow_fallback)
        info = {"realizable": res.realizable, "check": check.method}
    traj = drive_play(team, att, dfd, policy)
    traj.outcome = outcome
    return traj, label, info


def _pictures(team: Any, traj: Any, folder: Path, name: str, gif: bool, title: str) -> list[str]:
    from reachavoid.viz.team_scene import Robot, grid_background, team_gif, team_png

    domain, draw = grid_background(team.abstraction.partition, team.scenario.target)
    m = len(traj.attackers)
    robots = [Robot("attacker" if m == 1 else f"attacker {i + 1}", True, i, xy) for i, xy in enumerate(traj.xy("a"))]
    robots += [Robot(f"defender {j + 1}", False, j, xy) for j, xy in enumerate(traj.xy("d"))]
    team_png(folder / f"{name}.png", domain, draw, robots, title)
    files = [f"{name}.png"]
    if gif:
        times = np.arange(len(traj.xy("a")[0])) * team.base.dt
        team_gif(folder / f"{name}.gif", domain, draw, robots, times, team.scenario.name, traj.outcome)
        files.append(f"{name}.gif")
    return files


def simulate_grid_team(args: argparse.Namespace, sc: Any) -> int:
    """The command (module docstring); ``sc`` has the command line's options applied."""
    from reachavoid.common.staging import output_folder
    from reachavoid.grid.report.files import atomic_write
    from reachavoid.teams.model.team import team_of

    try:
        team = team_of(sc)
    except SpecError as exc:
        raise exc.located(args.spec) from None
    name = f"sim_{args.attacker_policy}" if args.attacker_policy else "sim"
    with output_folder(Path(args.out) if args.out else Path("build") / sc.name) as st:
        try:
            traj, label, info = _play(args, team)
        except SpecError as exc:  # the options a team game takes: name the spec
            raise (exc.located(args.spec) if exc.source is None else exc) from None
        title = f"{sc.name}: {traj.outcome} ({traj.plan_violations} plan violations)\ndefenders: {label}"
        files = _pictures(team, traj, st.dir, name, args.gif, title)
        data = {"name": name, "defenders": team.k, "attackers": team.m, "semantics": sc.semantics(),
                "defender_policy": label, **info, **traj.to_json(team.base.dt),
                "files": sorted([*files, f"{name}.json"])}
        atomic_write(st.dir / f"{name}.json", json.dumps(data, indent=1) + "\n")
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    extra = f"; {info['scored']} scored, {info['captured']} captured" if "scored" in info else ""
    print(f"{name}: {traj.outcome} after {data['rounds']} rounds{extra}; defenders: {label}; "
          f"{traj.plan_violations} plan violations")
    print(f"  files: {st.out}/ (" + ", ".join(data["files"]) + ")")
    return 0
