"""The attacker's certificate: the sure escape E (docs/SEMANTICS.md, "The attacker's certificate").

**Theorem (sure escape).** Let P be a path in the free space F from x_a into the
target T, of length l, with P(s) its point at arc length s, and let the attacker run
it at full speed: x_a(t) = P(v_a t) until t_E = l / v_a, when it is in T. Every
defender trajectory with speed <= v_d (observing anything, moving continuously)
has |x_d(t) - x_d(0)| <= v_d t: the Euclidean distance bounds every path, with or
without obstacles. With

    m = min over t in [0, t_E] of |P(v_a t) - x_d(0)| - r - v_d t,

|x_a(t) - x_d(t)| >= r + m on [0, t_E]. If m > 0 there is no capture before or at
the entry: the attacker wins. The tool claims it when m >= delta (the scenario's
slack): the run survives any error below delta of either robot's position, and any
delay below delta / (v_a + v_d). The attacker's plan does not look at the defender,
so the sampling period gives it nothing and takes nothing from it. Under the box
speed bound the attacker still runs at Euclidean speed v_a (|u|_inf <= |u|_2) and
the defender's Euclidean reach is sqrt(2) v_d t.

The paths tried (:func:`best_escape` keeps the one with the largest m): the
straight segment to the nearest point of T when it is free (always in an open
convex domain), else the shortest free path to the target's centre over the
visibility graph of the obstacles' vertices, cut at its first entry into T; and the
straight segments to other points of T (AIMS points on a disk's rim, a polygon's
vertices and edge midpoints) whose bounding box misses every obstacle's. Every run
ends delta / 2 inside T (toward the centre), so that round-off cannot make it end a
hair outside (the margin is computed for the path as run).

m is computed in closed form leg by leg: on a leg from point a (relative to x_d(0))
along the unit u, started at time t_i, f(s) = |a + s u| - (v_d / v_a) s - v_d t_i - r
is convex in s, with its minimum at s* = k p / sqrt(1 - k^2) - a.u (k = v_d / v_a < 1,
p = |a x u|), clipped to the leg; for k >= 1 it is non-increasing (minimum at the end).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.solve.legs import bbox_clear, leg_margin

__all__ = ["escape_paths", "best_escape", "best_team_escape", "polyline_margin", "escape_margin", "attacker_wins", "AIMS"]

#: Points on the rim of a disk target that the attacker's straight runs also try.
AIMS = 32


def _nearest_target_points(x: np.ndarray, y: np.ndarray, tgt: geo.TargetShape) -> np.ndarray:
    """The nearest point of T to each (x, y) (the point itself inside T), shape (n, 2)."""
    import shapely

    p = np.stack([x, y], -1)
    if not tgt.is_polygon:
        c = np.asarray(tgt.centre, float)
        d = p - c
        n = np.hypot(d[:, 0], d[:, 1])
        inside = n <= tgt.rho
        scale = np.where(inside, 1.0, tgt.rho / np.where(n > 0, n, 1.0))
        return np.where(inside[:, None], p, c + d * scale[:, None])
    lines = shapely.shortest_line(shapely.points(p), tgt.region)
    return shapely.get_coordinates(lines).reshape(-1, 2, 2)[:, 1]


def _segments_free(a: np.ndarray, b: np.ndarray, obs: Any) -> np.ndarray:
    """Segments [a, b] that miss the obstacles' interior (the domain is convex).

    The exact DE-9IM test runs only where the segment's bounding box meets an obstacle's.
    """
    import shapely

    out = np.ones(len(a), bool)
    if obs is None or len(a) == 0:
        return out
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    near = np.zeros(len(a), bool)
    for ox0, oy0, ox1, oy1 in shapely.bounds(shapely.get_parts(obs)):
        near |= (lo[:, 0] < ox1) & (hi[:, 0] > ox0) & (lo[:, 1] < oy1) & (hi[:, 1] > oy0)
    if near.any():
        shapely.prepare(obs)
        lines = shapely.linestrings(np.stack([a[near], b[near]], 1))
        out[near] = ~shapely.relate_pattern(lines, obs, "T********")
    return out


def _visibility(sc: Any, obs: Any, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Obstacle vertices in the domain, their shortest free distance to ``goal`` and the next node (-1: goal)."""
    from scipy.sparse.csgraph import dijkstra
    from shapely.geometry import Point, Polygon

    dom = Polygon(sc.domain)
    nodes = np.array([v for o in sc.obstacles for v in o if dom.covers(Point(v))], float).reshape(-1, 2)
    pts = np.vstack([nodes, goal[None]])
    n = len(pts)
    i, j = np.triu_indices(n, 1)
    free = _segments_free(pts[i], pts[j], obs)
    w = np.full((n, n), np.inf)
    length = np.hypot(*(pts[i] - pts[j]).T)
    w[i[free], j[free]] = length[free]
    w[j[free], i[free]] = length[free]
    np.fill_diagonal(w, 0.0)
    dist, pred = dijkstra(np.where(np.isfinite(w), w, 0.0), directed=False, indices=n - 1,
                          return_predecessors=True, min_only=False)
    nxt = np.where(pred[:-1] == n - 1, -1, pred[:-1])
    return nodes, dist[:-1], nxt


