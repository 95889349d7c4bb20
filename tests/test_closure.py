"""The symbolic check by closure: it passes on real results and fails on corrupted ones.

Each mutation below turns the result into a false claim (the oracle says so,
or the fixpoint argument in docs/SEMANTICS.md does), so the check must refute it.
"""

from __future__ import annotations

import dataclasses
import random

import numpy as np
import pytest
from oracle import solve
from scenarios import random_bricks, random_grid

from reachavoid.common.errors import VerificationError
from reachavoid.grid.check.verify import check
from reachavoid.grid.solve.synthesis import synthesize

SEEDS = range(30)


def _scenario(seed: int):
    rng = random.Random(1000 + seed)
    return random_bricks(rng) if seed % 4 == 3 else random_grid(rng)


def _state(res, a: int, d: int):
    enc = res.spec.encoding
    u = enc.cell("a", a) & enc.cell("d", d)
    if enc.with_flag:
        u &= enc.flag() if a == d else ~enc.flag()
    return u


def _mutations(res):
    """(name, corrupted result) pairs; each is a false claim."""
    spec = res.spec
    bdd = spec.encoding.bdd
    mask = res.winning_mask()
    out = []
    lose = np.argwhere(~mask)
    win = np.argwhere(mask & ~np.eye(len(mask), dtype=bool))
    if len(lose):
        a, d = lose[len(lose) // 2]
        s = _state(res, int(a), int(d))
        w2 = res.winning | s
        layers = res.strategy.layers[:-1] + (w2,)
        out.append(("a losing state claimed winning", dataclasses.replace(
            res, winning=w2, strategy=dataclasses.replace(res.strategy, layers=layers))))
    if len(win):
        a, d = win[len(win) // 2]
        s = _state(res, int(a), int(d))
        w2 = res.winning & ~s
        layers = tuple(x & ~s for x in res.strategy.layers)
        out.append(("a winning state claimed losing", dataclasses.replace(
            res, winning=w2, strategy=dataclasses.replace(res.strategy, layers=layers))))
    layers = res.strategy.layers
    for i in range(1, len(layers) - 1):
        if layers[i + 1] != layers[i]:  # dropping layer i leaves ring i + 1 without progress
            cut = layers[:i] + layers[i + 1:]
            out.append((f"layer {i} dropped", dataclasses.replace(
                res, strategy=dataclasses.replace(res.strategy, layers=cut))))
            break
    if res.scenario.objective != "reach-avoid" and (res.winning & ~spec.goal & spec.typed) != bdd.false:
        out.append(("one layer: W claimed to be the goal", dataclasses.replace(
            res, strategy=dataclasses.replace(res.strategy, layers=(res.winning,)))))
    att = res.attacker
    if att is not None and len(att.rings) > 2 and att.rings[2] != bdd.false:
        # the attacker at ring 2 claims to get by with keeping the defender out of less
        targets = att.targets[:2] + (att.targets[1] | att.rings[1],) + att.targets[3:]
        out.append(("attacker ring 2 weakened", dataclasses.replace(
            res, attacker=dataclasses.replace(att, targets=targets))))
    if att is not None and len(att.rings) > 1:
        rings = (att.rings[0] | att.rings[1],) + att.rings[2:]
        targets = (att.targets[0],) + att.targets[2:]
        out.append(("attacker rings merged", dataclasses.replace(
            res, attacker=dataclasses.replace(att, rings=rings, targets=targets))))
    return out


@pytest.mark.parametrize("seed", SEEDS)
def test_mutations_are_refuted(seed: int) -> None:
    sc, arena, names = _scenario(seed)
    res = synthesize(sc)
    rep = check(res, "symbolic")
    assert rep.strategy_checked and rep.counter_checked
    muts = _mutations(res)
    assert muts
    for what, bad in muts:
        with pytest.raises(VerificationError):
            check(bad, "symbolic")
            print(what)  # reached only if the check missed it


def test_mutations_are_false_claims() -> None:
    """The mutated winning sets differ from the oracle's (so refuting them is right)."""
    seen = 0
    for seed in list(SEEDS)[:12]:
        sc, arena, names = _scenario(seed)
        res = synthesize(sc)
        idx = {n: k for k, n in enumerate(names)}
        part = res.spec.abstraction.partition
        args = [idx[sc.target], [idx[n] for n in sc.attacker], [idx[n] for n in sc.defender]]
        keys = ("neighbours", "stay", "game_stay", "capture", "objective", "defender_moves")
        want = solve(arena, *args, **{k: getattr(sc, k) for k in keys})
        truth = np.zeros((part.size, part.size), dtype=bool)
        for a, d in want.winning:
            truth[part.cell(names[a]), part.cell(names[d])] = True
        for what, bad in _mutations(res):
            if "state" in what:
                assert not np.array_equal(bad.winning_mask(), truth), what
                seen += 1
    assert seen > 0


def test_initial_verdict_is_checked() -> None:
    """Flipping the reported verdict of one attacker start is refuted."""
    flipped_some = 0
    for seed in SEEDS:
        sc, _, _ = _scenario(seed)
        res = synthesize(sc)
        a0 = next(iter(res.witness))
        flipped = {**res.witness, a0: -1 if res.witness[a0] >= 0 else int(res.spec.abstraction.initial("defender")[0])}
        with pytest.raises(VerificationError):
            check(dataclasses.replace(res, witness=flipped), "symbolic")
        flipped_some += 1
        if flipped_some == 6:
            break
    assert flipped_some == 6


@pytest.mark.slow
def test_move_by_move_cpre_equals_the_relational_one() -> None:
    """The check's two CPre forms (game-guided defender) give the same sets on random games."""
    from reachavoid.grid.check.closure import _Ops

    compared = 0
    for seed in range(60):
        sc, _, _ = _scenario(seed)
        if sc.defender_moves != "game":
            continue
        res = synthesize(sc)
        ops = _Ops(res.spec)
        rel = _Ops(res.spec)
        rel.moves = None
        spec = res.spec
        for x in (*res.strategy.layers, spec.typed & spec.safe, spec.typed, spec.typed & ~res.winning):
            assert ops.cpre(x) == rel.cpre(x)
            compared += 1
    assert compared > 20


def test_omega_engine_results_are_certified_by_their_winning_set() -> None:
    """Without strategies, W certifies one side; a state moved across W is still refuted."""
    checked = 0
    for seed in range(8):
        sc, _, _ = _scenario(seed)
        res = synthesize(sc, engine="omega")
        rep = check(res, "symbolic")
        assert rep.strategy_checked == (sc.objective == "reach-avoid") or rep.counter_checked
        mask = res.winning_mask()
        side = np.argwhere(~mask) if sc.objective == "reach-avoid" else np.argwhere(mask & ~np.eye(len(mask), dtype=bool))
        if len(side):
            a, d = side[0]
            s = _state(res, int(a), int(d))
            bad = (res.winning & ~s) | (~res.winning & s)
            with pytest.raises(VerificationError):
                check(dataclasses.replace(res, winning=bad), "symbolic")
            checked += 1
    assert checked > 0
