"""``reachavoid query SPEC``: three-valued answers for start pairs of a continuous spec."""

from __future__ import annotations

import argparse
from typing import Any

from reachavoid.cli.limits import add_limit_options
from reachavoid.cli.shared import load
from reachavoid.common.errors import SpecError


def run(args: argparse.Namespace) -> int:
    from reachavoid.continuous.model.scenario import ContinuousScenario
    from reachavoid.estimate.resources import parse_size

    loaded = load(args, parse_size(args.max_memory) if args.max_memory else None)
    if not isinstance(loaded, ContinuousScenario):
        raise SpecError("query needs a continuous spec (ContinuousScenario)", source=args.spec)
    from reachavoid.cli.continuous import checked as continuous_module

    return int(continuous_module(args, loaded).query(args, loaded))


def add(sub: Any) -> None:
    from reachavoid.cli.continuous_options import add_options

    q = sub.add_parser("query", help="certified defender wins for start pairs (continuous specs)")
    q.add_argument("spec", help="a continuous spec file, e.g. specs/continuous_open.py")
    q.add_argument("--pairs", metavar="IN.csv", help="start pairs, header xa,ya,xd,yd")
    q.add_argument("--out", metavar="OUT.csv", help="the pairs with a column defender_wins (0/1)")
    q.add_argument("--attacker-at", dest="attacker_at", metavar="X,Y", help="one attacker start")
    q.add_argument("--defender-at", dest="defender_at", metavar="X,Y", help="one defender start")
    q.add_argument("--json", action="store_true", help="print the answer as JSON")
    add_options(q)
    add_limit_options(q)
    q.set_defaults(func=run)
