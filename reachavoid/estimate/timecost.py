"""Time: what a ``reachavoid synth`` run will take, estimated before anything is built.

A per-unit cost model, fitted on the CPU time of whole ``synth`` processes
(docs/RESOURCES.md has the measured points and how close it comes), in the
manner of :mod:`reachavoid.grid.solve.engine_choice`, whose measured per-iteration costs
it reuses:

- grids: start-up and imports ``T_START``; building the cells, moves and BDDs
  and writing the outputs, ``C_CELL`` per free cell; the independent checks,
  ``C_CHECK`` per free cell; the fixpoint, ``ITER_PER_SIDE`` iterations per
  cell of the larger side (measured: 2 n - 1 on n x n grids), each costing what
  :func:`reachavoid.grid.solve.engine_choice.choose` predicts per iteration for the engine
  :func:`reachavoid.estimate.memmodel.predicted_engine` picks; with obstacles, the BDD
  work of the checks and the strategy, ``C_OBSTACLE`` per obstacle and
  predicted EnvTrans node; with a game-guided defender the games of every
  (defender, attacker) pair, ``C_GAMES`` times the free cells to the power
  ``GAMES_EXPONENT`` (measured from 32x32 to 256x256: the grid kernel shares
  its row minima, so the cost grows slower than the n**2 pairs); on an open
  4-neighbour grid (:mod:`reachavoid.grid.model.opengrid`: a rule for the cones, exact work
  on the band) ``C_OPEN_GAMES`` times the free cells to the power 1.5, the
  band's pairs (measured on 256x256, 6 s of CPU on a loaded machine);
- grid teams (one attacker, k defenders over BDDs): ``C_TEAM`` times the joint
  states to the power ``TEAM_EXPONENT`` (BDDs compress the joint product), per
  attacker;
- continuous specs: start-up, imports and the region pictures
  ``T_START_CONTINUOUS``, and ``T_DEFENDER`` per further defender (its region
  picture over the joint set); the terminal set, ``C_PAIR`` per cell pair; the
  fixpoint, ``resolution / step`` iterations (the attacker's stencil reaches
  ``step`` cells a period), each ``C_WORD`` per state-set word and stencil or
  move width (plus 4 for the other set operations).
"""

from __future__ import annotations

import math

from reachavoid.estimate.memmodel import is_continuous

__all__ = ["estimate_seconds", "T_START"]

T_START = 1.5
C_CELL = 2e-5
ITER_PER_SIDE = 2.0
C_GAMES = 6.4e-5
GAMES_EXPONENT = 1.28
C_OPEN_GAMES = 3.6e-7
C_CHECK = 1e-5
C_OBSTACLE = 5e-7
C_TEAM = 0.0101
TEAM_EXPONENT = 0.45
T_START_CONTINUOUS = 1.8
T_DEFENDER = 2.5
C_PAIR = 1e-8
C_WORD = 1.5e-8


def estimate_seconds(scenario, engine: str = "auto", limit: float | None = None) -> float:
    """Estimated wall seconds of ``reachavoid synth`` on ``scenario`` (module docstring)."""
    if is_continuous(scenario):
        return _continuous(scenario)
    if scenario.defenders is not None or scenario.attackers is not None:
        return _team(scenario)
    return _grid(scenario, engine, limit)


def _grid(sc, engine: str, limit: float | None) -> float:
    from reachavoid.estimate.memmodel import (
        C_BDD,
        C_EXPLICIT,
        C_GATHER,
        _cells,
        _positions,
        env_nodes,
        predicted_engine,
    )

    n, grid_side = _cells(sc)
    side = float(grid_side) if grid_side is not None else math.sqrt(max(n, 1))
    moves = sc.neighbours + (1 if sc.stay else 0)
    planes = 2 if sc.capture == "swap" else 1
    size = _positions(sc)
    factor = moves if sc.defender_moves == "game" else 1
    if predicted_engine(sc, engine, limit) == "explicit":
        per_pair = C_EXPLICIT if hasattr(sc.arena, "rows") else C_GATHER
        per_iter = per_pair * planes * float(size) * size * moves * factor
    else:
        per_iter = C_BDD * env_nodes(sc) ** 2 * factor
    t = T_START + (C_CELL + C_CHECK) * n + ITER_PER_SIDE * side * per_iter
    t += C_OBSTACLE * len(sc.arena.obstacles) * env_nodes(sc)
    if sc.defender_moves == "game":
        open_grid = hasattr(sc.arena, "rows") and not sc.arena.obstacles and sc.neighbours == 4
        t += C_OPEN_GAMES * float(n) ** 1.5 if open_grid else C_GAMES * float(n) ** GAMES_EXPONENT
    return t


def _team(sc) -> float:
    from reachavoid.estimate.memmodel import _cells

    n = max(_cells(sc)[0], 1)
    k = len(sc.defenders) if sc.defenders is not None else 1
    m = len(sc.attackers) if sc.attackers is not None else 1
    states = float(n) ** (k + 1)
    return T_START + C_TEAM * m * states**TEAM_EXPONENT


def _continuous(sc) -> float:
    from reachavoid.estimate.memmodel import continuous_sizes

    n, k, ra, rd = continuous_sizes(sc)
    words = float(n) ** k * (-(-n // 64))
    iterations = sc.resolution / max(ra - 1, 1)
    start = T_START_CONTINUOUS + T_DEFENDER * (k - 1)
    return start + C_PAIR * float(n) * n * k + iterations * words * (ra + rd + 4) * C_WORD
