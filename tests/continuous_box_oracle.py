"""Analytic reference answers for the continuous game under the box speed bound |u|_inf <= v.

Written from docs/SEMANTICS.md ("The box speed bound") and issue 9 only; imports
nothing from reachavoid. Open convex domain, disk target of centre ``xt`` and
radius ``rho`` <= r, Euclidean capture |x_a - x_d| <= r (a capture at the instant
of entry counts for the defender). Distances are found by bisection and golden
search, not by the closed forms of the tool.

* :func:`linf_to_disk`: the least t >= 0 such that the square [x - t, x + t]^2
  meets the disk (bisection on t of the Euclidean distance from the centre to
  the square). A box-bounded robot needs at least this long / v to reach the disk.
* :func:`defender_surely_wins`: the defender, running straight at the centre at
  full box speed, is within r - rho of it no later than the attacker can reach
  the disk: then at the attacker's entry point y, |y - x_d| <= rho + (r - rho).
* :func:`attacker_surely_wins`: some straight run at full box speed, toward the
  centre, the L-inf-nearest point of the disk, or one of 8 points of its rim,
  keeps the attacker out of the defender's reachable set x_d + [-v_d t, v_d t]^2
  grown by r, for every t up to its arrival: whatever the defender does, it is
  never within r of the attacker before the attacker is in the target.
"""

from __future__ import annotations

import numpy as np


def _dist_point_square(c, x, t):
    """Euclidean distance from point c to the square [x - t, x + t]^2 (rows)."""
    g = np.maximum(np.abs(c - x) - t[..., None], 0.0)
    return np.linalg.norm(g, axis=-1)


def linf_to_disk(x, c, rho, iters=80):
    """min over y in disk(c, rho) of |x - y|_inf, rows of x (bisection)."""
    x = np.asarray(x, float)
    c = np.broadcast_to(np.asarray(c, float), x.shape)
    lo = np.zeros(x.shape[0])
    hi = np.max(np.abs(x - c), axis=-1)  # the centre is within this
    for _ in range(iters):
        mid = (lo + hi) / 2
        ok = _dist_point_square(c, x, mid) <= rho
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    return hi, lo


def straight_guard_time(xd, c, slack, vd, iters=80):
    """First time from which the straight full-box-speed run to c is within ``slack`` of c (bisection)."""
    xd = np.asarray(xd, float)
    w = np.asarray(c, float) - xd
    n_inf = np.max(np.abs(w), axis=-1)
    T = n_inf / vd  # arrival at c
    lo, hi = np.zeros_like(T), T.copy()

    def within(t):
        p = xd + (np.minimum(vd * t / np.maximum(n_inf, 1e-300), 1.0))[..., None] * w
        return np.linalg.norm(p - c, axis=-1) <= slack

    for _ in range(iters):
        mid = (lo + hi) / 2
        ok = within(mid)
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    return np.where(within(np.zeros_like(T)), 0.0, hi)


def defender_surely_wins(xa, xd, xt, rho, r, va, vd, margin=1e-7):
    """Vectorized over rows of ``xa`` and ``xd`` (shape (n, 2))."""
    td = straight_guard_time(xd, xt, r - rho, vd)
    _, ta_lo = linf_to_disk(xa, xt, rho)
    return td + margin <= ta_lo / va


def _escape_along(xa, xd, aim, rho, xt, r, va, vd):
    """min over the run of dist(p(t), x_d + [-v_d t, v_d t]^2) - r (convex in t; golden search)."""
    d = aim - xa
    n_inf = np.max(np.abs(d), axis=-1)
    vel = va * d / np.maximum(n_inf, 1e-300)[..., None]  # full box speed
    # arrival at the disk: first t with |xa + vel t - xt| <= rho (quadratic in t)
    w = xa - xt
    A = np.einsum("ij,ij->i", vel, vel)
    B = 2 * np.einsum("ij,ij->i", w, vel)
    C = np.einsum("ij,ij->i", w, w) - rho * rho
    disc = np.maximum(B * B - 4 * A * C, 0.0)
    arrive = np.where(C <= 0, 0.0, (-B - np.sqrt(disc)) / np.maximum(2 * A, 1e-300))
    reaches = (C <= 0) | ((B * B - 4 * A * C >= 0) & (arrive >= 0))
    arrive = np.where(reaches, np.maximum(arrive, 0.0), 0.0)

    def g(t):
        p = xa + vel * t[..., None]
        return _dist_point_square(p, xd, vd * t)

    lo, hi = np.zeros_like(arrive), arrive.copy()
    phi = (np.sqrt(5) - 1) / 2
    for _ in range(100):
        m1 = hi - phi * (hi - lo)
        m2 = lo + phi * (hi - lo)
        left = g(m1) <= g(m2)
        hi = np.where(left, m2, hi)
        lo = np.where(left, lo, m1)
    best = np.minimum(np.minimum(g(lo), g(hi)), np.minimum(g(np.zeros_like(arrive)), g(arrive)))
    return np.where(reaches, best - r, -np.inf)


