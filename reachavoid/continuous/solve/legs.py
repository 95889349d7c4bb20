"""Straight legs of an attacker's run: the margin of one leg against a defender's reach, and a cheap
obstacle test (shared by the straight escapes of :mod:`reachavoid.continuous.solve.escape` and the bent
runs of :mod:`reachavoid.continuous.solve.bent`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["bbox_clear", "leg_margin"]


def bbox_clear(a: np.ndarray, b: np.ndarray, obs: Any) -> np.ndarray:
    """Segments whose bounding box misses every obstacle's (so they miss the obstacles)."""
    import shapely

    out = np.ones(len(a), bool)
    if obs is None:
        return out
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    for ox0, oy0, ox1, oy1 in shapely.bounds(shapely.get_parts(obs)):
        out &= ~((lo[:, 0] <= ox1) & (hi[:, 0] >= ox0) & (lo[:, 1] <= oy1) & (hi[:, 1] >= oy0))
    return out


def leg_margin(start: np.ndarray, end: np.ndarray, xd: np.ndarray, k: float, r: float) -> np.ndarray:
    """:func:`polyline_margin` of single legs from ``start`` to ``end`` (n, 2), in flat arrays (fast)."""
    ux, uy = end[:, 0] - start[:, 0], end[:, 1] - start[:, 1]
    length = np.hypot(ux, uy)
    inv = 1.0 / np.where(length > 0, length, 1.0)
    ux, uy = ux * inv, uy * inv
    ax, ay = start[:, 0] - xd[:, 0], start[:, 1] - xd[:, 1]
    par = ax * ux + ay * uy
    s_star = np.clip(k * np.abs(ax * uy - ay * ux) / np.sqrt(1 - k * k) - par, 0.0, length) if k < 1 else length
    f = [np.hypot(ax + s * ux, ay + s * uy) - k * s - r for s in (0.0, s_star, length)]
    return np.minimum(np.minimum(f[0], f[1]), f[2])
