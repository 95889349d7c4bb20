"""The explicit engine on arenas of more than one block, under every option.

The explicit fixpoint works on blocks of attacker rows (``fixpoint._step``: about
``_BLOCK_WORDS`` words each, 1424 rows of a 38x38 grid), the ranks are unpacked
``fixpoint._BLOCK`` cells at a time and the rank check takes ``rankcheck._BLOCK_ENTRIES``
pairs per block. Every arena here is asserted to span several blocks, so that a
per-block array meeting a full-height one (the swap merge once did: open 38x38
grids with ``capture="swap"`` crashed) shows.

Three references: the BDD engine on the same specification (the same W node, layers,
rings, answers) where it runs in seconds (open or nearly open grids); the same engine
with one block (huge block constants), with the rank check's certificate of both
players, on grids with obstacles; and the independent oracle on small arenas cut
into blocks of 8 rows (the block constants shrunk).
"""

from __future__ import annotations

import itertools
import json
import random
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
    strategy_answers,
)

from reachavoid import GridArena, Scenario
from reachavoid.grid.check import rankcheck as rankcheck_module
from reachavoid.grid.check.rankcheck import check_ranks
from reachavoid.grid.check.verify import check
from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.grid.model.games import build_games
from reachavoid.grid.model.partition import grid_name
from reachavoid.grid.solve.explicit import fixpoint, solve_explicit
from reachavoid.grid.solve.explicit.fixpoint import solve_model
from reachavoid.grid.solve.explicit.model import build_model
from reachavoid.grid.solve.synthesis import synthesize

#: objective, capture, defender_moves, stay, neighbours
COMBOS = list(itertools.product(OBJECTIVES, CAPTURES, DEFENDER_MOVES, (True, False), (4, 8)))


def _grid(rows: int, cols: int, holes: float, seed: int, options: dict) -> Scenario:
    """A grid with a share ``holes`` of random obstacles and random starts (fixed seed)."""
    rng = random.Random(seed)
    names = [grid_name(i, j, rows, cols) for i in range(1, rows + 1) for j in range(1, cols + 1)]
    obstacles = tuple(n for n in names if rng.random() < holes)
    free = [n for n in names if n not in obstacles]
    return Scenario(arena=GridArena(rows, cols, obstacles), target=rng.choice(free),
                    attacker=set(rng.sample(free, 2)), defender=set(rng.sample(free, 2)), **options)


def _opts(objective, capture, moves, stay, neighbours, game_stay=False) -> dict:
    return dict(objective=objective, capture=capture, defender_moves=moves, stay=stay,
                game_stay=stay and game_stay, neighbours=neighbours)


