"""Guaranteed times of the grid game (reachavoid/grid/solve/values.py) against the oracle's own round counts.

The oracle (tests/oracle.py, written from docs/SEMANTICS.md alone) builds the game graph;
here its naive fixpoints are iterated one round at a time, and the round at which a state
joins the defender's attractor (reachability) or leaves the safe set (reach-avoid, the
attacker's time) is the exact value the tool must report.
"""

from __future__ import annotations

import json
import math
import random

import numpy as np
import oracle
import pytest
from scenarios import random_grid, some_slow

from reachavoid.grid.solve.synthesis import synthesize
from reachavoid.grid.solve.values import grid_values


def _cpre(graph, x: set, s) -> bool:
    kind = graph.kind[s]
    if kind == oracle._ATTACKER_STUCK:
        return True
    if kind == oracle._MOVE:
        return all(any(t == oracle.CAPTURED or t in x for t in succ) for succ in graph.branches[s])
    if kind == oracle._ABSORBING_ON_TARGET:
        return s in x
    return False


def _round_counts(graph, objective: str) -> dict:
    """state -> the round at which the winner's claim is settled (reach-avoid: the attacker's
    arrival; otherwise the defender's capture); states the other side wins are absent."""
    safe = {s for s in graph.states if s not in graph.on_target}
    if objective == "reach-avoid":
        times = {s: 0 for s in graph.states if s not in safe}
        z, j = set(safe), 0
        while True:
            j += 1
            new = {s for s in z if _cpre(graph, z, s)}
            times.update({s: j for s in z - new})
            if new == z:
                return times
            z = new
    y: set = set()
    times, j = {}, 0
    while True:
        j += 1
        new = {s for s in graph.states if (objective == "paper" or s in safe) and _cpre(graph, y, s)}
        times.update({s: j for s in new - y})
        if new == y:
            return times
        y = new


@pytest.mark.parametrize("seed", some_slow(range(24), 8))
@pytest.mark.parametrize("engine", ["fixpoint", "explicit"])
def test_grid_times_are_the_oracles_round_counts(seed: int, engine: str) -> None:
    sc, arena, onames = random_grid(random.Random(7000 + seed), max_side=4)
    res = synthesize(sc, engine=engine)
    val = grid_values(res)
    idx = [onames.index(n) for n in val.names]  # tool cell -> oracle cell
    opts = {k: getattr(sc, k) for k in ("neighbours", "stay", "game_stay", "capture", "objective", "defender_moves")}
    graph = oracle._build_graph(arena, onames.index(sc.target), **opts)
    times = _round_counts(graph, sc.objective)
    safety = sc.objective == "reach-avoid"
    n = len(val.names)
    for a in range(n):
        for d in range(n):
            want = _oracle_time(times, (idx[a], idx[d]), safety, a, d)
            assert val.at(a, d) == want, (seed, engine, sc.objective, val.names[a], val.names[d])
    _check_start_values(res, val, times, idx, safety)


def _oracle_time(times: dict, s, safety: bool, a: int, d: int) -> tuple[str, float]:
    if a == d:
        return "defender", math.inf if safety else 0.0
    if safety:
        return ("attacker", float(times[s])) if s in times else ("defender", math.inf)
    return ("defender", float(times[s])) if s in times else ("attacker", math.inf)


def _check_start_values(res, val, times: dict, idx: list, safety: bool) -> None:
    """summary.json's ``values`` from the oracle's counts: the winner's guarantee from the starts."""
    from reachavoid.grid.report.values import start_values

    ab = res.spec.abstraction
    a0, d0 = ab.initial("attacker"), ab.initial("defender")
    table = {(a, d): _oracle_time(times, (idx[a], idx[d]), safety, a, d) for a in a0 for d in d0}
    got = start_values(res, val)
    if res.realizable:
        want = max(min(t for d in d0 for w, t in [table[a, d]] if w == "defender") for a in a0)
    else:
        lost = [a for a in a0 if all(table[a, d][0] == "attacker" for d in d0)]
        want = min(max(table[a, d][1] for d in d0) for a in lost)
    assert got["side"] == ("defender" if res.realizable else "attacker")
    assert got["holds_forever"] == math.isinf(want) and got["rounds"] == (None if math.isinf(want) else int(want))


def test_synth_writes_the_values(tmp_path, capsys) -> None:
    """values.npz holds grid_values' arrays; summary.json and the screen give the start's value."""
    from pathlib import Path

    from reachavoid.cli import main
    from reachavoid.specfile import load_spec

    spec = str(Path(__file__).resolve().parents[1] / "specs" / "corridor8.py")
    assert main(["synth", spec, "--out", str(tmp_path / "o"), "--quiet", "--set", "objective=capture"]) == 0
    out = capsys.readouterr().out
    data = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert {"values.npz", "values.png"} <= set(data["files"])
    z = np.load(tmp_path / "o" / "values.npz")
    val = grid_values(synthesize(load_spec(spec).with_options(objective="capture")))
    assert list(z["cells"]) == list(val.names)
    np.testing.assert_array_equal(z["defender_rounds"], val.defender)
    np.testing.assert_array_equal(z["attacker_rounds"], val.attacker)
    assert data["values"]["unit"] == "rounds" and "  value: " in out
