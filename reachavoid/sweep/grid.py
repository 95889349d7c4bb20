"""The grid game as a sweep kind: a case changes fields of a :class:`~reachavoid.grid.model.scenario.Scenario`.

A case is a dict from field name to value. Plain names are fields of the
scenario (``capture``, ``stay``, ``target``, ``attacker``, ...), changed with
:meth:`Scenario.with_options`, which validates them. Names ``arena.<field>``
change a field of the arena (``arena.rows``, ``arena.cols``,
``arena.obstacles``) with :func:`dataclasses.replace`. The cells of the
changed scenario are checked against its partition when the sweep is loaded,
so a case naming a cell its arena lacks is a bad sweep file, not a failed case.

:func:`run_case` runs in a worker subprocess: the whole discrete pipeline
(:func:`reachavoid.grid.solve.synthesis.synthesize`) and the independent check
(:func:`reachavoid.grid.check.verify.check`), as ``reachavoid synth`` does.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import fields, replace
from typing import Any

from reachavoid.common.errors import SpecError
from reachavoid.grid.model.scenario import Scenario

__all__ = ["apply_case", "run_case"]


def apply_case(base: Scenario, case: Mapping[str, Any]) -> Scenario:
    """``base`` with the case's fields changed; raises :class:`SpecError` naming a bad field."""
    from reachavoid.grid.model.partition import (
        build_partition,  # checks the cells against the arena
    )

    top: dict[str, Any] = {}
    arena: dict[str, Any] = {}
    arena_fields = {f.name for f in fields(base.arena)}
    for key, value in case.items():
        head, dot, rest = key.partition(".")
        if key in ("arena", "name"):
            raise SpecError("cannot be swept; sweep arena.<field> (e.g. arena.rows) instead"
                            if key == "arena" else "cannot be swept (cases are named by their key)",
                            field=key)
        if not dot:
            top[key] = value
        elif head == "arena" and rest in arena_fields:
            arena[rest] = value
        else:
            valid = ", ".join(f"arena.{n}" for n in sorted(arena_fields))
            raise SpecError(f"unknown field; the arena's fields are {valid}", field=key)
    if arena:
        try:
            top["arena"] = replace(base.arena, **arena)
        except SpecError as exc:
            raise SpecError(exc.detail, field=exc.field or "arena") from None
        except TypeError as exc:
            raise SpecError(str(exc), field="arena") from None
    sc = base.with_options(**top)
    if sc.assumptions or sc.guarantees:
        raise SpecError("a sweep runs the built-in objectives only, not a scenario's own assumptions or guarantees",
                        field="guarantees")
    build_partition(sc)
    return sc


def run_case(sc: Scenario) -> dict[str, Any]:
    """Synthesize and check one scenario; the record of :mod:`reachavoid.sweep.records`."""
    from reachavoid.grid.check.verify import check
    from reachavoid.grid.solve.synthesis import synthesize

    t0 = time.perf_counter()
    res = synthesize(sc)
    t1 = time.perf_counter()
    report = check(res)
    res.timings["check"] = time.perf_counter() - t1
    n = res.spec.abstraction.partition.size
    won = res.winning_count()
    out: dict[str, Any] = {
        "realizable": res.realizable,
        "winner": "defender" if res.realizable else "attacker",
        "winning_count": won,
        "pairs": n * n,
        "winning_share": won / (n * n),
        "cells": n,
        "iterations": res.iterations,
    }
    nodes = res.bdd_nodes()
    for key in ("env_trans", "sys_trans", "winning", "strategy_layers", "strategy_largest_layer", "manager"):
        out[f"bdd_{key}"] = nodes.get(key)
    for key, value in res.timings.items():
        out[f"time_{key}"] = value
    out["time_pipeline"] = time.perf_counter() - t0
    out.update(check_method=report.method, check_states=report.states,
               check_transitions=report.transitions, check_strategy=report.strategy_checked,
               check_counter=report.counter_checked)
    return out
