"""The aimed guard: the guard lemma checked point by point of the target's boundary.

docs/SEMANTICS.md, "Lemma 3' (aimed guard)". The defender runs straight at full speed
to an *aim* p and holds there: x_d(t) = x_d + min(v_d t, |p - x_d|) u, u the unit from
x_d toward p. p is chosen so that the whole target lies within r - delta of it. For a
point x of the target's boundary let t_x = max(|x - x_a| / v_a - theta, 0), a lower
bound (less the time slack theta) on the instant the attacker can be at x. If

    phi(x) = |x - x_d(t_x)| <= r - delta for every x on the boundary of T,

the attacker, starting outside T, is captured at its first entry into T: at the entry
instant t >= t_x + theta at the boundary point x, |x - x_d(t)| <= r - delta, because
s -> |x - x_d - s u| is convex on [0, |p - x_d|] and both its value at the arc length
reached by t_x and its end value |x - p| are <= r - delta.

The lemma 3 of the finite game (the defender within r - delta - rho of the centre
before the attacker can reach T at all) is the special case p = c checked at the
attacker's earliest arrival anywhere; the aimed guard only asks the defender to be
near each boundary point by the time the attacker can be there.

The check is exact up to a bound: phi is (1 + v_d / v_a)-Lipschitz in x (t_x is
1 / v_a-Lipschitz and x_d(.) moves at speed <= v_d), so the largest phi over N boundary
samples plus (1 + v_d / v_a) times the largest distance from a boundary point to its
nearest sample bounds phi everywhere. Two coarse passes (COARSE / 4, then COARSE
samples) prune the aims (a sample that fails refutes the aim exactly) and accept the
pairs whose bounded slack is already >= 0; the others get FINE samples.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachavoid.continuous.model import geometry as geo

__all__ = ["AIM_DIRECTIONS", "COARSE", "FINE", "boundary_samples", "aim_points", "aimed_guard", "aimed_guard_aim"]

#: Fixed directions from the centre at which aims are tried (besides toward each robot).
AIM_DIRECTIONS = 8
#: Boundary samples of the pruning pass and of the bounded pass.
COARSE, FINE = 48, 720


def boundary_samples(tgt: geo.TargetShape, n: int) -> tuple[np.ndarray, float]:
    """About ``n`` points of the target's boundary and the largest distance from a boundary point to the nearest one."""
    if not tgt.is_polygon:
        ang = 2 * np.pi * np.arange(n) / n
        pts = np.asarray(tgt.centre, float) + tgt.rho * np.column_stack([np.cos(ang), np.sin(ang)])
        return pts, 2 * tgt.rho * np.sin(np.pi / (2 * n))
    v = np.asarray(tgt.region.exterior.coords, float)[:-1]
    w = np.roll(v, -1, axis=0)
    length = np.hypot(*(w - v).T)
    per = np.maximum(1, np.ceil(n * length / max(length.sum(), 1e-300)).astype(int))
    pts = np.vstack([v[i] + np.arange(k)[:, None] / k * (w[i] - v[i]) for i, k in enumerate(per)])
    return pts, float(np.max(length / per)) / 2


def _cover_radius(tgt: geo.TargetShape, p: np.ndarray) -> np.ndarray:
    """max over x in T of |x - p| for aims p (..., 2)."""
    if not tgt.is_polygon:
        return np.hypot(p[..., 0] - tgt.centre[0], p[..., 1] - tgt.centre[1]) + tgt.rho
    v = np.asarray(tgt.region.exterior.coords, float)[:-1]
    return np.max(np.hypot(p[..., None, 0] - v[:, 0], p[..., None, 1] - v[:, 1]), axis=-1)


