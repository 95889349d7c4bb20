r"""The general GR(1) engine over the explicit engine's bit-packed sets.

The same nested fixpoints as :mod:`reachavoid.grid.solve.gr1` (:func:`reachavoid.grid.solve.gr1.nested`),
with the explicit predecessor :class:`reachavoid.grid.solve.explicit.fixpoint.CPre` (the
round of docs/SEMANTICS.md over packed sets) and the goals evaluated on arrays
(:func:`reachavoid.grid.model.formulas.holds`). It takes every initial and liveness
formula, and the safety formulas that read one state only: a guarantee over
the current state ``phi`` or over the next one ``psi``, an assumption over the
current state ``chi``; then (``Dead = CPre(FALSE)``: no legal attacker move)

    CPre'(X) = (typed /\ ~chi) \/ (CPre(X /\ psi) /\ (phi \/ Dead))

which is the predecessor of the round with those formulas: where ``chi``
fails the attacker has broken an assumption, where ``phi`` fails the defender
loses if the attacker can move, and ``psi`` must hold at the next state. Any
other safety formula (``[] ...`` relating both states) goes to the BDD engine
(:func:`choose_gr1`).
The iterates are turned into BDDs at the end, so the strategy, the checks and
the pictures are those of the BDD engine.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError
from reachavoid.grid.solve.engine_choice import Choice, choose, require_explicit_memory
from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["choose_gr1", "solve_explicit_gr1", "has_safety_formulas"]


def _kind(f: Any) -> str:
    """``now``, ``next`` or ``both``: the states a safety formula reads."""
    primed = {pr for _, pr in f.names()}
    return "both" if primed == {False, True} else "next" if primed == {True} else "now"


def has_safety_formulas(spec: GR1Spec) -> bool:
    """Does the spec have a safety formula the explicit engine does not take (see the module docstring)?"""
    f = spec.formulas
    if f is None:
        return False
    for x in f.formulas:
        if x.kind == "safety":
            side, kind = x.field.split("[")[0], _kind(x)
            if kind == "both" or (side == "assumptions" and kind != "now"):
                return True
    return False


def choose_gr1(spec: GR1Spec, memory_limit: int | None = None) -> Choice:
    """The faster engine (as :func:`reachavoid.grid.solve.engine_choice.choose`), BDDs when there are safety formulas."""
    if has_safety_formulas(spec):
        return Choice("fixpoint", "the explicit engine takes no safety formula relating two states", float("nan"),
                      float("nan"))
    return choose(spec, memory_limit)


def _packer(spec: GR1Spec, m: Any):
    """Every state ``(a, d, k)`` per plane, and a function packing per-plane boolean arrays."""
    from reachavoid.grid.solve.explicit.bits import pack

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

    return a, d, planes, packed


def _state_masks(spec: GR1Spec, m: Any) -> tuple[list, list]:
    """(goals, assumptions) as packed ``(planes, L, words)`` sets."""
    from reachavoid.grid.solve.goals import goal_masks

    a, d, planes, packed = _packer(spec, m)
    by_plane = [goal_masks(spec, a, d, k) for k in planes]
    goals = [packed([bp[0][g] for bp in by_plane]) for g in range(len(by_plane[0][0]))]
    env = [packed([bp[1][e] for bp in by_plane]) for e in range(len(by_plane[0][1]))]
    return goals, env


def _safety_masks(spec: GR1Spec, m: Any) -> tuple:
    """``(chi, phi, psi)`` of the module docstring as packed sets (all typed states when absent)."""
    from reachavoid.grid.model.formulas import holds

    a, d, planes, packed = _packer(spec, m)
    part = spec.abstraction.partition
    forms = spec.formulas.formulas if spec.formulas is not None else ()
    out = []
    for side, kind in (("assumptions", "now"), ("guarantees", "now"), ("guarantees", "next")):
        primed = kind == "next"
        per_plane = []
        for k in planes:
            ok = np.ones(len(a), dtype=bool)
            for f in forms:
                if f.kind == "safety" and f.field.startswith(side) and _kind(f) == kind:
                    ok &= holds(f, part, {("a", primed): a, ("d", primed): d}, {primed: k})
            per_plane.append(ok)
        out.append(packed(per_plane))
    return tuple(out)


def _cpre(m: Any, spec: GR1Spec):
    """``CPre'`` of the module docstring over packed sets."""
    from reachavoid.grid.solve.explicit.fixpoint import CPre

    op = CPre(m)
    chi, phi, psi = _safety_masks(spec, m)
    dead = op(np.zeros_like(m.typed)).copy()
    broken, keep = m.typed & ~chi, phi | dead
    return lambda x: broken | (op(x & psi) & keep)


def _to_bdds(spec: GR1Spec, m: Any, it: Any) -> Any:
    """The iterates as BDDs (:class:`reachavoid.grid.solve.gr1.Iterates`)."""
    from reachavoid.grid.solve.explicit.bits import unpack
    from reachavoid.grid.solve.explicit.result import bdd_of
    from reachavoid.grid.solve.gr1 import Iterates

    def conv(x: np.ndarray) -> Any:
        dense = unpack(x, m.size)[:, m.pos][:, :, m.pos]
        return bdd_of(spec, dense)

    return Iterates(conv(it.z), tuple(conv(s) for s in it.starts), tuple(tuple(conv(y) for y in ys) for ys in it.ys),
                    tuple(tuple(tuple(conv(x) for x in xr) for xr in xj) for xj in it.xs), it.iterations)


def solve_explicit_gr1(spec: GR1Spec, progress: Any = None, memory_limit: int | None = None) -> tuple:
    """``(W as a BDD, the strategy, predecessor computations)`` by the explicit engine."""
    from reachavoid.grid.solve.explicit.bits import count
    from reachavoid.grid.solve.explicit.model import build_model
    from reachavoid.grid.solve.gr1 import GR1Strategy, _Algebra, nested

    if has_safety_formulas(spec):
        raise SpecError("the explicit engine takes no safety formula relating two states (or an assumption over "
                        "attacker'); use --engine auto or fixpoint", source="<command line>", field="--engine")
    require_explicit_memory(spec.abstraction, memory_limit)
    m = build_model(spec.abstraction, spec.games)
    alg = _Algebra(m.typed, np.zeros_like(m.typed), _cpre(m, spec), np.array_equal)
    goals, env = _state_masks(spec, m)
    holds = [m.typed & ~e for e in env] or [alg.false]
    it = _to_bdds(spec, m, nested(alg, goals, holds, progress, size=count))
    return it.z, GR1Strategy(spec, spec.sys_trans & spec.prime(spec.safe), it), it.iterations
