"""BDD helpers against brute force: truth tables in any variable order, vectorized evaluation."""

from __future__ import annotations

import gc

import dd.cudd as cudd
import numpy as np
import pytest

from reachavoid.common.bddops import evaluate, from_table, require_cudd


@pytest.mark.parametrize("seed", range(12))
def test_from_table_and_evaluate_match_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    bdd = cudd.BDD()
    names = [f"x{i}" for i in range(11)]
    bdd.declare(*names)
    n = int(rng.integers(1, 11))
    axes = [str(v) for v in rng.permutation(names)[:n]]
    table = rng.random((2,) * n) < rng.random()
    if seed % 3 == 0:  # structured tables too (few distinct sub-functions)
        table = np.broadcast_to(rng.random((2,) + (1,) * (n - 1)) < 0.5, (2,) * n).copy()
    u = from_table(bdd, axes, table)
    m = 300 if seed % 2 else 7  # the array walk and the few-assignment path
    cols = {v: rng.random(m) < 0.5 for v in names}
    got = evaluate(bdd, u, cols)
    for i in range(m):
        want = bool(table[tuple(int(cols[v][i]) for v in axes)])
        assert got[i] == want
        assert (bdd.let({v: bool(cols[v][i]) for v in names}, u) == bdd.true) == want


def test_constants_and_errors() -> None:
    bdd = cudd.BDD()
    bdd.declare("x", "y")
    assert from_table(bdd, [], np.array(True)) == bdd.true
    assert from_table(bdd, ["x", "y"], np.zeros((2, 2), bool)) == bdd.false
    assert evaluate(bdd, bdd.true, {"x": np.zeros(3, bool)}).tolist() == [True] * 3
    with pytest.raises(ValueError, match="does not match"):
        from_table(bdd, ["x"], np.zeros((2, 2), bool))
    with pytest.raises(KeyError, match="no values"):
        evaluate(bdd, bdd.var("x") & bdd.var("y"), {"x": np.zeros(2, bool)})
    require_cudd(bdd)
    with pytest.raises(ImportError, match="CUDD"):
        from dd import autoref

        require_cudd(autoref.BDD())


@pytest.mark.parametrize("block_bits", [2, 5, 22])
def test_pairs_blockwise_matches_the_table(block_bits: int, monkeypatch) -> None:
    """The integer encoding's blockwise pair relation equals its table on random masks."""
    from reachavoid import GridArena, Scenario
    from reachavoid.grid.model.partition import build_partition
    from reachavoid.grid.solve import encoding

    monkeypatch.setattr(encoding, "PAIRS_BLOCK_BITS", block_bits)
    rng = np.random.default_rng(block_bits)
    sc = Scenario(arena=GridArena(5, 6, obstacles=("P22", "P34")), target="P11", attacker="P12", defender="P13")
    part = build_partition(sc)
    enc = encoding.IntegerEncoding(part, with_flag=False)
    n = part.size
    table = rng.random((n, n)) < 0.3
    table[rng.integers(n)] = False  # an empty row too
    u = enc.pairs(table)
    d, a = np.divmod(np.arange(n * n), n)
    cols = {**enc.columns("d", d), **enc.columns("a", a)}
    assert np.array_equal(evaluate(enc.bdd, u, cols), table.reshape(-1))
    assert u == u & enc.typed("d") & enc.typed("a")
    del u


def test_evaluate_cache_across_managers_negations_and_reordering() -> None:
    """The dumped-graph cache of evaluate: alternating managers, a node and its negation,
    a dead node's number reused, and a reordered manager all give the brute-force answer."""
    rng = np.random.default_rng(5)
    names = [f"x{i}" for i in range(8)]
    managers = []
    for _ in range(2):
        bdd = cudd.BDD()
        bdd.declare(*names)
        managers.append(bdd)
    cols = {v: rng.random(200) < 0.5 for v in names}
    for rnd in range(6):
        for bdd in managers:
            table = rng.random((2,) * 5) < 0.5
            axes = [str(v) for v in rng.permutation(names)[:5]]
            u = from_table(bdd, axes, table)
            want = np.array([bool(table[tuple(int(cols[v][i]) for v in axes)]) for i in range(200)])
            assert (evaluate(bdd, u, cols) == want).all()
            assert (evaluate(bdd, ~u, cols) == ~want).all()
            if rnd == 3:  # same functions, new variable order: the cached copy stays a valid graph
                bdd.reorder({v: k for k, v in enumerate(reversed(names))})
                assert (evaluate(bdd, u, cols) == want).all()
            del u


