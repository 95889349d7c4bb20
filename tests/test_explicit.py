"""The explicit engine against the BDD engine and the independent oracle, on random scenarios.

Both engines compute the same iterates, so on one specification (one BDD
manager) the winning BDDs are the same node, the strategies' layers and the
attacker's rings are equal, and every next-move query gets the same answer.
"""

from __future__ import annotations

import random
from itertools import product
from pathlib import Path

import numpy as np
import pytest
from oracle import solve
from scenarios import (
    CAPTURES,
    DEFENDER_MOVES,
    OBJECTIVES,
    random_bricks,
    random_grid,
    some_slow,
    strategy_answers,
)

from reachavoid import load_spec
from reachavoid.grid.check.verify import check
from reachavoid.grid.solve.explicit import solve_explicit
from reachavoid.grid.solve.explicit.bits import Move, pack, pull_columns, pull_rows, unpack
from reachavoid.grid.solve.synthesis import synthesize

N_RANDOM = 3 * 48


def _states(res):
    n = res.spec.abstraction.partition.size
    a, d = np.divmod(np.arange(n * n), n)
    if res.spec.encoding.with_flag:
        return np.tile(a, 2), np.tile(d, 2), np.repeat([False, True], n * n)
    return a, d, a == d


#: Every combination of the semantics, in turn (the arena and the starts are random).
COMBOS = list(product(OBJECTIVES, CAPTURES, DEFENDER_MOVES, (True, False), (4, 8)))


def _case(seed: int):
    rng = random.Random(1000 + seed)
    sc, arena, names = random_bricks(rng) if seed % 4 == 3 else random_grid(rng, max_side=7)
    objective, capture, moves, stay, neighbours = COMBOS[seed % len(COMBOS)]
    sc = sc.with_options(objective=objective, capture=capture, defender_moves=moves, stay=stay,
                         game_stay=stay and sc.game_stay, neighbours=neighbours)
    return sc, arena, names


@pytest.mark.parametrize("seed", some_slow(range(N_RANDOM), len(COMBOS)))  # each combination once
def test_explicit_equals_bdd_engine(seed: int) -> None:
    sc, arena, names = _case(seed)
    res = synthesize(sc)
    ex = solve_explicit(res.spec)
    assert ex.winning == res.winning
    assert (ex.realizable, ex.witness, ex.iterations) == (res.realizable, res.witness, res.iterations)
    assert ex.winning_count() == res.winning_count()
    assert np.array_equal(ex.winning_mask(), res.winning_mask())
    assert ex.strategy.layers == res.strategy.layers
    assert ex.attacker.rings == res.attacker.rings
    assert ex.attacker.targets == res.attacker.targets
    a, d, k = _states(res)
    for got, want in zip(strategy_answers(ex, a, d, k), strategy_answers(res, a, d, k)):
        assert np.array_equal(got, want)
    lose = ~res.contains(a, d, k)
    assert np.array_equal(ex.attacker.next_many(a[lose], d[lose], k[lose]),
                          res.attacker.next_many(a[lose], d[lose], k[lose]))
    report = check(ex)
    assert report.strategy_checked and report.counter_checked
    idx = {n: i for i, n in enumerate(names)}
    expected = solve(arena, idx[sc.target], [idx[x] for x in sc.attacker], [idx[x] for x in sc.defender],
                     neighbours=sc.neighbours, stay=sc.stay, game_stay=sc.game_stay, capture=sc.capture,
                     objective=sc.objective, defender_moves=sc.defender_moves)
    part = res.spec.abstraction.partition
    assert ex.winning_count() == len(expected.winning)
    assert {(names[i], names[j]) for i, j in expected.winning} == {
        (part.names[i], part.names[j]) for i, j in zip(*np.nonzero(ex.winning_mask()))}


