"""Matrix games (eq. (7)): the paper's table, hand calculations, and properties of whole tables."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from oracle import grid_arena, matrix_game
from scenarios import random_bricks, shifted_rectangles

from reachavoid import Arena, GridArena, Scenario, load_spec
from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.grid.model.games import build_games, mixed_value


def _table(sc: Scenario):
    return build_games(build_abstraction(sc))


def test_paper_example1_table() -> None:
    """Section 3.1: rows Right (P32), Up (P21); columns Right (P12), Down (P21)."""
    game = _table(load_spec("specs/example1.py")).game("P31", "P11", mixed=True)
    assert game.rows == ("P32", "P21")
    assert game.cols == ("P12", "P21")
    np.testing.assert_allclose(game.matrix[0], [0.707, 1.414], atol=5e-4)
    assert game.matrix[1, 0] == pytest.approx(1.0)
    assert game.matrix[1, 1] == math.inf
    assert game.maximin == pytest.approx(1.0)
    assert game.minimax == pytest.approx(1.0)
    assert game.security_moves == ("P21",)
    assert game.saddle_point
    assert game.mixed_value == pytest.approx(1.0)


def test_hand_calculated_game_with_stay() -> None:
    """Defender P22, attacker P13 on 3x3, target P23, game_stay: computed by hand.

    Attacker moves: Left P12, Down P23 (target), stay P13. Defender moves: Right P23,
    Up P12, Left P21, Down P32, stay P22. Entry = |a'-t| / |a'-d'|, 0 on the target
    unless captured there, inf on capture.
    """
    sc = load_spec("specs/example1.py").with_options(game_stay=True)
    g = _table(sc).game("P22", "P13")
    assert g.rows == ("P23", "P12", "P21", "P32", "P22")
    assert g.cols == ("P12", "P23", "P13")
    s2 = math.sqrt(2)
    expected = [
        [s2 / s2, math.inf, 1 / 1],  # d'=P23: a'=P12 |(2,-1)-(3,-2)|=s2, |(2,-1)-(3,-2)|=s2
        [math.inf, 0.0, 1 / 1],  # d'=P12
        [s2 / s2, 0.0, 1 / math.hypot(2, 1)],  # d'=P21 (1,-2)
        [s2 / 2, 0.0, 1 / math.hypot(1, 2)],  # d'=P32 (2,-3)
        [s2 / 1, 0.0, 1 / s2],  # d'=P22 (2,-2)
    ]
    np.testing.assert_allclose(g.matrix, expected)
    assert g.maximin == pytest.approx(1.0)  # only P23 avoids a zero
    assert g.security_moves == ("P23",)
    assert g.minimax == pytest.approx(1.0)  # column P13: max(1, 1, 0.447, 0.447, 0.707)
    assert g.saddle_point


def test_mixed_value_known_game() -> None:
    """Matching pennies in eq. (7)-like numbers: [[2, 0], [0, 2]] has value 1; inf columns drop."""
    assert mixed_value(np.array([[2.0, 0.0], [0.0, 2.0]])) == pytest.approx(1.0)
    assert mixed_value(np.array([[2.0, math.inf], [0.0, 1.0]])) == pytest.approx(2.0)
    assert mixed_value(np.array([[math.inf], [0.0]])) == math.inf


def test_count_note_explains_paper_count() -> None:
    table = _table(load_spec("specs/example1.py"))
    assert table.n_games == 64  # 81 pairs - 9 captured - 9 on target + 1 counted twice
    assert "63" in table.count_note()


def _check_table(sc: Scenario, samples: int, rng: random.Random) -> None:
    table = _table(sc)
    ab = table.abstraction
    part = ab.partition
    n = part.size
    t = ab.target
    assert table.maximin is not None and table.minimax is not None
    live = ~np.isnan(table.maximin)
    assert live.sum() == table.n_games
    lo, hi = table.maximin[live], table.minimax[live]
    assert np.all(lo <= hi * (1 + 1e-6) + 1e-9)  # weak duality of pure values
    for _ in range(samples):
        d, a = rng.randrange(n), rng.randrange(n)
        if a == d or a == t:
            assert table.security[d, a] == 0
            continue
        g = table.game(part.names[d], part.names[a])
        # entries recomputed directly from the cell centres, eq. (7)
        for r, dn in enumerate(g.rows):
            for c, an in enumerate(g.cols):
                xd, xa, xt = (part.centres[part.cell(x)] for x in (dn, an, sc.target))
                if dn == an:
                    want = math.inf
                elif an == sc.target:
                    want = 0.0
                else:
                    want = math.dist(xa, xt) / math.dist(xa, xd)
                assert g.matrix[r, c] == pytest.approx(want)
        rowmin = g.matrix.min(axis=1) if g.cols else np.full(len(g.rows), math.inf)
        for name in g.security_moves:  # every security move attains the maximin
            assert rowmin[g.rows.index(name)] == pytest.approx(g.maximin)
        assert g.saddle_point == (g.maximin == g.minimax)
        assert set(g.security_moves) == {part.names[x] for x in table.security_cells(d, a)}
        assert float(table.maximin[d, a]) == pytest.approx(g.maximin, rel=1e-6)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
@given(
    rows=st.integers(2, 7),
    cols=st.integers(2, 7),
    neighbours=st.sampled_from([4, 8]),
    game_stay=st.booleans(),
    seed=st.integers(0, 10_000),
)
def test_table_properties_random_grids(rows, cols, neighbours, game_stay, seed) -> None:
    rng = random.Random(seed)
    target = f"P{rng.randint(1, rows)}{rng.randint(1, cols)}"
    sc = Scenario(
        arena=GridArena(rows, cols), target=target, attacker="P11", defender="P11",
        neighbours=neighbours, stay=True, game_stay=game_stay,
    )
    _check_table(sc, 30, rng)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
@given(seed=st.integers(0, 10_000))
def test_table_properties_random_partitions(seed) -> None:
    rng = random.Random(seed)
    sc, _, _ = random_bricks(rng)
    _check_table(sc, 30, rng)


@pytest.mark.parametrize("seed", range(6))
def test_security_moves_match_oracle(seed: int) -> None:
    """The vectorized table equals the oracle's loop-by-loop games on whole grids."""
    rng = random.Random(seed)
    rows, cols = rng.randint(2, 5), rng.randint(2, 5)
    names = [f"P{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
    obstacles = [x for x in names if rng.random() < 0.15][: len(names) - 2]
    free = [x for x in names if x not in obstacles]
    nb, gs = rng.choice([4, 8]), rng.random() < 0.5
    target = rng.choice(free)
    sc = Scenario(
        arena=GridArena(rows, cols, tuple(obstacles)), target=target, attacker=free[0],
        defender=free[0], neighbours=nb, stay=True, game_stay=gs,
    )
    table = _table(sc)
    part = table.abstraction.partition
    arena, onames = grid_arena(rows, cols, obstacles)
    t = onames.index(target)
    for d in range(arena.n):
        for a in range(arena.n):
            if a == d or a == t:
                continue
            og = matrix_game(arena, t, d, a, neighbours=nb, game_stay=gs)
            mine = {part.names[x] for x in table.security_cells(part.cell(onames[d]), part.cell(onames[a]))}
            assert mine == {onames[x] for x in og.security}, (onames[d], onames[a])


# -- the fast security masks (float32 pass, exact re-check) against the float64 table


def _same_masks(sc: Scenario, rng: random.Random) -> None:
    """Every path of the fast masks equals the float64 table bit for bit."""
    from reachavoid.grid.model import games as G

    ab = build_abstraction(sc)
    want = G.build_games(ab, keep_values=True).security  # the float64 reference (with values)
    stored = G.build_games(ab, keep_values=False, store=True)
    assert np.array_equal(stored.security, want)
    lazy = G.build_games(ab, keep_values=False, store=False)
    assert lazy.stored is None
    n = ab.partition.size
    rows = np.array(rng.sample(range(n), min(n, 7)), dtype=np.int64)
    assert np.array_equal(lazy.security_rows(rows), want[rows])
    fp = lazy._kernel
    assert fp.delta < G._MAX_DELTA  # the float32 pass runs (no silent float64 fallback here)
    every = np.arange(n)
    general = G._fast_bits(fp, every)  # the gather path, also on grids
    general[:, ab.target] = 0
    general[every, every] = 0
    assert np.array_equal(general, want)
    if fp.grid is not None:
        assert np.array_equal(G.security_rows(fp, every), want)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
@given(
    rows=st.integers(1, 9),
    cols=st.integers(2, 9),
    neighbours=st.sampled_from([4, 8]),
    game_stay=st.booleans(),
    holes=st.floats(0.0, 0.3),
    seed=st.integers(0, 10_000),
)
def test_fast_masks_equal_float64_on_grids(rows, cols, neighbours, game_stay, holes, seed) -> None:
    rng = random.Random(seed)
    names = [f"P{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
    obstacles = tuple(x for x in names[2:] if rng.random() < holes)
    free = [x for x in names if x not in obstacles]
    sc = Scenario(
        arena=GridArena(rows, cols, obstacles), target=rng.choice(free), attacker=free[0], defender=free[1],
        neighbours=neighbours, stay=True, game_stay=game_stay,
    )
    _same_masks(sc, rng)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
@given(seed=st.integers(0, 10_000), shift=st.sampled_from([0.0, 0.1, 1234.5678]), scale=st.sampled_from([1.0, 0.37]))
@example(seed=1254, shift=1234.5678, scale=0.37)  # cell R0_2, 0.0052 x 0.29, once lost its vertices
def test_fast_masks_equal_float64_on_polygon_arenas(seed, shift, scale) -> None:
    """Rows of rectangles with inexact float coordinates (T-junctions: not a grid), shifted
    far from the origin: the float32 margin comes from the data (``_f32_margin``)."""
    rng = random.Random(seed)
    polygons = shifted_rectangles(rng, shift, scale)
    names = list(polygons)
    sc = Scenario(
        arena=Arena.from_polygons(polygons), target=rng.choice(names), attacker=names[0], defender=names[1],
        neighbours=rng.choice([4, 8]), stay=True, game_stay=rng.random() < 0.5,
    )
    _same_masks(sc, rng)


def test_fast_masks_exact_ties_on_a_symmetric_grid() -> None:
    """A square grid with the target in the centre: many games tie exactly (symmetry), so the
    re-check decides them; the bits still equal the float64 table's."""
    from reachavoid.grid.model import games as G

    sc = Scenario(arena=GridArena(9, 9), target="P55", attacker="P11", defender="P99", neighbours=8, game_stay=True)
    ab = build_abstraction(sc)
    want = G.build_games(ab, keep_values=True).security
    many = want & (want - 1)
    assert (many != 0).sum() > 100  # pairs with several security moves exist
    assert np.array_equal(G.build_games(ab, keep_values=False, store=True).security, want)


def test_float32_margin_grows_with_inexact_coordinates() -> None:
    from reachavoid.grid.model.games import _f32_margin

    exact = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    assert _f32_margin(exact, exact.astype(np.float32)) < 1e-5
    far = exact * 1e-3 + 1e4  # 1 mm apart, 10 km from the origin: float32 cannot tell them apart well
    assert _f32_margin(far, far.astype(np.float32)) > 1e-2  # -> the float64 path


def test_security_rows_float64_path_when_float32_cannot_decide() -> None:
    """With the margin at 1 the float32 pass is skipped: rows come from the float64 blocks."""
    from dataclasses import replace

    from reachavoid.grid.model import games as G

    sc = Scenario(arena=GridArena(4, 5), target="P23", attacker="P11", defender="P45", neighbours=8)
    ab = build_abstraction(sc)
    want = G.build_games(ab, keep_values=True).security
    fp = replace(G._fast(ab), delta=1.0)
    assert np.array_equal(G.security_rows(fp, np.arange(ab.partition.size)), want)


def test_games_table_too_large_is_refused_before_computing(tmp_path, capsys) -> None:
    """`reachavoid games --table` over CSV_LIMIT games: one line, exit 2, no table computed or written."""
    from reachavoid.cli import main

    spec = tmp_path / "big.py"
    spec.write_text(
        "from reachavoid import GridArena, Scenario\n"
        "scenario = Scenario(arena=GridArena(40, 40), target='P1_1', attacker='P2_2', defender='P3_3')\n"
    )
    out = tmp_path / "t.csv"
    assert main(["games", str(spec), "--table", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--table" in err[0] and "2000000" in err[0]
    assert not out.exists()


@pytest.mark.parametrize("objective", ["reach-avoid", "paper", "capture"])
def test_no_cell_with_a_move_has_no_security_moves(objective: str) -> None:
    """Two cells touching at a corner only, 4 neighbours, no stay: no game has a row (found by a crash)."""
    from oracle import grid_arena, solve

    from reachavoid import GridArena, Scenario
    from reachavoid.grid.solve.synthesis import synthesize

    sc = Scenario(arena=GridArena(2, 2, obstacles=("P12", "P21")), target="P22", attacker="P11",
                  defender=("P11", "P22"), neighbours=4, stay=False, defender_moves="game", objective=objective)
    for keep in (True, False):
        games = build_games(build_abstraction(sc), keep_values=keep)
        assert not games.security.any()
    res = synthesize(sc)
    arena, names = grid_arena(2, 2, ["P12", "P21"])
    idx = {n: i for i, n in enumerate(names)}
    want = solve(arena, idx["P22"], [idx["P11"]], [idx["P11"], idx["P22"]], neighbours=4, stay=False,
                 capture="same-cell", objective=objective, defender_moves="game")
    assert res.realizable == want.realizable and res.winning_count() == len(want.winning)
