"""Interception by dominance regions: a terminal certificate at exact start points.

docs/SEMANTICS.md, "Interception (dominance regions)", states and proves the theorem;
in short, with alpha = v_a / v_d <= 1, sigma = v_a tau (what the attacker can move in
one period) and the slack mu = 10^-3 v_a tau + 10^-9 L (L the domain's longer side):

* r_v = r - sigma - mu >= 0 (the capture radius pays for the sampling, with slack mu);
* l0 = |x_a - x_d| > r_v, e = (x_a - x_d) / l0, and the *virtual defender*
  d^ = x_a - (l0 - r_v) e (the defender moved r_v toward the attacker);
* the attacker's dominance region A0 = {x : |x - x_a| <= alpha |x - d^|} (a disk for
  alpha < 1, a half-plane for alpha = 1) keeps the distance
  dist(A0, T) >= sigma + mu from the target (the *dominance slack* is
  dist(A0, T) - sigma - mu >= 0);
* with obstacles: the convex set K = (A0 n Omega) + [-l0, -r_v] e (every place the
  *phantom* defender of the parallel approach can be) projected onto Omega (where the
  real defender is) misses the obstacles' interior (:func:`defender_region`, an outer
  bound). Without obstacles this holds always: the real defender is the phantom's
  projection onto the convex domain.

Then the defender of :mod:`reachavoid.continuous.intercept_control` (parallel approach
against the attacker's positions delayed by one period) wins: the attacker is captured
no later than the virtual capture, and never enters T before it.

Only the Euclidean speed bound is covered (``speed_bound="disk"``) and only
v_d >= v_a: for v_d < v_a the attacker's dominance region contains a neighbourhood of
every point far from the defender, the parallel approach is not available to the
slower defender, and this certificate claims nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.continuous import geometry as geo

__all__ = ["InterceptData", "intercept_data", "dominance_slack", "point_intercept", "free_region",
           "apollonius", "defender_region", "POLYGON_SIDES"]

#: Sides of the polygon circumscribing an Apollonius disk in the free-space test (outer).
POLYGON_SIDES = 64


@dataclass(frozen=True)
class InterceptData:
    """The scenario's constants of the certificate (module docstring)."""

    alpha: float
    sigma: float
    margin: float
    r_virtual: float
    applicable: bool


def intercept_data(sc: Any, tau: float) -> InterceptData:
    """alpha, sigma = v_a tau, the slack mu and r_v; ``applicable`` when the theorem's speed conditions hold."""
    va, vd = float(sc.attacker_speed), float(sc.defender_speed)
    sigma = va * float(tau)
    xs = [p[0] for p in sc.domain]
    ys = [p[1] for p in sc.domain]
    scale = max(max(xs) - min(xs), max(ys) - min(ys))
    mu = 1e-3 * sigma + geo.EPS * scale
    rv = float(sc.capture_radius) - sigma - mu
    ok = va <= vd and rv >= 0 and getattr(sc, "speed_bound", "disk") == "disk"
    return InterceptData(va / vd, sigma, mu, rv, ok)


def apollonius(xa: np.ndarray, ya: np.ndarray, xd: np.ndarray, yd: np.ndarray, rv: float,
               alpha: float) -> dict[str, np.ndarray]:
    """The attacker's dominance region against the virtual defender d^ (vectorized).

    Returns ``l0``, ``ex``, ``ey`` (unit line of sight from the defender to the
    attacker) and ``lh`` = l0 - r_v; for alpha < 1 also ``cx``, ``cy``, ``R`` (the
    disk), for alpha = 1 ``h`` (the half-plane e . x >= h).
    """
    dx, dy = xa - xd, ya - yd
    l0 = np.hypot(dx, dy)
    safe = np.where(l0 > 0, l0, 1.0)
    ex, ey = dx / safe, dy / safe
    lh = l0 - rv
    out = {"l0": l0, "ex": ex, "ey": ey, "lh": lh}
    if alpha < 1:
        k = alpha * alpha / (1 - alpha * alpha)
        out.update(cx=xa + k * lh * ex, cy=ya + k * lh * ey, R=alpha * lh / (1 - alpha * alpha))
    else:
        out["h"] = ex * xa + ey * ya - lh / 2
    return out


def _target_distance(ap: dict[str, np.ndarray], alpha: float, tgt: geo.TargetShape, sc: Any) -> np.ndarray:
    """dist(A0, T) (0 where they meet)."""
    import shapely

    if alpha < 1:
        if tgt.is_polygon:
            dc = shapely.distance(shapely.points(ap["cx"], ap["cy"]), tgt.region)
        else:
            dc = np.maximum(np.hypot(ap["cx"] - tgt.centre[0], ap["cy"] - tgt.centre[1]) - tgt.rho, 0.0)
        return np.maximum(dc - ap["R"], 0.0)
    if tgt.is_polygon:
        v = np.asarray(sc.target, float)
        top = np.max(ap["ex"][..., None] * v[:, 0] + ap["ey"][..., None] * v[:, 1], axis=-1)
    else:
        top = ap["ex"] * tgt.centre[0] + ap["ey"] * tgt.centre[1] + tgt.rho
    return np.maximum(ap["h"] - top, 0.0)


