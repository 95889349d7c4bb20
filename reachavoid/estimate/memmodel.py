"""Memory: a model of the peak resident memory of ``reachavoid synth``, from a scenario's fields.

Fitted on whole ``synth`` processes measured here (peak RSS, ``bench/memory.py``;
docs/RESOURCES.md has the table). On a grid or polygon-cell scenario:

- ``BASE``: the interpreter, numpy, CUDD and the imports;
- ``PER_CELL`` bytes per free cell: the partition (vertices, centres,
  adjacency), the move arrays, the encodings' per-cell arrays, the strategy's
  and the checks' per-cell work (measured 1,500 B per cell from 256x256 to
  1024x1024);
- the truth tables the encoding builds BDDs from: ``2**w`` entries per player
  table (``w`` bits per player) at ``TABLE_BYTES`` bytes each;
- for the game-guided defender (``defender_moves="game"``): the games table,
  ``GAME_PAIR_BYTES`` per (defender, attacker) pair where it is stored (up to
  ``STORED_PAIRS`` pairs, :data:`reachavoid.grid.model.games.STORE_LIMIT`), the blocks of
  defender rows in flight while the security relations are built
  (:meth:`reachavoid.grid.solve.encoding.Encoding.pairs_blockwise`), ``GAME_BLOCK_PAIR_BYTES``
  per pair up to ``GAME_BLOCK_BYTES`` in all, and on grids the rows of row
  minima each worker keeps between blocks (about three grid rows of ``4 n``
  bytes each, at most ``ROW_CACHE_BYTES``); on an open 4-neighbour grid instead
  ``OPEN_BAND_FACTOR`` times the band's bytes (:func:`reachavoid.grid.model.opengrid.band_bytes`:
  the band itself, the leaf tables and the row images) plus the blocks' term
  (measured whole-process peaks 157 / 232 / 529 MB at 64x64 / 128x128 / 256x256,
  modelled 220 / 333 / 662 MB);
- the engine's sets: for the explicit engine ``EXPLICIT_FACTOR`` times
  :func:`explicit_bytes` (its packed sets and ranks), chosen as
  :func:`reachavoid.grid.solve.engine_choice.choose` would choose it, on a predicted
  transition-relation size (:func:`env_nodes`); for the BDD engine and the
  BDD checks, ``BDD_OBSTACLE_BYTES`` per obstacle to the power 1.2 (obstacles
  break the regularity the BDDs compress);
- grid teams (one attacker, k defenders, BDDs over the joint state):
  ``TEAM_BYTES`` times (joint states / 2**18) ** 0.12;
- the explicit check (up to 10**6 pairs): ``CHECK_PAIR_BYTES`` per pair.

On a continuous scenario (:mod:`reachavoid.continuous.solve.game`): ``C_BASE`` and
the solver's state sets, each ``n**k * ceil(n / 64)`` words of 8 bytes (``n``
cells, ``k`` defenders), of which it holds ``C_SETS`` plus one per width of the
attacker's stencil and of the defender's moves (the erosion and the dilation
keep one set per width), times ``C_TEAM_SETS`` for a team.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["MemoryEstimate", "estimate", "explicit_bytes", "env_nodes", "predicted_engine",
           "continuous_sizes"]

BASE = 85e6
PER_CELL = 1600.0
TABLE_BYTES = 40.0
GAME_PAIR_BYTES = 14.0
STORED_PAIRS = 1 << 20
GAME_BLOCK_PAIR_BYTES = 8.0
GAME_BLOCK_BYTES = 200e6
ROW_CACHE_BYTES = 256 * 2**20  # reachavoid.grid.model.games._ROW_CACHE_BYTES
GAME_WORKERS = 2  # reachavoid.grid.solve.encoding.PAIRS_WORKERS
EXPLICIT_FACTOR = 1.25
OPEN_BAND_FACTOR = 3.0
BDD_OBSTACLE_BYTES = 30e3
TEAM_BYTES = 55e6
CHECK_PAIR_BYTES = 80.0
CHECK_PAIRS = 1_000_000
ENV_OPEN = 433.0
ENV_DOUBLING = 82.0
ENV_OBSTACLE = 50.0
C_BASE = 155e6
C_SETS = 4.0
C_TEAM_SETS = 1.15


@dataclass(frozen=True)
class MemoryEstimate:
    """Bytes a scenario needs, by part (the model of the module docstring)."""

    cells: int
    parts: tuple[tuple[str, float], ...]

    @property
    def total(self) -> float:
        return sum(v for _, v in self.parts)

    def largest(self) -> str:
        return max(self.parts, key=lambda kv: kv[1])[0]

#: Seconds per bit-pair, attacker move and iteration of the explicit engine (measured).
C_EXPLICIT = 2.4e-10
#: The same off a grid (a defender move is a gather over unpacked bits; measured).
C_GATHER = 1.6e-8
#: Seconds per squared EnvTrans node and iteration of the BDD engine (measured).
C_BDD = 1.25e-8
#: Seconds per SysTrans node and iteration of the BDD engine for a game-guided defender (measured).
C_GUIDED = 2.5e-6


def sets_bytes(planes: int, size: int, n: int) -> int:
    """:func:`reachavoid.grid.solve.engine_choice.explicit_bytes` from the sizes: capture planes, grid positions and free cells."""
    words = (size + 63) // 64
    return planes * (12 * size * words * 8 + 2 * n * n) + 4 * size * words * 8


def _cells(scenario) -> tuple[int, int | None]:
    """Free cells and, for grids, the larger side (without building the partition)."""
    arena = scenario.arena
    if hasattr(arena, "rows"):
        return arena.rows * arena.cols - len(arena.obstacles), max(arena.rows, arena.cols)
    return len(arena.polygons) - len(arena.obstacles), None


def _positions(scenario) -> int:
    arena = scenario.arena
    return arena.rows * arena.cols if hasattr(arena, "rows") else len(arena.polygons)


def explicit_bytes(scenario) -> float:
    """:func:`reachavoid.grid.solve.engine_choice.explicit_bytes` from the scenario's sizes (before any build)."""
    planes = 2 if scenario.capture == "swap" else 1
    return float(sets_bytes(planes, _positions(scenario), _cells(scenario)[0]))


