"""Example 1 (or any scenario) under every combination of the semantic choices.

Whether the paper's Example 1 is realizable depends on choices the paper leaves
open (docs/SEMANTICS.md). This solves the scenario under every objective, defender
moves, stay and capture rule, checks each result independently, and reports
who wins from the initial cells, with the attacker's evasion where it wins.
"""

from __future__ import annotations

import itertools
from typing import Any

from reachavoid.grid.check.verify import check
from reachavoid.grid.control.automaton import counter_play
from reachavoid.grid.model.scenario import OPTIONS, Scenario
from reachavoid.grid.solve.synthesis import synthesize

__all__ = ["semantics_table"]


def semantics_table(scenario: Scenario) -> list[dict[str, Any]]:
    """One row per (objective, defender_moves, stay, capture)."""
    rows = []
    for obj, dm, stay, cap in itertools.product(
        OPTIONS["objective"], OPTIONS["defender_moves"], (True, False), OPTIONS["capture"]
    ):
        sc = scenario.with_options(
            objective=obj, defender_moves=dm, stay=stay, capture=cap,
            game_stay=scenario.game_stay and stay,
        )
        res = synthesize(sc)
        check(res)
        n = res.spec.abstraction.partition.size
        row: dict[str, Any] = {
            "objective": obj,
            "defender_moves": dm,
            "stay": stay,
            "capture": cap,
            "realizable": res.realizable,
            "winning_count": res.winning_count(),
            "pairs": n * n,
        }
        if not res.realizable:
            row["evasion"] = counter_play(res, rounds=10)
        rows.append(row)
    return rows
