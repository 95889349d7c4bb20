"""Symbolic synthesis against independent solvers on random scenarios.

The explicit oracle (tests/oracle.py) is written from docs/SEMANTICS.md and
imports nothing from reachavoid; gr1py is an enumerative GR(1) solver. Every
result is also passed through the independent strategy checker.
"""

from __future__ import annotations

import random

import numpy as np
import pytest
from gr1py_oracle import solve_gr1py
from oracle import graph_distances, solve
from scenarios import random_bricks, random_grid, some_slow

from reachavoid import GridArena, Scenario, load_spec
from reachavoid.grid.check.verify import check
from reachavoid.grid.solve.synthesis import synthesize

N_RANDOM = 300


def _problem(sc: Scenario, names) -> tuple[list, dict]:
    """The scenario in the oracles' terms: (target, A0, D0) by index, and the options."""
    idx = {n: k for k, n in enumerate(names)}
    args = [idx[sc.target], [idx[n] for n in sc.attacker], [idx[n] for n in sc.defender]]
    keys = ("neighbours", "stay", "game_stay", "capture", "objective", "defender_moves")
    return args, {k: getattr(sc, k) for k in keys}


def _oracle(sc: Scenario, arena, names):
    args, options = _problem(sc, names)
    return solve(arena, *args, **options), None


def _mask(winning: frozenset, names, part) -> np.ndarray:
    n = len(names)
    perm = [part.cell(x) for x in names]
    out = np.zeros((n, n), dtype=bool)
    for a, d in winning:
        out[perm[a], perm[d]] = True
    return out


@pytest.mark.parametrize("seed", some_slow(range(N_RANDOM), 100))
def test_random_scenario_matches_oracle(seed: int) -> None:
    rng = random.Random(seed)
    sc, arena, names = random_bricks(rng) if seed % 4 == 3 else random_grid(rng)
    res = synthesize(sc)
    part = res.spec.abstraction.partition
    expected, _ = _oracle(sc, arena, names)
    mask = _mask(expected.winning, names, part)
    got = res.winning_mask()
    assert np.array_equal(got, mask), f"{sc}: {np.argwhere(got != mask)[:5]}"
    assert res.realizable == expected.realizable
    assert res.winning_count() == int(mask.sum())
    report = check(res)  # the symbolic closure check and, on these small arenas, the explicit one
    assert report.method == "symbolic+explicit"
    assert report.strategy_checked and report.counter_checked
    assert report.states == part.size * part.size * (2 if sc.capture == "swap" else 1)
    onehot = synthesize(sc.with_options(encoding="onehot"))
    assert np.array_equal(onehot.winning_mask(), mask)
    assert onehot.realizable == res.realizable
    if seed % 3 == 0:
        generic = synthesize(sc, engine="omega")
        assert np.array_equal(generic.winning_mask(), mask)
        assert generic.realizable == res.realizable
    if seed % 5 == 0 and part.size <= 9:
        args, options = _problem(sc, names)
        g = solve_gr1py(arena, *args, **options)
        assert g.realizable == res.realizable
        assert np.array_equal(_mask(g.winning, names, part), mask)


@pytest.mark.slow
def test_random_set_covers_every_combination() -> None:
    seen = set()
    for seed in range(N_RANDOM):
        rng = random.Random(seed)
        sc, _, _ = random_bricks(rng) if seed % 4 == 3 else random_grid(rng)
        seen.add((sc.objective, sc.capture, sc.defender_moves, sc.stay, sc.neighbours))
    assert len(seen) == 3 * 2 * 2 * 2 * 2


@pytest.mark.parametrize("side", [4, 5, 7])
def test_distance_rule_free_defender(side: int) -> None:
    """Free defender, reach-avoid, stay, same-cell: a strictly closer attacker wins, a farther one loses."""
    from oracle import grid_arena

    rng = random.Random(side)
    rows, cols = side, side + 1
    target = f"P{rng.randint(1, rows)}{rng.randint(1, cols)}"
    sc = Scenario(
        arena=GridArena(rows, cols), target=target, attacker="P11", defender="P11",
        stay=True, capture="same-cell", objective="reach-avoid", defender_moves="free",
    )
    res = synthesize(sc)
    win = res.winning_mask()
    part = res.spec.abstraction.partition
    arena, names = grid_arena(rows, cols)
    dist = graph_distances(arena, 4, names.index(target))
    checked = 0
    for a, an in enumerate(names):
        for d, dn in enumerate(names):
            da, dd = dist[a], dist[d]
            i, j = part.cell(an), part.cell(dn)
            if da < dd:
                assert not win[i, j], (an, dn)
                checked += 1
            elif da > dd:
                assert win[i, j], (an, dn)
                checked += 1
    assert checked > 0


