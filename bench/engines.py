"""One baseline run: ``python bench/engines.py ENGINE SPEC`` prints JSON.

bench/run.py times this whole process (imports included), as it times this
project's own command ``reachavoid synth SPEC``. Engines:

- ``reachavoid``: this project's pipeline (games, GR(1) emission, dedicated
  fixpoints, a queryable layered strategy);
- ``omega``: the same automaton solved by omega's generic ``solve_streett_game``;
- ``tulip``: TuLiP's standard pipeline, ``tulip.synth.synthesize`` with omega
  on the string GRSpec (it enumerates a Mealy machine);
- ``explicit``: a vectorized numpy attractor over all pairs (free defender only);
- ``gr1py``: the enumerative GR(1) solver of the test-suite's oracle.

Instances: bench/instances.py.
"""

from __future__ import annotations

import json
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from reachavoid import Scenario, load_spec  # noqa: E402
from reachavoid.grid.model.abstraction import build_abstraction  # noqa: E402
from reachavoid.grid.model.games import build_games  # noqa: E402
from reachavoid.grid.solve.spec import build_spec  # noqa: E402
from reachavoid.grid.solve.synthesis import solve  # noqa: E402


def _front(sc: Scenario):
    t = time.perf_counter()
    ab = build_abstraction(sc)
    games = build_games(ab, keep_values=False) if sc.defender_moves == "game" else None
    t_games = time.perf_counter() - t
    t = time.perf_counter()
    spec = build_spec(ab, games)
    return ab, games, spec, {"games": t_games, "spec": time.perf_counter() - t}


def run_reachavoid(sc: Scenario) -> dict:
    _, _, spec, times = _front(sc)
    res = solve(spec, "fixpoint")
    times["solve"] = res.timings["solve"] + res.timings["initial"]
    # a queryable strategy: answer one query, from the defender's start or from any winning state
    a0 = spec.abstraction.initial("attacker")[0]
    d0 = res.witness[a0] if res.witness[a0] >= 0 else spec.abstraction.initial("defender")[0]
    an = int(spec.abstraction.moves[a0][0])
    t = time.perf_counter()
    if res.strategy is not None and res.winning_count() > 0:
        res.strategy.next_many(np.array([a0]), np.array([d0]), np.array([an]))
    times["query"] = time.perf_counter() - t
    return {"realizable": res.realizable, "winning": res.winning_count(), "times": times,
            "bdd_nodes": len(res.winning), "iterations": res.iterations}


def run_omega(sc: Scenario) -> dict:
    _, _, spec, times = _front(sc)
    res = solve(spec, "omega")
    times["solve"] = res.timings["solve"] + res.timings["initial"]
    return {"realizable": res.realizable, "winning": res.winning_count(), "times": times,
            "bdd_nodes": len(res.winning), "iterations": res.iterations}


def run_tulip(sc: Scenario) -> dict:
    import io
    from contextlib import redirect_stdout

    from tulip import synth

    from reachavoid.grid.solve.spectext import to_grspec

    _, _, spec, times = _front(sc)
    t = time.perf_counter()
    g = to_grspec(spec, limit=10**6)
    times["emit"] = time.perf_counter() - t
    sys.setrecursionlimit(200_000)  # TuLiP's parser recurses once per conjunct
    t = time.perf_counter()
    with redirect_stdout(io.StringIO()):
        machine = synth.synthesize(g, solver="omega")
    times["solve"] = time.perf_counter() - t
    return {"realizable": machine is not None, "winning": None, "times": times, "bdd_nodes": None,
            "states": len(machine.states) if machine is not None else 0}


def run_explicit(sc: Scenario) -> dict:
    """Vectorized safety game over all pairs: free defender, reach-avoid, same-cell, stay."""
    if sc.defender_moves != "free" or sc.capture != "same-cell" or sc.objective != "reach-avoid":
        raise SystemExit("explicit baseline: free defender, reach-avoid, same-cell capture only")
    t = time.perf_counter()
    ab = build_abstraction(sc)
    n = ab.partition.size
    tgt = ab.target
    moves = ab.moves
    valid = moves >= 0
    eye = np.eye(n, dtype=bool)
    captured = eye
    unsafe = np.zeros((n, n), dtype=bool)
    unsafe[tgt, :] = True
    unsafe &= ~captured
    win = ~unsafe  # W[a, d]
    iters = 0
    rows = np.where(valid, moves, np.arange(n)[:, None])  # invalid slots repeat a valid choice
    live = ~captured
    live[tgt, :] = False  # on the target, uncaptured: lost (absorbing)
    while True:
        iters += 1
        # X[d, a'] = some defender move d' of d with W[a', d']: row gathers of W^T
        wt = np.ascontiguousarray(win.T)
        x = np.zeros((n, n), dtype=bool)
        for k in range(moves.shape[1]):
            x |= np.where(valid[:, k][:, None], wt[rows[:, k]], False)
        xt = np.ascontiguousarray(x.T)  # X[a', d]
        # CPre[a, d] = every attacker move a' of a has X[a', d]: row gathers again
        pre = np.ones((n, n), dtype=bool)
        for k in range(moves.shape[1]):
            pre &= xt[rows[:, k]]
        new = win & ((pre & live) | captured)
        if np.array_equal(new, win):
            break
        win = new
    a0 = ab.initial("attacker")
    d0 = ab.initial("defender")
    real = all(win[a, d0].any() for a in a0)
    return {"realizable": bool(real), "winning": int(win.sum()), "times": {"solve": time.perf_counter() - t},
            "bdd_nodes": None, "iterations": iters}


def run_gr1py(sc: Scenario) -> dict:
    from gr1py_oracle import solve_gr1py
    from oracle import grid_arena

    n = sc.arena.rows
    t = time.perf_counter()
    arena, names = grid_arena(n, n, list(sc.arena.obstacles))
    idx = {x: k for k, x in enumerate(names)}
    res = solve_gr1py(arena, idx[sc.target], [idx[x] for x in sc.attacker], [idx[x] for x in sc.defender],
                      neighbours=4, stay=True, capture="same-cell", objective=sc.objective,
                      defender_moves=sc.defender_moves)
    return {"realizable": res.realizable, "winning": len(res.winning), "times": {"solve": time.perf_counter() - t},
            "bdd_nodes": None}


ENGINES = {"reachavoid": run_reachavoid, "omega": run_omega, "tulip": run_tulip,
           "explicit": run_explicit, "gr1py": run_gr1py}


def main() -> None:
    engine, spec = sys.argv[1], sys.argv[2]
    t = time.perf_counter()
    out = ENGINES[engine](load_spec(spec))
    out["total"] = time.perf_counter() - t
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps(out))


if __name__ == "__main__":
    main()
