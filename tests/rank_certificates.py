"""Rank certificates (arrays) from a result of the BDD engine, for tests/test_rankcheck.py.

The claimed winning set is read with ``res.contains`` at every typed state
``(a, d, k)``; the defender's rank of a state of W is the index of the first
of the strategy's nested layers that holds it, the attacker's rank of a losing
state the index of its ring. Arrays are indexed ``[k, a, d]``, with ``k`` the
capture flag under swap capture (two planes) and one plane under same-cell capture.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachavoid.common.bddops import evaluate
from reachavoid.grid.solve.game import state_columns
from reachavoid.grid.solve.synthesis import SynthesisResult


@dataclass(frozen=True)
class Certificate:
    win: np.ndarray
    strategy_rank: np.ndarray | None
    attacker_rank: np.ndarray | None
    witness: dict[int, int]


def _states(res: SynthesisResult):
    n = res.spec.abstraction.partition.size
    planes = 2 if res.spec.encoding.with_flag else 1
    k, a, d = (x.ravel() for x in np.meshgrid(np.arange(planes), np.arange(n), np.arange(n), indexing="ij"))
    shape = (planes, n, n)
    cols = state_columns(res.spec, a, d, k.astype(bool) if planes == 2 else None)
    return shape, cols


def certificate(res: SynthesisResult) -> Certificate:
    """The certificate the engine's result claims (reach-avoid: attacker ranks; else strategy ranks)."""
    bdd = res.spec.encoding.bdd
    shape, cols = _states(res)
    win = evaluate(bdd, res.winning, cols).reshape(shape)
    srank = arank = None
    if res.scenario.objective != "reach-avoid":
        assert res.strategy is not None
        srank = np.zeros(shape, dtype=np.int32)
        for layer in res.strategy.layers:  # nested: the rank counts the layers a state is not in
            srank += ~evaluate(bdd, layer, cols).reshape(shape)
        srank[~win] = -7  # ranks outside W carry no claim
    else:
        assert res.attacker is not None
        arank = np.full(shape, -1, dtype=np.int32)
        for i, ring in enumerate(res.attacker.rings):
            inside = evaluate(bdd, ring, cols).reshape(shape)
            assert not (inside & (arank >= 0)).any(), "the rings overlap"
            arank[inside] = i
        assert ((arank >= 0) == ~win).all(), "the rings are not the losing set"
        arank[win] = 123  # ranks on W carry no claim
    return Certificate(win, srank, arank, dict(res.witness))
