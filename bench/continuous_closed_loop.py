"""Closed-loop soundness run: the certified defender against every attacker policy, many starts.

For each spec, random start pairs that the tool certifies (half of them, when
there are enough, game wins where no terminal certificate holds at the start)
are played in continuous time against every attacker policy of
:data:`reachavoid.continuous.control.policies.ATTACKERS`. Prints one JSON row per spec:
the number of plays, attacker wins (must be 0), plays with a violated check
(must be 0), the median and maximum controller step in ms, and the seconds.

Usage: ``python bench/continuous_closed_loop.py [--plays 500] [--resolution 32]
[--speed-ratio 0.8 1 1.25] [SPEC ...]``
(default specs: specs/continuous_open.py and specs/continuous_obstacles.py).
"""

from __future__ import annotations

import argparse
import json
import runpy
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SPECS = ("specs/continuous_open.py", "specs/continuous_obstacles.py")


def certified_starts(res, count: int, rng: np.random.Generator) -> tuple[np.ndarray, int]:
    """``count`` certified pairs ``(xa, ya, xd, yd)`` (game-only wins first) and how many are."""
    lo, hi = res.abstraction.grid.boxes[:, :2].min(0), res.abstraction.grid.boxes[:, 2:].max(0)
    P = np.column_stack([rng.uniform(lo[0], hi[0], 20000), rng.uniform(lo[1], hi[1], 20000),
                         rng.uniform(lo[0], hi[0], 20000), rng.uniform(lo[1], hi[1], 20000)])
    cols = (P[:, 0], P[:, 1], P[:, 2], P[:, 3])
    r = res.scenario.capture_radius
    far = np.hypot(P[:, 0] - P[:, 2], P[:, 1] - P[:, 3]) > r
    game_only = P[far & res.game_wins(*cols) & ~res.start_certificate(*cols)]
    anyway = P[far & res.defender_wins(*cols)]
    take = game_only[: count // 2]
    return np.vstack([take, anyway[: count - len(take)]]), len(take)


def run_spec(path: str, plays: int, resolution: int | None, seed: int,
             ratio: float | None = None) -> dict:
    from reachavoid.continuous.control.closed_loop import simulate_certified
    from reachavoid.continuous.control.policies import ATTACKERS
    from reachavoid.continuous.solve import result as core

    sc = runpy.run_path(str(ROOT / path))["scenario"]
    if resolution is not None:
        sc = sc.with_options(resolution=resolution)
    if ratio is not None:
        sc = sc.with_options(defender_speed=ratio * sc.attacker_speed)
    res = core.solve_continuous(sc)
    rng = np.random.default_rng(seed)
    starts, game_only = certified_starts(res, -(-plays // len(ATTACKERS)), rng)
    t0 = time.perf_counter()
    wins = bad = n = 0
    steps: list[float] = []
    for k, p in enumerate(starts):
        for name in ATTACKERS:
            play = simulate_certified(res, name, p[:2], p[2:], seed=k, substeps=4, horizon=20.0)
            n += 1
            wins += play.winner == "attacker"
            bad += bool(play.violations)
            steps += list(play.solve_ms)
    ms = np.array(steps) if steps else np.zeros(1)
    return {"spec": path, "resolution": sc.resolution,
            "speed_ratio": round(sc.defender_speed / sc.attacker_speed, 4), "plays": n, "starts": int(len(starts)),
            "game_only_starts": game_only,
            "attacker_wins": wins, "plays_with_violations": bad,
            "median_step_ms": round(float(np.median(ms)), 2),
            "max_step_ms": round(float(ms.max()), 2),
            "seconds": round(time.perf_counter() - t0, 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("specs", nargs="*", default=list(DEFAULT_SPECS))
    ap.add_argument("--plays", type=int, default=500, help="plays per spec (all policies)")
    ap.add_argument("--resolution", type=int, default=None, help="override the spec's resolution")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--speed-ratio", type=float, nargs="+", default=[None],
                    help="v_d / v_a values to override the spec's (e.g. 0.8 1 1.25)")
    args = ap.parse_args(argv)
    status = 0
    for spec in args.specs:
        for ratio in args.speed_ratio:
            row = run_spec(spec, args.plays, args.resolution, args.seed, ratio)
            print(json.dumps(row), flush=True)
            status |= int(row["attacker_wins"] > 0 or row["plays_with_violations"] > 0)
    return status


if __name__ == "__main__":
    sys.exit(main())