@pytest.mark.parametrize("seed", range(20))
def test_pulls_match_dense_gathers(seed: int) -> None:
    """Shifts and gathers over packed bits against the same pulls on boolean arrays."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 200))
    x = rng.random((3, n, n)) < 0.5
    for shift in (int(rng.integers(-n, n + 1)), None):
        if shift is None:
            dest = rng.integers(-1, n, size=n)
        else:
            dest = np.arange(n) + shift
            dest[(dest < 0) | (dest >= n)] = -1
            dest[rng.random(n) < 0.2] = -1
        move = Move.of(dest)
        ok = dest >= 0
        want_cols = np.where(ok[None, None, :], x[..., np.maximum(dest, 0)], False)
        assert np.array_equal(unpack(pull_columns(pack(x), move, n), n), want_cols)
        want_rows = np.where(ok[None, :, None], x[:, np.maximum(dest, 0), :], False)
        assert np.array_equal(unpack(pull_rows(pack(x), move), n), want_rows)


SHIPPED = sorted(p for p in Path("specs").glob("*.py")
                 if not p.stem.startswith(("continuous_", "gr1_")) and p.stem not in ("pincer", "teams_2v2"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_specs_agree(path: Path) -> None:
    """Every shipped single-robot grid spec, under every objective: the same W, verdict and layers."""
    base = load_spec(path)
    for objective in OBJECTIVES:
        res = synthesize(base.with_options(objective=objective))
        ex = solve_explicit(res.spec)
        assert ex.winning == res.winning and ex.realizable == res.realizable
        assert ex.strategy.layers == res.strategy.layers


def _grid_spec(n: int, obstacle_share: float):
    from reachavoid import GridArena, Scenario
    from reachavoid.grid.model.abstraction import build_abstraction
    from reachavoid.grid.solve.spec import build_spec

    rng = random.Random(n)
    names = [f"P{i}_{j}" for i in range(1, n + 1) for j in range(1, n + 1)]
    keep = {"P1_1", f"P{n}_1", f"P2_{n}"}
    obstacles = tuple(c for c in rng.sample(names, int(obstacle_share * n * n)) if c not in keep)
    sc = Scenario(arena=GridArena(n, n, obstacles=obstacles), target=f"P2_{n}", attacker="P1_1",
                  defender=f"P{n}_1", objective="reach-avoid", defender_moves="free")
    return build_spec(build_abstraction(sc))


def test_auto_keeps_bdds_on_open_grids_and_takes_arrays_around_obstacles() -> None:
    from reachavoid.grid.solve.engine_choice import choose

    assert choose(_grid_spec(48, 0.0)).engine == "fixpoint"
    obstacles = choose(_grid_spec(32, 0.1))
    assert obstacles.engine == "explicit" and obstacles.explicit_s < obstacles.bdd_s
    tight = choose(_grid_spec(32, 0.1), memory_limit=1 << 20)
    assert tight.engine == "fixpoint" and "MB" in tight.reason


def test_explicit_engine_refuses_what_will_not_fit() -> None:
    from reachavoid.estimate.resources import ResourceLimitError

    with pytest.raises(ResourceLimitError, match="explicit engine needs about"):
        solve_explicit(_grid_spec(16, 0.1), memory_limit=1 << 10)


def test_cli_engines_write_the_same_strategy(tmp_path: Path, capsys) -> None:
    """`synth --engine explicit` and `--engine fixpoint`: same summary, same saved strategy's answers."""
    import json

    from reachavoid.cli import main
    from reachavoid.grid.control.export import load_strategy

    saved = {}
    for engine in ("explicit", "fixpoint", "auto"):
        out = tmp_path / engine
        assert main(["synth", "specs/example1.py", "--engine", engine, "--no-figures", "--out", str(out)]) == 0
        text = capsys.readouterr().out
        data = json.loads((out / "summary.json").read_text())
        assert f"engine: {data['engine']} (" in text
        assert (data["engine_choice"] is None) == (engine != "auto")
        saved[engine] = (data["winning_count"], data["realizable"], load_strategy(out / "strategy.json"))
    assert saved["explicit"][:2] == saved["fixpoint"][:2]
    ex, fx = saved["explicit"][2], saved["fixpoint"][2]
    names = ex.cells
    for a in names:
        for d in names:
            if ex.is_winning(a, d) != fx.is_winning(a, d):
                raise AssertionError((a, d))
            if ex.is_winning(a, d) and a != d:
                for an in ex.attacker_moves(a, d):
                    assert ex.next(a, d, an) == fx.next(a, d, an)


