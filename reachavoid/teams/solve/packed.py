"""The joint game of k free defenders against one attacker over bit-packed numpy sets (no BDDs).

A set of joint states ``(a, d1, ..., dk)`` is a ``uint64`` array of shape
``(P,) * k + (words(P),)``: axis 0 the attacker, axis i the defender i, the
last defender packed along the bits (:mod:`reachavoid.grid.solve.explicit.bits`), over
the grid's positions (row-major, obstacles included and never typed) so that
a grid move is one constant offset: a slice along an axis, a bit shift along
the last. Elsewhere a move is a gather.

The fixpoints are those of :class:`reachavoid.teams.solve.joint.JointGame` with the
relational CPre (free defenders, same-cell capture), computed on these sets:
``R(a', d) = \\E d'. /\\_i M(d_i, d_i') /\\ Z(a', d')`` one defender axis at a
time (an OR of pulls per move), then ``CPre = live /\\ (/\\_c R(g_c(a), d))``
(an AND of attacker-row pulls, true where the attacker has no such move), or
under ``paper`` ``R(a, d)`` on the target; captured states keep their value.

The iterates are not kept: each state's first (reachability) or dropping
(safety) iterate is recorded in one ``level`` array over the joint positions
(:class:`reachavoid.teams.solve.rankset.RankSet`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.grid.solve.explicit.bits import Move, count, pack, pull_columns, unpack
from reachavoid.grid.solve.explicit.model import _directions, _positions
from reachavoid.teams.model.team import Team
from reachavoid.teams.solve.rankset import level_dtype

__all__ = ["PackedJoint", "build_packed", "packed_fixpoint", "packed_supported", "PACKED_LIMIT"]

#: Most joint positions ``P ** (k + 1)`` the explicit joint engine takes (its check holds a few int16 arrays of them).
PACKED_LIMIT = 1 << 25
_ALL = np.uint64(0xFFFF_FFFF_FFFF_FFFF)
_NONE = np.uint64(0)


def packed_supported(team: Team) -> bool:
    """Does the explicit joint engine solve this team (free defenders, same-cell capture, small enough)?"""
    sc = team.scenario
    if team.m != 1 or sc.defender_moves != "free" or sc.capture != "same-cell":
        return False
    return _positions(team.abstraction)[1] ** (team.k + 1) <= PACKED_LIMIT


@dataclass(frozen=True, eq=False)
class PackedJoint:
    """The packed sets and moves of one joint game (positions ``pos`` of the cells, ``size`` of them)."""

    team: Team
    pos: np.ndarray
    size: int
    moves: tuple[Move, ...]
    typed: np.ndarray
    captured: np.ndarray
    safe: np.ndarray
    live: np.ndarray
    live_target: np.ndarray

    @property
    def k(self) -> int:
        return self.team.k

    @property
    def safety(self) -> bool:
        return self.team.scenario.objective == "reach-avoid"

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of an unpacked set (one axis per robot)."""
        return (self.size,) * (self.k + 1)


def _axes(size: int, k: int) -> list[np.ndarray]:
    """``arange(size)`` shaped to broadcast along each of the ``k + 1`` robot axes."""
    return [np.arange(size).reshape((1,) * i + (size,) + (1,) * (k - i)) for i in range(k + 1)]


def build_packed(team: Team) -> PackedJoint:
    """The packed joint game of a team with one attacker and free defenders."""
    ab = team.abstraction
    pos, size = _positions(ab)
    grid = ab.partition.grid is not None and ab.partition.rowcol is not None
    free = np.zeros(size, dtype=bool)
    free[pos] = True
    ax = _axes(size, team.k)
    typed = np.ones((1,) * (team.k + 1), dtype=bool)
    captured = np.zeros((1,) * (team.k + 1), dtype=bool)
    for i, x in enumerate(ax):
        typed = typed & free[x]
        if i:
            captured = captured | (ax[0] == x)
    captured = captured & typed
    at_target = (ax[0] == pos[ab.target]) & typed & ~captured
    paper = team.scenario.objective == "paper"
    p = {name: pack(np.broadcast_to(m, (size,) * (team.k + 1)))
         for name, m in (("typed", typed), ("captured", captured), ("target", at_target))}
    moves = tuple(Move.of(dest) for dest, _ in _directions(ab.moves, pos, size, grid))
    none = np.zeros_like(p["typed"])
    return PackedJoint(
        team=team, pos=pos, size=size, moves=moves, typed=p["typed"], captured=p["captured"],
        safe=p["typed"] if paper else p["typed"] & ~p["target"],
        live=p["typed"] & ~p["captured"] & ~p["target"], live_target=p["target"] if paper else none,
    )