@pytest.mark.parametrize("seed", range(8))
def test_table_builder_many_tables_any_dtype(seed: int) -> None:
    """One builder, several tables over 6..12 variables (words, constants, nonzero integers)."""
    from reachavoid.common.bddops import TableBuilder

    rng = np.random.default_rng(100 + seed)
    bdd = cudd.BDD()
    names = [f"x{i}" for i in range(12)]
    bdd.declare(*names)
    n = int(rng.integers(6, 13))
    axes = [str(v) for v in rng.permutation(names)[:n]]
    builder = TableBuilder(bdd, axes)
    m = 200
    cols = {v: rng.random(m) < 0.5 for v in names}
    idx = tuple(np.array([cols[v] for v in axes]).astype(int))
    tables = [
        rng.random((2,) * n) < 0.5,
        np.zeros((2,) * n, dtype=bool),
        np.ones((2,) * n, dtype=bool),
        np.broadcast_to(rng.random((2,) * 3 + (1,) * (n - 3)) < 0.5, (2,) * n).copy(),  # constant words
        (rng.integers(0, 3, (2,) * n) * 4).astype(np.uint8),  # nonzero is true
    ]
    for table in tables:
        u = builder.build(builder.level_order(table))
        assert np.array_equal(evaluate(bdd, u, cols), table[idx] != 0)
        assert u == from_table(bdd, axes, table != 0)


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("block_bits", [3, 6, 22])
def test_pairs_blockwise_from_a_callable(block_bits: int, workers: int, monkeypatch) -> None:
    """Bit-packed relations from a callable, block by block, in any completion order."""
    from reachavoid import GridArena, Scenario
    from reachavoid.grid.model.partition import build_partition
    from reachavoid.grid.solve import encoding

    monkeypatch.setattr(encoding, "PAIRS_BLOCK_BITS", block_bits)
    monkeypatch.setattr(encoding, "PAIRS_WORKERS", workers)
    rng = np.random.default_rng(block_bits + 10 * workers)
    sc = Scenario(arena=GridArena(5, 7, obstacles=("P22", "P34")), target="P11", attacker="P12", defender="P13")
    enc = encoding.IntegerEncoding(build_partition(sc), with_flag=False)
    n = enc.part.size
    table = rng.integers(0, 1 << 9, (n, n)).astype(np.uint16)
    table[3] = 0
    seen: list[int] = []

    def rows(d: np.ndarray) -> np.ndarray:
        seen.extend(d.tolist())
        return table[d]

    got = enc.pairs_blockwise(rows, bits=9)
    assert sorted(seen) == list(range(n))  # every defender row asked for exactly once
    d, a = np.divmod(np.arange(n * n), n)
    cols = {**enc.columns("d", d), **enc.columns("a", a)}
    for j, u in enumerate(got):
        assert np.array_equal(evaluate(enc.bdd, u, cols), ((table >> j) & 1).astype(bool).reshape(-1))
    assert enc.pairs_blockwise(lambda d: table[d] > 300) == enc.pairs(table > 300)
    low = table & 0xFF  # nine relations, the ninth empty: values that fit a byte
    assert enc.pairs_blockwise(lambda d: low[d], bits=9) == (*got[:8], enc.bdd.false)
    assert enc.pairs_blockwise(lambda d: low[d] * 256) == enc.pairs(low > 0)  # nonzero is true


def test_pairs_blockwise_errors_reach_the_caller(monkeypatch) -> None:
    from reachavoid import GridArena, Scenario
    from reachavoid.grid.model.partition import build_partition
    from reachavoid.grid.solve import encoding

    monkeypatch.setattr(encoding, "PAIRS_BLOCK_BITS", 4)
    sc = Scenario(arena=GridArena(4, 4), target="P11", attacker="P12", defender="P13")
    enc = encoding.IntegerEncoding(build_partition(sc), with_flag=False)

    def bad(d: np.ndarray) -> np.ndarray:
        if 9 in d.tolist():
            raise RuntimeError("block failed")
        return np.zeros((d.size, 16), dtype=bool)

    with pytest.raises(RuntimeError, match="block failed"):
        enc.pairs_blockwise(bad)
    with pytest.raises(ValueError, match="shape"):
        enc.pairs_blockwise(lambda d: np.zeros((d.size, 3), dtype=bool))
    with pytest.raises(ValueError, match="shape"):
        enc.pairs(np.zeros((3, 3), dtype=bool))
    gc.collect()  # the tracebacks' frames hold BDD nodes: free them before the manager


@pytest.mark.parametrize("seed", range(6))
def test_dump_json_is_dd_s_file_byte_for_byte(seed: int, tmp_path) -> None:
    """Random BDDs, negated roots, shared nodes, constants: the same file as dd writes, and it loads."""
    from reachavoid.common.bddops import dump_json

    rng = np.random.default_rng(seed)
    bdd = cudd.BDD()
    names = [f"x{i}" for i in range(9)]
    bdd.declare(*names)
    us = [from_table(bdd, [str(v) for v in rng.permutation(names)[:7]], rng.random((2,) * 7) < 0.4) for _ in range(4)]
    roots = {"a": us[0], "b": ~us[1], "c": us[0] & us[2], "d": us[3] | ~us[0], "t": bdd.true, "f": bdd.false}
    dump_json(bdd, tmp_path / "mine.json", roots)
    bdd.dump(str(tmp_path / "dd.json"), roots, filetype="json")
    assert (tmp_path / "mine.json").read_text() == (tmp_path / "dd.json").read_text()
    del roots["t"], roots["f"]  # (dd's loader fails on constant roots, in its own files too)
    dump_json(bdd, tmp_path / "mine.json", roots)
    other = cudd.BDD()
    other.declare(*names)
    back = other.load(str(tmp_path / "mine.json"))
    assert all(back[k] == bdd.copy(u, other) for k, u in roots.items())
