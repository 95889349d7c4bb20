"""The open grid's security moves (reachavoid.grid.model.opengrid): the cone rule, the band, the BDDs by blocks.

The reference is the float64 table of reachavoid.grid.model.games (``_block``, the table
with values), which computes every game in full; the fast path must give the
same bits on every pair, and the same BDDs as the dense rows.
"""

from __future__ import annotations

import random
from functools import partial

import numpy as np
import pytest

from reachavoid import GridArena, Scenario
from reachavoid.grid.model import games as G
from reachavoid.grid.model import opengrid
from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.grid.solve.encoding import make_encoding
from reachavoid.grid.solve.opengrid_bdd import direction_bdds, security_bdds


def _scenario(h: int, w: int, target: tuple[int, int], game_stay: bool, obstacles: tuple = ()) -> Scenario:
    cells = [(i, j) for i in range(1, h + 1) for j in range(1, w + 1) if f"P{i}_{j}" not in obstacles]
    others = [c for c in cells if c != target]
    a, d = others[0], others[-1]
    return Scenario(arena=GridArena(h, w, obstacles=obstacles), target=f"P{target[0]}_{target[1]}",
                    attacker=f"P{a[0]}_{a[1]}", defender=f"P{d[0]}_{d[1]}", objective="reach-avoid",
                    defender_moves="game", stay=True, game_stay=game_stay, capture="same-cell", neighbours=4,
                    encoding="integer")


def _random_open(rng: random.Random, most: int) -> Scenario:
    h, w = rng.randint(1, most), rng.randint(2, most)
    return _scenario(h, w, (rng.randint(1, h), rng.randint(1, w)), rng.random() < 0.5)


def _reference(ab) -> np.ndarray:
    return G.build_games(ab, keep_values=True).security  # every game in float64, with its values


@pytest.mark.parametrize("seed", range(4))
def test_fast_path_equals_the_float64_table_on_random_open_grids(seed: int) -> None:
    rng = random.Random(seed)
    for _ in range(12):
        ab = build_abstraction(_random_open(rng, 13))
        fp = G._fast(ab)
        assert fp.open is not None  # the fast path applies on every open 4-neighbour grid
        every = np.arange(ab.partition.size)
        assert np.array_equal(G.security_rows(fp, every), _reference(ab))
        assert fp.open.band.vals.size == opengrid.band_bytes(fp.open.h, fp.open.w)  # what memmodel counts


def test_fast_path_equals_the_float32_pass_on_a_larger_grid() -> None:
    """30x37 (band, cones, walls and the target's neighbours), against the float32 grid pass."""
    ab = build_abstraction(_scenario(30, 37, (7, 30), False))
    fp = G._fast(ab)
    every = np.arange(ab.partition.size)
    general = G._grid_bits(fp.grid, every)  # the general path's grid kernel
    general[:, ab.target] = 0
    general[every, every] = 0
    assert np.array_equal(G.security_rows(fp, every), general)


def test_obstacles_take_the_general_path_with_the_same_answers() -> None:
    rng = random.Random(7)
    for _ in range(6):
        h, w = rng.randint(4, 11), rng.randint(4, 11)
        names = [f"P{i}_{j}" for i in range(1, h + 1) for j in range(1, w + 1)]
        target = (rng.randint(1, h), rng.randint(1, w))
        holes = tuple(c for c in rng.sample(names, len(names) // 8) if c != f"P{target[0]}_{target[1]}")
        ab = build_abstraction(_scenario(h, w, target, rng.random() < 0.5, holes))
        fp = G._fast(ab)
        assert fp.open is None
        assert np.array_equal(G.security_rows(fp, np.arange(ab.partition.size)), _reference(ab))


def test_near_ties_go_to_the_reference_formulas(monkeypatch) -> None:
    """With a margin of 0.5 most band pairs are 'ambiguous' and recomputed in float64: same bits."""
    monkeypatch.setattr(opengrid, "_BELOW", 0.5)  # the rule's and the band's margin (one module)
    recomputed = []
    exact = opengrid.OpenGrid.exact_masks

    def counted(self, d, a):
        recomputed.append(len(d))
        return exact(self, d, a)

    monkeypatch.setattr(opengrid.OpenGrid, "exact_masks", counted)
    for h, w, t, stay in ((9, 12, (2, 12), False), (7, 7, (4, 4), True)):
        ab = build_abstraction(_scenario(h, w, t, stay))
        fp = G._fast(ab)
        assert np.array_equal(G.security_rows(fp, np.arange(ab.partition.size)), _reference(ab))
    assert sum(recomputed) > 500


def test_cone_rule_is_the_reference_where_it_applies() -> None:
    """Every pair the rule decides, away from the target, has exactly the rule's one move."""
    ab = build_abstraction(_scenario(17, 13, (3, 11), True))
    og = G._fast(ab).open
    ref = _reference(ab)
    rc = og.rc
    dr = rc[:, 0][:, None] - rc[:, 0][None, :]
    dc = rc[:, 1][:, None] - rc[:, 1][None, :]
    rule = opengrid.cone(dr, dc)
    near = np.abs(rc[:, 0] - og.t[0]) + np.abs(rc[:, 1] - og.t[1]) <= 1
    d, a = np.nonzero((rule != 0) & ~near[None, :])
    assert d.size > 1000
    want = og.slot_bit[d, np.log2(rule[d, a]).astype(int)]
    assert np.array_equal(ref[d, a], want)


@pytest.mark.parametrize("seed", range(3))
def test_bdds_by_blocks_equal_the_dense_ones(seed: int) -> None:
    rng = random.Random(100 + seed)
    for _ in range(6):
        ab = build_abstraction(_random_open(rng, 21))
        table = G.build_games(ab, keep_values=False, store=False)
        og = table.open_grid()
        enc = make_encoding("integer", ab.partition, False)
        slots = ab.game_moves.shape[1]
        dense = enc.pairs_blockwise(partial(_reference_rows, ab), bits=slots)
        blocks = security_bdds(og, enc, slots)
        if blocks is None:  # fewer than LEAF_VARS levels
            assert direction_bdds(og, enc) is None and 2 * enc.width < 8
            continue
        assert all(x == y for x, y in zip(dense, blocks))


def _reference_rows(ab, d: np.ndarray) -> np.ndarray:
    out = G._block(ab.partition.centres, ab.game_moves, ab.target, d, with_minimax=False)[2]
    out[:, ab.target] = 0
    out[np.arange(d.size), d] = 0
    return out


def test_auto_for_a_game_guided_defender_weighs_the_defender_relation() -> None:
    """Measured: swap capture at 38x38 game-guided, explicit 23 s against BDDs 127 s; same-cell
    64x64, BDDs about 2x faster. The choice follows the size of SysTrans, not of EnvTrans."""
    from reachavoid.grid.solve.engine_choice import choose
    from reachavoid.grid.solve.spec import build_spec

    def spec(n: int, capture: str):
        sc = _scenario(n, n, (2, n), False).with_options(capture=capture)
        ab = build_abstraction(sc)
        return build_spec(ab, G.build_games(ab))

    swap = choose(spec(38, "swap"))
    assert swap.engine == "explicit" and "defender relation" in swap.reason
    assert choose(spec(64, "same-cell")).engine == "fixpoint"
