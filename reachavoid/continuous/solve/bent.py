"""Bent runs: two-leg escapes around a slower defender (Theorem E with a via point).

Theorem E (docs/SEMANTICS.md, "The attacker's certificate") holds for every free path
into T. Against defenders at least as fast as the attacker a bent run never beats the
straight run to its own end point: along any path f(s) = |P(s) - x_d| - r - (v_d / v_a) s
is non-increasing (|P'| = 1 <= v_d / v_a), so its minimum is f at the end, which is
largest for the shortest path to that end, the segment. Against a slower defender
(v_d < v_a) a run that swerves around the defender's growing reach disk can escape
where every straight run is caught; :func:`bent_escapes` tries runs x_a -> via -> aim
with VIA_FRACTIONS x VIA_ANGLES via points in the frame of the run to the target's
centre (w toward the centre, n its normal, D the distance):
via = x_a + lambda D (cos(phi) w + sin(phi) n), and the aims of
:func:`reachavoid.continuous.solve.escape._aim_points`. Each leg's margin is exact
(:func:`reachavoid.continuous.solve.legs.leg_margin`); a via must lie in the free space and each leg's bounding
box must miss every obstacle's.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachavoid.continuous.model import geometry as geo

__all__ = ["VIA_FRACTIONS", "VIA_ANGLES", "via_points", "bent_escapes"]

#: Distances of the via points from x_a, as fractions of the distance to the target's centre.
VIA_FRACTIONS = (0.35, 0.6, 0.85)
#: Angles (degrees) of the via points off the direction to the target's centre, both sides.
VIA_ANGLES = (20.0, 40.0, 60.0, 80.0)


def via_points(sc: Any, start: np.ndarray) -> np.ndarray:
    """Via points (n, V, 2) for starts (n, 2) (module docstring)."""
    c = np.asarray(geo.target_shape(sc).centre, float)
    g = c - start
    D = np.hypot(g[:, 0], g[:, 1])
    w = g / np.where(D > 0, D, 1.0)[:, None]
    nrm = np.stack([-w[:, 1], w[:, 0]], -1)
    phis = np.radians([s * a for a in VIA_ANGLES for s in (1.0, -1.0)])
    out = [start + (lam * D * np.cos(p))[:, None] * w + (lam * D * np.sin(p))[:, None] * nrm
           for lam in VIA_FRACTIONS for p in phis]
    return np.stack(out, 1)


def bent_escapes(sc: Any, start: np.ndarray, defenders: list[tuple[np.ndarray, float]], aims: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The best bent run per start against all defenders (positions (n, 2), Euclidean reach speeds).

    Returns paths (n, 3, 2) (start, via, aim) and their margins m (n,) (-inf where no
    via is usable). m = min over defenders of min(f on leg 1, f on leg 2).
    """
    from reachavoid.continuous.solve.legs import bbox_clear as _bbox_clear
    from reachavoid.continuous.solve.legs import leg_margin as _leg_margin

    n, r, va = len(start), float(sc.capture_radius), float(sc.attacker_speed)
    vias = via_points(sc, start)
    obs = geo.obstacle_union(sc)
    best = np.full(n, -np.inf)
    paths = np.repeat(start[:, None], 3, 1)
    for v in range(vias.shape[1]):
        via = vias[:, v]
        ok = geo.in_free_space(sc, via[:, 0], via[:, 1]) & _bbox_clear(start, via, obs)
        if not ok.any():
            continue
        l1 = np.hypot(*(via - start).T)
        m1 = np.min([_leg_margin(start, via, xd, vd / va, r) for xd, vd in defenders], axis=0)
        for aim in aims:
            end = np.broadcast_to(aim, start.shape)
            m2 = np.min([_leg_margin(via, end, xd, vd / va, r) - (vd / va) * l1 for xd, vd in defenders], axis=0)
            m = np.where(ok & _bbox_clear(via, end, obs), np.minimum(m1, m2), -np.inf)
            better = m > best
            best = np.where(better, m, best)
            paths[better, 1], paths[better, 2] = via[better], aim
    return paths, best