@pytest.mark.parametrize("seed", range(6))
def test_nearest_search_by_explicit_verdicts_equals_the_search_by_synthesis(seed: int) -> None:
    from reachavoid.grid.solve.explicit import verdict
    from reachavoid.grid.solve.nearest import nearest_readings

    sc = _case(7 * seed)[0] if seed else load_spec("specs/example1.py")
    slow = nearest_readings(sc)
    fast = nearest_readings(sc, verdict=verdict)
    assert fast.solved == slow.solved and fast.minimal == slow.minimal
    assert (fast.result is None) == (slow.result is None)
    if fast.result is not None:  # (two managers: compare the sets, not the BDD nodes)
        assert np.array_equal(fast.result.winning_mask(), slow.result.winning_mask())


@pytest.mark.parametrize("seed", range(8))
def test_sparse_and_dense_sets_give_one_bdd(seed: int) -> None:
    from reachavoid.grid.solve.explicit.result import bdd_of, bdd_of_states

    sc = _case(seed)[0]
    spec = synthesize(sc).spec
    n = spec.abstraction.partition.size
    planes = 2 if spec.encoding.with_flag else 1
    rng = np.random.default_rng(seed)
    mask = rng.random((planes, n, n)) < rng.choice([0.01, 0.2, 0.9])
    assert bdd_of_states(spec, mask.shape, np.flatnonzero(mask)) == bdd_of(spec, mask)


@pytest.mark.parametrize("shape", some_slow([(3, 65), (1, 70), (3, 64), (5, 1)], 1))
@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("capture", CAPTURES)
def test_word_boundaries_and_thin_grids(shape, objective: str, capture: str) -> None:
    """Rows of 64, 65 and 70 cells (a move crosses a 64-bit word, or is a whole word) and 1-wide grids."""
    from reachavoid import GridArena, Scenario

    rows, cols = shape
    names = [f"P{i}_{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
    obstacles = tuple(names[3::17])
    free = [x for x in names if x not in obstacles]
    for moves, neighbours in (("free", 8), ("game", 4)):
        sc = Scenario(arena=GridArena(rows, cols, obstacles=obstacles), target=free[-1], attacker=free[0],
                      defender=set(free[1:3]), objective=objective, capture=capture, defender_moves=moves,
                      neighbours=neighbours)
        res = synthesize(sc)
        ex = solve_explicit(res.spec)
        assert ex.winning == res.winning and ex.realizable == res.realizable
        assert ex.strategy.layers == res.strategy.layers and ex.attacker.rings == res.attacker.rings


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("capture", CAPTURES)
def test_game_guided_defender_with_no_game_move_anywhere_is_stuck(objective: str, capture: str) -> None:
    """Two cells touching at a corner, 4 neighbours, stay only outside the games (found by
    make fuzz): the game-guided defender has no move in any game, so it is stuck wherever it
    must play one (docs/SEMANTICS.md, round step 4); the explicit engine used free moves there."""
    from reachavoid import GridArena, Scenario

    sc = Scenario(arena=GridArena(2, 2, obstacles=("P12", "P21")), target="P22", attacker="P11",
                  defender="P22", neighbours=4, stay=True, game_stay=False, capture=capture,
                  objective=objective, defender_moves="game")
    res = synthesize(sc, engine="fixpoint")
    ex = solve_explicit(res.spec)
    assert ex.winning == res.winning and ex.realizable == res.realizable
    names = res.spec.abstraction.partition.names
    want = solve(_two_cells(), 1, [0], [1], neighbours=4, stay=True, game_stay=False, capture=capture,
                 objective=objective, defender_moves="game")
    got = {(names[i], names[j]) for i, j in zip(*np.nonzero(ex.winning_mask()))}
    assert got == {(("P11", "P22")[i], ("P11", "P22")[j]) for i, j in want.winning}
    report = check(ex)
    assert report.strategy_checked and report.counter_checked


def _two_cells():
    from oracle import OracleArena

    return OracleArena(centres=((1.0, -1.0), (2.0, -2.0)), facet=(frozenset(), frozenset()),
                       corner=(frozenset({1}), frozenset({0})))
