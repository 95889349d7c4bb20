"""``reachavoid next DIR``: the defender's next move from a saved strategy, without re-synthesis."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from reachavoid.cli.shared import (
    print_json,
)
from reachavoid.common.errors import SpecError


def run(args: argparse.Namespace) -> int:
    from reachavoid.grid.control.export import load_strategy

    strat = load_strategy(args.dir)
    from reachavoid.cli.teams_next import is_team, next_team

    if is_team(strat):  # grid or continuous, several robots
        return next_team(args, strat)
    from reachavoid.cli.continuous_next import grid_args, is_continuous

    if is_continuous(strat):
        from reachavoid.cli.continuous_next import next_command

        return next_command(args, strat)
    grid_args(args)
    try:
        ans = strat.query(args.attacker, args.defender, args.attacker_to)
    except SpecError as exc:
        folder = Path(args.dir) if Path(args.dir).is_dir() else Path(args.dir).parent
        nearest = folder / "strategy_nearest.json"
        if "does not win" in str(exc) and not strat.meta["realizable"] and nearest.exists():
            raise SpecError(f"{exc.detail}; this reading is unrealizable: the nearest reading in "
                            f"which the defender wins is saved as {nearest}", source=exc.source,
                            field=exc.field) from None
        raise
    if args.json:
        print_json(ans)
        return 0
    end = " (captured)" if ans["captured"] else (" (game over)" if ans["game_over"] else "")
    print(f"defender {ans['defender']} -> {ans['defender_to']}{end} "
          f"(attacker {ans['attacker']} -> {ans['attacker_to']})")
    return 0


def add(sub: Any) -> None:
    x = sub.add_parser("next", help="the defender's next move from a saved strategy (synth writes it)")
    x.add_argument("dir", metavar="DIR", help="a synth output folder, or a strategy*.json file")
    x.add_argument("--attacker", help="the attacker's cell (grid game; teams: A1,A2,...)")
    x.add_argument("--defender", help="the defender's cell (grid game; teams: D1,D2,...)")
    x.add_argument("--attacker-to", dest="attacker_to", help="the attacker's new cell (grid game; teams: one per attacker)")
    x.add_argument("--json", action="store_true", help='print {"defender_to": ..., ...}')
    from reachavoid.cli.continuous_next import add_options as add_next_options

    add_next_options(x)
    x.set_defaults(func=run)
