"""Interception certificate: how much of Isaacs' dominance region the tool certifies.

Open 10 x 10 square, disk target at (7, 6), v_a = 1, resolution 64, 20,000 random
start pairs (seed 0). For each configuration and v_d / v_a in {1, 1.25, 1.5}:

* ``AP0``: share of pairs in Isaacs' point-capture dominance region (the target on the
  defender's side of the bisector, or outside the attacker's Apollonius disk), written
  here from the textbook formulas;
* ``tool/AP0``: share of the AP0 pairs that ``defender_wins`` certifies (game, guard,
  interception), and ``icpt/AP0`` the interception certificate alone;
* ``band``: pairs in AP0 where the guard lemma does not hold at the start, and the
  share of them the tool certifies;
* ``over``: certified pairs beyond the straight-run bound (a target point the
  attacker reaches straight before the defender can be within r): must be 0.

Usage: ``python bench/continuous_intercept.py [--quick]`` (--quick: 2,000 pairs).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.certificates import point_guard
from reachavoid.continuous.solve.result import solve_continuous

CONFIGS = [  # (capture radius, target radius, tau)
    (0.05, 0.3, 0.05), (0.05, 0.3, 0.049), (0.05, 0.3, 0.025), (0.3, 0.3, 0.05), (0.6, 0.7, 0.05),
]


def ap0(P: np.ndarray, vd: float, c: tuple[float, float], rho: float) -> np.ndarray:
    """Isaacs' point-capture dominance of the disk target (v_a = 1)."""
    xa, ya, xd, yd = P.T
    al = 1.0 / vd
    if al == 1:
        lhs = (xa - xd) * c[0] + (ya - yd) * c[1] + np.hypot(xa - xd, ya - yd) * rho
        return lhs < (xa ** 2 + ya ** 2 - xd ** 2 - yd ** 2) / 2
    ox, oy = (xa - al * al * xd) / (1 - al * al), (ya - al * al * yd) / (1 - al * al)
    return np.hypot(ox - c[0], oy - c[1]) > al * np.hypot(xa - xd, ya - yd) / (1 - al * al) + rho


def over_bound(P: np.ndarray, vd: float, r: float, c: tuple[float, float], rho: float) -> np.ndarray:
    """Pairs where a straight-running attacker wins (sampled target points)."""
    t = np.linspace(0, 2 * math.pi, 360, endpoint=False)
    X = np.vstack([np.column_stack([np.cos(t), np.sin(t)]) * rho, [[0.0, 0.0]]]) + np.asarray(c)
    out = np.zeros(len(P), bool)
    for k in range(0, len(P), 2000):
        Q = P[k:k + 2000]
        ta = np.hypot(X[None, :, 0] - Q[:, None, 0], X[None, :, 1] - Q[:, None, 1])
        td = (np.hypot(X[None, :, 0] - Q[:, None, 2], X[None, :, 1] - Q[:, None, 3]) - r) / vd
        out[k:k + 2000] = np.any(td > ta, axis=1)
    return out


def row(P: np.ndarray, vd: float, r: float, rho: float, tau: float) -> str:
    sc = ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), target=(7.0, 6.0), target_radius=rho,
                            attacker=(1.0, 1.0), defender=(7.0, 6.0), capture_radius=r,
                            defender_speed=vd, resolution=64, tau=tau)
    t0 = time.perf_counter()
    res = solve_continuous(sc)
    args = tuple(P.T)
    tool = res.defender_wins(*args)
    icpt = res.intercept_certificate(*args)
    secs = time.perf_counter() - t0
    a = ap0(P, vd, sc.target, rho)
    band = a & ~point_guard(sc, *args)
    over = int((tool & over_bound(P, vd, r, sc.target, rho)).sum())
    return (f"r={r:<5} rho={rho:<4} tau={tau:<6} vd/va={vd:<5} AP0 {a.mean():6.1%}  tool/AP0 "
            f"{(tool & a).sum() / a.sum():6.1%}  icpt/AP0 {(icpt & a).sum() / a.sum():6.1%}  band {int(band.sum()):5d} "
            f"certified {(tool & band).sum() / max(1, band.sum()):6.1%}  over {over}  ({secs:.1f} s)")


def main() -> None:
    n = 2000 if "--quick" in sys.argv else 20000
    P = np.random.default_rng(0).uniform(0.0, 10.0, (n, 4))
    for r, rho, tau in CONFIGS:
        for vd in (1.0, 1.25, 1.5):
            print(row(P, vd, r, rho, tau), flush=True)


if __name__ == "__main__":
    main()
