"""Random small scenarios for the cross-checks: grids with obstacles and non-grid partitions.

Each generator returns a :class:`reachavoid.Scenario` together with an
:class:`oracle.OracleArena` whose adjacency is computed here from the cell
coordinates, independently of :mod:`reachavoid.grid.model.partition`.
"""

from __future__ import annotations

import random
from itertools import combinations

import numpy as np
from oracle import OracleArena, grid_arena

from reachavoid import Arena, GridArena, Scenario
from reachavoid.grid.model.partition import build_partition

OBJECTIVES = ("reach-avoid", "paper", "capture")
CAPTURES = ("same-cell", "swap")
DEFENDER_MOVES = ("game", "free")


def options(rng: random.Random) -> dict:
    stay = rng.random() < 0.6
    return dict(
        objective=rng.choice(OBJECTIVES),
        capture=rng.choice(CAPTURES),
        defender_moves=rng.choice(DEFENDER_MOVES),
        stay=stay,
        game_stay=stay and rng.random() < 0.3,
        neighbours=rng.choice((4, 8)),
    )


def _pick(rng: random.Random, free: list[str]) -> tuple[str, list[str], list[str]]:
    target = rng.choice(free)
    att = rng.sample(free, rng.randint(1, min(3, len(free))))
    dfd = rng.sample(free, rng.randint(1, min(3, len(free))))
    return target, att, dfd


def random_grid(rng: random.Random, max_side: int = 6) -> tuple[Scenario, OracleArena, tuple[str, ...]]:
    """A grid of 2x2 .. max_side x max_side with random obstacles."""
    while True:
        rows, cols = rng.randint(2, max_side), rng.randint(2, max_side)
        names = [f"P{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
        obstacles = [n for n in names if rng.random() < 0.15]
        free = [n for n in names if n not in obstacles]
        if len(free) >= 2:
            break
    target, att, dfd = _pick(rng, free)
    sc = Scenario(
        arena=GridArena(rows, cols, obstacles=tuple(obstacles)),
        target=target,
        attacker=set(att),
        defender=set(dfd),
        **options(rng),
    )
    arena, onames = grid_arena(rows, cols, obstacles)
    return sc, arena, onames


def shifted_rectangles(
    rng: random.Random, shift: float, scale: float
) -> dict[str, list[tuple[float, float]]]:
    """Rows of rectangles with inexact float coordinates (random cuts: thin cells happen), of
    size about ``scale``, their lower-left corner at ``(shift, shift)``; vertices CCW."""
    polygons = {}
    y = shift
    for r in range(rng.randint(2, 4)):
        h = scale * rng.uniform(0.6, 1.4)
        xs = sorted({shift + scale * rng.uniform(0.2, 3.8) for _ in range(rng.randint(1, 3))})
        xs = [shift, *xs, shift + 4 * scale]
        for c, (x0, x1) in enumerate(zip(xs, xs[1:])):
            polygons[f"R{r}_{c}"] = [(x0, y), (x1, y), (x1, y + h), (x0, y + h)]
        y += h
    return polygons


def random_bricks(rng: random.Random) -> tuple[Scenario, OracleArena, tuple[str, ...]]:
    """A box cut into rows of rectangles of random widths (T-junctions: not a grid)."""
    rects: dict[str, tuple[float, float, float, float]] = {}
    y = 0.0
    for r in range(rng.randint(2, 4)):
        h = rng.choice((0.8, 1.0, 1.3))
        cuts = sorted(rng.sample([0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5], rng.randint(1, 3)))
        xs = [0.0, *cuts, 4.0]
        for c, (x0, x1) in enumerate(zip(xs, xs[1:])):
            rects[f"R{r}_{c}"] = (x0, x1, y, y + h)
        y += h
    names = list(rects)
    polygons = {n: [(x0, y0), (x1, y0), (x1, y1), (x0, y1)] for n, (x0, x1, y0, y1) in rects.items()}
    obstacles = [n for n in names if rng.random() < 0.1][:1]
    free = [n for n in names if n not in obstacles]
    target, att, dfd = _pick(rng, free)
    sc = Scenario(
        arena=Arena.from_polygons(polygons, obstacles=obstacles),
        target=target,
        attacker=set(att),
        defender=set(dfd),
        **options(rng),
    )
    part = build_partition(sc)
    order = list(part.names)
    facet: list[set[int]] = [set() for _ in order]
    corner: list[set[int]] = [set() for _ in order]
    for i, j in combinations(range(len(order)), 2):
        ax0, ax1, ay0, ay1 = rects[order[i]]
        bx0, bx1, by0, by1 = rects[order[j]]
        ox = min(ax1, bx1) - max(ax0, bx0)
        oy = min(ay1, by1) - max(ay0, by0)
        if ox < -1e-12 or oy < -1e-12:
            continue
        bucket = facet if (ox > 1e-9) != (oy > 1e-9) else corner
        bucket[i].add(j)
        bucket[j].add(i)
    centres = tuple((float(x), float(y)) for x, y in part.centres)
    arena = OracleArena(centres, tuple(map(frozenset, facet)), tuple(map(frozenset, corner)))
    return sc, arena, tuple(order)


def some_slow(values, fast: int) -> list:
    """pytest parameters: the first ``fast`` values run in ``make test``, the rest are marked
    slow (``make test-all``), so the fast suite samples every random test and the slow one
    runs all of it."""
    import pytest

    return [v if i < fast else pytest.param(v, marks=pytest.mark.slow) for i, v in enumerate(values)]


def strategy_answers(res, a, d, k):
    """Every (state, legal attacker move) of the winning set and the defender's answer."""
    inside = res.contains(a, d, k)
    a, d, k = a[inside], d[inside], k[inside]
    moves = np.concatenate([res.spec.abstraction.moves[a], a[:, None]], axis=1)
    out = []
    for c in range(moves.shape[1]):
        an = moves[:, c].astype(np.int64)
        ok = an >= 0
        out.append(res.strategy.next_many(a[ok], d[ok], an[ok], k[ok]))
    return out


def json_close(a, b, tol: float = 1e-6) -> bool:
    """Equal JSON, numbers to ``tol``: a controller's cvxpy solves end within the solver's tolerance,
    and two processes (one warm-started) need not agree in the last bits; the discrete parts must."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(json_close(a[k], b[k], tol) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(json_close(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return isinstance(a, (int, float)) and isinstance(b, (int, float)) and abs(a - b) <= tol
    return a == b
