"""Memory: estimate what a scenario needs before allocating it, and refuse what will not fit.

The estimate is a model of the peak resident memory of ``reachavoid synth``,
fitted on grids measured here (peak RSS of the whole process, 2 cores):

- ``BASE``: the interpreter, numpy, CUDD and the imports (about 160 MB);
- ``PER_CELL`` bytes per free cell: the partition (vertices, centres,
  adjacency), the move arrays and the encodings' per-cell arrays (measured
  about 450 B per cell at 1024x1024 for the partition alone);
- the truth tables the encoding builds BDDs from: ``2**w`` entries per player
  table (``w`` bits per player) at ``TABLE_BYTES`` bytes each;
- for the game-guided defender (``defender_moves="game"``): the games table,
  ``GAME_PAIR_BYTES`` per (defender, attacker) pair where it is stored (up to
  ``STORED_PAIRS`` pairs, :data:`reachavoid.games.STORE_LIMIT`), and the blocks
  of defender rows in flight while the security relations are built
  (:meth:`reachavoid.encoding.Encoding.pairs_blockwise`: at most two per worker
  thread, each one float32 pass and one truth table), ``GAME_BLOCK_BYTES`` in
  all, whatever the size, and on grids the rows of row minima each worker keeps
  between blocks (about three grid rows of ``4 n`` bytes each, at most
  ``ROW_CACHE_BYTES``);
- the explicit check (up to 10**6 pairs): ``CHECK_PAIR_BYTES`` per pair.

The limit is the smallest of the memory the machine has available
(``MemAvailable`` of ``/proc/meminfo``), the process's address-space limit
(``ulimit -v``, ``RLIMIT_AS``) and the room left under a container's memory
limit (cgroup ``memory.max`` or ``memory.limit_in_bytes``, less what is in
use), unless ``--max-memory`` gives another.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from reachavoid.errors import SpecError

__all__ = ["MemoryEstimate", "estimate", "available_memory", "parse_size", "require_memory",
           "ResourceLimitError"]

BASE = 160e6
PER_CELL = 700.0
TABLE_BYTES = 40.0
GAME_PAIR_BYTES = 14.0
STORED_PAIRS = 1 << 20
GAME_BLOCK_BYTES = 300e6
ROW_CACHE_BYTES = 256 * 2**20  # reachavoid.games._ROW_CACHE_BYTES
GAME_WORKERS = 2  # reachavoid.encoding.PAIRS_WORKERS
CHECK_PAIR_BYTES = 80.0
CHECK_PAIRS = 1_000_000


class ResourceLimitError(SpecError):
    """The scenario needs more memory than the limit: refused before allocating."""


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


def _cells(scenario) -> tuple[int, int | None]:
    """Free cells and, for grids, the larger side (without building the partition)."""
    arena = scenario.arena
    if hasattr(arena, "rows"):
        return arena.rows * arena.cols - len(arena.obstacles), max(arena.rows, arena.cols)
    return len(arena.polygons) - len(arena.obstacles), None


def estimate(scenario) -> MemoryEstimate:
    """The memory model for a scenario (module docstring)."""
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
        if pairs <= STORED_PAIRS:
            parts.append(("games table", GAME_PAIR_BYTES * pairs))
        parts.append(("game blocks", GAME_BLOCK_BYTES))
        if side is not None:
            parts.append(("game row cache", GAME_WORKERS * min(ROW_CACHE_BYTES, 4.0 * side * 4 * n)))
    if pairs <= CHECK_PAIRS:
        parts.append(("explicit check", CHECK_PAIR_BYTES * pairs))
    return MemoryEstimate(n, tuple(parts))


def available_memory() -> int:
    """The default limit in bytes: :func:`reachavoid.memlimit.default_limit` of the current readings
    (the smallest of the address-space room, the cgroup room and MemAvailable, less a margin)."""
    from reachavoid.memlimit import default_limit, readings

    return default_limit(readings())


_UNITS = {"": 1, "b": 1, "k": 1e3, "kb": 1e3, "m": 1e6, "mb": 1e6, "g": 1e9, "gb": 1e9,
          "t": 1e12, "tb": 1e12, "kib": 2**10, "mib": 2**20, "gib": 2**30, "tib": 2**40}


def parse_size(text: str) -> int:
    """``"8G"``, ``"500MB"``, ``"2.5GiB"`` or bytes -> bytes (SpecError if malformed)."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([a-zA-Z]*)\s*", str(text))
    if not m or m.group(2).lower() not in _UNITS or float(m.group(1)) <= 0:
        raise SpecError(f"--max-memory {text!r}: give a positive size such as 8G, 500M or 2GiB",
                        source="<command line>", field="--max-memory")
    return int(float(m.group(1)) * _UNITS[m.group(2).lower()])


def _gb(x: float) -> str:
    return f"{x / 1e9:.1f} GB" if x >= 1e9 else f"{x / 1e6:.0f} MB"


def _largest_grid(scenario, limit: float) -> int:
    """Largest n such that an n x n grid with the same options fits in ``limit`` (0 if none)."""
    from dataclasses import replace

    from reachavoid.scenario import GridArena

    def fits(side: int) -> bool:
        return estimate(replace(scenario, arena=GridArena(side, side))).total <= limit

    lo, hi = 1, 4096
    if not fits(2):
        return 0
    while lo < hi:
        mid = (lo + hi + 1) // 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid - 1)
    return lo


def require_memory(scenario, max_memory: int | str | None = None, source: str = "<command line>") -> MemoryEstimate:
    """Refuse (:class:`ResourceLimitError`) a scenario whose estimate exceeds the limit.

    Parameters
    ----------
    scenario
        The scenario, with the options it will be solved under.
    max_memory
        The limit (bytes, or a size such as ``"8G"``); default :func:`available_memory`.
    source
        Where the scenario comes from (for the message).
    """
    limit = available_memory() if max_memory is None else (
        parse_size(max_memory) if isinstance(max_memory, str) else int(max_memory))
    est = estimate(scenario)
    if est.total <= limit:
        return est
    side = _largest_grid(scenario, limit)
    fits = (f"grids up to {side}x{side} fit with defender_moves={scenario.defender_moves}"
            if side else "nothing fits")
    raise ResourceLimitError(
        f"{est.cells} cells need about {_gb(est.total)} (mostly the {est.largest()}), "
        f"more than the {_gb(limit)} limit; {fits} (raise the limit with --max-memory)",
        source=source,
    )
