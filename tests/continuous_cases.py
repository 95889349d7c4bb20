"""Random rectangular continuous scenarios for the soundness tests (one generator, every speed bound)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.continuous.model.scenario import ContinuousScenario


@dataclass(frozen=True)
class RandomCase:
    """A scenario and the parameters the analytic oracles need."""

    scenario: ContinuousScenario
    w: float
    h: float
    target: tuple[float, float]
    rho: float
    r: float
    va: float
    vd: float


def random_rectangle(rng: np.random.Generator, max_resolution: int, **fields: Any) -> RandomCase:
    """A random open rectangle, disk target, radii, speeds, resolution in [3, max_resolution) and period."""
    w, h = rng.uniform(4, 12), rng.uniform(4, 12)
    r = rng.uniform(0.3, 1.5)
    rho = rng.uniform(0, r)
    va, vd = rng.uniform(0.5, 2.0), rng.uniform(0.5, 2.0)
    target = (rng.uniform(rho, w - rho), rng.uniform(rho, h - rho))
    kw = {"tau": rng.uniform(0.05, 2.0)} if rng.random() < 0.5 else {"cells_per_period": rng.uniform(1, 8)}
    sc = ContinuousScenario(domain=(0.0, 0.0, w, h), target=target, target_radius=rho, capture_radius=r,
                            attacker_speed=va, defender_speed=vd, attacker=(0.0, 0.0), defender=(w, h),
                            resolution=int(rng.integers(3, max_resolution)), **kw, **fields)
    return RandomCase(sc, w, h, target, rho, r, va, vd)


def sampled_margin(path: np.ndarray, xd: np.ndarray, k: float, r: float, n: int = 3001) -> float:
    """The escape margin of a polyline run against one defender (speed k, capture radius r),
    sampled at n points per leg: the reference the closed form is checked against."""
    best, s0 = np.inf, 0.0
    for a, b in zip(path[:-1], path[1:]):
        L = float(np.hypot(*(b - a)))
        u = np.linspace(0.0, 1.0, n)
        Q = a + u[:, None] * (b - a)
        best = min(best, float(np.min(np.hypot(*(Q - xd).T) - r - k * (s0 + u * L))))
        s0 += L
    return best
