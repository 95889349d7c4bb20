"""Several defenders against one attacker: the joint finite game and its solver.

The game (docs/SEMANTICS.md, "Several defenders in the continuous game") is the
single-defender abstraction of :mod:`reachavoid.continuous.solve.abstraction` run once
per defender (same cells, same period, same attacker stencil and touch set; each
defender its own speed, moves and guard certificate), played over states
(A, D1, ..., Dk):

    G = union_i {(A, D1..Dk) : (A, Di) in G_i}      (certain capture or guard by ANY defender)
    S = {(A, D1..Dk) : A cannot touch the target within one period}
    CPre(X) = {(A, D1..Dk) : exists Di' in PostD_i(Di) (each i), for all A' in PostA(A):
               (A', D1'..Dk') in X}
    W = nu X. G | (S & CPre(X)).

A set is an array (cells,) * k + (words,) of uint64: attacker cell, defenders 1 to
k - 1 as array axes, defender k as bits. ``for all A'`` is the single solver's
erosion (:func:`solve.erode`) over the attacker's grid axes; the existential over
the defenders' product is separable, so it is one dilation per defender in turn:
the single solver's :func:`solve.dilate_planned` along the bits for defender k,
and a union over the legal moves of each other defender along its array axis.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from reachavoid.common import progress
from reachavoid.common.errors import SpecError
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.abstraction import Abstraction, Grid, build_abstraction, build_grid
from reachavoid.continuous.solve.game import (
    ALL,
    Solution,
    dilate_planned,
    dilation_plan,
    erode,
    pack,
    terminal_set,
    unpack,
)

__all__ = ["MAX_TEAM_STATE_BITS", "TeamAbstraction", "build_team", "state_bits", "solve_team", "dilate_axis"]

#: The largest joint state set accepted, in bits (64 MB per set; the solver holds about a dozen sets).
MAX_TEAM_STATE_BITS = 2**29


@dataclass(frozen=True)
class TeamAbstraction:
    """One single-defender abstraction per defender, sharing cells, period and attacker stencil."""

    scenario: ContinuousScenario
    parts: tuple[Abstraction, ...]
    tau: float

    @property
    def k(self) -> int:
        """The number of defenders."""
        return len(self.parts)

    @property
    def grid(self) -> Grid:
        """The cells (the same for every defender)."""
        return self.parts[0].grid


def state_bits(cells: int, k: int) -> int:
    """Bits of one joint state set: cells^k rows of ceil(cells / 64) words."""
    return cells**k * 64 * (-(-cells // 64))


def proxy(sc: ContinuousScenario, i: int, tau: float) -> ContinuousScenario:
    """The single-defender scenario of defender ``i`` (its start and speed; the common period)."""
    return replace(sc, defenders=None, defender_speeds=None, defender=sc.defenders[i],
                   defender_speed=sc.speeds[i], tau=tau)


def build_team(sc: ContinuousScenario) -> TeamAbstraction:
    """The k single-defender abstractions of a several-defender scenario (refuses sets that do not fit)."""
    if sc.defenders is None:
        raise ValueError("build_team needs a scenario with defenders=(...)")
    k = len(sc.defenders)
    g = build_grid(replace(sc, defenders=None, defender_speeds=None, defender=sc.defenders[0]))
    bits = state_bits(g.size, k)
    if bits > MAX_TEAM_STATE_BITS:
        raise SpecError(f"{k} defenders at resolution {sc.resolution} ({g.nx}x{g.ny} cells) need "
                        f"{bits:.3g} bits per joint state set ({bits / 8e6:.0f} MB); the limit is "
                        f"{MAX_TEAM_STATE_BITS:.3g} bits: lower the resolution or the number of defenders",
                        field="resolution")
    tau = float(sc.tau) if sc.tau is not None else \
        sc.cells_per_period * g.h / max(sc.attacker_speed, *sc.speeds)
    parts = tuple(build_abstraction(proxy(sc, i, tau)) for i in range(k))
    return TeamAbstraction(sc, parts, tau)


def dilate_axis(z: np.ndarray, ab: Abstraction, axis: int) -> np.ndarray:
    """out[.., d, ..] = OR over legal moves d -> d + s of ``ab`` of z[.., d + s, ..] along ``axis``.

    Each move is one contiguous slice of ``z`` and'ed with the move's mask of legal
    sources (which also removes what wraps around a grid row).
    """
    out = np.zeros_like(z)
    flat = ab.moves[:, 0] * ab.grid.nx + ab.moves[:, 1]
    for s, m in zip(flat, ab.move_mask):
        src = np.nonzero(m)[0]
        if src.size == 0:
            continue
        lo, hi = int(src[0]), int(src[-1]) + 1
        dst: list[Any] = [slice(None)] * z.ndim
        frm: list[Any] = [slice(None)] * z.ndim
        dst[axis], frm[axis] = slice(lo, hi), slice(lo + int(s), hi + int(s))
        out[tuple(dst)] |= z[tuple(frm)] & _on_axis(m[lo:hi], axis, z.ndim)
    return out


def _on_axis(mask: np.ndarray, axis: int, ndim: int) -> np.ndarray:
    """A boolean vector over cells as ALL/0 words, shaped to broadcast along ``axis``."""
    shape = [1] * ndim
    shape[axis] = mask.size
    return np.where(mask, ALL, np.uint64(0)).reshape(shape)


def sets(tab: TeamAbstraction) -> tuple[np.ndarray, np.ndarray]:
    """The terminal set G and the base S & (valid states), both (cells,) * k + (words,)."""
    g, k = tab.grid, tab.k
    n = g.size
    nd = k + 1
    dbits = pack(g.defender[None, :])[0]
    valid = _on_axis(g.attacker, 0, nd) & dbits
    for i in range(1, k):
        valid = valid & _on_axis(g.defender, i, nd)
    shape = (n,) * k + (dbits.size,)
    term = np.zeros(shape, np.uint64)
    for i, ab in enumerate(tab.parts):
        ti = terminal_set(ab)
        if i == k - 1:
            term |= ti.reshape((n,) + (1,) * (k - 1) + (-1,))
        else:
            tb = unpack(ti, n)  # (A, D_i)
            term |= np.where(tb.reshape((n,) + (1,) * i + (n,) + (1,) * (k - 2 - i) + (1,)), ALL, np.uint64(0))
    term &= valid
    safe = g.attacker & ~tab.parts[0].touch
    base = np.broadcast_to(valid & _on_axis(safe, 0, nd), shape).copy()
    return term, base


def cpre_team(x: np.ndarray, tab: TeamAbstraction, plan: object) -> np.ndarray:
    """exists D1'..Dk' forall A': x(A', D1'..Dk'), before the intersection with S."""
    g = tab.grid
    xa = x.copy()
    xa[~g.attacker] = ALL
    z = erode(xa.reshape((g.ny, g.nx) + x.shape[1:]), tab.parts[0].stencil).reshape(x.shape)
    z = dilate_planned(z, plan)  # type: ignore[arg-type]
    for i in range(tab.k - 1):
        z = dilate_axis(z, tab.parts[i], i + 1)
    return z


def solve_team(tab: TeamAbstraction) -> Solution:
    """The greatest fixpoint W = nu X. G | (S & CPre(X)) of the joint game."""
    t0 = time.perf_counter()
    stencils = [p.stencil for p in tab.parts]
    if any(not np.array_equal(s, stencils[0]) for s in stencils):
        raise AssertionError("the defenders' abstractions disagree on the attacker stencil")
    term, base = sets(tab)
    plan = dilation_plan(tab.parts[-1])
    x = term | base
    it = 0
    while True:
        it += 1
        progress.tick(f"joint continuous fixpoint ({tab.k} defenders): iteration {it}")
        nxt = (term | (cpre_team(x, tab, plan) & base)) & x
        if np.array_equal(nxt, x):
            break
        x = nxt
    progress.clear()
    return Solution(x, term, it, time.perf_counter() - t0)
