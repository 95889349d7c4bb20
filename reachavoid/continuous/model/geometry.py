"""Exact planar geometry of the continuous game: free space, target, boxes.

Every cell of the abstraction is an axis-aligned box ``(x0, y0, x1, y1)``, so the
distances the soundness argument needs are closed forms (vectorized over numpy
arrays). For boxes P, Q and a point c:

* ``dmin(P, Q)`` = |(gap_x, gap_y)| with gap = max(Q0 - P1, P0 - Q1, 0) per axis;
* ``dmax(P, Q)`` = |(max(P1 - Q0, Q1 - P0), ...)|, the largest distance between a
  point of P and a point of Q (attained at a pair of vertices);
* ``dmax_to(P, Q)`` = max over p in P of dist(p, Q): dist(., Q) is convex, so the
  maximum is attained at a vertex of P (checked over the four vertices).

The free space is F = domain minus the interior of the union of the obstacles (a
robot may touch an obstacle's boundary). Comparisons that decide soundness carry a
margin :data:`EPS` times the domain's size, always in the safe direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "EPS",
    "SLACK_REL",
    "domain_size",
    "slack",
    "time_slack",
    "TargetShape",
    "free_space",
    "in_free_space",
    "target_shape",
    "dmin_box_point",
    "dmax_box_point",
    "dmin_box_box",
    "dmax_box_box",
    "dmax_box_box_sq",
    "dmax_to_box",
    "hulls_clear",
    "defender_move_ok",
]

#: Relative round-off margin of geometric predicates (times the domain's size).
EPS = 1e-9

#: The default spatial slack of every certificate, relative to the domain's size
#: (docs/SEMANTICS.md, "Slack"): 1000 times the controller's checked tolerance.
SLACK_REL = 1e-6


def domain_size(sc: Any) -> float:
    """L: the longer side of the domain's bounding box."""
    xs = [float(p[0]) for p in sc.domain]
    ys = [float(p[1]) for p in sc.domain]
    return max(max(xs) - min(xs), max(ys) - min(ys))


def slack(sc: Any) -> float:
    """The spatial slack delta > 0 of every certificate: ``sc.slack``, else ``SLACK_REL * L``.

    Every capture a certificate promises is at distance <= r - delta, every planned
    defender move is <= v_d tau - delta long, every attacker reach and touch is
    over-approximated by delta, and every attacker escape keeps distance >= r + delta
    (docs/SEMANTICS.md, "Slack").
    """
    given = getattr(sc, "slack", None)
    return float(given) if given is not None else SLACK_REL * domain_size(sc)


def time_slack(sc: Any) -> float:
    """theta = delta / max(v_a, v_d): the time in which no robot moves more than delta."""
    speeds = getattr(sc, "speeds", None) or (sc.attacker_speed, sc.defender_speed)
    return slack(sc) / max(sc.attacker_speed, *speeds)


@dataclass(frozen=True)
class TargetShape:
    """The target as the certificates see it.

    ``centre`` and ``rho``: a disk that contains the target (the target itself for a
    disk target; for a convex polygon, a centre inside it and the largest vertex
    distance from it). ``region``: the polygon target itself, or for a disk a
    polygon that circumscribes it (used only to validate the placement; distances
    to a disk are computed exactly from ``centre`` and ``rho``).
    """

    centre: tuple[float, float]
    rho: float
    region: Any
    is_polygon: bool


def free_space(sc: Any) -> tuple[Any, Any]:
    """The domain and the free space (shapely geometries) of a ContinuousScenario."""
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    dom = Polygon(sc.domain)
    if not sc.obstacles:
        return dom, dom
    return dom, dom.difference(unary_union([Polygon(o) for o in sc.obstacles]))


def obstacle_union(sc: Any) -> Any:
    """The union of the obstacles (shapely geometry), or None without obstacles."""
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    if not sc.obstacles:
        return None
    return unary_union([Polygon(o) for o in sc.obstacles])


