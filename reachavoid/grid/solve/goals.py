"""The scenario's own GR(1) formulas evaluated on explicit states: goals, assumptions, values.

Shared by the explicit general GR(1) engine and the explicit checks (both evaluate the
parsed formulas of :mod:`reachavoid.grid.model.formulas` on arrays of states).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachavoid.grid.model.formulas import holds


def forms(spec: Any, side: str, kind: str) -> list:
    f = spec.formulas
    forms = f.formulas if f is not None else ()
    return [x for x in forms if x.field.startswith(side) and x.kind == kind]


def state_values(a, d, k, an=None, dn=None, kn=None) -> tuple[dict, dict]:
    values = {("a", False): a, ("d", False): d}
    captured = {False: k}
    if an is not None:
        values[("a", True)] = an
    if dn is not None:
        values[("d", True)] = dn
        captured[True] = kn
    return values, captured


def goal_masks(spec: Any, a, d, k) -> tuple[list, list]:
    """(defender goals, attacker assumptions) evaluated per state, written from the scenario."""
    part = spec.abstraction.partition
    values, captured = state_values(a, d, k)
    own = [holds(f, part, values, captured) for f in forms(spec, "guarantees", "liveness")]
    builtin = [np.asarray(k, dtype=bool)] if spec.scenario.objective in ("paper", "capture") else []
    goals = builtin + own or [np.ones(len(a), dtype=bool)]
    env = [holds(f, part, values, captured) for f in forms(spec, "assumptions", "liveness")]
    return goals, env
