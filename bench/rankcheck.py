"""Cost of the explicit rank check (reachavoid/grid/check/rankcheck.py) against the solve that produced the certificate.

Each case runs in its own process: it builds a certificate, then checks it with
:func:`reachavoid.grid.check.rankcheck.check_ranks`, and prints the check's wall and CPU
time, the certificate's source and the time it took (``solve_s``), the
process's peak RSS before and after the check, and their ratio. Certificates come from

- ``dist``: reach-avoid with stay and a free defender, where docs/SEMANTICS.md
  ("No pincers under reach-avoid with stay") proves that the defender wins iff
  ``dist(d, t) <= dist(a, t)`` (or captured); the attacker's rank of a losing
  state is ``dist(a, t)`` (it walks a shortest path, every reply stays losing).
  One breadth-first search (``solve_s`` is its time: no solve to compare with);
  used where the BDD engine is slow (random obstacles);
- ``bdd``: the BDD engine (``synthesize``), its layers and rings read by bisection;
- ``values``: no certificate (the BDD engine is too slow there): the game table
  is built and both sides' min-max values are computed block by block on the
  ``dist`` arrays, which is the bulk of a check's work (``solve_s`` is then the
  game table's time).

Usage: ``python bench/rankcheck.py [CASE ...]`` (default: all cases).
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from instances import Instance  # noqa: E402

CASES = {
    "open64-free-dist": (Instance("open", 64, "free", "far"), "dist"),
    "open64-free-bdd": (Instance("open", 64, "free", "far"), "bdd"),
    "open64-game-bdd": (Instance("open", 64, "game", "far"), "bdd"),
    "open64-free-paper-bdd": (Instance("open", 64, "free", "far", "paper"), "bdd"),
    "obst64-free-dist": (Instance("obst", 64, "free", "far"), "dist"),
    "obst128-free-dist": (Instance("obst", 128, "free", "far"), "dist"),
    # no certificate: the cost of both sides' min-max values (the bulk of a check), game-guided
    "obst64-game-values": (Instance("obst", 64, "game", "far"), "values"),
    "obst128-game-values": (Instance("obst", 128, "game", "far"), "values"),
}
_CHUNK = 1 << 20


def _scenario(inst: Instance):
    import importlib.util

    path = inst.write(Path(tempfile.mkdtemp()))
    spec = importlib.util.spec_from_file_location("bench_spec", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.scenario


def _dist_certificate(sc):
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import shortest_path

    from reachavoid.grid.model.abstraction import build_abstraction

    t = time.perf_counter()
    ab = build_abstraction(sc)
    n, mv = ab.partition.size, ab.moves
    r, c = np.nonzero(mv >= 0)
    graph = csr_matrix((np.ones(len(r)), (r, mv[r, c])), shape=(n, n))
    dist = shortest_path(graph, indices=ab.target, unweighted=True)
    win = (dist[None, :] <= dist[:, None]) | np.eye(n, dtype=bool)
    rank = np.repeat(np.where(np.isfinite(dist), dist, 0).astype(np.int32)[:, None], n, axis=1)
    d0 = np.array(ab.initial("defender"))
    witness = {a: int(d0[np.argmax(win[a, d0])]) if win[a, d0].any() else -1 for a in ab.initial("attacker")}
    return ab, None, win[None], None, rank[None], witness, time.perf_counter() - t


def _ranks(n_states: int, rank_of) -> np.ndarray:
    out = np.empty(n_states, dtype=np.int32)
    for lo in range(0, n_states, _CHUNK):
        out[lo : lo + _CHUNK] = rank_of(np.arange(lo, min(n_states, lo + _CHUNK)))
    return out


def _bdd_certificate(sc):
    from reachavoid.grid.solve.game import rank_of
    from reachavoid.grid.solve.synthesis import synthesize

    res = synthesize(sc)
    spec, n = res.spec, res.spec.abstraction.partition.size
    planes = 2 if spec.encoding.with_flag else 1
    shape = (planes, n, n)

    def split(idx):
        k, a, d = np.unravel_index(idx, shape)
        return a, d, (k == 1) if planes == 2 else (a == d)

    win = np.empty(planes * n * n, dtype=bool)
    for lo in range(0, win.size, _CHUNK):
        a, d, k = split(np.arange(lo, min(win.size, lo + _CHUNK)))
        win[lo : lo + len(a)] = res.contains(a, d, k if planes == 2 else None)
    srank = arank = None
    if sc.objective == "reach-avoid":
        assert res.attacker is not None
        att = res.attacker
        arank = _ranks(win.size, lambda i: att._rank(*split(i))).reshape(shape)
    else:
        assert res.strategy is not None
        layers = res.strategy.layers
        srank = _ranks(win.size, lambda i: rank_of(spec, layers, *split(i))).reshape(shape)
    return spec.abstraction, spec.games, win.reshape(shape), srank, arank, dict(res.witness), res.timings["solve"]


def _values_only(sc):
    from reachavoid.grid.check import rankcheck
    from reachavoid.grid.model.games import build_games

    ab, _, win, _, arank, _, _ = _dist_certificate(sc)
    t = time.perf_counter()
    games = build_games(ab)
    built = time.perf_counter() - t

    def run() -> rankcheck.RankReport:
        rd = rankcheck._Round(ab, games)
        step = max(1, rankcheck._BLOCK_ENTRIES // rd.n)
        for values in (rankcheck._Values(win, None, 1), rankcheck._Values(win, arank, -1)):
            for _ in rankcheck._values(rd, values, step):
                pass
        return rankcheck.RankReport(rd.planes * rd.n**2, rankcheck._transitions(rd), False, False)

    return ab, run, built


def child(name: str) -> dict:
    from reachavoid.grid.check.rankcheck import check_ranks

    inst, source = CASES[name]
    sc = _scenario(inst)
    if source == "values":
        ab, run, solve = _values_only(sc)
    else:
        ab, games, win, srank, arank, witness, solve = (_dist_certificate if source == "dist" else _bdd_certificate)(sc)

        def run():
            return check_ranks(ab, games, win, srank, arank, witness)

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t, cpu = time.perf_counter(), time.process_time()
    rep = run()
    check, cpu = time.perf_counter() - t, time.process_time() - cpu
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"case": name, "cells": ab.partition.size, "states": rep.states, "transitions": rep.transitions,
            "source": source, "solve_s": round(solve, 3), "check_s": round(check, 3), "check_cpu_s": round(cpu, 3),
            "check_per_solve": round(check / solve, 3), "rss_before_mb": round(before), "rss_peak_mb": round(peak)}


def main(argv: list[str]) -> None:
    if argv[:1] == ["--child"]:
        print(json.dumps(child(argv[1])))
        return
    for name in argv or list(CASES):
        t = time.perf_counter()
        out = subprocess.run([sys.executable, __file__, "--child", name], capture_output=True, text=True)
        wall = time.perf_counter() - t
        if out.returncode:
            print(f"{name}: failed\n{out.stderr.strip().splitlines()[-1] if out.stderr else ''}")
            continue
        row = json.loads(out.stdout.strip().splitlines()[-1])
        print(" ".join(f"{k}={v}" for k, v in row.items()), f"process_s={wall:.1f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
