"""Sets of joint states given by a level array: what the explicit joint engine hands to queries.

The explicit engine (:mod:`reachavoid.teams.solve.packed`) keeps, for every joint
position ``(a, d1, ..., dk)``, one integer level; each strategy layer, attacker
ring and ring target is the set of states whose level lies in ``[lo, hi]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RankSet", "level_dtype"]


def level_dtype(top: int) -> type:
    """The narrowest signed dtype holding levels ``0 .. top`` and a distinct "never" (its maximum)."""
    return np.int16 if top < np.iinfo(np.int16).max else np.int32


@dataclass(frozen=True, eq=False)
class RankSet:
    """The joint states with ``lo <= level <= hi`` (``level`` over positions, ``pos`` of each cell)."""

    level: np.ndarray
    pos: np.ndarray
    lo: int
    hi: int

    def contains(self, a, D) -> np.ndarray:
        """Is each state ``(a[j], D[j, 0], ..., D[j, k-1])`` (cell indices) in the set?"""
        D = np.asarray(D)
        idx = (self.pos[np.asarray(a)],) + tuple(self.pos[D[:, i]] for i in range(D.shape[1]))
        v = self.level[idx]
        return (v >= self.lo) & (v <= self.hi)

    def count(self, typed: np.ndarray) -> int:
        """Number of states of the set among the (boolean) ``typed`` positions."""
        return int(np.count_nonzero((self.level >= self.lo) & (self.level <= self.hi) & typed))