def _pull(x: np.ndarray, mv: Move, axis: int, fill: np.uint64 = _NONE) -> np.ndarray:
    """``Y = X`` with the robot of ``axis`` (not the packed one) moved by ``mv``; ``fill`` where undefined."""
    n = x.shape[axis]
    if mv.shift is None:
        y = np.take(x, np.maximum(mv.dest, 0), axis=axis)
    else:
        s = mv.shift
        y = np.full_like(x, fill)
        lo, hi = max(0, -s), min(n, n - s)
        if hi > lo:
            dst = [slice(None)] * x.ndim
            src = [slice(None)] * x.ndim
            dst[axis], src[axis] = slice(lo, hi), slice(lo + s, hi + s)
            y[tuple(dst)] = x[tuple(src)]
    idx: list[Any] = [slice(None)] * x.ndim
    idx[axis] = ~mv.rows
    y[tuple(idx)] = fill
    return y


def _replies(g: PackedJoint, z: np.ndarray) -> np.ndarray:
    """``R(a', d)``: some joint free reply from ``d`` lands in ``z`` next to ``a'``."""
    r = z
    for axis in range(g.k, 0, -1):
        acc = np.zeros_like(r)
        for mv in g.moves:
            acc |= pull_columns(r, mv, g.size) if axis == g.k else _pull(r, mv, axis)
        r = acc
    return r


def packed_cpre(g: PackedJoint, z: np.ndarray) -> np.ndarray:
    """Mealy CPre of ``z`` (``z`` holds the captured states it keeps), as :meth:`JointGame.cpre`."""
    r = _replies(g, z)
    every = np.full_like(r, _ALL)
    for mv in g.moves:
        every &= _pull(r, mv, 0, _ALL)
    return ((g.live & every) | (g.live_target & r) | (g.captured & z)) & g.typed


class _Levels:
    """Levels as packed bit planes while iterating (bit b of each state's level), unpacked once at the end."""

    def __init__(self, like: np.ndarray) -> None:
        self.planes: list[np.ndarray] = []
        self.ever = np.zeros_like(like)

    def mark(self, mask: np.ndarray, value: int) -> None:
        self.ever |= mask
        for b in range(value.bit_length()):
            if len(self.planes) <= b:
                self.planes.append(np.zeros_like(mask))
            if (value >> b) & 1:
                self.planes[b] |= mask

    def unpacked(self, g: PackedJoint, top: int) -> np.ndarray:
        dtype = level_dtype(top)
        level: np.ndarray = np.zeros(g.shape, dtype=dtype)
        for b, plane in enumerate(self.planes):
            level |= unpack(plane, g.size).astype(dtype) << dtype(b)
        level[~unpack(self.ever, g.size)] = np.iinfo(dtype).max
        return level


def packed_fixpoint(g: PackedJoint, progress: Callable | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """The winning set (packed), the level of every joint position, and the number of iterates.

    Levels (``TOP`` = the dtype's maximum: "never"): reachability, the first
    iterate holding the state (``TOP`` outside W); safety, ``0`` off ``Safe``
    and ``i`` for ``Z_{i-1} \\ Z_i`` (``TOP`` in W), as the BDD engine's rings.
    """
    base = g.typed & g.safe
    cur = base if g.safety else base & g.captured
    levels = _Levels(cur)
    levels.mark((g.typed & ~base) if g.safety else cur, 0)
    i = 1
    while True:
        pre = packed_cpre(g, cur)
        nxt = cur & pre if g.safety else cur | (base & pre)
        if progress is not None:
            progress(i, count(nxt))
        if np.array_equal(nxt, cur):
            return cur, levels.unpacked(g, i), i
        levels.mark((cur & ~nxt) if g.safety else (nxt & ~cur), i)
        cur, i = nxt, i + 1
