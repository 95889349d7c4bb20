"""Terminal certificates: analytic defender wins the finite game may treat as won.

**Lemma (guard, with slack).** Let delta > 0 and theta > 0 be the scenario's slacks
(:func:`geometry.slack`, :func:`geometry.time_slack`), let the target T lie in the
closed disk of centre c and radius rho, with rho <= r - delta, s = r - delta - rho,
and let the segment from x_d to c lie in the free space. If

    (|c - x_d| - s)^+ / v_d  <=  dist(x_a, T) / v_a - theta,

then the defender that moves straight to c at full speed and stays there wins, with
every entry of the attacker into T at distance <= r - delta from it, even if it
starts its run up to theta late.

*Proof.* Its distance to c decreases at rate v_d until it is 0, so from the time
t_d = (|c - x_d| - s)^+ / v_d (+ theta if late) on, |x_d(t) - c| <= s. An attacker
with speed <= v_a needs at least dist(x_a, T) / v_a >= t_d + theta to enter T (the
Euclidean distance bounds every path, obstacles or not). When it enters T at time
t, |x_a(t) - x_d(t)| <= rho + s = r - delta < r: a capture, with room delta. []

For a box pair (A, D) the certificate holds for every point pair when
``defender_time[D] <= attacker_time[A] - theta`` with ``defender_time[D]`` =
(max_{x in D} |c - x| - s)^+ / v_d (infinite unless conv(D u {c}) misses
the obstacles' interior, which contains every segment from D to c) and
``attacker_time[A]`` = min_{x in A} dist(x, T) / v_a (exact box distances).
The lemma does not apply when rho > r - delta (:func:`guard_obstruction`).

Under the box speed bound (|u|_inf <= v) the same lemma holds with the
defender's time of :func:`boxbound.guard_time_box` (straight at full box speed)
and the attacker's time dist_inf(x_a, T) / v_a (docs/SEMANTICS.md, "The box
speed bound").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.continuous.model import geometry as geo

__all__ = ["Guard", "guard_data", "box_target_distance", "point_target_distance", "point_guard",
           "guard_obstruction"]


def guard_obstruction(sc: Any) -> str | None:
    """Why the guard lemma cannot apply to a scenario (one line naming the parameter), or None."""
    tgt = geo.target_shape(sc)
    r, delta = sc.capture_radius, geo.slack(sc)
    if tgt.rho <= r - delta:
        return None
    what = "target_radius" if not tgt.is_polygon else "the target polygon (its enclosing radius)"
    return (f"no guard certificate: the target's radius {tgt.rho:g} exceeds capture_radius - slack = "
            f"{r - delta:.9g}; reduce {what} below that or raise capture_radius")


@dataclass(frozen=True)
class Guard:
    """The guard certificate's data: aim point, radius, per-cell times.

    ``applicable`` is False when rho > r - delta (no guard position covers the target
    with the slack). Cell times are in the abstraction's cell index; ``margin`` is
    the time slack theta subtracted from the attacker's side of every comparison.
    """

    centre: tuple[float, float]
    rho: float
    applicable: bool
    defender_time: np.ndarray
    attacker_time: np.ndarray
    margin: float

    def holds(self, a: np.ndarray, d: np.ndarray) -> np.ndarray:
        """The certificate for attacker cells ``a`` and defender cells ``d`` (broadcast)."""
        if not self.applicable:
            return np.zeros(np.broadcast(a, d).shape, bool)
        return self.defender_time[d] <= self.attacker_time[a] - self.margin


def box_target_distance(boxes: np.ndarray, tgt: geo.TargetShape) -> np.ndarray:
    """min over x in each box of dist(x, T)."""
    import shapely

    if not tgt.is_polygon:
        return np.maximum(geo.dmin_box_point(boxes, tgt.centre) - tgt.rho, 0.0)
    return shapely.distance(shapely.box(*np.asarray(boxes, float).T), tgt.region)


def point_target_distance(x: np.ndarray, y: np.ndarray, tgt: geo.TargetShape) -> np.ndarray:
    """dist(p, T) for points p = (x, y)."""
    import shapely

    if not tgt.is_polygon:
        return np.maximum(np.hypot(x - tgt.centre[0], y - tgt.centre[1]) - tgt.rho, 0.0)
    return shapely.distance(shapely.points(np.asarray(x, float), np.asarray(y, float)), tgt.region)


def guard_data(sc: Any, boxes: np.ndarray, defender: np.ndarray, scale: float, obs: Any) -> Guard:
    """The guard certificate for the cells of an abstraction."""
    tgt = geo.target_shape(sc)
    r, rho = sc.capture_radius - geo.slack(sc), tgt.rho  # r - delta: docs/SEMANTICS.md, "Slack"
    box = getattr(sc, "speed_bound", "disk") == "box"
    if box:  # docs/SEMANTICS.md, "The box speed bound": L-inf times (module boxbound)
        from reachavoid.continuous.model import boxbound as bb

        dtime = bb.guard_time_box(boxes, tgt.centre, max(r - rho, 0.0), sc.defender_speed)
    else:
        dmax = geo.dmax_box_point(boxes, tgt.centre)
        dtime = np.maximum(dmax - (r - rho), 0.0) / sc.defender_speed
    clear = defender.copy()
    if obs is not None:
        idx = np.nonzero(defender)[0]
        pts = np.concatenate([geo.box_corners(boxes[idx]),
                              np.broadcast_to(np.array(tgt.centre), (idx.size, 1, 2))], 1)
        clear[idx] = geo.hulls_clear(pts, obs)
    dtime = np.where(clear, dtime, np.inf)
    atime = (bb.box_target_distance_inf(boxes, tgt) if box else box_target_distance(boxes, tgt)) / sc.attacker_speed
    return Guard(tgt.centre, rho, rho <= r, dtime, atime, geo.time_slack(sc))


def point_guard(sc: Any, xa: np.ndarray, ya: np.ndarray, xd: np.ndarray, yd: np.ndarray) -> np.ndarray:
    """The guard lemma at exact start points (vectorized); False where it does not apply."""

    tgt = geo.target_shape(sc)
    xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
    r, rho = sc.capture_radius - geo.slack(sc), tgt.rho  # r - delta: docs/SEMANTICS.md, "Slack"
    if rho > r:
        return np.zeros(xa.shape, bool)
    margin = geo.time_slack(sc)
    if getattr(sc, "speed_bound", "disk") == "box":  # docs/SEMANTICS.md, "The box speed bound"
        from reachavoid.continuous.model import boxbound as bb

        dtime = bb.point_guard_time_box(xd, yd, tgt.centre, r - rho, sc.defender_speed)
        atime = bb.point_target_distance_inf(xa, ya, tgt) / sc.attacker_speed
    else:
        dtime = np.maximum(np.hypot(xd - tgt.centre[0], yd - tgt.centre[1]) - (r - rho), 0.0) / sc.defender_speed
        atime = point_target_distance(xa, ya, tgt) / sc.attacker_speed
    ok = dtime <= atime - margin
    obs = geo.obstacle_union(sc)
    if obs is not None and ok.any():
        import shapely

        idx = np.nonzero(ok.ravel())[0]
        seg = np.stack([np.stack([xd.ravel()[idx], yd.ravel()[idx]], -1),
                        np.broadcast_to(np.array(tgt.centre), (idx.size, 2))], 1)
        shapely.prepare(obs)
        flat = ok.ravel().copy()
        flat[idx] = ~shapely.relate_pattern(shapely.linestrings(seg), obs, "T********")
        ok = flat.reshape(ok.shape)
    return ok
