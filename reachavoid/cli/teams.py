"""``reachavoid synth`` for team scenarios (called from :mod:`reachavoid.cli`)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from reachavoid.common import progress
from reachavoid.common.errors import SpecError
from reachavoid.grid.model.scenario import Scenario
from reachavoid.teams.model.team import team_of

__all__ = ["synth_team"]


def synth_team(sc: Scenario, args: argparse.Namespace) -> int:
    """Solve a team scenario, check it, write ``build/<name>/`` and print a summary."""
    if getattr(args, "engine", "auto") != "auto":
        raise SpecError("teams are solved by the joint fixpoint engine only; drop --engine",
                        source="<command line>", field="engine")
    team = team_of(sc)
    from reachavoid.common.staging import output_folder
    from reachavoid.overrides import record

    with output_folder(Path(args.out) if args.out else Path("build") / sc.name) as st:
        record(args, st)
        if team.m > 1:
            from reachavoid.teams.report.attackers import synth_attackers

            data = synth_attackers(team, st, pictures=getattr(args, "figures", True))
            lines = data.pop("_lines")
        else:
            data, lines = _defenders(team, st, getattr(args, "figures", True))
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print("\n".join(lines))
    return 0


def _defenders(team, st, pictures: bool = True) -> tuple[dict, list[str]]:
    from reachavoid.teams.check.verify import check_team
    from reachavoid.teams.report.files import write_team_outputs
    from reachavoid.teams.solve.engine import solve_team, team_engine

    sc = team.scenario
    t = time.perf_counter()
    _ = team.games
    built = time.perf_counter() - t
    size = "states" if team_engine(team) == "explicit" else "BDD nodes"
    res = solve_team(team, progress=lambda i, nodes: progress.tick(
        f"joint fixpoint ({team.k} defenders): iteration {i}, {nodes} {size}"))
    progress.clear()
    res.timings["abstraction_and_games"] = built
    t = time.perf_counter()
    check = check_team(res)
    res.timings["check"] = time.perf_counter() - t
    from reachavoid.teams.control.saved import save_defenders

    save_defenders(res, st.dir)  # strategy.json + strategy.bdd.json: `reachavoid next`, load_strategy
    data = write_team_outputs(res, check, st, pictures=pictures)
    names = team.abstraction.partition.names
    verdict = "REALIZABLE: the defenders win" if res.realizable else "UNREALIZABLE: the attacker wins"
    lines = [
        f"{sc.name}: {verdict} ({data['solved']})",
        "  semantics: " + ", ".join(f"{k}={v}" for k, v in sc.semantics().items()),
        f"  {team.k} defenders; winning set: {data['winning_count']} of {data['states']} joint states",
    ]
    for a, w in res.witness.items():
        how = ("defenders start in " + ", ".join(names[x] for x in w) + " and win") if w else "no joint start wins"
        lines.append(f"  attacker from {names[a]}: {how}")
    play = " -> ".join("/".join(c) for c in data["play"]["cells"])
    lines.append(f"  one play ({data['play']['policy']}; {data['play']['outcome']}): {play}")
    lines.append(f"  checked independently ({check.method}): strategy and counterstrategy")
    lines.append("  time: " + ", ".join(f"{k} {v:.3f} s" for k, v in data["timings"].items()))
    lines.append(f"  files: {st.out}/ (" + ", ".join(data["files"]) + ")")
    return data, lines
