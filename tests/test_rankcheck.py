"""The explicit rank check: it passes on true certificates and refutes corrupted ones.

True certificates come from the BDD engine (tests/rank_certificates.py) and
are confirmed against the independent oracle (tests/oracle.py). Every
corruption below is a false claim, by the argument given with it, so the check
must refute each one. The scenarios cover every objective, both capture rules,
free and game-guided defenders, with and without stay, 4 and 8 neighbours, on
grids with obstacles and on non-grid (brick) arenas.
"""

from __future__ import annotations

import dataclasses
import itertools
import random

import numpy as np
import pytest
from oracle import solve
from rank_certificates import Certificate, certificate
from scenarios import random_bricks, random_grid

from reachavoid.common.errors import VerificationError
from reachavoid.grid.check import rankcheck
from reachavoid.grid.check.rankcheck import check_ranks
from reachavoid.grid.check.verify import check_symbolic
from reachavoid.grid.solve.synthesis import synthesize

COMBOS = list(itertools.product(
    ("reach-avoid", "paper", "capture"), ("same-cell", "swap"), ("free", "game"), (False, True), (4, 8)
))


def _scenario(i: int, bricks: bool):
    objective, capture, moves, stay, nb = COMBOS[i % len(COMBOS)]
    rng = random.Random(7919 * i + bricks)
    sc, arena, names = random_bricks(rng) if bricks else random_grid(rng, max_side=5)
    opts = dict(objective=objective, capture=capture, defender_moves=moves, stay=stay,
                game_stay=stay and i % 3 == 0, neighbours=nb)
    return dataclasses.replace(sc, **opts), arena, names


def _run(res, cert: Certificate, **changes):
    args = dict(win=cert.win, strategy_rank=cert.strategy_rank, attacker_rank=cert.attacker_rank,
                witness=cert.witness)
    args.update(changes)
    return check_ranks(res.spec.abstraction, res.spec.games, **args)


def _truth(sc, arena, names, res) -> np.ndarray:
    """The oracle's winning pairs (a, d) with k = (a == d), in the partition's cell order."""
    idx = {n: k for k, n in enumerate(names)}
    keys = ("neighbours", "stay", "game_stay", "capture", "objective", "defender_moves")
    want = solve(arena, idx[sc.target], [idx[n] for n in sc.attacker], [idx[n] for n in sc.defender],
                 **{k: getattr(sc, k) for k in keys})
    part = res.spec.abstraction.partition
    out = np.zeros((part.size, part.size), dtype=bool)
    for a, d in want.winning:
        out[part.cell(names[a]), part.cell(names[d])] = True
    return out


def _initial_view(cert: Certificate) -> np.ndarray:
    """W at the states (a, d, a == d): the pairs the oracle classifies."""
    n = cert.win.shape[1]
    eye = np.eye(n, dtype=bool)
    return np.where(eye, cert.win[-1], cert.win[0])


CASES = [(i, False) for i in range(len(COMBOS))] + [(i, True) for i in range(0, len(COMBOS), 3)]


@pytest.mark.parametrize("i, bricks", CASES)
def test_true_certificate_passes(i: int, bricks: bool, monkeypatch) -> None:
    if i % 2:
        monkeypatch.setattr(rankcheck, "_COLUMNS", 3)  # game-guided rows in several column tiles
    sc, arena, names = _scenario(i, bricks)
    res = synthesize(sc)
    cert = certificate(res)
    assert np.array_equal(_initial_view(cert), _truth(sc, arena, names, res))
    rep = _run(res, cert)
    assert rep.strategy_checked and rep.counter_checked
    sym = check_symbolic(res)  # the symbolic check counts the same states and attacker moves
    assert (rep.states, rep.transitions) == (sym.states, sym.transitions)
    for muts in _mutations(res, cert, random.Random(i)):
        what, changes = muts
        try:
            _run(res, cert, **changes)
        except VerificationError as err:
            assert "rank check" in str(err)
            continue
        pytest.fail(f"{sc.name} {COMBOS[i % len(COMBOS)]}: not refuted: {what}")