def in_free_space(sc: Any, x: Any, y: Any) -> np.ndarray:
    """Whether points lie in the closed free space: in the (convex) domain, in no obstacle's interior."""
    import shapely

    x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
    v = np.asarray(sc.domain, float)
    w = np.roll(v, -1, axis=0)
    area2 = float(np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]))
    sign = 1.0 if area2 > 0 else -1.0
    ok = np.ones(x.shape, bool)
    for (ax, ay), (bx, by) in zip(v, w):
        ok &= sign * ((bx - ax) * (y - ay) - (by - ay) * (x - ax)) >= 0
    obs = obstacle_union(sc)
    if obs is not None and ok.any():
        shapely.prepare(obs)
        ok &= ~shapely.contains_xy(obs, x, y)
    return ok


def target_shape(sc: Any) -> TargetShape:
    """The target of a ContinuousScenario as a containing disk and an exact region."""
    import shapely
    from shapely.geometry import Point, Polygon

    if not sc.target_is_polygon:
        c = (float(sc.target[0]), float(sc.target[1]))
        rho = float(sc.target_radius)
        # a polygon circumscribing the disk (buffer() alone inscribes it), so that
        # "the target misses the obstacles" is checked on an outer bound
        region = Point(c).buffer(rho / math.cos(math.pi / 256), 64) if rho > 0 else Point(c)
        return TargetShape(c, rho, region, False)
    poly = Polygon(sc.target)
    circle = shapely.minimum_bounding_circle(poly)
    cen = circle.centroid
    c = (float(cen.x), float(cen.y))
    if not poly.covers(Point(c)):  # the centre must lie in the (convex) target; fall back to a vertex mean
        v = np.asarray(sc.target, float)
        c = (float(v[:, 0].mean()), float(v[:, 1].mean()))
    v = np.asarray(sc.target, float)
    rho = float(np.max(np.hypot(v[:, 0] - c[0], v[:, 1] - c[1])))
    return TargetShape(c, rho, poly, True)


def _split(b: np.ndarray) -> tuple[np.ndarray, ...]:
    b = np.asarray(b, float)
    return b[..., 0], b[..., 1], b[..., 2], b[..., 3]


def dmin_box_point(b: np.ndarray, c: tuple[float, float]) -> np.ndarray:
    """The distance from point c to the nearest point of each box."""
    x0, y0, x1, y1 = _split(b)
    gx = np.maximum(np.maximum(x0 - c[0], c[0] - x1), 0.0)
    gy = np.maximum(np.maximum(y0 - c[1], c[1] - y1), 0.0)
    return np.hypot(gx, gy)


def dmax_box_point(b: np.ndarray, c: tuple[float, float]) -> np.ndarray:
    """The distance from point c to the farthest point of each box."""
    x0, y0, x1, y1 = _split(b)
    return np.hypot(np.maximum(np.abs(c[0] - x0), np.abs(c[0] - x1)),
                    np.maximum(np.abs(c[1] - y0), np.abs(c[1] - y1)))


