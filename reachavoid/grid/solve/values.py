"""Guaranteed times of the grid game: how many rounds each side's certified win takes.

For every pair of cells (a, d) (with k = a == d under swap capture), from the ranks
the solver already computed (docs/SEMANTICS.md, "Values"):

- a defender win under a reachability objective (``paper``, ``capture``): the rank
  of the state in the attractor layers, i.e. the strategy captures within that many
  rounds (rank 0: captured now). Under ``reach-avoid`` the defender's win is safety:
  it holds forever (``inf``), with no capture promised;
- an attacker win under ``reach-avoid``: the state's ring in the counterstrategy,
  i.e. the attacker stands uncaptured on the target (or the defender has no legal
  move) within that many rounds. Under a reachability objective the attacker's
  win is evasion: it holds forever (``inf``).

Both are the exact values of the finite game (the least number of rounds the
winner can guarantee against every opponent, and the most the loser can force), so
no slack applies: the bound is met by an optimal opponent. ``nan`` marks the pairs
the other side wins. Only reads a :class:`reachavoid.grid.solve.result.SynthesisResult`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.common.errors import SizeLimitError

__all__ = ["GridValues", "grid_values", "VALUES_LIMIT", "BDD_VALUES_LIMIT"]

#: Cell pairs whose values are computed from the explicit engine's rank arrays (read, not computed).
VALUES_LIMIT = 4_000_000
#: ... and from the BDD engines' layers, evaluated pair by pair: measured 0.9 s for 160,000 pairs
#: and 3-10 s for 923,000 (2 shared cores, load 16).
BDD_VALUES_LIMIT = 100_000


@dataclass(frozen=True)
class GridValues:
    """Rounds per pair ``[a, d]``: ``defender`` (capture within, ``inf``: holds forever, ``nan``:
    the attacker wins) and ``attacker`` (on the target within, ``inf``: evades forever, ``nan``:
    the defender wins); ``names`` the cells."""

    defender: np.ndarray
    attacker: np.ndarray
    names: tuple[str, ...]
    objective: str

    def at(self, a: int, d: int) -> tuple[str, float]:
        """(who wins, rounds) at one pair of cell indices."""
        if np.isnan(self.defender[a, d]):
            return "attacker", float(self.attacker[a, d])
        return "defender", float(self.defender[a, d])

    def to_arrays(self) -> dict[str, np.ndarray]:
        """values.npz's arrays (rounds as float: ``inf`` holds forever, ``nan`` the other side wins)."""
        return {"defender_rounds": self.defender, "attacker_rounds": self.attacker,
                "cells": np.asarray(self.names)}


def _pairs(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a, d = np.divmod(np.arange(n * n, dtype=np.int64), n)
    return a, d, a == d


def _defender_ranks(res: Any, a: np.ndarray, d: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The strategy's rank of each state (-1 outside W)."""
    strat = res.strategy
    ranks = getattr(strat, "ranks", None)
    if ranks is not None:  # the explicit engine: arrays [plane, a, d]
        plane = k.astype(np.int64) if res.scenario.capture == "swap" else np.zeros_like(a)
        return ranks.at(plane, a, d)
    from reachavoid.grid.solve.game import rank_of

    r = rank_of(res.spec, strat.layers, a, d, k)
    return np.where(r < len(strat.layers), r, -1)


def _attacker_ranks(res: Any, a: np.ndarray, d: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The counterstrategy's ring of each state (-1 in W)."""
    att = res.attacker if res.attacker is not None else res.counter
    ranks = getattr(att, "ranks", None)
    if ranks is not None:
        plane = k.astype(np.int64) if res.scenario.capture == "swap" else np.zeros_like(a)
        return ranks.at(plane, a, d)
    return att._rank(a, d, k)


def grid_values(res: Any) -> GridValues:
    """The guaranteed rounds of both sides at every cell pair (module docstring).

    Raises :class:`SizeLimitError` above :data:`VALUES_LIMIT` pairs, and when the
    engine kept no ranks (``omega``).
    """
    part = res.spec.abstraction.partition
    n = part.size
    explicit = getattr(res.strategy, "ranks", None) is not None
    limit = VALUES_LIMIT if explicit else BDD_VALUES_LIMIT
    if n * n > limit:
        more = "" if explicit else f" from the BDD engines' layers ({VALUES_LIMIT} from the explicit engine's ranks)"
        raise SizeLimitError(f"{n * n} cell pairs: values are computed up to {limit}{more}")
    if res.strategy is None or (res.attacker is None and res.counter is None):
        raise SizeLimitError(f"engine {res.engine!r} keeps no ranks")
    a, d, k = _pairs(n)
    win = res.contains(a, d)
    safety = res.scenario.objective == "reach-avoid"
    dr = _defender_ranks(res, a, d, k).astype(float)
    ar = _attacker_ranks(res, a, d, k).astype(float)
    if (win & (dr < 0)).any() or (~win & (ar < 0)).any():
        raise AssertionError("a winning state without a rank (solver bug)")  # pragma: no cover
    defender = np.where(win, np.inf if safety else dr, np.nan)
    attacker = np.where(win, np.nan, ar if safety else np.inf)
    return GridValues(defender.reshape(n, n), attacker.reshape(n, n), tuple(part.names),
                      res.scenario.objective)