def _pick(rng: random.Random, mask: np.ndarray, count: int = 3) -> list[tuple[int, int, int]]:
    cells = [tuple(int(x) for x in c) for c in np.argwhere(mask)]
    return rng.sample(cells, min(count, len(cells)))


def _mutations(res, cert: Certificate, rng: random.Random) -> list[tuple[str, dict]]:
    """(what, changed arguments): each a false claim (W is exact, so any flip of it is false)."""
    out: list[tuple[str, dict]] = []
    win, srank, arank = cert.win, cert.strategy_rank, cert.attacker_rank
    top = 0 if srank is None else int(srank[win].max(initial=0))
    for s in _pick(rng, ~win):  # a losing state claimed winning, with a rank that might do
        w = win.copy()
        w[s] = True
        ch: dict = {"win": w}
        if srank is not None:
            r = srank.copy()
            r[s] = rng.choice((1, top + 1))
            ch["strategy_rank"] = r
        out.append((f"losing {s} claimed winning", ch))
    for s in _pick(rng, win):  # a winning state claimed losing
        w = win.copy()
        w[s] = False
        ch = {"win": w}
        if arank is not None:
            r = arank.copy()
            r[s] = rng.randint(0, int(arank[~win].max(initial=0)) + 1)
            ch["attacker_rank"] = r
        out.append((f"winning {s} claimed losing", ch))
    if srank is not None:
        out += _rank_mutations("strategy_rank", srank, win, rng)
    if arank is not None:
        out += _rank_mutations("attacker_rank", arank, ~win, rng)
    out += _witness_mutations(res, cert)
    return out


def _rank_mutations(name: str, rank: np.ndarray, inside: np.ndarray, rng: random.Random) -> list:
    """Lowered ranks, a raised ring, a negative rank.

    The engine's ranks are tight: a state of rank r > 0 has its best value
    exactly r - 1 (it is in the predecessor of ring r - 1 and not of r - 2), so
    rank r - 1 fails there. Raising all of ring r above the top leaves a state of
    ring r + 1 whose best reply (or attacker move) was of rank r without one below
    r + 1. (Not the attacker's ring 0: unsafe states are never a legal landing, so
    their rank is never read; any rank there is a true claim.)
    """
    out = []
    for s in _pick(rng, inside & (rank > 0)):
        r = rank.copy()
        r[s] -= 1
        out.append((f"{name} lowered at {s}", {name: r}))
    levels = sorted(set(rank[inside].tolist()))
    for lv in levels[:-1][-2:]:
        if lv + 1 in levels and not (lv == 0 and name == "attacker_rank"):
            r = rank.copy()
            r[inside & (rank == lv)] = levels[-1] + 1
            out.append((f"{name} ring {lv} raised above the top", {name: r}))
    for s in _pick(rng, inside, 1):
        r = rank.copy()
        r[s] = -1
        out.append((f"{name} negative at {s}", {name: r}))
    return out


def _witness_mutations(res, cert: Certificate) -> list:
    """Verdicts that disagree with W (the certificate's own W is exact)."""
    ab = res.spec.abstraction
    starts_d = ab.initial("defender")
    view = _initial_view(cert)
    out = []
    for a0, d0 in cert.witness.items():
        if d0 >= 0:
            out.append((f"start {a0} reported lost", {a0: -1}))
            others = [d for d in range(ab.partition.size) if d not in starts_d]
            if others:
                out.append((f"witness of {a0} not a defender start", {a0: others[0]}))
        for d in starts_d:
            safe = not (ab.target == a0 != d and res.scenario.objective != "paper")
            if not (view[a0, d] and safe):
                out.append((f"witness {d} of {a0} not winning", {a0: d}))
    muts = [(w, {"witness": {**cert.witness, **ch}}) for w, ch in out]
    first = next(iter(cert.witness))
    muts.append(("a start missing from the verdicts", {"witness": {k: v for k, v in cert.witness.items() if k != first}}))
    return muts