def _blocks(spec) -> tuple[int, int]:
    """Blocks of the explicit fixpoint and of the rank check on this specification."""
    m = build_model(spec.abstraction, spec.games)
    n = spec.abstraction.partition.size
    return -(-m.size // fixpoint._step(m)), -(-n // max(1, rankcheck_module._BLOCK_ENTRIES // n))


def _sample(res, count: int, seed: int):
    """``count`` random states ``(a, d, k)`` of the specification (k = a == d without swap)."""
    n = res.spec.abstraction.partition.size
    rng = np.random.default_rng(seed)
    a, d = rng.integers(0, n, count), rng.integers(0, n, count)
    d[: count // 8] = a[: count // 8]  # some on the diagonal
    k = rng.random(count) < 0.5 if res.spec.encoding.with_flag else a == d
    return a, d, k


def _answers(res, a, d, k):
    """The defender's answer to every legal attacker move from the states of W; the attacker's move elsewhere."""
    inside = res.contains(a, d, k)
    return [*strategy_answers(res, a, d, k), res.attacker.next_many(a[~inside], d[~inside], k[~inside])]


def _equal_to_bdd_engine(sc: Scenario) -> None:
    res = synthesize(sc, engine="fixpoint")
    ex = solve_explicit(res.spec)
    assert _blocks(res.spec)[0] > 1, _blocks(res.spec)
    assert ex.winning == res.winning
    assert (ex.realizable, ex.witness, ex.iterations) == (res.realizable, res.witness, res.iterations)
    assert ex.winning_count() == res.winning_count()
    assert ex.strategy.layers == res.strategy.layers
    assert ex.attacker.rings == res.attacker.rings and ex.attacker.targets == res.attacker.targets
    a, d, k = _sample(res, 400, 0)
    for got, want in zip(_answers(ex, a, d, k), _answers(res, a, d, k), strict=True):
        assert np.array_equal(got, want)
    report = check(ex)
    assert report.method.startswith("rank") and report.strategy_checked and report.counter_checked


#: Open (and nearly open) grids past one block, where the BDD engine takes a few seconds:
#: every option value meets one (rows, cols, obstacle share, options).
BDD_CASES = [
    (38, 38, 0.0, _opts("reach-avoid", "swap", "free", True, 4)),
    (38, 41, 0.0, _opts("paper", "swap", "game", False, 8)),
    (41, 38, 0.0, _opts("capture", "swap", "free", False, 8)),
    (38, 41, 0.0, _opts("paper", "same-cell", "game", True, 4, game_stay=True)),
    (39, 40, 0.0, _opts("reach-avoid", "same-cell", "free", False, 8)),
    (38, 41, 0.01, _opts("paper", "same-cell", "game", True, 8)),
]


@pytest.mark.parametrize("rows, cols, holes, options", BDD_CASES, ids=lambda x: str(x) if not isinstance(x, dict)
                         else "-".join(str(v) for v in x.values()))
@pytest.mark.slow
def test_past_one_block_equals_bdd_engine(rows, cols, holes, options) -> None:
    _equal_to_bdd_engine(_grid(rows, cols, holes, 11, options))


def _rank_blocks(rows: int, cols: int, holes: float, seed: int, options: dict) -> int:
    from reachavoid.grid.model.partition import build_partition

    n = build_partition(_grid(rows, cols, holes, seed, options)).size
    return -(-n // max(1, rankcheck_module._BLOCK_ENTRIES // n))


def test_the_cases_span_several_blocks_of_the_rank_check_too() -> None:
    """(Each test asserts the fixpoint's blocks; a 38x38 grid fits one block of the rank check.)"""
    for case in BDD_CASES + SLOW_BDD_CASES:
        assert (_rank_blocks(*case[:3], 11, case[3]) > 1) == (case[:2] != (38, 38)), case
    assert sum(_rank_blocks(*case[:3], 5, case[3]) > 1 for case in ONE_BLOCK_CASES) >= 3


#: Heavier ones (the BDDs take 5-15 s): a game-guided defender under reach-avoid, a few obstacles.
#: (Reach-avoid, swap and a game-guided defender together take the BDDs 50 s on 38x41: that
#: combination meets the BDDs under paper above, and the one-block reference below.)
SLOW_BDD_CASES = [
    (38, 41, 0.0, _opts("reach-avoid", "same-cell", "game", False, 4)),
    (38, 41, 0.01, _opts("reach-avoid", "swap", "free", True, 4)),
    (41, 38, 0.0, _opts("capture", "same-cell", "free", False, 4)),
]


@pytest.mark.slow
@pytest.mark.parametrize("rows, cols, holes, options", SLOW_BDD_CASES, ids=lambda x: str(x) if not isinstance(x, dict)
                         else "-".join(str(v) for v in x.values()))
def test_past_one_block_equals_bdd_engine_slow(rows, cols, holes, options) -> None:
    _equal_to_bdd_engine(_grid(rows, cols, holes, 11, options))


def _solved(ab, games):
    """The explicit fixpoint alone (no specification, no BDD): model, outcome, and W as booleans."""
    m = build_model(ab, games)
    solved = solve_model(m)
    return m, solved, (solved.rank < 0) if ab.scenario.objective == "reach-avoid" else (solved.rank >= 0)


def _equal_to_one_block(sc: Scenario, monkeypatch) -> None:
    """Several blocks against one block (the same code, huge block constants), and the rank check
    of both players' certificates on the several blocks' sets and ranks."""
    ab = build_abstraction(sc)
    games = build_games(ab, keep_values=False) if sc.defender_moves == "game" else None
    m, many, win = _solved(ab, games)
    assert -(-m.size // fixpoint._step(m)) > 1
    with monkeypatch.context() as mp:
        mp.setattr(fixpoint, "_BLOCK_WORDS", 1 << 40)
        mp.setattr(fixpoint, "_BLOCK", 1 << 30)
        m1, one, _ = _solved(ab, games)
        assert -(-m1.size // fixpoint._step(m1)) == 1
    assert many.iterations == one.iterations
    assert np.array_equal(many.win, one.win) and np.array_equal(many.rank, one.rank)
    reach = sc.objective != "reach-avoid"
    report = check_ranks(ab, games, win, strategy_rank=many.rank if reach else None,
                         attacker_rank=None if reach else many.rank)
    assert report.strategy_checked and report.counter_checked


#: Grids with 10-20 % random obstacles, past one block (38x38 and up, not square): every
#: option value at least twice, fixed seeds.
ONE_BLOCK_CASES = [
    (38, 41, 0.1, _opts("reach-avoid", "swap", "game", True, 4)),
    (44, 41, 0.15, _opts("reach-avoid", "same-cell", "free", False, 8)),
    (38, 38, 0.1, _opts("paper", "swap", "free", True, 8)),
    (39, 43, 0.2, _opts("paper", "same-cell", "game", False, 4, game_stay=True)),
    (40, 38, 0.1, _opts("capture", "swap", "game", False, 8)),
    (40, 45, 0.15, _opts("capture", "same-cell", "free", True, 4)),
    (45, 48, 0.1, _opts("capture", "swap", "free", True, 4, game_stay=True)),
]


@pytest.mark.parametrize("rows, cols, holes, options", ONE_BLOCK_CASES, ids=lambda x: str(x) if not isinstance(x, dict)
                         else "-".join(str(v) for v in x.values()))
def test_past_one_block_equals_one_block(rows, cols, holes, options, monkeypatch) -> None:
    _equal_to_one_block(_grid(rows, cols, holes, 5, options), monkeypatch)


@pytest.mark.slow
@pytest.mark.parametrize("combo", range(len(COMBOS)))
def test_past_one_block_equals_one_block_every_combination(combo: int, monkeypatch) -> None:
    rows, cols = random.Random(combo).choice([(38, 41), (41, 38), (39, 40), (38, 38)])
    _equal_to_one_block(_grid(rows, cols, 0.12, 100 + combo, _opts(*COMBOS[combo], game_stay=combo % 3 == 0)),
                        monkeypatch)


# -- small arenas cut into many blocks, against the independent oracle


def _small_blocks(monkeypatch) -> None:
    """Blocks of 8 attacker rows in the fixpoint, of 7 cells for the ranks, of one row or two in the rank check."""
    monkeypatch.setattr(fixpoint, "_BLOCK_WORDS", 1)
    monkeypatch.setattr(fixpoint, "_BLOCK", 7)
    monkeypatch.setattr(rankcheck_module, "_BLOCK_ENTRIES", 50)


def _small_case(combo: int):
    """A random grid (or, one in five, a brick wall) of more than two blocks of 8 positions."""
    rng = random.Random(2000 + combo)
    while True:
        sc, arena, names = random_bricks(rng) if combo % 5 == 4 else random_grid(rng, max_side=9)
        a = sc.arena
        if (a.rows * a.cols if isinstance(a, GridArena) else len(a.polygons)) > (8 if combo % 5 == 4 else 16):
            break
    objective, capture, moves, stay, neighbours = COMBOS[combo]
    sc = sc.with_options(objective=objective, capture=capture, defender_moves=moves, stay=stay,
                         game_stay=stay and sc.game_stay, neighbours=neighbours)
    return sc, arena, names


def _equal_to_oracle(combo: int) -> None:
    sc, arena, names = _small_case(combo)
    res = synthesize(sc)
    ex = solve_explicit(res.spec)
    fix_blocks, rank_blocks = _blocks(res.spec)
    assert fix_blocks > 1 and rank_blocks > 1, (fix_blocks, rank_blocks)
    assert ex.winning == res.winning
    assert (ex.realizable, ex.witness, ex.iterations) == (res.realizable, res.witness, res.iterations)
    assert ex.strategy.layers == res.strategy.layers and ex.attacker.rings == res.attacker.rings
    report = check(ex)
    assert report.strategy_checked and report.counter_checked
    idx = {n: i for i, n in enumerate(names)}
    want = solve(arena, idx[sc.target], [idx[x] for x in sc.attacker], [idx[x] for x in sc.defender],
                 neighbours=sc.neighbours, stay=sc.stay, game_stay=sc.game_stay, capture=sc.capture,
                 objective=sc.objective, defender_moves=sc.defender_moves)
    part = res.spec.abstraction.partition
    assert ex.realizable == want.realizable
    assert {(names[i], names[j]) for i, j in want.winning} == {
        (part.names[i], part.names[j]) for i, j in zip(*np.nonzero(ex.winning_mask()))}


#: A third of the combinations in the fast tests (every option value among them), the rest slow.
FAST_SMALL = [c for c in range(len(COMBOS)) if c % 3 == 0]


def test_fast_small_cases_cover_every_option() -> None:
    for position, values in enumerate((OBJECTIVES, CAPTURES, DEFENDER_MOVES, (True, False), (4, 8))):
        assert {COMBOS[c][position] for c in FAST_SMALL} == set(values)


@pytest.mark.parametrize("combo", FAST_SMALL)
def test_many_small_blocks_equal_oracle(combo: int, monkeypatch) -> None:
    _small_blocks(monkeypatch)
    _equal_to_oracle(combo)


@pytest.mark.slow
@pytest.mark.parametrize("combo", [c for c in range(len(COMBOS)) if c not in FAST_SMALL])
def test_many_small_blocks_equal_oracle_rest(combo: int, monkeypatch) -> None:
    _small_blocks(monkeypatch)
    _equal_to_oracle(combo)


# -- the command line on the arena of the report


def _spec(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.py"
    path.write_text("from reachavoid import GridArena, Scenario\n\n" + text)
    return path


def _synth(spec: Path, engine: str, out: Path, capsys) -> dict:
    from reachavoid.cli import main

    code = main(["synth", str(spec), "--engine", engine, "--no-figures", "--quiet", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    summary = json.loads((out / "summary.json").read_text())
    assert f"engine: {summary['engine']} (" in captured.out and "checked independently" in captured.out
    return summary


OPEN38 = ('scenario = Scenario(arena=GridArena(38, 38), target="P19_19", attacker="P1_1", defender="P38_38", '
          'capture="swap", defender_moves="free")\n')


@pytest.mark.parametrize("engine", ["explicit", "auto"])
@pytest.mark.slow
def test_cli_open_38x38_swap(engine: str, tmp_path: Path, capsys) -> None:
    """The report's repro: an open 38x38 grid, capture="swap" (the explicit engine crashed in the swap
    merge); `auto` takes the BDDs here. Both give the verdict and W of the BDD engine."""
    from reachavoid import load_spec
    from reachavoid.grid.solve.explicit import verdict

    spec = _spec(tmp_path, "open38", OPEN38)
    summary = _synth(spec, engine, tmp_path / "out", capsys)
    assert engine == "auto" or summary["engine"] == "explicit"
    sc = load_spec(spec)
    if summary["engine"] == "explicit":  # the other engine as the reference
        res = synthesize(sc, engine="fixpoint")
        want = (res.realizable, res.winning_count())
    else:
        want = verdict(sc)
    assert (summary["realizable"], summary["winning_count"]) == want


@pytest.mark.slow
def test_cli_swap_past_one_block_game_guided_and_auto_on_obstacles(tmp_path: Path, capsys) -> None:
    """The same with the report's defaults (game-guided defender), and `--engine auto` where the
    obstacles make it take the explicit engine (38x41, 10 % obstacles)."""
    text = ('scenario = Scenario(arena=GridArena(38, 38), target="P19_19", attacker="P1_1", '
            'defender="P38_38", capture="swap")\n')
    assert _synth(_spec(tmp_path, "open38_game", text), "explicit", tmp_path / "game", capsys)["engine"] == "explicit"
    sc = _grid(38, 41, 0.1, 3, _opts("reach-avoid", "swap", "free", True, 4))
    text = (f"scenario = Scenario(arena=GridArena(38, 41, obstacles={sc.arena.obstacles!r}), "
            f"target={sc.target!r}, attacker={sorted(sc.attacker)!r}, defender={sorted(sc.defender)!r}, "
            "capture='swap', defender_moves='free')\n")
    auto = _synth(_spec(tmp_path, "holes", text), "auto", tmp_path / "holes", capsys)
    assert auto["engine"] == "explicit", "auto no longer takes the explicit engine here: pick another arena"
