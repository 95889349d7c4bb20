"""The shipped specs: each declares its expected outcome; the independent oracle and the tool agree."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from oracle import OracleArena, solve

from reachavoid.grid.check.verify import check
from reachavoid.grid.solve.synthesis import synthesize
from reachavoid.specfile import load_module, load_spec

SPECS = sorted(p for p in Path("specs").glob("*.py") if not p.stem.startswith(("continuous_", "gr1_")))  # continuous specs: tests/test_continuous_cli.py; gr1_: tests/test_gr1_specs.py


def _oracle_arena(part) -> OracleArena:
    facet = tuple(frozenset(int(x) for x in row if x >= 0) for row in part.facet)
    corner = tuple(frozenset(int(x) for x in row if x >= 0) for row in part.corner)
    return OracleArena(tuple(map(tuple, part.centres.tolist())), facet, corner)


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.stem)
def test_shipped_spec_outcome(path: Path) -> None:
    ns = load_module(path)
    sc = load_spec(path)
    if sc.defenders is not None or sc.attackers is not None:
        pytest.skip("a team spec: tests/test_teams.py checks it")
    assert isinstance(ns.get("expected_realizable"), bool), f"{path} must declare expected_realizable"
    res = synthesize(sc)
    check(res)
    part = res.spec.abstraction.partition
    idx = part.cell
    want = solve(
        _oracle_arena(part), idx(sc.target), [idx(x) for x in sc.attacker], [idx(x) for x in sc.defender],
        neighbours=sc.neighbours, stay=sc.stay, game_stay=sc.game_stay, capture=sc.capture,
        objective=sc.objective, defender_moves=sc.defender_moves,
    )
    assert want.realizable == ns["expected_realizable"]
    assert res.realizable == want.realizable
    mask = np.zeros((part.size, part.size), dtype=bool)
    for a, d in want.winning:
        mask[a, d] = True
    assert np.array_equal(res.winning_mask(), mask)
    for fig in ns.get("figures", []):  # the figures' semantics must be winning ones
        assert synthesize(sc.with_options(**fig.get("options", {}))).realizable, fig["name"]