def attacker_surely_wins(xa, xd, xt, rho, r, va, vd, margin=1e-7):
    """Some straight full-box-speed run (module docstring) provably escapes."""
    xa, xd, xt = np.asarray(xa, float), np.asarray(xd, float), np.asarray(xt, float)
    t_hi, _ = linf_to_disk(xa, xt, rho)
    nearest = np.clip(xt, xa - t_hi[:, None], xa + t_hi[:, None])  # the square touches the disk there
    aims = [np.broadcast_to(xt, xa.shape), nearest]
    for k in range(8):
        ang = k * np.pi / 4
        aims.append(np.broadcast_to(xt + 0.999 * rho * np.array([np.cos(ang), np.sin(ang)]), xa.shape))
    best = np.full(xa.shape[0], -np.inf)
    for aim in aims:
        best = np.maximum(best, _escape_along(xa, xd, aim, rho, xt, r, va, vd))
    return best > margin


def _in_convex(p, V):
    """Points p (..., 2) in the closed convex polygon with vertices V (either orientation)."""
    V = np.asarray(V, float)
    W = np.roll(V, -1, axis=0)
    cross = (W[:, 0] - V[:, 0]) * (p[..., None, 1] - V[:, 1]) - (W[:, 1] - V[:, 1]) * (p[..., None, 0] - V[:, 0])
    return np.all(cross >= 0, axis=-1) | np.all(cross <= 0, axis=-1)


def attacker_surely_wins_polygon(xa, xd, V, r, va, vd, samples=400, margin=1e-7):
    """A straight full-box-speed run to the centroid or near a vertex of the convex target ``V`` escapes.

    The arrival is the first of ``samples`` instants at which the run is in the
    target (an over-estimate by at most one sample step, which only adds instants
    to check); on [0, arrival] the margin dist(p(t), x_d + [-v_d t, v_d t]^2) - r is
    convex in t and minimised by golden search.
    """
    xa, xd, V = np.asarray(xa, float), np.asarray(xd, float), np.asarray(V, float)
    cen = V.mean(axis=0)
    best = np.full(xa.shape[0], -np.inf)
    for aim in [cen] + [cen + 0.9 * (v - cen) for v in V]:
        d = aim - xa
        n_inf = np.max(np.abs(d), axis=-1)
        vel = va * d / np.maximum(n_inf, 1e-300)[..., None]
        T = n_inf / va  # at the aim (inside the target) by then
        ts = np.linspace(0.0, 1.0, samples)[None, :] * T[:, None]
        inside = _in_convex(xa[:, None, :] + vel[:, None, :] * ts[..., None], V)
        arrive = ts[np.arange(len(xa)), np.argmax(inside, axis=1)]

        def g(t, vel=vel):
            return _dist_point_square(xa + vel * t[..., None], xd, vd * t)

        lo, hi = np.zeros_like(arrive), arrive.copy()
        phi = (np.sqrt(5) - 1) / 2
        for _ in range(100):
            m1 = hi - phi * (hi - lo)
            m2 = lo + phi * (hi - lo)
            left = g(m1) <= g(m2)
            hi = np.where(left, m2, hi)
            lo = np.where(left, lo, m1)
        m = np.minimum(np.minimum(g(lo), g(hi)), np.minimum(g(np.zeros_like(arrive)), g(arrive)))
        best = np.maximum(best, m - r)
    return best > margin
