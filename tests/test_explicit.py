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
from scenarios import CAPTURES, DEFENDER_MOVES, OBJECTIVES, random_bricks, random_grid

from reachavoid import load_spec
from reachavoid.explicit import solve_explicit
from reachavoid.explicit.bits import Move, pack, pull_columns, pull_rows, unpack
from reachavoid.synthesis import synthesize
from reachavoid.verify import check

N_RANDOM = 3 * 48


def _states(res):
    n = res.spec.abstraction.partition.size
    a, d = np.divmod(np.arange(n * n), n)
    if res.spec.encoding.with_flag:
        return np.tile(a, 2), np.tile(d, 2), np.repeat([False, True], n * n)
    return a, d, a == d


def _strategy_answers(res, a, d, k):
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


#: Every combination of the semantics, in turn (the arena and the starts are random).
COMBOS = list(product(OBJECTIVES, CAPTURES, DEFENDER_MOVES, (True, False), (4, 8)))


def _case(seed: int):
    rng = random.Random(1000 + seed)
    sc, arena, names = random_bricks(rng) if seed % 4 == 3 else random_grid(rng, max_side=7)
    objective, capture, moves, stay, neighbours = COMBOS[seed % len(COMBOS)]
    sc = sc.with_options(objective=objective, capture=capture, defender_moves=moves, stay=stay,
                         game_stay=stay and sc.game_stay, neighbours=neighbours)
    return sc, arena, names


@pytest.mark.parametrize("seed", range(N_RANDOM))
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
    for got, want in zip(_strategy_answers(ex, a, d, k), _strategy_answers(res, a, d, k)):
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
                 if not p.stem.startswith("continuous_") and p.stem not in ("pincer", "teams_2v2"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_specs_agree(path: Path) -> None:
    """Every shipped single-robot grid spec, under every objective: the same W, verdict and layers."""
    base = load_spec(path)
    for objective in OBJECTIVES:
        res = synthesize(base.with_options(objective=objective))
        ex = solve_explicit(res.spec)
        assert ex.winning == res.winning and ex.realizable == res.realizable
        assert ex.strategy.layers == res.strategy.layers