def dominance_slack(sc: Any, tau: float, xa: Any, ya: Any, xd: Any, yd: Any) -> np.ndarray:
    """dist(A0, T) - sigma - mu at exact points (-inf where the theorem's speed or l0 conditions fail).

    The free-space condition is not part of it (:func:`free_region`).
    """
    xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
    data = intercept_data(sc, tau)
    if not data.applicable:
        return np.full(xa.shape, -np.inf)
    ap = apollonius(xa, ya, xd, yd, data.r_virtual, data.alpha)
    dist = _target_distance(ap, data.alpha, geo.target_shape(sc), sc)
    return np.where(ap["lh"] > 0, dist - data.sigma - data.margin, -np.inf)


def free_region(sc: Any, tau: float, xa: float, ya: float, xd: float, yd: float) -> Any:
    """The convex set K of the module docstring (a shapely polygon) for one pair, or None if A0 n Omega is empty."""
    import shapely
    from shapely.geometry import Polygon

    data = intercept_data(sc, tau)
    ap = {k: float(v) for k, v in apollonius(*(np.array(float(c)) for c in (xa, ya, xd, yd)),
                                             data.r_virtual, data.alpha).items()}
    dom = Polygon(sc.domain)
    if data.alpha < 1:
        n = POLYGON_SIDES
        ang = 2 * math.pi * np.arange(n) / n
        rad = ap["R"] / math.cos(math.pi / n)  # circumscribed: contains the disk
        region = Polygon(np.column_stack([ap["cx"] + rad * np.cos(ang), ap["cy"] + rad * np.sin(ang)]))
    else:
        x0, y0, x1, y1 = dom.bounds
        big = 4 * (abs(x0) + abs(x1) + abs(y0) + abs(y1) + 1)
        ex, ey, h = ap["ex"], ap["ey"], ap["h"]
        px, py = ex * h, ey * h  # a point of the bisector line; its direction (-ey, ex)
        region = Polygon([(px - ey * big, py + ex * big), (px + ey * big, py - ex * big),
                          (px + ey * big + ex * big, py - ex * big + ey * big),
                          (px - ey * big + ex * big, py + ex * big + ey * big)])
    part = shapely.intersection(region, dom)
    if part.is_empty:
        return None
    pts = np.asarray(shapely.get_coordinates(part), float)
    lo, hi = data.r_virtual, ap["l0"]
    e = np.array([ap["ex"], ap["ey"]])
    return shapely.multipoints(np.vstack([pts - lo * e, pts - hi * e])).convex_hull


def defender_region(sc: Any, tau: float, xa: float, ya: float, xd: float, yd: float) -> Any:
    """A convex set holding every position of the real defender, Pi_Omega(K), for one pair (shapely).

    Pi_Omega moves a point of K by at most delta = max over K's vertices of dist(., Omega)
    (a convex function), so Pi_Omega(K) lies in Omega n (K + disk(delta)), which is convex;
    the buffer is circumscribed (outer). None if K is None.
    """
    import shapely
    from shapely.geometry import Polygon

    k = free_region(sc, tau, xa, ya, xd, yd)
    if k is None:
        return None
    dom = Polygon(sc.domain)
    delta = float(np.max(shapely.distance(shapely.points(shapely.get_coordinates(k)), dom)))
    if delta <= 0:
        return k
    q = 16
    return shapely.intersection(dom, k.buffer(delta / math.cos(math.pi / (4 * q)), quad_segs=q))


def _free_ok(sc: Any, tau: float, xa: np.ndarray, ya: np.ndarray, xd: np.ndarray, yd: np.ndarray) -> np.ndarray:
    """The defender's region misses the obstacles' interior, pair by pair (always, without obstacles)."""
    import shapely

    obs = geo.obstacle_union(sc)
    if obs is None:
        return np.ones(xa.shape, bool)
    shapely.prepare(obs)
    out = np.zeros(xa.shape, bool)
    for i in range(xa.size):
        k = defender_region(sc, tau, xa.flat[i], ya.flat[i], xd.flat[i], yd.flat[i])
        out.flat[i] = k is not None and not shapely.relate_pattern(k, obs, "T********")
    return out


def point_intercept(sc: Any, tau: float, xa: Any, ya: Any, xd: Any, yd: Any) -> np.ndarray:
    """The interception certificate at exact start points (vectorized; module docstring)."""
    xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
    ok = dominance_slack(sc, tau, xa, ya, xd, yd) >= 0
    if ok.any():
        idx = np.nonzero(ok.ravel())[0]
        flat = ok.ravel().copy()
        flat[idx] = _free_ok(sc, tau, xa.ravel()[idx], ya.ravel()[idx], xd.ravel()[idx], yd.ravel()[idx])
        ok = flat.reshape(ok.shape)
    return ok
