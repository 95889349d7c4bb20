"""The bench's instances, written as spec files so that the whole command can run on them.

``open``: an n x n grid, target P2n, attacker P11, defender P(n)1 (``far``) or
P3n next to the target (``near``), reach-avoid, 4 neighbours, stay, same-cell.
``obst``: the same grid with 10% of the cells, drawn with a fixed seed, made
obstacles (never the target or the start cells), with the objective given.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path


def grid_name(i: int, j: int, n: int) -> str:
    return f"P{i}{j}" if n < 10 else f"P{i}_{j}"


@dataclass(frozen=True)
class Instance:
    kind: str  # "open" or "obst"
    n: int
    moves: str  # "free" or "game"
    placement: str  # "far" or "near"
    objective: str = "reach-avoid"
    seed: int = 0

    @property
    def name(self) -> str:
        base = f"{self.kind}{self.n}_{self.moves}_{self.placement}_{self.objective}"
        return base + (f"_s{self.seed}" if self.kind == "obst" else "")

    def cells(self) -> tuple[str, str, str]:
        n = self.n
        defender = grid_name(n, 1, n) if self.placement == "far" else grid_name(3, n, n)
        return grid_name(2, n, n), grid_name(1, 1, n), defender

    def obstacles(self) -> tuple[str, ...]:
        if self.kind == "open":
            return ()
        n = self.n
        keep = set(self.cells())
        cells = [grid_name(i, j, n) for i in range(1, n + 1) for j in range(1, n + 1)]
        rng = random.Random(self.seed * 1_000_003 + n)
        return tuple(c for c in rng.sample(cells, n * n // 10) if c not in keep)

    def write(self, folder: Path) -> Path:
        target, attacker, defender = self.cells()
        path = folder / f"{self.name}.py"
        path.write_text(
            "from reachavoid import GridArena, Scenario\n\n"
            f"scenario = Scenario(\n    arena=GridArena({self.n}, {self.n}, obstacles={self.obstacles()!r}),\n"
            f"    target={target!r}, attacker={attacker!r}, defender={defender!r},\n"
            f"    objective={self.objective!r}, defender_moves={self.moves!r}, stay=True,\n"
            f"    capture='same-cell', neighbours=4, encoding='integer', name={self.name!r},\n)\n"
        )
        return path
