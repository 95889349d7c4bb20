"""The box speed bound |u_x|, |u_y| <= v of the continuous game: its exact L-inf geometry.

With ``speed_bound="box"`` both robots are single integrators with
``|u|_inf <= v`` (docs/SEMANTICS.md, "The box speed bound"). A trajectory of
speed <= v in the box norm moves at most ``v t`` in the L-inf norm in time ``t``
(but up to ``v t sqrt(2)`` in the Euclidean norm, diagonally). So the
attacker's sets and time lower bounds use L-inf distances; capture stays
Euclidean. Closed forms, vectorized:

* ``gap_inf(P, Q)`` = max(gap_x, gap_y): the L-inf distance between boxes;
* ``dmax_to_box_inf(P, Q)`` = max over p in P of dist_inf(p, Q), attained at a
  vertex of P (dist_inf(., Q) is convex);
* ``disk_distance_inf(gx, gy, rho)`` = the L-inf distance from a point (or a
  box) whose per-axis gaps to the centre c of a disk are (gx, gy) to the disk
  of radius rho: the least t >= 0 with |((gx - t)^+, (gy - t)^+)|_2 <= rho (the
  L-inf ball of radius t around the point, or the box grown by t, meets the
  disk). With a = max(gx, gy), b = min(gx, gy): t = a - rho if a - b >= rho (the
  disk is met through a side), else the smaller root of (a - t)^2 + (b - t)^2 =
  rho^2, t = ((a + b) - sqrt(2 rho^2 - (a - b)^2)) / 2 (through a corner),
  clamped at 0 (inside).
* the distance to a convex polygon target is bounded below by its Euclidean
  distance / sqrt(2) (|w|_inf >= |w|_2 / sqrt(2)): an outer bound for the
  attacker, used for touch and the attacker's time.
* the guard's defender time (straight at full box speed to the aim c, from
  w = c - x_d): its Euclidean distance to c is |w|_2 (1 - v t / |w|_inf)^+, so it
  is within s = r - rho of c from t = |w|_inf (1 - s / |w|_2)^+ / v on; for a box
  of starts, |w|_inf <= max_inf and |w|_2 <= max_2 (both maxima at vertices)
  bound it by max_inf (1 - s / max_2)^+ / v.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "SPEED_BOUNDS",
    "gap_inf",
    "dmax_to_box_inf",
    "disk_distance_inf",
    "box_target_distance_inf",
    "point_target_distance_inf",
    "guard_time_box",
    "point_guard_time_box",
    "attacker_stencil_inf",
]

#: The accepted values of ``ContinuousScenario.speed_bound``.
SPEED_BOUNDS = ("disk", "box")


def _split(b: Any) -> tuple[np.ndarray, ...]:
    b = np.asarray(b, float)
    return b[..., 0], b[..., 1], b[..., 2], b[..., 3]


def _gaps(p: Any, q: Any) -> tuple[np.ndarray, np.ndarray]:
    px0, py0, px1, py1 = _split(p)
    qx0, qy0, qx1, qy1 = _split(q)
    gx = np.maximum(np.maximum(qx0 - px1, px0 - qx1), 0.0)
    gy = np.maximum(np.maximum(qy0 - py1, py0 - qy1), 0.0)
    return gx, gy


def gap_inf(p: Any, q: Any) -> np.ndarray:
    """min |x - y|_inf over x in box p, y in box q (broadcast)."""
    gx, gy = _gaps(p, q)
    return np.maximum(gx, gy)


def dmax_to_box_inf(p: Any, q: Any) -> np.ndarray:
    """max over x in box p of dist_inf(x, box q): the worst start of a box-bounded move into q."""
    from reachavoid.continuous.model.geometry import dmax_to_box

    return dmax_to_box(p, q, np.maximum)


def disk_distance_inf(gx: Any, gy: Any, rho: float) -> np.ndarray:
    """L-inf distance to a disk of radius ``rho`` from per-axis gaps (gx, gy) >= 0 to its centre."""
    gx, gy = np.asarray(gx, float), np.asarray(gy, float)
    a, b = np.maximum(gx, gy), np.minimum(gx, gy)
    side = a - rho
    disc = np.maximum(2.0 * rho * rho - (a - b) ** 2, 0.0)
    corner = ((a + b) - np.sqrt(disc)) / 2.0
    return np.maximum(np.where(a - b >= rho, side, corner), 0.0)


def box_target_distance_inf(boxes: Any, tgt: Any) -> np.ndarray:
    """A lower bound on min over x in each box of dist_inf(x, T) (exact for a disk target)."""
    import shapely

    boxes = np.asarray(boxes, float)
    if not tgt.is_polygon:
        c = np.asarray(tgt.centre, float)
        gx, gy = _gaps(boxes, np.array([c[0], c[1], c[0], c[1]]))
        return disk_distance_inf(gx, gy, tgt.rho)
    return shapely.distance(shapely.box(*boxes.T), tgt.region) / math.sqrt(2.0)


def point_target_distance_inf(x: Any, y: Any, tgt: Any) -> np.ndarray:
    """A lower bound on dist_inf(p, T) for points p = (x, y) (exact for a disk target)."""
    import shapely

    x, y = np.asarray(x, float), np.asarray(y, float)
    if not tgt.is_polygon:
        return disk_distance_inf(np.abs(x - tgt.centre[0]), np.abs(y - tgt.centre[1]), tgt.rho)
    return shapely.distance(shapely.points(x, y), tgt.region) / math.sqrt(2.0)


def guard_time_box(boxes: Any, centre: tuple[float, float], slack: float, speed: float) -> np.ndarray:
    """An upper bound, over the starts in each box, of the box-bounded guard's time (module docstring).

    ``slack`` is s = r - rho >= 0: the defender must be within s of ``centre``.
    """
    x0, y0, x1, y1 = _split(boxes)
    mx = np.maximum(np.abs(centre[0] - x0), np.abs(centre[0] - x1))
    my = np.maximum(np.abs(centre[1] - y0), np.abs(centre[1] - y1))
    max_inf, max_2 = np.maximum(mx, my), np.hypot(mx, my)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(max_2 > slack, 1.0 - slack / np.where(max_2 > 0, max_2, 1.0), 0.0)
    return max_inf * frac / speed


def point_guard_time_box(x: Any, y: Any, centre: tuple[float, float], slack: float,
                         speed: float) -> np.ndarray:
    """The box-bounded guard's exact time from points (x, y): within ``slack`` of ``centre`` from then on."""
    wx, wy = np.abs(np.asarray(x, float) - centre[0]), np.abs(np.asarray(y, float) - centre[1])
    n_inf, n_2 = np.maximum(wx, wy), np.hypot(wx, wy)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(n_2 > slack, 1.0 - slack / np.where(n_2 > 0, n_2, 1.0), 0.0)
    return n_inf * frac / speed


def attacker_stencil_inf(h: float, reach: float, margin: float) -> np.ndarray:
    """Offsets (di, dj) of squares within L-inf distance ``reach`` (+ margin) of square (0, 0)."""
    r = int(math.floor(reach / h + 1e-6)) + 1
    d = np.arange(-r, r + 1)
    di, dj = np.meshgrid(d, d, indexing="ij")
    gap = h * np.maximum(np.maximum(np.abs(di) - 1, 0), np.maximum(np.abs(dj) - 1, 0))
    keep = gap <= reach + margin
    return np.stack([di[keep], dj[keep]], 1)