def dmin_box_box(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """min |x - y| over x in box p, y in box q (broadcast)."""
    px0, py0, px1, py1 = _split(p)
    qx0, qy0, qx1, qy1 = _split(q)
    gx = np.maximum(np.maximum(qx0 - px1, px0 - qx1), 0.0)
    gy = np.maximum(np.maximum(qy0 - py1, py0 - qy1), 0.0)
    return np.hypot(gx, gy)


def dmax_box_box(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """max |x - y| over x in box p, y in box q (broadcast)."""
    px0, py0, px1, py1 = _split(p)
    qx0, qy0, qx1, qy1 = _split(q)
    return np.hypot(np.maximum(px1 - qx0, qx1 - px0), np.maximum(py1 - qy0, qy1 - py0))


def dmax_box_box_sq(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The square of :func:`dmax_box_box` (no square root: for threshold tests)."""
    px0, py0, px1, py1 = _split(p)
    qx0, qy0, qx1, qy1 = _split(q)
    dx = np.maximum(px1 - qx0, qx1 - px0)
    dy = np.maximum(py1 - qy0, qy1 - py0)
    return dx * dx + dy * dy


def dmax_to_box(p: np.ndarray, q: np.ndarray, combine: Any = np.hypot) -> np.ndarray:
    """max over x in box p of dist(x, box q): the worst start of a move into q.

    ``combine`` joins the per-axis gaps into the distance: ``np.hypot`` for the
    Euclidean norm, ``np.maximum`` for L-inf (either is convex, so the maximum over
    p is attained at a vertex of p).
    """
    px0, py0, px1, py1 = _split(p)
    qx0, qy0, qx1, qy1 = _split(q)
    out = None
    for vx in (px0, px1):
        gx = np.maximum(np.maximum(qx0 - vx, vx - qx1), 0.0)
        for vy in (py0, py1):
            gy = np.maximum(np.maximum(qy0 - vy, vy - qy1), 0.0)
            d = combine(gx, gy)
            out = d if out is None else np.maximum(out, d)
    assert out is not None
    return out


def hulls_clear(points: np.ndarray, blocked: Any) -> np.ndarray:
    """For each row of ``points`` (n, k, 2): whether conv(points) misses the interior of ``blocked``.

    The test is shapely's DE-9IM pattern ``T********`` (the interiors meet), exact
    on the given coordinates. ``blocked`` None means nothing is blocked.
    """
    import shapely

    pts = np.asarray(points, float)
    n = pts.shape[0]
    if blocked is None or n == 0:
        return np.ones(n, bool)
    hulls = shapely.convex_hull(shapely.multipoints(pts))
    shapely.prepare(blocked)
    return ~shapely.relate_pattern(hulls, blocked, "T********")


def box_corners(b: np.ndarray) -> np.ndarray:
    """The four vertices of each box, shape (..., 4, 2)."""
    x0, y0, x1, y1 = _split(b)
    return np.stack([np.stack([x0, y0], -1), np.stack([x1, y0], -1),
                     np.stack([x1, y1], -1), np.stack([x0, y1], -1)], -2)


def defender_move_ok(d_box: Any, c_box: Any, v_d: float, tau: float, obstacles: Any = None,
                     scale: float = 1.0, norm: str = "disk", slack: float | None = None) -> bool:
    """The defender's move predicate D -> C (the contract with the per-step controller).

    True iff max over p in D of dist(p, C) <= v_d * tau - slack (``slack``: the
    scenario's delta of :func:`slack`; default ``EPS * scale``) and conv(D u C) does
    not meet the interior of the obstacles.
    Then from every p in D the segment to the nearest point of C lies in the free
    space and takes at most tau at speed v_d.

    Parameters
    ----------
    d_box, c_box
        Boxes ``(x0, y0, x1, y1)``.
    obstacles
        A shapely geometry (the union of the obstacles), a list of vertex lists, or None.
    scale
        The domain's size, for the margin (the abstraction passes its own).
    norm
        The speed bound: ``"disk"`` (Euclidean distances) or ``"box"`` (L-inf distances).
    """
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    d = np.asarray(d_box, float)
    c = np.asarray(c_box, float)
    worst = dmax_to_box(d, c, np.maximum) if norm == "box" else dmax_to_box(d, c)  # box: L-inf (boxbound)
    if float(worst) > v_d * tau - (EPS * scale if slack is None else slack):
        return False
    if obstacles is not None and not hasattr(obstacles, "geom_type"):
        obstacles = unary_union([Polygon(o) for o in obstacles]) if len(obstacles) else None
    pts = np.concatenate([box_corners(d), box_corners(c)])[None]
    return bool(hulls_clear(pts, obstacles)[0])
