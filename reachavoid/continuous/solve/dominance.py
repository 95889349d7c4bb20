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
  real defender is) misses the obstacles' interior (:func:`defender_regions`, an outer
  bound). Without obstacles this holds always: the real defender is the phantom's
  projection onto the convex domain.

Then the defender of :mod:`reachavoid.continuous.control.intercept` (parallel approach
against the attacker's positions delayed by one period) wins: the attacker is captured
no later than the virtual capture, and never enters T before it (the *direct* mode).

The *dash* mode serves a faster defender when r < sigma + mu: r_v = min((r - mu) /
alpha - sigma, sigma / alpha - sigma - mu) >= 0, the band 3 sigma in place of sigma,
and the free-space region grown by r_v + sigma; after the virtual capture the defender
runs, at the next sampling instant, straight to the attacker's observed position,
which it reaches within the period while the attacker is within alpha (r_v + sigma)
<= r - mu of it.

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

from reachavoid.continuous.model import geometry as geo

__all__ = ["InterceptData", "intercept_data", "dominance_slack", "point_intercept", "mode_holds", "intercept_mode",
           "MODES",
           "apollonius", "free_regions", "defender_regions", "POLYGON_SIDES"]

#: Sides of the polygon circumscribing an Apollonius disk in the free-space test (outer).
POLYGON_SIDES = 32


#: The two ends of the interception: capture at the virtual capture, or one dash after it.
MODES = ("direct", "dash")


@dataclass(frozen=True)
class InterceptData:
    """The scenario's constants of the certificate in one mode (module docstring).

    ``band``: the distance A0 must keep from T beyond the slack mu (sigma in the direct
    mode, 3 sigma in the dash mode); ``grow``: how far the dash may take the defender
    beyond its region (0, or r_v + sigma).
    """

    alpha: float
    sigma: float
    margin: float
    r_virtual: float
    applicable: bool
    mode: str = "direct"
    band: float = 0.0
    grow: float = 0.0


def intercept_data(sc: Any, tau: float, mode: str = "direct") -> InterceptData:
    """alpha, sigma = v_a tau, the slack mu and r_v of a mode; ``applicable`` when its conditions on the scenario hold.

    direct: r_v = r - sigma - mu >= 0, v_d >= v_a. dash (v_d > v_a): r_v = min((r - mu) /
    alpha - sigma, sigma / alpha - sigma - mu) >= 0, so that the dash of length <= r_v +
    sigma fits in the period with slack and ends within alpha (r_v + sigma) <= r - mu.
    """
    va, vd = float(sc.attacker_speed), float(sc.defender_speed)
    sigma = va * float(tau)
    xs = [p[0] for p in sc.domain]
    ys = [p[1] for p in sc.domain]
    scale = max(max(xs) - min(xs), max(ys) - min(ys))
    mu = max(1e-3 * sigma + geo.EPS * scale, geo.slack(sc))  # never below the scenario's slack delta
    r, alpha = float(sc.capture_radius), va / vd
    disk = getattr(sc, "speed_bound", "disk") == "disk"
    if mode == "direct":
        rv = r - sigma - mu
        return InterceptData(alpha, sigma, mu, rv, va <= vd and rv >= 0 and disk, mode, sigma, 0.0)
    if mode != "dash":
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    rv = min((r - mu) / alpha - sigma, sigma / alpha - sigma - mu) if va < vd else -1.0
    return InterceptData(alpha, sigma, mu, rv, va < vd and rv >= 0 and disk, mode, 3 * sigma, max(rv, 0) + sigma)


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


def dominance_slack(sc: Any, tau: float, xa: Any, ya: Any, xd: Any, yd: Any, mode: str = "direct") -> np.ndarray:
    """dist(A0, T) - band - mu at exact points (-inf where the mode's speed, radius or l0 conditions fail).

    The free-space condition is not part of it (:func:`free_regions`).
    """
    xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
    data = intercept_data(sc, tau, mode)
    if not data.applicable:
        return np.full(xa.shape, -np.inf)
    ap = apollonius(xa, ya, xd, yd, data.r_virtual, data.alpha)
    dist = _target_distance(ap, data.alpha, geo.target_shape(sc), sc)
    return np.where(ap["lh"] > 0, dist - data.band - data.margin, -np.inf)


def _dominance_polygons(ap: dict[str, np.ndarray], alpha: float, dom: Any) -> np.ndarray:
    """Outer polygons of A0 (circumscribed 32-gons, or the half-plane cut to a big quad), cut to Omega."""
    import shapely

    if alpha < 1:
        n = POLYGON_SIDES
        ang = 2 * math.pi * np.arange(n) / n
        rad = (ap["R"] / math.cos(math.pi / n))[:, None]  # circumscribed: contains the disk
        ring = np.stack([ap["cx"][:, None] + rad * np.cos(ang), ap["cy"][:, None] + rad * np.sin(ang)], -1)
    else:
        x0, y0, x1, y1 = dom.bounds
        big = 10 * (abs(x0) + abs(x1) + abs(y0) + abs(y1) + 1)  # beyond every point of Omega from the line
        ex, ey, h = ap["ex"], ap["ey"], ap["h"]
        px, py = ex * h, ey * h  # a point of the bisector line; its direction (-ey, ex)
        ring = np.stack([np.stack([px - ey * big, py + ex * big], -1), np.stack([px + ey * big, py - ex * big], -1),
                         np.stack([px + (ey + ex) * big, py + (ey - ex) * big], -1),
                         np.stack([px + (ex - ey) * big, py + (ex + ey) * big], -1)], 1)
    return shapely.intersection(shapely.polygons(ring), dom)


def free_regions(sc: Any, tau: float, xa: Any, ya: Any, xd: Any, yd: Any, mode: str = "direct") -> np.ndarray:
    """The convex sets K of the module docstring (shapely polygons; None where A0 n Omega is empty), 1-D."""
    import shapely
    from shapely.geometry import Polygon

    xa, ya, xd, yd = (np.atleast_1d(np.asarray(v, float)).ravel() for v in (xa, ya, xd, yd))
    data = intercept_data(sc, tau, mode)
    ap = apollonius(xa, ya, xd, yd, data.r_virtual, data.alpha)
    part = _dominance_polygons(ap, data.alpha, Polygon(sc.domain))
    pts, idx = shapely.get_coordinates(part, return_index=True)
    e = np.stack([ap["ex"], ap["ey"]], -1)[idx]
    both = np.vstack([pts - data.r_virtual * e, pts - ap["l0"][idx, None] * e])
    which = np.concatenate([idx, idx])
    order = np.argsort(which, kind="stable")
    out = np.full(xa.size, None, dtype=object)
    if which.size:
        shapely.multipoints(both[order], indices=which[order], out=out)
    have = np.array([g is not None for g in out], bool)
    out[have] = shapely.convex_hull(out[have])
    return out


def defender_regions(sc: Any, tau: float, xa: Any, ya: Any, xd: Any, yd: Any, mode: str = "direct") -> np.ndarray:
    """Convex sets holding every position of the real defender in the obstacles' domain (None where K is).

    Pi_Omega moves a point of K by at most delta = max over K's vertices of dist(., Omega)
    (a convex function), so Pi_Omega(K) lies in K + disk(delta), here K + the octagon
    circumscribing disk(delta) (the hull of K's vertices shifted to its corners). The
    obstacles lie in Omega, so cutting to Omega would not change the obstacle test. In
    the dash mode the octagon's radius grows by r_v + sigma: the dash's segment lies
    within that distance of the defender's position when it starts.
    """
    import shapely
    from shapely.geometry import Polygon

    k = free_regions(sc, tau, xa, ya, xd, yd, mode)
    grow = intercept_data(sc, tau, mode).grow
    ok = np.array([g is not None for g in k], bool)
    out = k.copy()
    if not ok.any():
        return out
    pts, idx = shapely.get_coordinates(k[ok], return_index=True)
    delta = np.zeros(int(ok.sum()))
    np.maximum.at(delta, idx, shapely.distance(shapely.points(pts), Polygon(sc.domain)))
    ang = 2 * math.pi * np.arange(8) / 8
    octagon = np.column_stack([np.cos(ang), np.sin(ang)]) / math.cos(math.pi / 8)
    delta += grow
    grown = (pts[:, None, :] + delta[idx, None, None] * octagon[None]).reshape(-1, 2)
    hulls = shapely.multipoints(grown, indices=np.repeat(idx, 8))
    out[ok] = np.where(delta > 0, shapely.convex_hull(hulls), k[ok])
    return out


def _free_ok(sc: Any, tau: float, xa: np.ndarray, ya: np.ndarray, xd: np.ndarray, yd: np.ndarray,
             mode: str) -> np.ndarray:
    """The defender's region misses the obstacles' interior, pair by pair (always, without obstacles)."""
    import shapely

    obs = geo.obstacle_union(sc)
    if obs is None:
        return np.ones(xa.shape, bool)
    shapely.prepare(obs)
    out = ~_boxes_meet_obstacles(sc, tau, xa, ya, xd, yd, obs, mode)
    todo = np.nonzero(~out.ravel())[0]
    if todo.size:
        k = defender_regions(sc, tau, xa.ravel()[todo], ya.ravel()[todo], xd.ravel()[todo], yd.ravel()[todo], mode)
        have = np.array([g is not None for g in k], bool)
        clear = np.zeros(todo.size, bool)
        if have.any():
            clear[have] = ~shapely.relate_pattern(k[have], obs, "T********")
        flat = out.ravel().copy()
        flat[todo] = clear
        out = flat.reshape(out.shape)
    return out


def _boxes_meet_obstacles(sc: Any, tau: float, xa: np.ndarray, ya: np.ndarray, xd: np.ndarray, yd: np.ndarray,
                          obs: Any, mode: str) -> np.ndarray:
    """A vectorized outer test: whether a box around the defender's region meets an obstacle's box.

    The box: bbox(A0's circumscribed polygon) n bbox(Omega), plus the segment's bbox
    (bbox of a Minkowski sum), grown by the largest distance from its corners to Omega
    (>= every point's, by convexity) and cut to bbox(Omega). Where it meets no
    obstacle's bounding box, the region misses the obstacles; elsewhere the exact
    test decides.
    """
    import shapely

    data = intercept_data(sc, tau, mode)
    ap = apollonius(xa, ya, xd, yd, data.r_virtual, data.alpha)
    dom = np.asarray(sc.domain, float)
    dlo, dhi = dom.min(axis=0), dom.max(axis=0)
    if data.alpha < 1:
        rad = ap["R"] / math.cos(math.pi / POLYGON_SIDES)
        lo = np.maximum(np.stack([ap["cx"] - rad, ap["cy"] - rad], -1), dlo)
        hi = np.minimum(np.stack([ap["cx"] + rad, ap["cy"] + rad], -1), dhi)
    else:
        lo, hi = np.broadcast_to(dlo, xa.shape + (2,)), np.broadcast_to(dhi, xa.shape + (2,))
    e = np.stack([ap["ex"], ap["ey"]], -1)
    far, near = ap["l0"][..., None] * e, data.r_virtual * e
    lo, hi = lo - np.maximum(far, near), hi - np.minimum(far, near)
    corners = np.stack([lo, np.stack([lo[..., 0], hi[..., 1]], -1), hi, np.stack([hi[..., 0], lo[..., 1]], -1)], -2)
    from shapely.geometry import Polygon

    delta = np.max(shapely.distance(shapely.points(corners), Polygon(sc.domain)), axis=-1) + data.grow
    lo, hi = np.maximum(lo - delta[..., None], dlo), np.minimum(hi + delta[..., None], dhi)
    meet = np.zeros(xa.shape, bool)
    for ox0, oy0, ox1, oy1 in shapely.bounds(shapely.get_parts(obs)):
        meet |= (lo[..., 0] <= ox1) & (hi[..., 0] >= ox0) & (lo[..., 1] <= oy1) & (hi[..., 1] >= oy0)
    return meet


def mode_holds(sc: Any, tau: float, xa: Any, ya: Any, xd: Any, yd: Any, mode: str) -> np.ndarray:
    """The certificate in one mode at exact points (vectorized)."""
    xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
    ok = dominance_slack(sc, tau, xa, ya, xd, yd, mode) >= 0
    if ok.any():
        idx = np.nonzero(ok.ravel())[0]
        flat = ok.ravel().copy()
        flat[idx] = _free_ok(sc, tau, xa.ravel()[idx], ya.ravel()[idx], xd.ravel()[idx], yd.ravel()[idx], mode)
        ok = flat.reshape(ok.shape)
    return ok


def point_intercept(sc: Any, tau: float, xa: Any, ya: Any, xd: Any, yd: Any) -> np.ndarray:
    """The interception certificate at exact start points: the direct or the dash mode (module docstring)."""
    return mode_holds(sc, tau, xa, ya, xd, yd, "direct") | mode_holds(sc, tau, xa, ya, xd, yd, "dash")


def intercept_mode(sc: Any, tau: float, xa: float, ya: float, xd: float, yd: float) -> str | None:
    """The mode the controller plays from one pair (direct preferred), or None if neither holds."""
    for mode in MODES:
        if bool(mode_holds(sc, tau, xa, ya, xd, yd, mode)):
            return mode
    return None
