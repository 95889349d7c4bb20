"""The outcome of synthesis, whichever engine computed it, and the interface of its strategies.

:class:`SynthesisResult` holds the winning set and both players' strategies;
:class:`DefenderQueries` and :class:`AttackerQueries` are what a strategy
offers (``next``, ``next_many`` and its sets as BDDs). The BDD engine
(:mod:`reachavoid.grid.solve.synthesis`) and the explicit one (:mod:`reachavoid.grid.solve.explicit`)
both build on this module, which depends on neither.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from reachavoid.common.bddops import evaluate
from reachavoid.common.errors import SizeLimitError
from reachavoid.grid.model.scenario import Scenario
from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["ENUMERATION_LIMIT", "DefenderStrategy", "AttackerStrategy", "DefenderQueries", "AttackerQueries",
           "SynthesisResult"]

#: Largest number of cell pairs that is ever enumerated explicitly.
ENUMERATION_LIMIT = 4_000_000


class DefenderStrategy(Protocol):
    """What a defender's strategy offers, whichever engine built it."""

    @property
    def spec(self) -> GR1Spec: ...

    @property
    def layers(self) -> tuple: ...  # the nested layers as BDDs

    @property
    def sys_eff(self) -> Any: ...  # SysTrans /\ Safe'

    def next_many(self, a, d, a_new, k=None) -> np.ndarray: ...

    def next(self, a: int, d: int, a_new: int, k: bool | None = None) -> int: ...


class AttackerStrategy(Protocol):
    """What an attacker's strategy offers, whichever engine built it."""

    @property
    def spec(self) -> GR1Spec: ...

    @property
    def rings(self) -> tuple: ...  # the rings as BDDs

    @property
    def targets(self) -> tuple: ...  # the set kept out of from each ring

    def next_many(self, a, d, k=None) -> np.ndarray: ...

    def next(self, a: int, d: int, k: bool | None = None) -> int: ...


class DefenderQueries:
    """``next`` from ``next_many`` (shared by the defender's strategies of both engines)."""

    spec: GR1Spec

    def next_many(self, a, d, a_new, k=None) -> np.ndarray:
        raise NotImplementedError

    def next(self, a: int, d: int, a_new: int, k: bool | None = None) -> int:
        """The defender's next cell after the attacker moved from a to ``a_new``."""
        out = self.next_many(
            np.array([a]), np.array([d]), np.array([a_new]), None if k is None else np.array([k])
        )
        if out[0] < 0:
            names = self.spec.abstraction.partition.names
            raise KeyError(
                f"the strategy has no move at attacker {names[a]} -> {names[a_new]}, defender {names[d]}"
            )
        return int(out[0])


class AttackerQueries:
    """``next`` from ``next_many`` (shared by the attacker's strategies of both engines)."""

    spec: GR1Spec

    def next_many(self, a, d, k=None) -> np.ndarray:
        raise NotImplementedError

    def next(self, a: int, d: int, k: bool | None = None) -> int:
        """The attacker's next cell (raises outside its winning set)."""
        out = self.next_many(np.array([a]), np.array([d]), None if k is None else np.array([k]))
        if out[0] < 0:
            names = self.spec.abstraction.partition.names
            raise KeyError(f"no winning attacker move at attacker {names[a]}, defender {names[d]}")
        return int(out[0])


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """Outcome of synthesis. Unrealizable is a result: ``counter`` then holds the attacker's strategy.

    Attributes
    ----------
    realizable
        For every attacker start some defender start wins (``\\A \\E``).
    winning
        BDD of the defender's winning states (typed).
    witness
        For each attacker start (cell index): a winning defender start, or -1.
    attacker
        The attacker's strategy on the losing states, also when the game is
        realizable (``counter`` is it when the game is not): with the
        strategy's layers it certifies the whole winning set
        (:func:`reachavoid.grid.check.verify.check`). None from the ``omega`` engine.
    choice
        How ``engine="auto"`` chose (:class:`reachavoid.grid.solve.engine_choice.Choice`), else None.
    """

    spec: GR1Spec
    engine: str
    realizable: bool
    winning: Any
    strategy: DefenderStrategy | None
    counter: AttackerStrategy | None
    witness: dict[int, int]
    iterations: int
    timings: dict[str, float] = field(default_factory=dict)
    attacker: AttackerStrategy | None = None
    choice: Any = None  # reachavoid.grid.solve.engine_choice.Choice when the engine was chosen (auto)

    @property
    def scenario(self) -> Scenario:
        return self.spec.scenario

    def winning_mask(self) -> np.ndarray:
        """Boolean ``(N, N)`` array indexed ``[a, d]``: the defender wins from (a, d)."""
        n = self.spec.abstraction.partition.size
        if n * n > ENUMERATION_LIMIT:
            raise SizeLimitError(f"{n * n} pairs: winning sets are enumerated up to {ENUMERATION_LIMIT}")
        a, d = np.divmod(np.arange(n * n), n)
        return self.contains(a, d).reshape(n, n)

    def contains(self, a: np.ndarray, d: np.ndarray, k: np.ndarray | None = None) -> np.ndarray:
        """Is each state (a, d, k) winning for the defender? (k defaults to a == d.)"""
        enc = self.spec.encoding
        cols = {**enc.columns("a", a), **enc.columns("d", d)}
        if enc.with_flag:
            cols["k"] = (a == d) if k is None else np.asarray(k, dtype=bool)
        return evaluate(enc.bdd, self.winning, cols)

    def winning_count(self) -> int:
        """Number of winning pairs (a, d), with k = (a == d)."""
        spec = self.spec
        aut = spec.aut
        u = self.winning & spec.typed
        if spec.encoding.with_flag:
            u &= aut.bdd.apply("<=>", spec.encoding.flag(), spec.encoding.equal(False, False))
            u = aut.exist(["k"], u)
        care = spec.encoding.vars_of("a") + spec.encoding.vars_of("d")
        return int(aut.count(u, care_vars=care))

    def bdd_nodes(self) -> dict[str, int]:
        """Node counts of the main BDDs."""
        out = {
            "env_trans": len(self.spec.env_trans),
            "sys_trans": len(self.spec.sys_trans),
            "winning": len(self.winning),
        }
        if self.strategy is not None:
            out["strategy_layers"] = len(self.strategy.layers)
            out["strategy_largest_layer"] = max(len(x) for x in self.strategy.layers)
        out["manager"] = len(self.spec.encoding.bdd)
        return out
