"""Random small team scenarios for the cross-checks against tests/teams_oracle.py."""

from __future__ import annotations

import random

from oracle import OracleArena, grid_arena
from teams_oracle import TeamRules

from reachavoid import GridArena, Scenario

OBJECTIVES = ("reach-avoid", "paper", "capture")


def team_options(rng: random.Random, game: bool = True) -> dict:
    stay = rng.random() < 0.6
    return dict(
        objective=rng.choice(OBJECTIVES),
        capture=rng.choice(("same-cell", "swap")),
        defender_moves=rng.choice(("game", "free")) if game else "free",
        stay=stay,
        game_stay=stay and rng.random() < 0.3,
        neighbours=rng.choice((4, 8)),
    )


def random_team(rng: random.Random, k: int, max_cells: int) -> tuple[Scenario, OracleArena, TeamRules]:
    """A grid with obstacles and at most ``max_cells`` free cells, k defenders with random initial sets."""
    while True:
        rows, cols = rng.randint(1, 4), rng.randint(2, 4)
        names = [f"P{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
        obstacles = [x for x in names if rng.random() < 0.15]
        free = [x for x in names if x not in obstacles]
        arena, onames = grid_arena(rows, cols, obstacles)
        # an arena without a single facet contact trips reachavoid.grid.model.games (reported; not a team issue)
        if 2 <= len(free) <= max_cells and any(arena.facet):
            break
    opts = team_options(rng)
    target = rng.choice(free)
    att = set(rng.sample(free, rng.randint(1, min(2, len(free)))))
    dfd = tuple(set(rng.sample(free, rng.randint(1, min(2, len(free))))) for _ in range(k))
    sc = Scenario(arena=GridArena(rows, cols, obstacles=tuple(obstacles)), target=target,
                  attacker=att, defenders=dfd, **opts)
    assert len(onames) == len(free)
    rules = TeamRules(target=list(onames).index(target), **opts)
    return sc, arena, rules