@pytest.mark.parametrize("i", range(0, len(COMBOS), 2))
def test_blockwise_values_follow_the_round(i: int, monkeypatch) -> None:
    """The vectorized min-max over blocks (and column tiles) equals the round state by state, on random values."""
    from reachavoid.grid.model.abstraction import build_abstraction
    from reachavoid.grid.model.games import build_games

    sc, _, _ = _scenario(i, bricks=i % 4 == 2)
    ab = build_abstraction(sc)
    games = build_games(ab) if sc.defender_moves == "game" else None
    rd = rankcheck._Round(ab, games)
    gen = np.random.default_rng(i)
    monkeypatch.setattr(rankcheck, "_COLUMNS", int(gen.integers(2, 6)))  # several tiles, the last one partial
    shape = (rd.planes, rd.n, rd.n)
    win = gen.random(shape) < 0.6
    rank = gen.integers(0, 6, shape).astype(np.int16)
    k, a, d = (x.ravel() for x in np.indices(shape))
    for sign, dtype in itertools.product((1, -1), (np.int16, np.int32)):
        q = rankcheck._Values(win, rank, sign, dtype)
        want = rankcheck._exact(rd, q, a, d, k.astype(bool)).max(axis=1).reshape(shape)
        step = int(gen.integers(1, 4))
        got = np.concatenate([v.copy() for _, _, v in rankcheck._values(rd, q, step)], axis=1)
        assert np.array_equal(got, want)


@pytest.mark.parametrize("i", range(1, len(COMBOS), 4))
def test_random_certificates_pass_only_when_true(i: int) -> None:
    """Certificates perturbed at random: whenever the check passes, W is the oracle's winning set."""
    sc, arena, names = _scenario(i, bricks=False)
    res = synthesize(sc)
    cert = certificate(res)
    truth = _truth(sc, arena, names, res)
    gen = np.random.default_rng(i)
    refuted = 0
    for trial in range(40):
        win = cert.win.copy()
        flips = gen.random(win.shape) < (0.02 if trial % 2 else 0.0)
        win ^= flips
        changes: dict = {"win": win}
        for name in ("strategy_rank", "attacker_rank"):
            r = getattr(cert, name)
            if r is not None:
                noise = gen.integers(-1, 2, r.shape) * (gen.random(r.shape) < 0.05)
                changes[name] = (r + noise).astype(np.int32)
        try:
            _run(res, cert, **changes)
        except VerificationError:
            refuted += 1
            continue
        assert np.array_equal(_initial_view(Certificate(win, None, None, {})), truth), f"trial {trial}"
    assert refuted > 0


def _one(i: int):
    sc, arena, names = _scenario(i, bricks=False)
    res = synthesize(sc)
    return sc, res, certificate(res)


def test_refutation_names_the_claim_and_the_cells() -> None:
    sc, res, cert = _one(COMBOS.index(("paper", "same-cell", "free", True, 4)))
    names = res.spec.abstraction.partition.names
    r = cert.strategy_rank.copy()
    s = tuple(int(x) for x in np.argwhere(cert.win & (r > 0))[0])
    r[s] -= 1
    with pytest.raises(VerificationError) as err:
        _run(res, cert, strategy_rank=r)
    msg = str(err.value)
    assert msg.startswith(f"{sc.name}: rank check: strategy refuted at attacker {names[s[1]]}, defender {names[s[2]]}")
    assert f"rank {r[s]}" in msg


