"""The band of an open grid: exact security bits at the displacements the cone rule leaves.

For every displacement ``delta = d - a`` outside the cones (:func:`reachavoid.opengrid.cone`)
this computes the direction bits of every pair ``(a + delta, a)`` at once, as
images over the attacker cell ``a`` (the classification of the module docstring of
:mod:`reachavoid.opengrid`), and stores them in one flat array, a rectangle of
attacker cells per displacement.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachavoid.opengrid import _BELOW, STEPS, OpenGrid, cone

__all__ = ["Band", "build_band"]


@dataclass(frozen=True, eq=False)
class Band:
    """Direction bits at every band pair: ``vals[base[delta] + a_r * w + a_c]`` (each displacement
    a block of whole grid rows, so that the index is affine in the attacker's cell)."""

    h: int
    w: int
    base: np.ndarray  # (2h - 1, 2w - 1) index offset of each displacement; 0 outside the band
    vals: np.ndarray  # uint8

    def lookup(self, dr, dc, ar, ac) -> np.ndarray:
        """Bits of the pairs with displacements ``(dr, dc)`` and attacker cells ``(ar, ac)`` (band only)."""
        return self.vals[self.base[dr + (self.h - 1), dc + (self.w - 1)] + ar * self.w + ac]


def _rect(h: int, w: int, pr: int, pc: int) -> tuple[int, int, int, int]:
    """Attacker cells ``a`` with ``a + (pr, pc)`` on the grid: rows ``[r0, r1)``, columns ``[c0, c1)``."""
    return max(0, -pr), h - max(0, pr), max(0, -pc), w - max(0, pc)


class _Rows:
    """Row images ``M_p[a] = min_e W_e[a] / |p - e|^2`` (-inf where ``a + p`` is off the grid), cached."""

    def __init__(self, og: OpenGrid) -> None:
        self.og = og
        h, w = og.h, og.w
        rr, cc = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
        self.cols = []
        for er, ec in og.steps:  # W_e: squared distance of a + e to the target, inf off the grid
            r, c = rr + er, cc + ec
            img = np.full((h, w), np.inf)
            inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
            img[inside] = ((r - og.t[0]) ** 2 + (c - og.t[1]) ** 2)[inside].astype(np.float64)
            self.cols.append(((er, ec), img))
        self.cache: dict[tuple[int, int], np.ndarray] = {}

    def get(self, pr: int, pc: int) -> np.ndarray:
        hit = self.cache.get((pr, pc))
        if hit is not None:
            return hit
        og = self.og
        out = np.full((og.h, og.w), -np.inf)
        r0, r1, c0, c1 = _rect(og.h, og.w, pr, pc)
        if r0 < r1 and c0 < c1:
            sub = out[r0:r1, c0:c1]
            sub[...] = np.inf
            for (er, ec), img in self.cols:
                q = (pr - er) ** 2 + (pc - ec) ** 2
                if q:  # q = 0: the capture, +inf, never the minimum
                    np.minimum(sub, img[r0:r1, c0:c1] / q, out=sub)
        self.cache[(pr, pc)] = out
        return out

    def evict_below(self, pr: int) -> None:
        for key in [k for k in self.cache if k[0] < pr]:
            del self.cache[key]


def _classify(vals: list[np.ndarray], bits: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """``(direction bits, ambiguous)`` of stacked row values (module docstring of opengrid)."""
    c = 1.0 - _BELOW
    if len(vals) == 2:
        v1, v2 = vals
        eq = v1 == v2
        hi, lo = np.maximum(v1, v2), np.minimum(v1, v2)
        amb = ~eq & (lo >= hi * c)
        mask = np.where(eq, bits[0] | bits[1], np.where(v1 > v2, bits[0], bits[1])).astype(np.uint8)
        return mask, amb
    best = vals[0].copy()
    for v in vals[1:]:
        np.maximum(best, v, out=best)
    thr = best * c
    mask = np.zeros(best.shape, dtype=np.uint8)
    amb = np.zeros(best.shape, dtype=bool)
    for v, b in zip(vals, bits):
        eq = v == best
        mask[eq] |= np.uint8(b)
        amb |= ~eq & (v >= thr)
    return mask, amb


def _one(og: OpenGrid, rows: _Rows, dr: int, dc: int) -> tuple[np.ndarray, np.ndarray]:
    """Bits and ambiguous flags over the rectangle of attacker cells of displacement ``(dr, dc)``."""
    r0, r1, c0, c1 = _rect(og.h, og.w, dr, dc)
    if abs(dr) >= 2 and abs(dc) >= 2:  # only the two steps towards the attacker compete
        steps = [(-int(np.sign(dr)), 0), (0, -int(np.sign(dc)))]
    else:
        steps = list(og.steps)
    vals = [rows.get(dr + f[0], dc + f[1])[r0:r1, c0:c1] for f in steps]
    return _classify(vals, [1 << STEPS.index(f) for f in steps])


def build_band(og: OpenGrid) -> Band:
    """The band's bits for every displacement outside the cones (the rare near-ties by the reference)."""
    h, w = og.h, og.w
    grid_r, grid_c = np.meshgrid(np.arange(-(h - 1), h), np.arange(-(w - 1), w), indexing="ij")
    inband = (cone(grid_r, grid_c) == 0) & ((grid_r != 0) | (grid_c != 0))
    drs, dcs = grid_r[inband], grid_c[inband]  # row-major: by row displacement, then column
    r0s, c0s = np.maximum(0, -drs), np.maximum(0, -dcs)
    sizes = (h - np.abs(drs)) * w  # whole grid rows [r0, r1) of each displacement
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    base = np.zeros(grid_r.shape, dtype=np.int64)
    base[inband] = starts - r0s * w
    vals = np.zeros(int(sizes.sum()), dtype=np.uint8)
    rows = _Rows(og)
    amb_a: list[np.ndarray] = []
    amb_d: list[np.ndarray] = []
    amb_at: list[np.ndarray] = []
    last = None
    for dr, dc, s, c0 in zip(drs.tolist(), dcs.tolist(), starts.tolist(), c0s.tolist()):
        if dr != last:
            rows.evict_below(dr - 1)
            last = dr
        mask, amb = _one(og, rows, dr, dc)
        block = vals[s : s + mask.shape[0] * w].reshape(mask.shape[0], w)
        block[:, c0 : c0 + mask.shape[1]] = mask
        if amb.any():
            r0 = max(0, -dr)
            i, j = np.nonzero(amb)
            amb_a.append(og.cell_of[r0 + i, c0 + j])
            amb_d.append(og.cell_of[r0 + i + dr, c0 + j + dc])
            amb_at.append(s + i * w + c0 + j)
    if amb_a:
        vals[np.concatenate(amb_at)] = og.exact_masks(np.concatenate(amb_d), np.concatenate(amb_a))
    return Band(h, w, base, vals)
