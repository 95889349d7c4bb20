"""Tests of the independent oracles themselves (``tests/oracle.py``, ``tests/gr1py_oracle.py``).

Known answers are derived by hand in the comments, from docs/SEMANTICS.md. Grid
cells are numbered row-major (skipping obstacles); cell ``P{i}{j}`` (row i from the
top, column j from the left, 1-based) is centred at ``(j, -i)``.
"""

from __future__ import annotations

import itertools
import math
import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scenarios import some_slow

try:  # tests/ as a plain directory on sys.path, or as a package
    from gr1py_oracle import emit_spec, solve_gr1py
    from oracle import (
        OracleArena,
        graph_distances,
        grid_arena,
        matrix_game,
        moves,
        solve,
        solve_naive,
    )
except ModuleNotFoundError:  # pragma: no cover
    from tests.gr1py_oracle import emit_spec, solve_gr1py
    from tests.oracle import (
        OracleArena,
        graph_distances,
        grid_arena,
        matrix_game,
        moves,
        solve,
        solve_naive,
    )

#: Every valid option combination (game_stay=True requires stay=True): 72 of them.
COMBOS: list[dict[str, object]] = [
    dict(
        neighbours=nb,
        stay=stay,
        game_stay=gs,
        capture=cap,
        objective=obj,
        defender_moves=dm,
    )
    for nb, stay, gs, cap, obj, dm in itertools.product(
        (4, 8),
        (True, False),
        (False, True),
        ("same-cell", "swap"),
        ("reach-avoid", "paper", "capture"),
        ("game", "free"),
    )
    if stay or not gs
]

