"""The continuous game: certified share of the analytic defender wins against resolution.

For the open 10 x 10 square (disk target at (5, 5), rho 0.3, capture radius 0.6,
v_a = 1), speed ratios v_d / v_a in {0.8, 1, 1.25} and a range of resolutions,
one child process per row solves the abstraction and answers 20,000 random start
pairs; the parent times the whole child process. Columns:

* ``game share``: analytic defender wins (tests/continuous_oracle.py) that the
  finite game certifies (cells only, no certificate at the exact start points);
* ``tool share``: the same for ``defender_wins`` (game or start certificate);
* ``false wins``: certified pairs where the attacker's straight run escapes (must be 0);
  with obstacles, both references count only pairs whose straight segment to the
  target centre (the attacker's for the escape, the defender's for the guard) is free;
* ``game only``: share of all pairs the game certifies where the guard lemma does
  not hold at the start (interceptions, detours).

Usage: ``python bench/continuous.py [--quick] [--obstacles]``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import json, sys, time
import numpy as np
sys.path.insert(0, "tests")
from continuous_oracle import attacker_surely_wins, defender_surely_wins
from reachavoid import load_spec
from reachavoid.continuous.solve.result import solve_continuous
spec, res, ratio, cpp = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
sc = load_spec(spec).with_options(resolution=res, defender_speed=ratio)
sc = sc.with_options(cells_per_period=cpp) if cpp > 0 else sc
t0 = time.perf_counter()
r = solve_continuous(sc)
solve_s = time.perf_counter() - t0
rng = np.random.default_rng(0)
n = 20000
xa = rng.uniform(0, 10, (n, 2)); xd = rng.uniform(0, 10, (n, 2))
free = r.in_free_space(xa[:, 0], xa[:, 1]) & r.in_free_space(xd[:, 0], xd[:, 1])
xa, xd = xa[free], xd[free]
args = (xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
game, start = r.game_wins(*args), r.start_certificate(*args)
c = sc.target
dw = defender_surely_wins(xa, xd, c, sc.target_radius, sc.capture_radius, sc.attacker_speed, ratio)
aw = attacker_surely_wins(xa, xd, c, sc.target_radius, sc.capture_radius, sc.attacker_speed, ratio)
if sc.obstacles:  # the references need straight segments in the free space (tests/continuous_oracle.py)
    import shapely
    from reachavoid.continuous.model.geometry import obstacle_union
    obs = obstacle_union(sc)
    def clear(x):
        segs = shapely.linestrings(np.stack([x, np.broadcast_to(np.asarray(c, float), x.shape)], 1))
        return ~shapely.relate_pattern(segs, obs, "T********")
    aw &= clear(xa)
    dw &= clear(xd)
tool = game | start
print(json.dumps({"tau": r.abstraction.tau, "solve_s": solve_s, "iterations": r.solution.iterations,
                  "game_share": float(game[dw].mean()), "tool_share": float(tool[dw].mean()),
                  "false_wins": int((tool & aw).sum()), "game_only": float((game & ~start).mean())}))
"""


def row(spec: str, res: int, ratio: float, cpp: float) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", CHILD, spec, str(res), str(ratio), str(cpp)], cwd=ROOT,
                         env=env, capture_output=True, text=True, check=True)
    data = json.loads(out.stdout.strip().splitlines()[-1])
    data["process_s"] = time.perf_counter() - t0
    return data


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    spec = "specs/continuous_obstacles.py" if "--obstacles" in argv else "specs/continuous_open.py"
    resolutions = (16, 32, 64) if quick else (16, 32, 48, 64, 96, 128)
    print(f"continuous game, {spec}: certified share of the analytic defender wins (20,000 random pairs)")
    print(f"{'v_d/v_a':>7} {'res':>4} {'tau':>7} {'game share':>10} {'tool share':>10} {'false wins':>10} "
          f"{'game only':>9} {'solve s':>8} {'process s':>9}")
    for ratio in (1.0,) if quick else (0.8, 1.0, 1.25):
        for res in resolutions:
            d = row(spec, res, ratio, 0.0)  # the default period rule
            print(f"{ratio:>7} {res:>4} {d['tau']:>7.4f} {d['game_share']:>10.3f} {d['tool_share']:>10.3f} "
                  f"{d['false_wins']:>10} {d['game_only']:>9.4f} {d['solve_s']:>8.2f} {d['process_s']:>9.2f}")
    if not quick:
        print("period rule at resolution 64, v_d/v_a = 1 (cells per period of the faster robot):")
        for cpp in (1.0, 2.0, 4.0, 6.0, 8.0):
            d = row(spec, 64, 1.0, cpp)
            print(f"  {cpp:>4} cells/period: tau {d['tau']:.4f}, game share {d['game_share']:.3f}, "
                  f"game only {d['game_only']:.4f}, process {d['process_s']:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