def _inward(p: np.ndarray, c: np.ndarray, depth: float) -> np.ndarray:
    """Points of T moved ``depth`` toward the interior point c (at most to c): still in T, by convexity."""
    d = c - p
    n = np.hypot(d[..., 0], d[..., 1])
    f = np.minimum(1.0, depth / np.where(n > 0, n, 1.0))
    return p + d * f[..., None]


def _cut_at_entry(path: np.ndarray, tgt: geo.TargetShape, depth: float) -> np.ndarray:
    """The polyline up to its first point in T, moved ``depth`` on toward the centre (the rest repeats it)."""
    import shapely

    out = path.copy()
    for k in range(len(path) - 1):
        a, b = path[k], path[k + 1]
        hit: np.ndarray | None
        if tgt.is_polygon:
            inter = shapely.intersection(shapely.linestrings([a, b]), tgt.region)
            hit = None if inter.is_empty else min(shapely.get_coordinates(inter),
                                                  key=lambda q: float(np.hypot(*(q - a))))
        else:
            hit = _disk_entry(a, b, np.asarray(tgt.centre, float), tgt.rho)
        if hit is not None:
            out[k + 1:] = _inward(np.asarray(hit, float), np.asarray(tgt.centre, float), depth)
            return out
    return out


def _disk_entry(a: np.ndarray, b: np.ndarray, c: np.ndarray, rho: float) -> np.ndarray | None:
    w, d = a - c, b - a
    c0 = float(w @ w) - rho * rho
    if c0 <= 0:
        return a
    qa, qb = float(d @ d), 2.0 * float(w @ d)
    disc = qb * qb - 4 * qa * c0
    if qa == 0.0 or disc < 0:
        return None
    s = (-qb - np.sqrt(disc)) / (2 * qa)
    return a + s * d if 0.0 <= s <= 1.0 else None


def _tails(nodes: np.ndarray, nxt: np.ndarray, goal: np.ndarray, tgt: geo.TargetShape,
           depth: float) -> np.ndarray:
    """Per node, its shortest route to the goal cut at the first entry into T, padded to len(nodes) + 1 points."""
    out = np.repeat(goal[None, None], len(nodes), 0).repeat(len(nodes) + 1, 1)
    for v0 in range(len(nodes)):
        route: list[np.ndarray] = []
        v = v0
        while v >= 0 and len(route) <= len(nodes):
            route.append(nodes[v])
            v = nxt[v]
        route.append(goal)
        pts = np.array(route + [goal] * (len(nodes) + 1 - len(route)))
        out[v0] = _cut_at_entry(pts, tgt, depth)
    return out


def _detours(sc: Any, start: np.ndarray, obs: Any, depth: float) -> tuple[np.ndarray, np.ndarray]:
    """Visibility-graph runs (n, m + 2, 2) from blocked starts, and whether one exists."""
    import shapely

    tgt = geo.target_shape(sc)
    goal = np.asarray(tgt.centre, float)
    nodes, dist, nxt = _visibility(sc, obs, goal)
    n, m = len(start), len(nodes)
    if m == 0:
        return np.repeat(start[:, None], 2, 1), np.zeros(n, bool)
    vis = _segments_free(np.repeat(start, m, 0), np.tile(nodes, (n, 1)), obs).reshape(n, m)
    cost = np.where(vis, np.hypot(*(start[:, None] - nodes[None]).transpose(2, 0, 1)) + dist[None], np.inf)
    best = np.argmin(cost, axis=1)
    found = np.isfinite(cost[np.arange(n), best])
    paths = np.concatenate([start[:, None], _tails(nodes, nxt, goal, tgt, depth)[best]], 1)
    first = shapely.linestrings(paths[:, :2])
    enters = np.nonzero(shapely.intersects(first, tgt.region) if tgt.is_polygon else
                        shapely.distance(first, shapely.points(goal)) <= tgt.rho)[0]
    for k in enters:  # the first leg already enters T (rare): cut it there
        paths[k] = _cut_at_entry(paths[k], tgt, depth)
    return paths, found