def aim_points(sc: Any, xa: np.ndarray, ya: np.ndarray, xd: np.ndarray, yd: np.ndarray) -> np.ndarray:
    """Candidate aims (n, K, 2): the centre, and the centre moved toward each robot and in AIM_DIRECTIONS fixed directions.

    Each move goes as far as keeps T within R = r - delta of the aim (closed form per
    vertex for a polygon), less 10^-9 L; aims that still fail the cover test are set
    back to the centre.
    """
    tgt = geo.target_shape(sc)
    R = sc.capture_radius - geo.slack(sc)
    c = np.asarray(tgt.centre, float)
    n = len(xa)
    ang = 2 * np.pi * np.arange(AIM_DIRECTIONS) / AIM_DIRECTIONS
    dirs = [np.stack([xa - c[0], ya - c[1]], -1), np.stack([xd - c[0], yd - c[1]], -1)]
    dirs += [np.broadcast_to([np.cos(t), np.sin(t)], (n, 2)) for t in ang]
    u = np.stack(dirs, 1)
    u = u / np.maximum(np.hypot(u[..., 0], u[..., 1]), 1e-300)[..., None]
    if not tgt.is_polygon:
        reach = np.full(u.shape[:-1], max(R - tgt.rho, 0.0))
    else:
        w = np.asarray(tgt.region.exterior.coords, float)[:-1] - c
        b = u[..., None, 0] * w[:, 0] + u[..., None, 1] * w[:, 1]
        disc = b * b - np.sum(w * w, -1) + R * R
        reach = np.min(np.where(disc >= 0, b + np.sqrt(np.maximum(disc, 0.0)), 0.0), -1).clip(0.0)
    reach = np.maximum(reach - 1e-9 * geo.domain_size(sc), 0.0)
    p = c + reach[..., None] * u
    p = np.where((_cover_radius(tgt, p) <= R)[..., None], p, c)
    return np.concatenate([np.broadcast_to(c, (n, 1, 2)), p], 1)


def _phi_max(sc: Any, start: np.ndarray, xd: np.ndarray, aims: np.ndarray, X: np.ndarray) -> np.ndarray:
    """max over the samples X of phi for each pair and aim: (n, K)."""
    va, vd, theta = float(sc.attacker_speed), float(sc.defender_speed), geo.time_slack(sc)
    ta = np.maximum(np.hypot(X[None, :, 0] - start[:, None, 0], X[None, :, 1] - start[:, None, 1]) / va - theta, 0)
    g = aims - xd[:, None, :]
    L = np.hypot(g[..., 0], g[..., 1])
    u = g / np.where(L > 0, L, 1.0)[..., None]
    s = np.minimum(vd * ta[:, None, :], L[..., None])  # (n, K, N) arc length reached by t_x
    px = xd[:, None, None, 0] + s * u[..., None, 0]
    py = xd[:, None, None, 1] + s * u[..., None, 1]
    return np.max(np.hypot(X[None, None, :, 0] - px, X[None, None, :, 1] - py), axis=-1)