def test_wide_and_large_ranks() -> None:
    """Ranks shifted past int16 (all but the goal's 0) are still a certificate, in int64 too; a lowered one is not."""
    for i, combo in enumerate(COMBOS):  # the first reachability scenario with a ring beyond rank 1
        if combo[0] != "reach-avoid":
            _, res, cert = _one(i)
            if (cert.win & (cert.strategy_rank > 1)).any():
                break
    r = cert.strategy_rank.astype(np.int64)
    r[cert.win & (r > 0)] += 40_000
    _run(res, cert, strategy_rank=r)
    _run(res, cert, strategy_rank=r.astype(np.int32))
    s = tuple(np.argwhere(cert.win & (r > 40_001))[0])  # its best reply has rank r - 1 exactly
    r[s] -= 1
    with pytest.raises(VerificationError):
        _run(res, cert, strategy_rank=r)


def test_sides_left_unchecked_are_reported() -> None:
    _, res, cert = _one(COMBOS.index(("paper", "swap", "free", False, 4)))
    rep = _run(res, cert, strategy_rank=None)
    assert not rep.strategy_checked and rep.counter_checked
    _, res, cert = _one(COMBOS.index(("reach-avoid", "swap", "free", False, 4)))
    rep = _run(res, cert, attacker_rank=None)
    assert rep.strategy_checked and not rep.counter_checked
    rep = _run(res, cert, strategy_rank=np.zeros_like(cert.attacker_rank), attacker_rank=None)
    assert rep.strategy_checked and not rep.counter_checked


def test_bad_arguments_are_value_errors() -> None:
    _, res, cert = _one(COMBOS.index(("reach-avoid", "same-cell", "game", True, 4)))
    ab = res.spec.abstraction
    with pytest.raises(ValueError, match="game table"):
        check_ranks(ab, None, cert.win)
    with pytest.raises(ValueError, match="bool array of shape"):
        _run(res, cert, win=cert.win[None])
    with pytest.raises(ValueError, match="integer array"):
        _run(res, cert, attacker_rank=cert.attacker_rank.astype(float))
    with pytest.raises(ValueError, match="strategy_rank must be None"):
        _run(res, cert, strategy_rank=np.ones_like(cert.attacker_rank))
    _, res, cert = _one(COMBOS.index(("paper", "same-cell", "free", True, 4)))
    with pytest.raises(ValueError, match="attacker_rank must be None"):
        _run(res, cert, attacker_rank=np.ones_like(cert.strategy_rank))


def _distance_certificate(ab) -> tuple[np.ndarray, np.ndarray]:
    """W and attacker ranks from the theorem "No pincers under reach-avoid with stay" (docs/SEMANTICS.md).

    With stay and a free defender, the defender wins iff dist(d, t) <= dist(a, t)
    (or captured); a losing attacker walks a shortest path, so its rank is dist(a, t).
    """
    n = ab.partition.size
    dist = np.full(n, np.inf)
    dist[ab.target] = 0
    frontier = [ab.target]
    while frontier:  # breadth-first search on the (symmetric) move graph
        nxt = [int(c) for a in frontier for c in ab.moves[a] if c >= 0 and dist[c] == np.inf]
        for c in nxt:
            dist[c] = dist[frontier[0]] + 1
        frontier = sorted(set(nxt))
    win = (dist[None, :] <= dist[:, None]) | np.eye(n, dtype=bool)
    rank = np.repeat(np.where(np.isfinite(dist), dist, 0).astype(np.int32)[:, None], n, axis=1)
    return win, rank