def escape_paths(sc: Any, xa: np.ndarray, ya: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The attacker's run for each start: polylines (n, K, 2), padded by repeating the end, and found (n,)."""
    tgt = geo.target_shape(sc)
    xa, ya = np.asarray(xa, float).ravel(), np.asarray(ya, float).ravel()
    start = np.stack([xa, ya], -1)
    depth = geo.slack(sc) / 2  # end inside T, so that round-off cannot miss it
    end = _nearest_target_points(xa, ya, tgt)
    end = np.where(np.all(end == start, -1)[:, None], end, _inward(end, np.asarray(tgt.centre, float), depth))
    obs = geo.obstacle_union(sc)
    found = _segments_free(start, end, obs)
    paths = np.stack([start, end], 1)
    blocked = np.nonzero(~found)[0]
    if blocked.size:
        detour, ok = _detours(sc, start[blocked], obs, depth)
        K = detour.shape[1]
        paths = np.concatenate([paths, np.repeat(paths[:, -1:], K - 2, 1)], 1)
        paths[blocked] = detour
        found[blocked] = ok
    return paths, found


def polyline_margin(paths: np.ndarray, xd: np.ndarray, v_a: float, v_d: float, r: float) -> np.ndarray:
    """min over the run of |P(v_a t) - x_d| - r - v_d t for polylines (n, K, 2) and defender points (n, 2)."""
    a0, b0 = paths[:, :-1], paths[:, 1:]
    seg = b0 - a0
    length = np.hypot(seg[..., 0], seg[..., 1])
    s0 = np.concatenate([np.zeros((len(paths), 1)), np.cumsum(length, 1)[:, :-1]], 1)
    u = seg / np.where(length > 0, length, 1.0)[..., None]
    a = a0 - xd[:, None, :]
    par = np.sum(a * u, -1)
    perp = np.abs(a[..., 0] * u[..., 1] - a[..., 1] * u[..., 0])
    k = v_d / v_a
    if k < 1:
        s_star = np.clip(k * perp / np.sqrt(1 - k * k) - par, 0.0, length)
    else:
        s_star = length
    cands = np.stack([np.zeros_like(length), s_star, length], -1)
    pos = a[..., None, :] + cands[..., None] * u[..., None, :]
    f = np.hypot(pos[..., 0], pos[..., 1]) - k * (s0[..., None] + cands) - r
    return np.min(f.reshape(len(paths), -1), axis=1)


def _aim_points(tgt: geo.TargetShape, depth: float, n: int = AIMS) -> np.ndarray:
    """Other points of T to run at: ``n`` on the rim of a disk, the vertices and edge midpoints of a polygon.

    Each is moved ``depth`` toward the centre (still in T, by convexity).
    """
    c = np.asarray(tgt.centre, float)
    if not tgt.is_polygon:
        if tgt.rho <= depth:
            return c[None]
        ang = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        return c + (tgt.rho - depth) * np.column_stack([np.cos(ang), np.sin(ang)])
    V = np.asarray(tgt.region.exterior.coords, float)[:-1]
    pts = np.vstack([V, (V + np.roll(V, -1, 0)) / 2])
    return _inward(pts, c, depth)


def best_escape(sc: Any, xa: Any, ya: Any, xd: Any, yd: Any) -> tuple[np.ndarray, np.ndarray]:
    """The best run per start pair and its margin m: paths (n, K, 2) and m (n,), flattened.

    Candidates: the run of :func:`escape_paths`, and, where that run does not already
    have m >= delta, straight runs to the points of :func:`_aim_points` whose bounding
    box misses every obstacle; m is the largest over the runs tried, -inf where no
    free path to T exists.
    """
    xa, ya, xd, yd = (a.ravel() for a in np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd))))
    return best_team_escape(sc, xa, ya, [(xd, yd, sc.defender_speed)])


def _reach_speed(sc: Any, v: float) -> float:
    """The Euclidean speed bounding a defender's reach (sqrt(2) v under the box bound)."""
    return v * (np.sqrt(2.0) if getattr(sc, "speed_bound", "disk") == "box" else 1.0)