NO_DB = settings(database=None, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _grid(rows: int, cols: int, obstacles: tuple[str, ...] = ()) -> tuple[OracleArena, dict]:
    arena, names = grid_arena(rows, cols, obstacles)
    return arena, {name: i for i, name in enumerate(names)}


def _pairs(ix: dict[str, int], *names: tuple[str, str]) -> set[tuple[int, int]]:
    return {(ix[a], ix[d]) for a, d in names}


def _captured(n: int) -> set[tuple[int, int]]:
    return {(c, c) for c in range(n)}


# --------------------------------------------------------------------- arenas


def test_grid_arena_numbering_and_adjacency() -> None:
    # 2x3 grid without P12: free cells P11 P13 / P21 P22 P23 -> 0 1 / 2 3 4.
    arena, names = grid_arena(2, 3, ["P12"])
    assert names == ("P11", "P13", "P21", "P22", "P23")
    assert arena.centres == ((1.0, -1.0), (3.0, -1.0), (1.0, -2.0), (2.0, -2.0), (3.0, -2.0))
    assert arena.facet[0] == {2}  # P11: P21 below; P12 is an obstacle
    assert arena.facet[3] == {2, 4}  # P22: P21, P23 (P12 removed)
    assert arena.corner[0] == {3}  # P11 touches P22 at a corner
    assert arena.corner[1] == {3}
    assert arena.corner[3] == {0, 1}
    assert moves(arena, 0, neighbours=4, stay=False) == {2}
    assert moves(arena, 0, neighbours=8, stay=True) == {0, 2, 3}
    with pytest.raises(ValueError):
        grid_arena(2, 2, ["P33"])


def test_graph_distances_by_hand() -> None:
    # 3x3 with the centre P22 removed: going around the ring.
    arena, ix = _grid(3, 3, ("P22",))
    d4 = graph_distances(arena, 4, ix["P11"])
    assert d4[ix["P33"]] == 4 and d4[ix["P13"]] == 2 and d4[ix["P11"]] == 0
    d8 = graph_distances(arena, 8, ix["P11"])
    # Only P22 touches both P11 and P33, so 3 moves (e.g. P11 -> P12 -> P23 -> P33).
    assert d8[ix["P33"]] == 3 and d8[ix["P23"]] == 2 and d8[ix["P21"]] == 1
    # Unreachable cells are absent.
    arena2, ix2 = _grid(1, 3, ("P12",))
    assert graph_distances(arena2, 4, ix2["P11"]) == {ix2["P11"]: 0}


@given(
    rows=st.integers(1, 6),
    cols=st.integers(2, 6),
    src=st.integers(0, 35),
)
@NO_DB
def test_graph_distances_full_grid_are_manhattan_and_chebyshev(
    rows: int, cols: int, src: int
) -> None:
    arena, names = grid_arena(rows, cols)
    src %= len(names)
    (xs, ys) = arena.centres[src]
    d4 = graph_distances(arena, 4, src)
    d8 = graph_distances(arena, 8, src)
    assert len(d4) == len(d8) == len(names)
    for c, (x, y) in enumerate(arena.centres):
        assert d4[c] == abs(x - xs) + abs(y - ys)
        assert d8[c] == max(abs(x - xs), abs(y - ys))


# ---------------------------------------------------------------- matrix games


def test_example1_matrix_game() -> None:
    # The paper's Example 1: 3x3 grid, defender P31, attacker P11, target P23,
    # neighbours=4, game_stay=False. Rows (defender): Up P21, Right P32; columns
    # (attacker): Right P12, Down P21 (ascending cell index: P12=1, P21=3, P32=7).
    #   (P21, P12): |P12-P23| / |P12-P21| = sqrt2 / sqrt2 = 1
    #   (P21, P21): same cell -> inf
    #   (P32, P12): |P12-P23| / |P12-P32| = sqrt2 / 2 = 0.707
    #   (P32, P21): |P21-P23| / |P21-P32| = 2 / sqrt2 = 1.414
    # Row minima 1 (P21) and 0.707 (P32): maximin 1, security move Up (P21).
    # Column maxima 1 (P12) and inf (P21): minimax 1 -> saddle point.
    arena, ix = _grid(3, 3)
    g = matrix_game(arena, ix["P23"], ix["P31"], ix["P11"], neighbours=4, game_stay=False)
    assert g.rows == (ix["P21"], ix["P32"])
    assert g.cols == (ix["P12"], ix["P21"])
    assert g.values[0][0] == pytest.approx(1.0)
    assert g.values[0][1] == math.inf
    assert g.values[1][0] == pytest.approx(math.sqrt(2) / 2)
    assert g.values[1][1] == pytest.approx(math.sqrt(2))
    assert g.maximin == pytest.approx(1.0)
    assert g.minimax == pytest.approx(1.0)
    assert g.saddle
    assert g.security == {ix["P21"]}
    res = solve(arena, ix["P23"], [ix["P11"]], [ix["P31"]], neighbours=4, game_stay=False)
    assert res.security[(ix["P31"], ix["P11"])] == {ix["P21"]}


def test_matrix_game_ties_and_attacker_on_target_column() -> None:
    # 1x3 corridor P11 P12 P13 = 0 1 2, target P13, defender P12, attacker P11.
    # game_stay=False: rows G(1) = {0, 2}, column G(0) = {1}:
    #   (0, 1): |x1-x2| / |x1-x0| = 1/1 = 1; (2, 1): |x1-x2| / |x1-x2| = 1 -> exact tie,
    #   both rows are security moves.
    arena, _ = grid_arena(1, 3)
    g = matrix_game(arena, 2, 1, 0, game_stay=False)
    assert g.values == ((1.0,), (1.0,))
    assert g.security == {0, 2}
    # game_stay=True: rows {0, 1, 2}, columns {0, 1}:
    #   d'=0: (inf, 1) -> 1;  d'=1: (|x0-x2|/|x0-x1| = 2, inf) -> 2;  d'=2: (2/2, 1/1) -> 1.
    #   maximin 2, security {1} (stay). Column maxima: inf, inf -> minimax inf, no saddle.
    g = matrix_game(arena, 2, 1, 0, game_stay=True)
    assert g.security == {1} and g.maximin == 2.0 and g.minimax == math.inf and not g.saddle
    # Attacker next to the target: defender P13 (on target), attacker P12, game_stay=False.
    # Row G(2) = {1}; columns G(1) = {0, 2}: (1, 0): 2/1 = 2; (1, 2): a' = t -> 0. Min 0.
    g = matrix_game(arena, 2, 2, 1, game_stay=False)
    assert g.values == ((2.0, 0.0),)
    assert g.security == {1} and g.maximin == 0.0
    # Terminal pairs have no matrix game.
    with pytest.raises(ValueError):
        matrix_game(arena, 2, 1, 2)
    with pytest.raises(ValueError):
        matrix_game(arena, 2, 1, 1)


def test_matrix_game_degenerate_rows_and_columns() -> None:
    # 1x4 without P12: cells P11=0 (isolated), P13=1, P14=2; target P14.
    arena, _ = grid_arena(1, 4, ["P12"])
    # Defender on the isolated cell: no rows -> no security moves.
    assert matrix_game(arena, 2, 0, 1).security == frozenset()
    # Attacker on the isolated cell: no columns -> row minima +inf, all rows tie.
    g = matrix_game(arena, 2, 1, 0)
    assert g.rows == (2,) and g.cols == () and g.maximin == math.inf
    assert g.security == {2}


def test_matrix_game_relative_tolerance() -> None:
    # Defender cell 0 with rows {1, 2}, attacker cell 3 with the single column 4, target 5.
    # C = centre of 4 = (0, 0), T = (1, 1): entries sqrt2 / |C - R| with R1 = (0.1 + 0.2, 0)
    # = (0.30000000000000004, 0) and R2 = (0, 0.3). Mathematically equal, different floats:
    # a tie within the 1e-9 relative tolerance -> both are security moves.
    def arena_with(r2: tuple[float, float]) -> OracleArena:
        return OracleArena(
            centres=((5.0, 5.0), (0.1 + 0.2, 0.0), r2, (9.0, 9.0), (0.0, 0.0), (1.0, 1.0)),
            facet=(
                frozenset({1, 2}), frozenset({0}), frozenset({0}),
                frozenset({4}), frozenset({3}), frozenset(),
            ),
            corner=tuple(frozenset() for _ in range(6)),
        )  # fmt: skip

    g = matrix_game(arena_with((0.0, 0.3)), 5, 0, 3)
    assert g.values[0][0] != g.values[1][0]
    assert g.security == {1, 2}
    # Moving R2 out by 1e-6 (relative ~3e-6) breaks the tie: R1 is closer to C, so its
    # ratio is larger and it is the only security move.
    g = matrix_game(arena_with((0.0, 0.3 + 1e-6)), 5, 0, 3)
    assert g.security == {1}


# ------------------------------------------------------- games known by hand


def test_corridor_block_reach_avoid_free() -> None:
    # 1x3 corridor P11 P12 P13 = 0 1 2, target P13 = 2, neighbours=4, stay=True,
    # defender_moves="free", same-cell, reach-avoid.
    #   (a, d) = (0, 1): the attacker picks a' in {0, 1}; if a' = 1 the defender stays
    #       (d' = 1, capture), else it stays at 1: the attacker never passes -> win.
    #   (0, 2): a' = 1 -> d' = 1 captures; a' = 0 -> d' = 1 gives (0, 1) -> win.
    #   (1, 2): a' = 2 -> d' = 2 captures; a' = 1 -> d' = 1; a' = 0 -> (0, 1) -> win.
    #   (1, 0): a' = 2 is on target and the defender (at 0) cannot reach 2 -> lose.
    #   (2, 0), (2, 1): on target -> lose.
    arena, _ = grid_arena(1, 3)
    res = solve(arena, 2, [0], [1], defender_moves="free")
    assert res.winning == _captured(3) | {(0, 1), (0, 2), (1, 2)}
    assert res.realizable
    # Realizability is "for all a0 exists d0", with k0 = (a0 == d0):
    assert solve(arena, 2, [0, 1], [0, 1, 2], defender_moves="free").realizable  # (1,1) captured
    assert solve(arena, 2, [0, 1], [2], defender_moves="free").realizable
    assert not solve(arena, 2, [0, 1], [0], defender_moves="free").realizable  # (1, 0) loses
    # capture: the same pairs (from (0, 1) the defender captures at once when a' = 0 by
    # stepping to 0, from (0, 2) via (0, 1), from (1, 2) by staying or stepping to 1).
    res = solve(arena, 2, [0], [1], defender_moves="free", objective="capture")
    assert res.winning == _captured(3) | {(0, 1), (0, 2), (1, 2)}
    # paper: the attacker on the target stays there (eq. (12)) and the defender walks
    # to it; every other pair is adjacent or becomes adjacent -> all 9 pairs win.
    res = solve(arena, 2, [0], [1], defender_moves="free", objective="paper")
    assert res.winning == {(a, d) for a in range(3) for d in range(3)}


def test_corridor_game_moves_force_the_defender_away() -> None:
    # Same corridor, defender_moves="game", game_stay=False: at (0, 1) the security moves
    # are {0, 2} (tie, see above), never staying. The attacker steps to 1: d' in {0, 2}
    # gives (1, 0) (lost: the attacker then reaches 2) or (1, 2), where the only row is
    # d' = 1 (security {1}); the attacker steps onto 2 -> (2, 1) on target. -> (0, 1) loses.
    arena, _ = grid_arena(1, 3)
    res = solve(arena, 2, [0], [1], defender_moves="game", game_stay=False)
    assert not res.realizable
    assert res.security[(1, 0)] == {0, 2}
    assert res.security[(2, 1)] == {1}
    # With game_stay=True the security move at (0, 1) is staying (maximin 2, above): the
    # attacker stays (same state) or steps to 1, where the defender stays -> capture.
    res = solve(arena, 2, [0], [1], defender_moves="game", game_stay=True)
    assert res.realizable and (0, 1) in res.winning
    assert res.security[(1, 0)] == {1}


def test_attacker_stuck_defender_wins() -> None:
    # 1x3 without P12: P11 = 0 and P13 = 1 are isolated; target P13 = 1; stay=False.
    # (a, d) = (0, 1): the attacker has no move (step 3) -> the defender wins, even though
    #   the defender has no move either (step 3 comes before step 4), under every objective.
    # (1, 0): the attacker is on the target. Not paper: absorbing, lost. paper: a' = a,
    #   the defender's ordinary moves M(0) are empty -> stuck -> lost.
    arena, _ = grid_arena(1, 3, ["P12"])
    for objective in ("reach-avoid", "paper", "capture"):
        for dm in ("game", "free"):
            res = solve(arena, 1, [0], [1], stay=False, objective=objective, defender_moves=dm)
            assert res.winning == _captured(2) | {(0, 1)}, (objective, dm)
            assert res.realizable
            assert not solve(arena, 1, [1], [0], stay=False, objective=objective).realizable


def test_defender_stuck_defender_loses() -> None:
    # 1x5 without P12: P11 = 0 isolated; P13 P14 P15 = 1 2 3 a corridor. Target P11 = 0,
    # which the attacker can never reach. Attacker at P14 = 2, defender at P11 = 0.
    arena, _ = grid_arena(1, 5, ["P12"])
    # stay=False: the attacker can move (to 1 or 3), the defender cannot -> it loses.
    for dm in ("game", "free"):
        assert not solve(arena, 0, [2], [0], stay=False, defender_moves=dm).realizable
    # stay=True, free: the defender stays forever and the target is unreachable -> win.
    assert solve(arena, 0, [2], [0], stay=True, defender_moves="free").realizable
    # stay=True, game, game_stay=False: G_def(0) is empty -> no security move -> stuck.
    assert not solve(arena, 0, [2], [0], stay=True, game_stay=False).realizable
    # game_stay=True: G_def(0) = {0}, the security move is staying -> win.
    assert solve(arena, 0, [2], [0], stay=True, game_stay=True).realizable
    # paper: never stuck here with stay=True, but the defender cannot ever capture.
    assert not solve(
        arena, 0, [2], [0], stay=True, defender_moves="free", objective="paper"
    ).realizable


def test_swap_capture() -> None:
    # 1x2: P11 = 0, P12 = 1 = target; attacker 0, defender 1 (on the target), stay=False,
    # free moves: the attacker must step to 1, the defender must step to 0.
    #   same-cell: (1, 0) is not a capture and is on the target -> lose.
    #   swap: a' == d and d' == a -> captured -> win.
    arena, _ = grid_arena(1, 2)
    kw = dict(stay=False, defender_moves="free")
    assert not solve(arena, 1, [0], [1], capture="same-cell", **kw).realizable
    assert solve(arena, 1, [0], [1], capture="swap", **kw).realizable
    # With neighbours=8 the swap along a diagonal also captures (2x2, P11 <-> P22).
    arena, ix = _grid(2, 2, ("P12", "P21"))
    kw8 = dict(stay=False, defender_moves="free", neighbours=8)
    assert solve(arena, ix["P22"], [ix["P11"]], [ix["P22"]], capture="swap", **kw8).realizable
    assert not solve(
        arena, ix["P22"], [ix["P11"]], [ix["P22"]], capture="same-cell", **kw8
    ).realizable


def test_defender_sees_attacker_move() -> None:
    # 1x2, target P12 = 1, paper, stay=True, free: from (0, 1) the attacker picks a' in
    # {0, 1} and the defender, knowing a', steps onto it -> captured in one round. (A
    # defender choosing d' blind could be dodged.) From (1, 0) the attacker stays on the
    # target (eq. (12)) and the defender steps onto it. -> all 4 pairs win.
    arena, _ = grid_arena(1, 2)
    res = solve(arena, 1, [0], [1], objective="paper", defender_moves="free")
    assert res.winning == {(0, 0), (0, 1), (1, 0), (1, 1)}


def test_initial_state_must_be_safe_and_paper_on_target() -> None:
    # 1x2, target P12 = 1. The attacker starts on the target, the defender at P11 = 0.
    arena, _ = grid_arena(1, 2)
    assert not solve(arena, 1, [1], [0], objective="reach-avoid").realizable
    assert not solve(arena, 1, [1], [0], objective="capture").realizable
    # paper: the attacker stays, the defender uses its ordinary moves (not the matrix game,
    # undefined there; even with game moves, game_stay=False, stay=False) and captures.
    assert solve(
        arena, 1, [1], [0], objective="paper", stay=False, defender_moves="game"
    ).realizable
    # Starting on the same cell is a capture: k0 = (a0 == d0), safe.
    assert solve(arena, 1, [1], [0, 1], objective="reach-avoid").realizable


def test_bad_arguments() -> None:
    arena, _ = grid_arena(1, 3)
    with pytest.raises(ValueError):
        solve(arena, 2, [0], [1], stay=False, game_stay=True)
    with pytest.raises(ValueError):
        solve(arena, 2, [], [1])
    with pytest.raises(ValueError):
        solve(arena, 3, [0], [1])
    with pytest.raises(ValueError):
        solve(arena, 2, [0], [1], objective="win")


# ------------------------------------------------------ random cross-checks


def _random_game(rng: random.Random, max_cells: int) -> tuple[OracleArena, int, set, set]:
    while True:
        rows, cols = rng.randint(1, 4), rng.randint(2, 4)
        names = [f"P{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
        obstacles = [x for x in names if rng.random() < 0.25]
        free = len(names) - len(obstacles)
        if 2 <= free <= max_cells:
            break
    arena, _ = grid_arena(rows, cols, obstacles)
    n = free
    target = rng.randrange(n)
    a0 = {c for c in range(n) if rng.random() < 0.3} or {rng.randrange(n)}
    d0 = {c for c in range(n) if rng.random() < 0.3} or {rng.randrange(n)}
    return arena, target, a0, d0


@pytest.mark.parametrize("seed", range(12))
def test_attractor_solver_matches_naive_fixpoint(seed: int) -> None:
    rng = random.Random(1000 + seed)
    arena, target, a0, d0 = _random_game(rng, 16)
    for kw in COMBOS:
        fast = solve(arena, target, a0, d0, **kw)
        slow = solve_naive(arena, target, a0, d0, **kw)
        assert fast == slow, kw


@pytest.mark.parametrize("index", some_slow(range(2 * len(COMBOS)), len(COMBOS)))  # each once
def test_gr1py_agrees_with_oracle(index: int) -> None:
    # Two random small grids per option combination (144 games in all), comparing
    # realizability and the whole winning set.
    kw = COMBOS[index % len(COMBOS)]
    rng = random.Random(index)
    arena, target, a0, d0 = _random_game(rng, 12 if kw["neighbours"] == 8 else 16)
    ours = solve(arena, target, a0, d0, **kw)
    theirs = solve_gr1py(arena, target, a0, d0, **kw)
    assert theirs.realizable == ours.realizable, theirs.spec
    assert theirs.winning == ours.winning


def test_gr1py_on_hand_derived_games() -> None:
    arena, _ = grid_arena(1, 3)
    res = solve_gr1py(arena, 2, [0], [1], defender_moves="free")
    assert res.realizable and res.winning == _captured(3) | {(0, 1), (0, 2), (1, 2)}
    assert not solve_gr1py(arena, 2, [0, 1], [0], defender_moves="free").realizable
    assert not solve_gr1py(arena, 2, [0], [1], game_stay=False).realizable
    assert solve_gr1py(arena, 2, [0], [1], game_stay=True).realizable
    arena, _ = grid_arena(1, 3, ["P12"])  # attacker stuck -> the defender wins
    assert solve_gr1py(arena, 1, [0], [1], stay=False, objective="paper").realizable
    arena, _ = grid_arena(1, 2)  # swap
    kw = dict(stay=False, defender_moves="free")
    assert solve_gr1py(arena, 1, [0], [1], capture="swap", **kw).realizable
    assert not solve_gr1py(arena, 1, [0], [1], capture="same-cell", **kw).realizable
    spec = emit_spec(arena, 1, [0], [1], capture="swap")
    assert spec.startswith("ENV: a [0,2];\nSYS: d [0,1] k;\n")


@given(
    rows=st.integers(1, 5),
    cols=st.integers(2, 5),
    blocked=st.sets(st.integers(0, 24), max_size=6),
    picks=st.tuples(st.integers(0, 24), st.integers(0, 24), st.integers(0, 24)),
    combo=st.integers(0, len(COMBOS) - 1),
)
@settings(NO_DB, max_examples=150)
def test_attacker_closer_to_target_wins_safety_games(
    rows: int, cols: int, blocked: set[int], picks: tuple[int, int, int], combo: int
) -> None:
    # If the attacker is strictly closer (graph distance) to the target than the defender,
    # the attacker wins reach-avoid and capture: walking a shortest path, it reaches every
    # path cell c (and, for swaps, every edge) before the defender can, since
    # dist_d(t) <= dist_d(c) + dist(c, t) would otherwise give dist_d(t) <= dist_a(t).
    names = [f"P{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
    obstacles = [names[b] for b in blocked if b < len(names)]
    if len(names) - len(obstacles) < 2:
        return
    arena, _ = grid_arena(rows, cols, obstacles)
    n = arena.n
    t, a, d = (p % n for p in picks)
    kw = dict(COMBOS[combo])
    da = graph_distances(arena, kw["neighbours"], a)
    dd = graph_distances(arena, kw["neighbours"], d)
    if a == d or t not in da or da[t] >= dd.get(t, math.inf):
        return
    for objective in ("reach-avoid", "capture"):
        kw["objective"] = objective
        res = solve(arena, t, [a], [d], **kw)
        assert (a, d) not in res.winning
        assert not res.realizable


def test_oracle_scales_to_a_few_hundred_cells() -> None:
    arena, _ = grid_arena(12, 12)  # 144 cells, 20 592 non-captured pairs
    res = solve(arena, 5, [0], [143], neighbours=8, capture="swap", objective="capture")
    assert len(res.security) == 144 * 143 - 143