@pytest.mark.parametrize("capture, neighbours", list(itertools.product(("same-cell", "swap"), (4, 8))))
def test_distance_certificates_from_the_theorem(capture: str, neighbours: int) -> None:
    """An independent source of certificates, on a 12x12 grid with obstacles: it passes, corrupted it fails."""
    from reachavoid import GridArena, Scenario
    from reachavoid.grid.model.abstraction import build_abstraction

    rng = random.Random(neighbours)
    cells = [f"P{i}_{j}" for i in range(1, 13) for j in range(1, 13)]
    blocked = tuple(rng.sample(cells[2:], 20))
    sc = Scenario(arena=GridArena(12, 12, obstacles=blocked), target="P1_1", attacker="P12_12",
                  defender="P1_2", objective="reach-avoid", defender_moves="free", stay=True,
                  capture=capture, neighbours=neighbours)
    ab = build_abstraction(sc)
    win, rank = _distance_certificate(ab)
    planes = 2 if capture == "swap" else 1
    w = np.repeat(win[None], planes, axis=0)
    if planes == 2:
        w[1] = True  # captured states are winning
        w[0, ab.target, ab.target] = False  # on the target with the flag clear: unsafe (rank 0)
    r = np.repeat(rank[None], planes, axis=0)
    rep = check_ranks(ab, None, w, None, r, None)
    assert rep.states == planes * ab.partition.size ** 2
    gen = np.random.default_rng(neighbours)
    for _ in range(6):
        bad_w, bad_r = w.copy(), r.copy()
        s = tuple(gen.integers(0, ab.partition.size, 2))
        if gen.random() < 0.5:
            bad_w[(0, *s)] = ~bad_w[(0, *s)]
        else:
            lose = np.argwhere(~w & (r > 0))
            bad_r[tuple(lose[gen.integers(len(lose))])] -= 1
        if np.array_equal(bad_w, w) and np.array_equal(bad_r, r):
            continue
        with pytest.raises(VerificationError):
            check_ranks(ab, None, bad_w, None, bad_r, None)


def test_values_off_the_claimed_set_are_ignored() -> None:
    """Extreme ranks where they carry no claim neither break the check nor widen its arithmetic."""
    for combo in (("paper", "swap", "game", True, 4), ("reach-avoid", "swap", "free", True, 8)):
        _, res, cert = _one(COMBOS.index(combo))
        name = "strategy_rank" if cert.strategy_rank is not None else "attacker_rank"
        r = getattr(cert, name).copy()
        inside = cert.win if name == "strategy_rank" else ~cert.win
        r[~inside] = np.where(np.indices(r.shape)[2][~inside] % 2 == 0, np.iinfo(np.int32).max, np.iinfo(np.int32).min)
        _run(res, cert, **{name: r})
        assert rankcheck._Values(cert.win, r, 1 if name == "strategy_rank" else -1).dtype == np.int16


@pytest.mark.parametrize("objective, capture, moves", list(itertools.product(
    ("reach-avoid", "paper", "capture"), ("same-cell", "swap"), ("free", "game"))))
def test_stuck_players(objective: str, capture: str, moves: str) -> None:
    """An isolated cell without stay: there the attacker has no move (it loses) and the defender none (it loses)."""
    from reachavoid import GridArena, Scenario

    sc = Scenario(arena=GridArena(3, 4, obstacles=("P12", "P21", "P22")), target="P34",
                  attacker={"P11", "P23"}, defender={"P11", "P33"}, objective=objective, capture=capture,
                  defender_moves=moves, stay=False, neighbours=8)
    res = synthesize(sc)
    cert = certificate(res)
    part = res.spec.abstraction.partition
    iso, other = part.cell("P11", "cell"), part.cell("P24", "cell")
    assert cert.win[0, iso, other] and not cert.win[0, other, iso]  # the oracle agrees (below)
    assert np.array_equal(_initial_view(cert), _truth(sc, *_oracle_grid(sc), res))
    _run(res, cert)
    for s in ((0, iso, other), (0, other, iso)):
        w = cert.win.copy()
        w[s] = ~w[s]
        ranks = {}
        for name in ("strategy_rank", "attacker_rank"):  # a rank that would do, were the flip true
            r = getattr(cert, name)
            if r is not None:
                r = r.copy()
                r[s] = int(r.max()) + 1
                ranks[name] = r
        with pytest.raises(VerificationError, match="refuted"):
            _run(res, cert, win=w, **ranks)


def _oracle_grid(sc):
    from oracle import grid_arena

    arena, names = grid_arena(3, 4, list(sc.arena.obstacles))
    return arena, names