def best_team_escape(sc: Any, xa: Any, ya: Any, defenders: list[tuple[Any, Any, float]],
                     bend: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """The best run per start against several defenders (xd_i, yd_i, v_i): paths (n, K, 2), m (n,).

    All coordinates are arrays of the same size (flattened).

    One run for all defenders (the attacker's run is open-loop): m = min over i of the
    run's margin against defender i (docs/SEMANTICS.md, "Several defenders in the
    continuous game"), maximised over the same candidate runs as :func:`best_escape`;
    where ``bend`` (a boolean mask, default none) holds, m < delta after them and some
    defender is slower than the attacker, also over the bent runs of
    :mod:`reachavoid.continuous.solve.bent`.
    """
    xa, ya = np.asarray(xa, float).ravel(), np.asarray(ya, float).ravel()
    dps = [(np.stack([np.asarray(x, float).ravel(), np.asarray(y, float).ravel()], -1), _reach_speed(sc, v))
           for x, y, v in defenders]
    uniq, inv = np.unique(np.stack([xa, ya], -1), axis=0, return_inverse=True)
    paths, found = escape_paths(sc, uniq[:, 0], uniq[:, 1])  # a slice repeats one attacker start
    paths, found = paths[inv.ravel()], found[inv.ravel()]
    r, v_a = sc.capture_radius, sc.attacker_speed
    m = np.min([polyline_margin(paths, dp, v_a, v, r) for dp, v in dps], axis=0)
    m = np.where(found, m, -np.inf)
    best = np.full(len(m), -1)
    start = np.stack([xa, ya], -1)
    outside = np.any(paths[:, -1] != start, -1)  # a start inside T enters at t = 0: nothing is better
    obs = geo.obstacle_union(sc)
    aims = _aim_points(geo.target_shape(sc), geo.slack(sc) / 2)
    todo = np.nonzero(outside & (m < geo.slack(sc)))[0]  # the others are claimed by the first run already
    st, mt, bt = start[todo], m[todo], best[todo]
    for j, aim in enumerate(aims):
        end = np.broadcast_to(aim, st.shape)
        mc = np.min([leg_margin(st, end, dp[todo], v / v_a, r) for dp, v in dps], axis=0)
        better = (mc > mt) & bbox_clear(st, end, obs)
        bt = np.where(better, j, bt)
        mt = np.where(better, mc, mt)
    m[todo], best[todo] = mt, bt
    sel = np.nonzero(best >= 0)[0]
    paths[sel, 0] = start[sel]
    paths[sel, 1:] = aims[best[sel]][:, None]
    if bend is not None and min(v for _, v in dps) < v_a:
        paths, m = _bend(sc, start, dps, aims, np.asarray(bend, bool).ravel() & outside & (m < geo.slack(sc)),
                         paths, m)
    return paths, m


def _bend(sc: Any, start: np.ndarray, dps: list[tuple[np.ndarray, float]], aims: np.ndarray, todo: np.ndarray,
          paths: np.ndarray, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where ``todo``, replace the run by the best bent run if its margin is larger (paths padded to 3 points)."""
    from reachavoid.continuous.solve.bent import bent_escapes

    idx = np.nonzero(todo)[0]
    if idx.size == 0:
        return paths, m
    bp, bm = bent_escapes(sc, start[idx], [(xd[idx], v) for xd, v in dps], aims)
    if paths.shape[1] < 3:
        paths = np.concatenate([paths, np.repeat(paths[:, -1:], 3 - paths.shape[1], 1)], 1)
    better = bm > m[idx]
    k = idx[better]
    paths[k, :3] = bp[better]
    paths[k, 3:] = bp[better, 2:3]
    m = m.copy()
    m[k] = bm[better]
    return paths, m


def escape_margin(sc: Any, xa: Any, ya: Any, xd: Any, yd: Any, bend: Any = None) -> np.ndarray:
    """The margin m of the best sure escape for start pairs (broadcast); -inf where no free path to T exists.

    ``bend``: pairs (broadcast to the same shape) where bent runs are tried too.
    """
    arrs = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
    shape = arrs[0].shape
    xa, ya, xd, yd = (a.ravel() for a in arrs)
    mask = None if bend is None else np.broadcast_to(np.asarray(bend, bool), shape).ravel()
    return best_team_escape(sc, xa, ya, [(xd, yd, sc.defender_speed)], mask)[1].reshape(shape)


def attacker_wins(sc: Any, xa: Any, ya: Any, xd: Any, yd: Any, bend: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """(claimed, margin): the sure escape holds with margin >= delta, both points in the free space.

    ``bend``: where bent runs are tried too (default nowhere; :func:`escape_margin`).
    """
    m = escape_margin(sc, xa, ya, xd, yd, bend)
    free = geo.in_free_space(sc, xa, ya) & geo.in_free_space(sc, xd, yd)
    return (m >= geo.slack(sc)) & free, m