def _evaluate(sc: Any, start: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A bounded slack r - delta - sup phi of the aim chosen per pair (-inf where none works) and its index.

    Each sample count (COARSE / 4, COARSE, then FINE) refutes aims exactly (a sample
    that fails) and accepts a pair as soon as its best aim's bounded slack is >= 0 at
    that count; FINE samples are tried aim by aim, in the order of the coarse largest phi.
    """
    tgt = geo.target_shape(sc)
    R = sc.capture_radius - geo.slack(sc)
    k = float(sc.defender_speed) / float(sc.attacker_speed)
    aims = aim_points(sc, start[:, 0], start[:, 1], xd[:, 0], xd[:, 1])
    coarse = np.where(_cover_radius(tgt, aims) <= R, 0.0, np.inf)
    best, which = np.full(len(start), -np.inf), np.full(len(start), -1)
    for count in (COARSE // 4, COARSE):
        Xc, gap = boundary_samples(tgt, count)
        rows = np.nonzero((best < 0) & (coarse <= R).any(1))[0]
        for lo in range(0, rows.size, 2048):
            idx = rows[lo:lo + 2048]
            coarse[idx] = np.maximum(coarse[idx], _phi_max(sc, start[idx], xd[idx], aims[idx], Xc))
        j = np.argmin(coarse[rows], 1)
        slack = R - (coarse[rows, j] + (1 + k) * gap)
        ok = slack >= 0
        best[rows[ok]], which[rows[ok]] = slack[ok], j[ok]
    order = np.argsort(coarse, axis=1)
    Xf, gap = boundary_samples(tgt, FINE)
    for j in range(aims.shape[1]):
        cand = order[:, j]
        rows = np.nonzero((best < 0) & (coarse[np.arange(len(start)), cand] <= R))[0]
        for lo in range(0, rows.size, 2048):
            idx = rows[lo:lo + 2048]
            pick = aims[idx, cand[idx]][:, None]
            slack = R - (_phi_max(sc, start[idx], xd[idx], pick, Xf)[:, 0] + (1 + k) * gap)
            better = slack > best[idx]
            best[idx[better]], which[idx[better]] = slack[better], cand[idx[better]]
    return best, which


def aimed_guard(sc: Any, xa: Any, ya: Any, xd: Any, yd: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(holds, slack, aim) at exact start pairs (broadcast shapes; aim (..., 2)).

    Holds where the bounded slack is >= 0, the attacker starts outside T, the speed bound
    is Euclidean, both robots are in the free space and the segment to the aim is free.
    """
    xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
    shape = xa.shape
    start = np.stack([xa.ravel(), ya.ravel()], -1)
    dpos = np.stack([xd.ravel(), yd.ravel()], -1)
    slack = np.full(len(start), -np.inf)
    aim = np.repeat(np.asarray(geo.target_shape(sc).centre, float)[None], len(start), 0)
    if getattr(sc, "speed_bound", "disk") == "disk" and sc.capture_radius - geo.slack(sc) >= 0:
        from reachavoid.continuous.solve.certificates import point_target_distance

        out = point_target_distance(start[:, 0], start[:, 1], geo.target_shape(sc)) > 0
        todo = np.nonzero(out & _may_hold(sc, start, dpos) & geo.in_free_space(sc, start[:, 0], start[:, 1])
                          & geo.in_free_space(sc, dpos[:, 0], dpos[:, 1]))[0]
        if todo.size:
            best, which = _evaluate(sc, start[todo], dpos[todo])
            aims = aim_points(sc, start[todo, 0], start[todo, 1], dpos[todo, 0], dpos[todo, 1])
            got = which >= 0
            aim[todo[got]] = aims[np.nonzero(got)[0], which[got]]
            slack[todo] = best
    ok = (slack >= 0) & _segments_clear(sc, dpos, aim, slack >= 0)
    return ok.reshape(shape), slack.reshape(shape), aim.reshape(shape + (2,))


def _may_hold(sc: Any, start: np.ndarray, xd: np.ndarray) -> np.ndarray:
    """A necessary condition, for every aim: phi <= R at the boundary point nearest the attacker.

    |x - x_d(t_x)| >= |x - x_d| - v_d t_x for every motion from x_d at speed <= v_d.
    """
    from reachavoid.continuous.solve.escape import _nearest_target_points

    x = _nearest_target_points(start[:, 0], start[:, 1], geo.target_shape(sc))
    tx = np.maximum(np.hypot(*(x - start).T) / float(sc.attacker_speed) - geo.time_slack(sc), 0.0)
    return np.hypot(*(x - xd).T) - float(sc.defender_speed) * tx <= sc.capture_radius - geo.slack(sc)


def _segments_clear(sc: Any, a: np.ndarray, b: np.ndarray, where: np.ndarray) -> np.ndarray:
    """The segments [a, b] miss the obstacles' interior (checked only ``where``; True elsewhere)."""
    obs = geo.obstacle_union(sc)
    out = np.ones(len(a), bool)
    if obs is None or not where.any():
        return out
    import shapely

    shapely.prepare(obs)
    idx = np.nonzero(where)[0]
    out[idx] = ~shapely.relate_pattern(shapely.linestrings(np.stack([a[idx], b[idx]], 1)), obs, "T********")
    return out


def aimed_guard_aim(sc: Any, xa: float, ya: float, xd: float, yd: float) -> np.ndarray | None:
    """The aim the guard runs to from one start pair, or None when the aimed guard does not hold."""
    ok, _, aim = aimed_guard(sc, np.array([xa]), np.array([ya]), np.array([xd]), np.array([yd]))
    return aim[0] if bool(ok[0]) else None
