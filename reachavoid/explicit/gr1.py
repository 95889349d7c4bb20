"""The general GR(1) engine over the explicit engine's bit-packed sets.

The same nested fixpoints as :mod:`reachavoid.gr1` (:func:`reachavoid.gr1.nested`),
with the explicit predecessor :class:`reachavoid.explicit.fixpoint.CPre` (the
round of docs/SEMANTICS.md over packed sets) and the goals evaluated on arrays
(:func:`reachavoid.formulas.holds`). The predecessor is the built-in round's,
so this engine takes the scenario's initial and liveness formulas but no
safety formula (``[] ...``); :func:`choose_gr1` then picks the BDD engine.
The iterates are turned into BDDs at the end, so the strategy, the checks and
the pictures are those of the BDD engine.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachavoid.engine_choice import Choice, choose, require_explicit_memory
from reachavoid.errors import SpecError
from reachavoid.spec import GR1Spec

__all__ = ["choose_gr1", "solve_explicit_gr1", "has_safety_formulas"]


def has_safety_formulas(spec: GR1Spec) -> bool:
    f = spec.formulas
    return f is not None and any(x.kind == "safety" for x in f.formulas)


def choose_gr1(spec: GR1Spec, memory_limit: int | None = None) -> Choice:
    """The faster engine (as :func:`reachavoid.engine_choice.choose`), BDDs when there are safety formulas."""
    if has_safety_formulas(spec):
        return Choice("fixpoint", "the explicit engine takes no safety formulas ([] ...)", float("nan"),
                      float("nan"))
    return choose(spec, memory_limit)


def _state_masks(spec: GR1Spec, m: Any) -> tuple[list, list]:
    """(goals, assumptions) as packed ``(planes, L, words)`` sets."""
    from reachavoid.explicit.bits import pack
    from reachavoid.gr1check import goal_masks

    n = spec.abstraction.partition.size
    a, d = np.divmod(np.arange(n * n), n)
    planes = [(a == d)] if m.planes == 1 else [np.zeros(n * n, bool), np.ones(n * n, bool)]

    def packed(per_plane: list) -> np.ndarray:
        out = np.zeros_like(m.typed)
        for p, mask in enumerate(per_plane):
            dense = np.zeros((m.size, m.size), dtype=bool)
            dense[np.ix_(m.pos, m.pos)] = mask.reshape(n, n)
            out[p] = pack(dense)
        return out & m.typed

    by_plane = [goal_masks(spec, a, d, k) for k in planes]
    goals = [packed([bp[0][g] for bp in by_plane]) for g in range(len(by_plane[0][0]))]
    env = [packed([bp[1][e] for bp in by_plane]) for e in range(len(by_plane[0][1]))]
    return goals, env


def _to_bdds(spec: GR1Spec, m: Any, it: Any) -> Any:
    """The iterates as BDDs (:class:`reachavoid.gr1.Iterates`)."""
    from reachavoid.explicit.bits import unpack
    from reachavoid.explicit.result import bdd_of
    from reachavoid.gr1 import Iterates

    def conv(x: np.ndarray) -> Any:
        dense = unpack(x, m.size)[:, m.pos][:, :, m.pos]
        return bdd_of(spec, dense)

    return Iterates(conv(it.z), tuple(conv(s) for s in it.starts), tuple(tuple(conv(y) for y in ys) for ys in it.ys),
                    tuple(tuple(tuple(conv(x) for x in xr) for xr in xj) for xj in it.xs), it.iterations)


def solve_explicit_gr1(spec: GR1Spec, progress: Any = None, memory_limit: int | None = None) -> tuple:
    """``(W as a BDD, the strategy, predecessor computations)`` by the explicit engine."""
    from reachavoid.explicit.bits import count
    from reachavoid.explicit.fixpoint import CPre
    from reachavoid.explicit.model import build_model
    from reachavoid.gr1 import GR1Strategy, _Algebra, nested

    if has_safety_formulas(spec):
        raise SpecError("the explicit engine takes no safety formulas ([] ...); use --engine auto or fixpoint",
                        source="<command line>", field="--engine")
    require_explicit_memory(spec.abstraction, memory_limit)
    m = build_model(spec.abstraction, spec.games)
    op = CPre(m)
    alg = _Algebra(m.typed, np.zeros_like(m.typed), lambda x: op(x).copy(), np.array_equal)
    goals, env = _state_masks(spec, m)
    holds = [m.typed & ~e for e in env] or [alg.false]
    it = _to_bdds(spec, m, nested(alg, goals, holds, progress, size=count))
    return it.z, GR1Strategy(spec, spec.sys_trans & spec.prime(spec.safe), it), it.iterations
