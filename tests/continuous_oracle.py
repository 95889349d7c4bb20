"""Analytic reference answers for the continuous reach-avoid game (open convex domain).

Written from docs/SEMANTICS.md ("The continuous game") and issue 9's reference
criteria only; imports nothing from reachavoid. Target: the closed disk of centre
``xt`` and radius ``rho`` <= r; capture when |x_a - x_d| <= r, a capture at the
instant of entry counting for the defender.

* :func:`defender_surely_wins`: the defender reaches within r - rho of the centre
  no later than the attacker can reach the disk.
* :func:`attacker_surely_wins`: running straight at the centre, the attacker stays
  out of every defender's reach disk, |p(t) - x_d| > v_d t + r for all t up to its
  arrival (whatever the defender does, it cannot be within r of p(t) at time t).
"""

from __future__ import annotations

import numpy as np


def defender_surely_wins(xa, xd, xt, rho, r, va, vd):
    """Vectorized over the leading axis of ``xa`` and ``xd`` (shape (n, 2))."""
    xa, xd, xt = np.asarray(xa, float), np.asarray(xd, float), np.asarray(xt, float)
    td = np.maximum(np.linalg.norm(xd - xt, axis=-1) - (r - rho), 0.0) / vd
    ta = (np.linalg.norm(xa - xt, axis=-1) - rho) / va
    return td <= ta


def attacker_surely_wins(xa, xd, xt, rho, r, va, vd, margin=1e-7):
    """Minimum over t in [0, T] of |p(t) - x_d| - v_d t (convex in t), by golden search."""
    xa, xd, xt = np.asarray(xa, float), np.asarray(xd, float), np.asarray(xt, float)
    dist = np.linalg.norm(xt - xa, axis=-1)
    u = (xt - xa) / np.maximum(dist, 1e-300)[..., None]
    arrive = np.maximum(dist - rho, 0.0) / va

    def g(t):
        p = xa + (va * t)[..., None] * u
        return np.linalg.norm(p - xd, axis=-1) - vd * t

    lo, hi = np.zeros_like(arrive), arrive.copy()
    phi = (np.sqrt(5) - 1) / 2
    for _ in range(120):
        m1 = hi - phi * (hi - lo)
        m2 = lo + phi * (hi - lo)
        left = g(m1) <= g(m2)
        hi = np.where(left, m2, hi)
        lo = np.where(left, lo, m1)
    best = np.minimum(np.minimum(g(lo), g(hi)), np.minimum(g(np.zeros_like(arrive)), g(arrive)))
    return best - r > margin