def test_example1_semantics_known_cases() -> None:
    """Known answers from the independent oracle on the paper's Example 1."""
    from oracle import grid_arena

    arena, names = grid_arena(3, 3)
    base = load_spec("specs/example1.py")
    for obj in ("paper", "reach-avoid", "capture"):
        for dm in ("game", "free"):
            for stay in (True, False):
                sc = base.with_options(objective=obj, defender_moves=dm, stay=stay)
                expected, _ = _oracle(sc, arena, names)
                res = synthesize(sc)
                assert res.realizable == expected.realizable, (obj, dm, stay)


@pytest.mark.parametrize("seed", range(0, 120, 3))
def test_cpre_forms_agree(seed: int) -> None:
    """The slot-by-slot CPre equals the relational one on every layer of random games."""
    from reachavoid.grid.solve.game import BddGame

    rng = random.Random(seed)
    sc, _, _ = random_bricks(rng) if seed % 4 == 3 else random_grid(rng)
    res = synthesize(sc)
    game = BddGame.of(res.spec)
    care = res.spec.typed & ~res.winning if res.winning != res.spec.typed else res.spec.typed
    for z in (*res.strategy.layers, res.spec.typed & res.spec.safe, res.spec.typed):
        want = game.cpre_relational(z)
        assert want == game.cpre_shifted(z)
        for u in (z, care):  # the forms restricted to a care set
            assert game.cpre_shifted(z, care=u) == u & want
            assert game.cpre(z, care=u) == u & want
        if game.game_moves is not None:
            assert game.cpre_moves(z) == want
            assert game.cpre_moves(z, care=z) == z & want


@pytest.mark.parametrize("seed", range(1, 120, 4))
def test_frontier_steps_give_the_plain_iterates(seed: int) -> None:
    """The frontier-restricted fixpoint steps return exactly Z and CPre(Z), and Y or (Base and CPre(Y))."""
    from reachavoid.grid.solve.game import BddGame

    rng = random.Random(seed)
    sc, _, _ = random_bricks(rng) if seed % 4 == 3 else random_grid(rng)
    spec = synthesize(sc).spec
    game = BddGame.of(spec)
    base = spec.typed & spec.safe
    for safety in (True, False):
        step = game.stepper(safety)
        z = base if safety else base & spec.goal
        for _ in range(60):
            want = z & game.cpre(z) if safety else z | (base & game.cpre(z))
            got = step(z)
            assert got == want
            if got == z:
                break
            z = got


def test_counter_rank_bisection_matches_first_ring() -> None:
    """CounterStrategy._rank (bisection over ring unions) equals the first ring holding each state."""
    from reachavoid.common.bddops import evaluate
    from reachavoid.grid.solve.game import state_columns

    sc = Scenario(arena=GridArena(5, 5), target="P25", attacker="P11", defender="P51",
                  objective="reach-avoid", stay=True)
    res = synthesize(sc)
    assert res.counter is not None and len(res.counter.rings) > 3
    spec = res.spec
    n = spec.abstraction.partition.size
    a, d = (x.ravel() for x in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    k = a == d
    want = np.full(len(a), -1)
    for i, r in enumerate(res.counter.rings):
        hit = evaluate(spec.encoding.bdd, r, state_columns(spec, a, d, k)) & (want < 0)
        want[hit] = i
    assert (want >= 0).any() and (want < 0).any()
    assert (res.counter._rank(a, d, k) == want).all()
    for i in range(0, len(a), 97):  # single queries (the few-assignment path)
        assert res.counter._rank(a[i:i + 1], d[i:i + 1], k[i:i + 1])[0] == want[i]
