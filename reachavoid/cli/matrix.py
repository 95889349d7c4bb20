"""``reachavoid matrix SPEC``: who wins under every objective, defender moves, stay and capture rule."""

from __future__ import annotations

import argparse
from typing import Any

from reachavoid.cli.shared import (
    grid_scenario,
    print_json,
    semantic_options,
)
from reachavoid.common.errors import SpecError


def run(args: argparse.Namespace) -> int:
    from reachavoid.estimate.resources import parse_size, require_memory
    from reachavoid.grid.control.semantics_table import semantics_table
    from reachavoid.grid.report.screen import format_play

    sc = grid_scenario(args)
    if sc.assumptions or sc.guarantees:
        raise SpecError("matrix compares the built-in objectives only; this scenario has its own assumptions or "
                        "guarantees (solve it with reachavoid synth)", source=args.spec, field="guarantees")
    limit = parse_size(args.max_memory) if args.max_memory else None
    require_memory(sc.with_options(defender_moves="game"), limit,
                   source=f"{args.spec} (matrix solves the game-guided defender too)")
    rows = semantics_table(sc)
    if args.json:
        print_json(rows)
        return 0
    print(f"{sc.name}: who wins from the initial cells ({', '.join(sc.attacker)} vs {', '.join(sc.defender)})")
    print(f"{'objective':<12}{'defender':<9}{'stay':<7}{'capture':<11}{'winner':<10}{'winning pairs':>14}  attacker's evasion")
    for r in rows:
        who = "defender" if r["realizable"] else "attacker"
        line = f"{r['objective']:<12}{r['defender_moves']:<9}{str(r['stay']):<7}{r['capture']:<11}{who:<10}{r['winning_count']:>9} / {r['pairs']:<4}"
        if r.get("evasion"):
            line += "  " + format_play(r["evasion"])
        print(line)
    return 0


def add(sub: Any) -> None:
    m = sub.add_parser("matrix", help="who wins under every objective, defender moves, stay, capture")
    m.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    m.add_argument("--json", action="store_true")
    semantic_options(m)
    m.set_defaults(func=run)
