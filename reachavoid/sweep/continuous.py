"""The robots' game as a sweep kind: a case changes fields of a :class:`~reachavoid.continuous.ContinuousScenario`.

A case is a dict from field name to value (``defender_speed``,
``capture_radius``, ``resolution``, ``attacker``, ...); it is applied with
:func:`dataclasses.replace`, which validates it (``__post_init__``). Points
and polygons come from the sweep file as lists and are read as the scenario
reads them.

:func:`run_case` runs in a worker's attempt process: the abstraction and the
solve (:func:`reachavoid.continuous.solve_continuous`) and the verdict for
the scenario's starts, as ``reachavoid synth`` does for a continuous spec.
``winning_share`` is the certified share of the finite game's start pairs
(attacker cell, defender cell): its winning states over its states.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import fields, replace
from typing import Any

from reachavoid.common.errors import SpecError

__all__ = ["apply_case", "run_case"]


def apply_case(base: Any, case: Mapping[str, Any]) -> Any:
    """``base`` with the case's fields changed; raises :class:`SpecError` naming a bad field."""
    known = {f.name for f in fields(base)} - {"name"}
    for key in case:
        if key not in known:
            raise SpecError(f"unknown field; valid: {', '.join(sorted(known))}", field=key)
    return replace(base, **case)


def run_case(sc: Any, query: tuple[tuple[float, float, float, float], ...] = ()) -> dict[str, Any]:
    """Solve one continuous scenario; the record of a case (see :mod:`reachavoid.sweep.kinds`).

    With ``query`` (start pairs ``(xa, ya, xd, yd)``, as ``reachavoid query
    --pairs`` reads them), the record also has how many of them are certified
    defender wins: ``query_wins`` of ``query_pairs``, and ``query_share``.
    """
    from reachavoid.continuous.solve.result import solve_continuous
    from reachavoid.continuous.solve.verdict import start_verdict as verdict

    t0 = time.perf_counter()
    res = solve_continuous(sc)
    v = verdict(res)
    p = res.parameters()
    won = res.winning_count()
    out: dict[str, Any] = {
        "realizable": bool(v["defender_wins"]),
        "winner": "defender" if v["defender_wins"] else "attacker",
        "certified_by": v["certified_by"],
        "winning_count": won,
        "pairs": p["states"],
        "winning_share": won / p["states"] if p["states"] else 0.0,
        "iterations": p["iterations"],
    }
    for key in ("cell_side_h", "nx", "ny", "tau", "attacker_cells", "defender_cells"):
        out[key] = p[key]
    for key, value in res.seconds.items():
        out[f"time_{key}"] = value
    if query:
        import numpy as np

        pts = np.array(query, dtype=float)
        free = res.in_free_space(pts[:, 0], pts[:, 1]) & res.in_free_space(pts[:, 2], pts[:, 3])
        if not free.all():
            k = int(np.argmin(free))
            raise SpecError(f"pair {k} {tuple(pts[k])} is not in the free space (inside the domain, "
                            "outside every obstacle)", field="query")
        wins = int(res.defender_wins(pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3]).sum())
        out.update(query_pairs=len(pts), query_wins=wins, query_share=wins / len(pts))
    out["time_pipeline"] = time.perf_counter() - t0
    return out
