"""``reachavoid synth`` for a scenario with its own GR(1) formulas (``assumptions=``, ``guarantees=``).

Solve with the general engine (:mod:`reachavoid.grid.solve.gr1`), check
(:func:`check_gr1`: the symbolic certificates at every size, the explicit
closed loops on small arenas), then write ``summary.json`` and, on small
arenas, the pictures of both closed loops (:mod:`reachavoid.viz.gr1loop`).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field
from typing import Any

from reachavoid.common.errors import SizeLimitError, VerificationError

__all__ = ["GR1Check", "check_gr1", "synth_gr1", "EXPLICIT_AUTO_PAIRS"]

#: The explicit checks run by default up to this many cell pairs.
EXPLICIT_AUTO_PAIRS = 2_500
#: With ``--check auto`` the attacker's side of a realizable game is certified up to this many pairs.
COUNTER_AUTO_PAIRS = 1 << 16


@dataclass(frozen=True)
class GR1Check:
    """Which checks ran (``method``) and what they certified."""

    method: str
    strategy_checked: bool
    counter_checked: bool
    details: dict = field(default_factory=dict)


def check_gr1(res: Any, method: str = "auto") -> tuple[GR1Check, Any]:
    """Check a general GR(1) result; returns the report and the attacker's counterstrategy (or None).

    The defender's certificate always (it proves every claimed winning state
    winning, hence a realizable verdict). The attacker's counterstrategy (which
    proves the rest losing, hence an unrealizable verdict and the exact winning
    set) is computed and certified when the game is unrealizable, or with
    ``method`` ``"symbolic"``/``"explicit"``, or on arenas up to
    ``COUNTER_AUTO_PAIRS`` pairs. The omega engine keeps no iterates: its W must
    equal this engine's, whose iterates are then certified.
    """
    from reachavoid.grid.check.gr1check import check_gr1_explicit, check_gr1_symbolic
    from reachavoid.grid.check.gr1check_counter import (
        check_counter_explicit,
        check_counter_symbolic,
    )
    from reachavoid.grid.solve.gr1_engine import solve_gr1
    from reachavoid.grid.solve.gr1counter import GR1Counter, counter_fixpoint

    spec = res.spec
    own = res
    if res.strategy is None:
        own = solve_gr1(spec, "fixpoint")
        if own.winning != res.winning:
            raise VerificationError(f"{spec.scenario.name}: the {res.engine} engine's winning set differs "
                                    "from the general engine's")
    details = {"strategy_inclusions": check_gr1_symbolic(own).edges}
    counter = None
    n = spec.abstraction.partition.size
    wanted = not res.realizable or method != "auto" or n * n <= COUNTER_AUTO_PAIRS
    if wanted and spec.typed & ~res.winning != spec.encoding.bdd.false:
        counter = GR1Counter(spec, counter_fixpoint(spec))
        details["counter_inclusions"] = check_counter_symbolic(own, counter).edges
    name = "symbolic"
    if method == "explicit" or (method == "auto" and n * n <= EXPLICIT_AUTO_PAIRS):
        try:
            details["strategy_loop_nodes"] = check_gr1_explicit(own).nodes
            if counter is not None:
                details["counter_loop_nodes"] = check_counter_explicit(own, counter).nodes
            name = "symbolic+explicit"
        except SizeLimitError:
            if method == "explicit":
                raise
    return GR1Check(name, True, wanted, details), counter


def _summary(res: Any, report: GR1Check, counter: Any) -> dict:
    sc = res.scenario
    part = res.spec.abstraction.partition
    names = part.names
    excluded = sorted(set(res.spec.abstraction.initial("attacker")) - set(res.starts))
    return {
        "scenario": sc.name,
        "game": "general GR(1)",
        "realizable": res.realizable,
        "semantics": sc.semantics(),
        "assumptions": list(sc.assumptions),
        "guarantees": list(sc.guarantees),
        "regions": {k: list(v) for k, v in sc.regions.items()},
        "defender_goals": len(res.spec.sys_goals),
        "attacker_assumptions": len(res.spec.env_goals),
        "winning_count": res.winning_count(),
        "winning_count_exact": report.counter_checked,
        "pairs": part.size ** 2,
        "initial": {names[a]: (names[d] if d >= 0 else None) for a, d in res.witness.items()},
        "attacker_starts_excluded_by_assumptions": [names[a] for a in excluded],
        "engine": res.engine,
        "engine_choice": res.choice.to_json() if res.choice is not None else None,
        "iterations": res.iterations,
        "check": {"method": report.method, "strategy_checked": report.strategy_checked,
                  "counter_checked": report.counter_checked, **report.details},
        "counterstrategy_levels": len(counter.it.zs) - 1 if counter is not None else 0,
    }


def _lines(data: dict, out: Any, total: float) -> list[str]:
    verdict = "REALIZABLE: the defender wins" if data["realizable"] else "UNREALIZABLE: the attacker wins"
    lines = [f"{data['scenario']}: {verdict} (general GR(1): {data['defender_goals']} defender goal(s), "
             f"{data['attacker_assumptions']} attacker liveness assumption(s))"]
    if data["winning_count"] is not None:
        exact = "" if data["check"]["counter_checked"] else " at least (the attacker's side was not checked)"
        lines.append(f"  winning set: {data['winning_count']} of {data['pairs']} pairs (attacker, defender){exact}")
    for a, d in list(data["initial"].items())[:6]:
        lines.append(f"  attacker from {a}: " + (f"defender starts in {d} and wins" if d else "no defender start wins"))
    if data["attacker_starts_excluded_by_assumptions"]:
        lines.append("  attacker starts the initial assumptions exclude: "
                     + ", ".join(data["attacker_starts_excluded_by_assumptions"]))
    lines.append(f"  engine: {data['engine']}, {data['iterations']} predecessor computations")
    what = "strategy and counterstrategy" if data["check"]["counter_checked"] else "strategy (--check symbolic: also the counterstrategy)"
    lines.append(f"  checked independently ({data['check']['method']}): {what}")
    lines.append(f"  time: {total:.2f} s; files: {out}/ (" + ", ".join(data["files"]) + ")")
    return lines


def synth_gr1(args: argparse.Namespace, sc: Any, limit: int | None, st: Any) -> list[str]:
    """Solve, check and write; the lines to print (``reachavoid synth`` on a scenario with formulas)."""
    from reachavoid.cli.shared import progress_printer as _progress
    from reachavoid.common import progress
    from reachavoid.grid.solve.synthesis import synthesize

    clock = args.clock
    res = synthesize(sc, engine=args.engine, progress=_progress(args.quiet or args.json), memory_limit=limit)
    progress.clear()
    for k, v in res.timings.items():
        clock.add(k, v)
    t0 = time.perf_counter()
    report, counter = check_gr1(res, args.check)
    clock.add("check", time.perf_counter() - t0)
    t0 = time.perf_counter()
    if args.figures:
        from reachavoid.viz.gr1loop import write_loops

        write_loops(res, counter, st.dir)
    clock.add("outputs", time.perf_counter() - t0)
    stages, total = clock.stages()
    data = _summary(res, report, counter)
    data["timings"] = {**stages, "total": total}
    data = st.write_last("summary.json", data)
    if args.json:
        return [json.dumps(data, indent=2)]
    return _lines(data, st.out, total)

