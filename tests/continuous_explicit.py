"""An explicit solver of the continuous game's finite abstraction, from docs/SEMANTICS.md alone.

Imports nothing from reachavoid. The game is given by explicit lists: the
attacker's successors ``post_a[A]``, the defender's ``post_d[D]``, the terminal
(won) pairs ``goal`` and the attacker cells ``safe`` that cannot touch the target
within one period. The defender commits first (Moore):

    W = nu X. goal | (safe x cells) & {(A, D) : exists D' in post_d[D], all A' in post_a[A]: (A', D') in X}.
"""

from __future__ import annotations

import numpy as np


def solve_explicit(n_a, n_d, post_a, post_d, goal, safe):
    """The winning set as a boolean matrix (n_a, n_d), by plain iteration."""
    goal = np.asarray(goal, bool)
    safe = np.asarray(safe, bool)
    x = goal | safe[:, None]
    move = np.zeros((n_d, n_d), np.int64)
    for d, succ in enumerate(post_d):
        for e in succ:
            move[d, e] = 1
    while True:
        z = np.ones((n_a, n_d), bool)
        for a in range(n_a):
            for b in post_a[a]:
                z[a] &= x[b]
        y = (z.astype(np.int64) @ move.T) > 0
        nxt = x & (goal | (safe[:, None] & y))
        if np.array_equal(nxt, x):
            return x
        x = nxt


def box_vertices(b):
    """The four vertices of box (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = b
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def box_point_dist(b, p):
    """Distance from point p to box b (clamping)."""
    qx = min(max(p[0], b[0]), b[2])
    qy = min(max(p[1], b[1]), b[3])
    return float(np.hypot(p[0] - qx, p[1] - qy))


def box_box_gap(b, c):
    """min distance between boxes b and c."""
    gx = max(c[0] - b[2], b[0] - c[2], 0.0)
    gy = max(c[1] - b[3], b[1] - c[3], 0.0)
    return float(np.hypot(gx, gy))