def env_nodes(scenario) -> float:
    """Predicted node count of EnvTrans: ``ENV_OPEN + ENV_DOUBLING * log2(side / 64)`` on an open
    grid plus ``ENV_OBSTACLE * obstacles ** 0.75`` (fitted on 4-neighbour grids, 32 to 128 a side)."""
    n, grid_side = _cells(scenario)
    side = float(grid_side) if grid_side is not None else math.sqrt(max(n, 1))
    obstacles = len(scenario.arena.obstacles)
    return ENV_OPEN + ENV_DOUBLING * math.log2(max(side, 2.0) / 64) + ENV_OBSTACLE * obstacles**0.75


def predicted_engine(scenario, engine: str = "auto", limit: float | None = None) -> str:
    """``explicit`` or ``fixpoint``: the rule of :func:`reachavoid.grid.solve.engine_choice.choose` on predicted
    sizes (the choice itself, once the specification is built, checks the explicit sets again)."""
    if engine in ("explicit", "fixpoint", "omega"):
        return "explicit" if engine == "explicit" else "fixpoint"
    planes = 2 if scenario.capture == "swap" else 1
    size = _positions(scenario)
    moves = scenario.neighbours + (1 if scenario.stay else 0)
    per_pair = C_EXPLICIT if hasattr(scenario.arena, "rows") else C_GATHER
    t_explicit = per_pair * planes * size * size * moves
    t_bdd = C_BDD * env_nodes(scenario) ** 2
    fits = limit is None or explicit_bytes(scenario) <= limit
    return "explicit" if fits and t_explicit < t_bdd else "fixpoint"


