"""Which engine solves a grid game fastest: a measured size predictor.

Both dedicated engines compute the same iterates (:mod:`reachavoid.grid.solve.synthesis`
over BDDs, :mod:`reachavoid.grid.solve.explicit` over bit-packed arrays); only their cost
differs. Per iteration, measured on grids from 16x16 to 128x128 (open and
with 10% random obstacles, 2 cores):

- the explicit engine touches every pair: about ``C_EXPLICIT * P * L^2 * K``
  seconds (``L`` positions, ``P`` planes of the capture flag, ``K`` attacker
  moves per cell) on a grid, where every move is a bit shift; elsewhere a
  defender move is a gather over unpacked bits, ``C_GATHER`` per pair and
  move (measured 230x slower per pull than a shift at 4,096 cells);
- the BDD engine costs about ``C_BDD * E^2`` seconds, where ``E`` is the node
  count of the attacker's transition relation ``EnvTrans``: small on an open
  grid (the BDDs compress its regularity: 433 nodes at 64x64), large when
  obstacles break it (about 5,000 at 64x64 with 10% obstacles, where the
  winning set's BDD reaches 58,000 nodes).

For the game-guided defender the BDD engine's step is dominated by the
defender's relation instead (the security relations of eq. (17) are far larger
than ``EnvTrans``): about ``C_GUIDED * S`` seconds with ``S`` the node count of
``SysTrans``, linear in it (measured 16x16 to 64x64, open, both capture rules:
5.2-5.4 us per node under one load for all). ``C_GUIDED`` is scaled to the
explicit engine's constants by the ratio of the two engines measured back to
back on 32x32 (3.2x for same-cell capture, 6.2x for swap, explicit faster): the
crossover is near 48x48 for same-cell capture and near 60x60 for swap.

The iteration counts are the same for both, so the predictor compares the two
per-iteration costs. The explicit engine is also refused when its sets would
not fit the memory limit. The fit was within a factor of 2 on every measured
instance; where the two estimates are close, either engine is about as fast.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from reachavoid.estimate.memmodel import C_BDD, C_EXPLICIT, C_GATHER, C_GUIDED, sets_bytes

if TYPE_CHECKING:  # the memory model asks for the constants before any BDD exists
    from reachavoid.grid.model.abstraction import Abstraction
    from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["Choice", "choose", "explicit_bytes", "sets_bytes", "require_explicit_memory", "C_EXPLICIT",
           "C_GATHER", "C_BDD", "C_GUIDED"]



@dataclass(frozen=True)
class Choice:
    """The engine chosen, why, and the two per-iteration estimates (seconds)."""

    engine: str
    reason: str
    explicit_s: float
    bdd_s: float

    def to_json(self) -> dict:
        return {"engine": self.engine, "reason": self.reason,
                "explicit_s_per_iteration": self.explicit_s, "bdd_s_per_iteration": self.bdd_s}


def _positions(ab: Abstraction) -> int:
    part = ab.partition
    return part.grid[0] * part.grid[1] if part.grid is not None else part.size


def explicit_bytes(ab: Abstraction) -> int:
    """Peak memory of the explicit engine, about: a dozen packed sets and the int16 ranks."""
    planes = 2 if ab.scenario.capture == "swap" else 1
    return sets_bytes(planes, _positions(ab), ab.partition.size)


def choose(spec: GR1Spec, memory_limit: int | None = None) -> Choice:
    """The faster of ``fixpoint`` (BDDs) and ``explicit`` for this specification.

    ``memory_limit`` defaults to :func:`reachavoid.estimate.resources.available_memory`.
    """
    from reachavoid.estimate.resources import available_memory

    if memory_limit is None:
        memory_limit = available_memory()
    planes = 2 if spec.encoding.with_flag else 1
    size = _positions(spec.abstraction)
    moves = spec.abstraction.moves.shape[1]
    guided = spec.scenario.defender_moves == "game"
    factor = spec.abstraction.game_moves.shape[1] if guided else 1
    per_pair = C_EXPLICIT if spec.abstraction.partition.grid is not None else C_GATHER
    t_explicit = per_pair * planes * size * size * moves * factor
    env = len(spec.env_trans)
    sys_nodes = len(spec.sys_trans) if guided else 0
    t_bdd = C_GUIDED * sys_nodes if guided else C_BDD * env * env
    need = explicit_bytes(spec.abstraction)
    if need > memory_limit:
        return Choice("fixpoint", f"the explicit engine would need about {need / 2**20:.0f} MB "
                      f"(limit {memory_limit / 2**20:.0f} MB)", t_explicit, t_bdd)
    engine = "explicit" if t_explicit < t_bdd else "fixpoint"
    rel = f"a {sys_nodes}-node defender relation" if guided else f"a {env}-node transition relation"
    reason = (f"predicted {t_explicit * 1e3:.3g} ms per iteration over {planes * size * size} bit pairs, "
              f"against {t_bdd * 1e3:.3g} ms for BDDs with {rel}")
    return Choice(engine, reason, t_explicit, t_bdd)


def require_explicit_memory(ab: Abstraction, memory_limit: int | None = None) -> None:
    """Refuse (:class:`reachavoid.estimate.resources.ResourceLimitError`) an explicit solve that will not fit."""
    from reachavoid.estimate.resources import ResourceLimitError, available_memory

    limit = available_memory() if memory_limit is None else memory_limit
    need = explicit_bytes(ab)
    if need > limit:
        raise ResourceLimitError(
            f"the explicit engine needs about {need / 2**20:.0f} MB for {ab.partition.size} cells, "
            f"more than the {limit / 2**20:.0f} MB limit; use --engine fixpoint (BDDs) or auto",
            source="<command line>", field="--engine")
