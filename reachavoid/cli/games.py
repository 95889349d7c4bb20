"""``reachavoid games SPEC``: the matrix games of eq. (7), one of them or the whole decision table (17)."""

from __future__ import annotations

import argparse
from typing import Any

from reachavoid.cli.shared import (
    grid_scenario,
    print_json,
    semantic_options,
)
from reachavoid.common.errors import SizeLimitError, SpecError
from reachavoid.grid.model.scenario import Scenario


def run(args: argparse.Namespace) -> int:
    from reachavoid.grid.model.abstraction import build_abstraction
    from reachavoid.grid.model.games import count_note, game_at

    sc = grid_scenario(args)
    if args.table:
        ab = _write_table(args, sc)
    else:
        ab = build_abstraction(sc)  # one game needs one matrix, not the table
    if args.defender or args.attacker:
        if not (args.defender and args.attacker):
            raise SpecError("give both --defender and --attacker", source="<command line>")
        try:
            game = game_at(ab, args.defender, args.attacker, mixed=args.mixed)
        except SpecError as exc:
            raise exc.located("<command line>") from None
        except ValueError as exc:
            raise SpecError(str(exc), source="<command line>") from None
        if args.json:
            print_json(game.to_json())
        else:
            print(_format_game(game))
    elif not args.table:
        print(count_note(ab))
    return 0


def _write_table(args: argparse.Namespace, sc: Scenario) -> Any:
    """``--table CSV``: the whole decision table, staged (nothing is written unless all of it is)."""
    from reachavoid.common.staging import output_file
    from reachavoid.grid.model.abstraction import build_abstraction
    from reachavoid.grid.model.games import build_games, require_csv_size

    if args.defender and not args.attacker or args.attacker and not args.defender:
        raise SpecError("give both --defender and --attacker", source="<command line>")
    with output_file(args.table, "--table") as st:
        ab = build_abstraction(sc)
        try:
            require_csv_size(ab)  # before computing a table that will not be written
        except SizeLimitError as exc:
            raise SpecError(f"{exc}; ask for one game with --defender and --attacker",
                            source="<command line>", field="--table") from None
        table = build_games(ab, keep_values=True)
        rows = table.write_csv(st.path)
    print(f"{table.count_note()}\nwrote {rows} rows (defender, attacker, security moves) to {st.out}")
    return ab


def _format_game(game: Any) -> str:
    def cell(x: float) -> str:
        return "+inf" if x == float("inf") else f"{x:.3f}"

    width = max(8, *(len(c) for c in game.cols))
    head = " " * 10 + "".join(f"{c:>{width + 2}}" for c in game.cols)
    lines = [
        f"game: defender {game.defender}, attacker {game.attacker} "
        "(rows: defender moves, columns: attacker moves; defender maximises)",
        head,
    ]
    for name, row in zip(game.rows, game.matrix):
        lines.append(f"{name:>10}" + "".join(f"{cell(x):>{width + 2}}" for x in row))
    lines.append(f"maximin {cell(game.maximin)}, minimax {cell(game.minimax)}, "
                 f"saddle point: {'yes' if game.saddle_point else 'no'}")
    lines.append(f"security moves: {', '.join(game.security_moves) or '(none)'}")
    if game.mixed_value is not None:
        lines.append(f"mixed value: {cell(game.mixed_value)}")
    return "\n".join(lines)


def add(sub: Any) -> None:
    g = sub.add_parser("games", help="the matrix games of eq. (7) and the decision table (17)")
    g.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    g.add_argument("--defender", help="defender cell of the game to print")
    g.add_argument("--attacker", help="attacker cell of the game to print")
    g.add_argument("--json", action="store_true", help="print the game as JSON")
    g.add_argument("--mixed", action="store_true", help="also the mixed-strategy value (LP)")
    g.add_argument("--table", metavar="CSV", help="write the whole decision table to CSV")
    semantic_options(g)
    g.set_defaults(func=run)