def estimate(scenario, engine: str = "auto", limit: float | None = None) -> MemoryEstimate:
    """The memory model for a scenario (module docstring); ``engine`` as for ``synth --engine``."""
    if is_continuous(scenario):
        return _continuous_estimate(scenario)
    n, side = _cells(scenario)
    n = max(n, 1)
    arena = scenario.arena
    if hasattr(arena, "rows") and scenario.encoding == "integer":
        w = max(1, math.ceil(math.log2(arena.rows))) + max(1, math.ceil(math.log2(arena.cols)))
    else:
        w = max(1, math.ceil(math.log2(n)))
    parts = [("start-up", BASE), ("cells", PER_CELL * n), ("truth tables", TABLE_BYTES * 2.0**w)]
    pairs = float(n) * n
    if scenario.defender_moves == "game":
        parts += _game_parts(n, side, scenario)
    team = scenario.defenders is not None or scenario.attackers is not None
    if team:
        k = len(scenario.defenders) if scenario.defenders is not None else 1
        parts.append(("joint BDDs", TEAM_BYTES * (float(n) ** (k + 1) / 2**18) ** 0.12))
    elif predicted_engine(scenario, engine, limit) == "explicit":
        parts.append(("explicit engine's sets", EXPLICIT_FACTOR * explicit_bytes(scenario)))
    parts.append(("BDDs", BDD_OBSTACLE_BYTES * len(arena.obstacles) ** 1.2))
    if pairs <= CHECK_PAIRS and not team:
        parts.append(("explicit check", CHECK_PAIR_BYTES * pairs))
    return MemoryEstimate(n, tuple(parts))


def _game_parts(n: int, side: int | None, scenario=None) -> list[tuple[str, float]]:
    """The game-guided defender's table, blocks in flight and row cache (module docstring);
    on an open 4-neighbour grid the band and the leaf tables of :mod:`reachavoid.grid.model.opengrid`."""
    pairs = float(n) * n
    arena = getattr(scenario, "arena", None)
    if arena is not None and hasattr(arena, "rows") and not arena.obstacles and scenario.neighbours == 4:
        from reachavoid.grid.model.opengrid import BAND_LIMIT, band_bytes

        band = band_bytes(arena.rows, arena.cols)
        if band <= BAND_LIMIT:  # and the game blocks' term, kept for the larger BDDs (measured 1.3-1.5x over)
            return [("open grid's band", OPEN_BAND_FACTOR * band),
                    ("game blocks", min(GAME_BLOCK_BYTES, GAME_BLOCK_PAIR_BYTES * pairs))]
    parts = [("game blocks", min(GAME_BLOCK_BYTES, GAME_BLOCK_PAIR_BYTES * pairs))]
    if pairs <= STORED_PAIRS:
        parts.append(("games table", GAME_PAIR_BYTES * pairs))
    if side is not None:
        parts.append(("game row cache", GAME_WORKERS * min(ROW_CACHE_BYTES, 4.0 * side * 4 * n)))
    return parts


def continuous_sizes(sc) -> tuple[int, int, int, int]:
    """(cells n = nx * ny, defenders k, attacker stencil radius, defender move radius) of a continuous
    scenario, from its fields (:func:`reachavoid.continuous.solve.abstraction.build_grid`, ``choose_tau``)."""
    xs = [p[0] for p in sc.domain]
    ys = [p[1] for p in sc.domain]
    h = sc.cell_side()
    nx = max(1, math.ceil((max(xs) - min(xs)) / h - 1e-9))
    ny = max(1, math.ceil((max(ys) - min(ys)) / h - 1e-9))
    speeds = sc.speeds
    tau = sc.tau if sc.tau is not None else sc.cells_per_period * h / max(sc.attacker_speed, *speeds)
    ra = int(math.floor(sc.attacker_speed * tau / h + 1e-6)) + 1
    rd = int(math.floor(max(speeds) * tau / h)) + 1
    return nx * ny, len(speeds) if sc.team else 1, ra, rd


def _continuous_estimate(sc) -> MemoryEstimate:
    """Start-up and the solver's state sets (module docstring)."""
    n, k, ra, rd = continuous_sizes(sc)
    set_bytes = float(n) ** k * (-(-n // 64)) * 8
    parts = [("start-up", C_BASE),
             ("state sets", set_bytes * (C_SETS + ra + rd) * (C_TEAM_SETS if k > 1 else 1))]
    return MemoryEstimate(n**k, tuple(parts))


def is_continuous(scenario) -> bool:
    """A robots' game scenario (:class:`reachavoid.continuous.model.scenario.ContinuousScenario`)."""
    return getattr(scenario, "game", "grid") == "continuous"
