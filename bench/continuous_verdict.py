"""Three-valued answers in the open square: how many sure escapes are claimed, how much is left unknown.

Open 10 x 10 square, disk target (7, 6) of radius 0.3, capture radius 0.6, v_a = 1,
resolution 64, 20,000 random start pairs (seed 20000), v_d / v_a in {0.8, 1, 1.25, 1.5}.
Columns: the three classes of ``ContinuousResult.winner``; ``sure escapes``: pairs
whose straight run escapes by the independent oracle ``tests/continuous_oracle.py``
(golden-section search, margin 1e-7); ``claimed``: the share of those the tool
certifies for the attacker; ``unknown``: the share of all pairs with no claim.

Usage: ``python bench/continuous_verdict.py [--tau T]`` (default: the tool's period,
4 cells per period; ``--tau 0.05`` lets the interception certificate apply).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from continuous_oracle import attacker_surely_wins  # noqa: E402

from reachavoid.continuous.model.scenario import ContinuousScenario  # noqa: E402
from reachavoid.continuous.solve.result import solve_continuous  # noqa: E402


def row(vd: float, tau: float | None) -> str:
    sc = ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), target=(7.0, 6.0), target_radius=0.3,
                            attacker=(1.0, 1.0), defender=(9.0, 1.0), capture_radius=0.6,
                            defender_speed=vd, resolution=64, tau=tau)
    t0 = time.perf_counter()
    res = solve_continuous(sc)
    P = np.random.default_rng(20000).uniform(0.0, 10.0, (20000, 4))
    v = res.winner(*P.T)
    secs = time.perf_counter() - t0
    sure = attacker_surely_wins(P[:, :2], P[:, 2:], np.array([7.0, 6.0]), 0.3, 0.6, 1.0, vd)
    c = v.counts()
    claimed = np.sum(sure & (v.code == 2)) / max(int(sure.sum()), 1)
    return (f"| {vd:g} | {c['defender']} | {c['attacker']} | {c['unknown']} | {int(sure.sum())} | "
            f"{100 * claimed:.2f}% | {100 * c['unknown'] / len(P):.2f}% | {secs:.1f} |")


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tau", type=float, default=None, help="the sampling period (default: the tool's)")
    tau = ap.parse_args().tau
    print(f"tau = {tau if tau is not None else 'default'}")
    print("| v_d/v_a | defender | attacker | unknown | sure escapes | claimed | unknown share | solve+answer (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for vd in (0.8, 1.0, 1.25, 1.5):
        print(row(vd, tau), flush=True)


if __name__ == "__main__":
    main()
