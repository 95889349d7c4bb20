"""Security moves of eq. (7) on an open grid: a rule for most pairs, exact images for the rest.

On an ``h x w`` grid without obstacles (4 neighbours, centres ``(column, -row)``,
game moves the in-grid steps, plus the zero step with ``game_stay``) the
security bits of :mod:`reachavoid.grid.model.games` are computed without a pass over
every pair. Write a pair as the displacement ``delta = d - a`` (rows, columns;
rows grow downwards) and the attacker's cell ``a``; for a row (defender step)
``f`` and a column (attacker step) ``e`` the squared payoff is
``L^2 = w_e / q_f(e)`` with ``w_e = |a + e - t|^2`` and
``q_f(e) = |delta + f - e|^2`` (``q = 0``: capture, ``L = inf``).

**Lemma.** If ``a`` is not ``t`` nor next to it (so every ``w_e >= 1``) and rows
``f, g`` satisfy ``q_f(e) >= q_g(e) + 1`` and ``q_g(e) >= 1`` for every column
``e``, then ``f`` is not a security move. Proof: let ``e1`` be a column where
row ``g`` attains its minimum (``E(a)`` is not empty; ``q_g > 0`` makes it
finite). Then ``min_e L_f^2 <= w_e1 / q_f(e1) <= L_g^2 q / (q + 1)`` with
``q = q_g(e1) < Q = h^2 + w^2`` (both ends are cells), so in ``L`` row ``f`` is
below row ``g`` by a relative margin ``> 1 / (2Q)``. With ``Q <= 2^22`` that is
``> 1.1e-7``, far above ``TIE_RTOL = 1e-9`` and the float64 rounding of the
reference table (3 ulp per payoff): the reference marks ``f`` below its maximin.

**Cone rule.** If ``delta_r >= |delta_c| + 2`` and ``delta != (2, 0)`` (and
``a`` is not ``t`` nor next to it), the only security move is ``N = (-1, 0)``,
towards the attacker; by the grid's symmetries the same holds for ``S``
(``-delta_r >= |delta_c| + 2``, ``delta != (-2, 0)``), ``W`` and ``E``. Proof:
``N`` is a move (it ends between d and a). ``q_f(e) - q_N(e) = 2 (f - N).(delta - e)
+ |f|^2 - 1``, and with ``|e_r| + |e_c| <= 1`` this is at least ``4 (delta_r - 1)``
for ``S``, ``2 (delta_r + delta_c - 1) >= 2`` for ``E``, ``2 (delta_r - delta_c - 1)
>= 2`` for ``W`` and ``2 (delta_r - 1) - 1 >= 1`` for the zero step. ``q_N(e) = 0``
means ``delta = e + (1, 0)``, which with ``delta_r >= 2`` is only ``(2, 0)``. So
the lemma applies to every other row, and the maximin row is ``N`` alone.
Walls only remove rows and columns, which keeps every inequality.

**Two rows in the band.** Elsewhere, when ``|delta_r| >= 2`` and ``|delta_c| >= 2``,
the lemma removes the step away from ``a`` along each axis (difference ``>= 4``
against the step towards it along that axis) and the zero step (``>= 1``), with
``q_g >= 1`` since ``|delta_c| >= 2``: only the two steps towards ``a`` compete.

**Exact classification.** The remaining pairs (the band ``||delta_r| - |delta_c|| <= 1``
and short displacements) are computed by displacement: for a fixed ``delta``
the row values over all attacker cells are images ``min_e W_e / q_f(e)``, with
``W_e`` the image of ``w_e`` and ``q_f(e)`` one integer. These are quotients of
integers at most ``Q``, each rounded once, so two of them are equal in float64
iff they are equal exactly (distinct ones differ by a relative ``>= Q^-2 >= 2^-44``).
A row equal to the best is a tie (the reference's values differ by a few ulp);
one below ``best * (1 - 2.2e-9)`` is below the reference's tolerance even after
its square root; the rare ones in between are recomputed by the reference's own
float64 formulas (:func:`reachavoid.grid.model.games._exact_bits`). Attackers next to the
target (payoffs 0) have their own exact rule (:attr:`OpenGrid.special`).

So :meth:`OpenGrid.slot_rows` equals the float64 table bit for bit;
:func:`reachavoid.grid.solve.opengrid_bdd.security_bdds` builds the same relations as BDDs
by blocks of the variable order, without visiting the pairs of the cones.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from reachavoid.grid.model.abstraction import Abstraction
    from reachavoid.grid.model.games import _Fast

__all__ = ["OpenGrid", "open_grid", "STEPS", "cone", "band_bytes", "BAND_LIMIT", "Band", "build_band"]

#: The steps (row, column) of the direction bits: E, N, W, S, zero (``game_stay``).
STEPS = ((0, 1), (-1, 0), (0, -1), (1, 0), (0, 0))
#: Largest ``h^2 + w^2`` of the fast path (the margins of the module docstring).
Q_LIMIT = 1 << 22
#: Largest band (bytes, :func:`band_bytes`) of the fast path; larger grids take the general path.
BAND_LIMIT = 1 << 30
#: A row below ``best * (1 - _BELOW)`` (squared payoffs) is not a security move.
_BELOW = 2.2e-9


def band_bytes(h: int, w: int) -> int:
    """Bytes of the band's bits on an ``h x w`` open grid (whole grid rows per displacement).

    The band lies within ``| |dc| - |dr| | <= 2`` (the cones hold the rest), so only
    those ten column displacements per row displacement are looked at.
    """
    dr = np.arange(-(h - 1), h)[:, None]
    k = np.abs(dr)
    cand = k + np.arange(-2, 3)[None, :]  # |dc| candidates
    dc = np.concatenate([cand, -cand], axis=1)
    keep = (cand >= 0) & (cand < w)
    keep = np.concatenate([keep, keep & (cand > 0)], axis=1)  # dc = 0 once
    inband = keep & (cone(np.broadcast_to(dr, dc.shape), dc) == 0) & ((dr != 0) | (dc != 0))
    return int((np.broadcast_to((h - k) * w, dc.shape)[inband]).sum())


def cone(dr: np.ndarray, dc: np.ndarray) -> np.ndarray:
    """Direction bits (uint8) of the cone rule at displacements ``d - a``; 0 where it does not apply."""
    adr, adc = np.abs(dr), np.abs(dc)
    out = np.zeros(np.shape(dr), dtype=np.uint8)
    axis_r, axis_c = dc == 0, dr == 0
    out[(dr >= adc + 2) & ~(axis_r & (dr == 2))] = 1 << 1  # N
    out[(-dr >= adc + 2) & ~(axis_r & (dr == -2))] = 1 << 3  # S
    out[(dc >= adr + 2) & ~(axis_c & (dc == 2))] = 1 << 2  # W
    out[(-dc >= adr + 2) & ~(axis_c & (dc == -2))] = 1 << 0  # E
    return out


@dataclass(frozen=True, eq=False)
class OpenGrid:
    """An open grid's geometry, its special attacker cells and the band's exact images."""

    fp: _Fast
    h: int
    w: int
    t: tuple[int, int]
    stay: bool
    rc: np.ndarray  # (N, 2) 0-based row, column of each cell
    cell_of: np.ndarray  # (h, w) cell index
    dir_of_slot: np.ndarray  # (N, K) direction index of each game move slot, -1 none
    exact: Callable[..., np.ndarray]  # the reference's float64 security bits (games._exact_bits)

    @property
    def steps(self) -> tuple[tuple[int, int], ...]:
        return STEPS if self.stay else STEPS[:4]

    @cached_property
    def slot_bit(self) -> np.ndarray:
        """``(N, 5)`` uint16: the slot bit ``1 << r`` of each direction of each cell (0: no move)."""
        n, k = self.dir_of_slot.shape
        out = np.zeros((n, 5), dtype=np.uint16)
        for r in range(k):
            has = self.dir_of_slot[:, r] >= 0
            out[np.flatnonzero(has), self.dir_of_slot[has, r]] = np.uint16(1 << r)
        return out

    def exact_masks(self, d: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Direction bits of the pairs ``(d[i], a[i])`` by the reference's float64 formulas."""
        d, a = np.asarray(d, dtype=np.int64), np.asarray(a, dtype=np.int64)
        out = np.zeros(d.size, dtype=np.uint8)
        keep = (d != a) & (a != self.fp.target)
        if not keep.any():
            return out
        d, a = d[keep], a[keep]
        bits = self.exact(self.fp, d, a, self.fp.moves[d] >= 0).astype(np.int64)
        dirs = self.dir_of_slot[d]
        got = np.zeros(d.size, dtype=np.uint8)
        for r in range(dirs.shape[1]):
            on = ((bits >> r) & 1).astype(bool) & (dirs[:, r] >= 0)
            got[on] |= (np.uint8(1) << dirs[on, r].astype(np.uint8)).astype(np.uint8)
        out[keep] = got
        return out

    @cached_property
    def special(self) -> dict[int, np.ndarray]:
        """For each attacker cell ``a`` next to the target: the direction bits against every defender cell.

        The column of the target is 0 except in the row of the target itself (a capture there),
        whose minimum is positive (every other column has ``w_e > 0`` and no capture). So the
        step to the target is the only security move where it is a row, and elsewhere every
        row ties at 0.
        """
        rows = np.zeros(self.rc.shape[0], dtype=np.uint8)
        for k in range(5 if self.stay else 4):
            rows |= (self.slot_bit[:, k] > 0).astype(np.uint8) << np.uint8(k)
        out = {}
        for dr, dc in STEPS[:4]:
            r, c = self.t[0] + dr, self.t[1] + dc
            if 0 <= r < self.h and 0 <= c < self.w:
                a = int(self.cell_of[r, c])
                row = rows.copy()
                for k, (sr, sc) in enumerate(self.steps):  # defender cells with the target as a row
                    d = (self.t[0] - sr, self.t[1] - sc)
                    if 0 <= d[0] < self.h and 0 <= d[1] < self.w:
                        row[self.cell_of[d]] = np.uint8(1 << k)
                row[a] = 0  # captured: terminal
                out[a] = row
        return out

    @cached_property
    def band(self):  # -> reachavoid.grid.model.opengrid.Band
        return build_band(self)

    @cached_property
    def displacements(self) -> tuple[np.ndarray, np.ndarray]:
        """Over every displacement ``(dr, dc)`` of the grid, flat at ``(dr + h - 1) * (2w - 1) + dc + w - 1``:
        the cone rule's bits (255 in the band, 0 at ``(0, 0)``) and the band's index offsets."""
        h, w = self.h, self.w
        dr, dc = np.meshgrid(np.arange(-(h - 1), h), np.arange(-(w - 1), w), indexing="ij")
        tab = cone(dr, dc)
        inband = (tab == 0) & ((dr != 0) | (dc != 0))
        tab[inband] = 255
        return tab.reshape(-1), np.where(inband, self.band.base, 0).reshape(-1)

    def masks(self, ar, ac, dr, dc) -> np.ndarray:
        """Direction bits (uint8) of the pairs at cells ``(dr, dc)`` (defender) and ``(ar, ac)``
        (attacker), coordinates inside the grid; 0 at terminal pairs."""
        table, base = self.displacements
        x = (dr - ar + (self.h - 1)) * (2 * self.w - 1) + (dc - ac + (self.w - 1))
        m = table.take(x)
        p = np.flatnonzero(m == 255)
        if p.size:
            flat_x = np.broadcast_to(x, m.shape).reshape(-1)[p]
            a_at = (np.broadcast_to(ar, m.shape).reshape(-1)[p] * self.w + np.broadcast_to(ac, m.shape).reshape(-1)[p])
            m.reshape(-1)[p] = self.band.vals[base.take(flat_x) + a_at]
        near = np.abs(ar - self.t[0]) + np.abs(ac - self.t[1]) <= 1
        if near.any():
            near = np.broadcast_to(near, m.shape)
            idx = np.flatnonzero(near.reshape(-1))
            flat = m.reshape(-1)
            cells = self.cell_of[np.broadcast_to(ar, m.shape).reshape(-1)[idx],
                                 np.broadcast_to(ac, m.shape).reshape(-1)[idx]]
            dcell = self.cell_of[np.broadcast_to(dr, m.shape).reshape(-1)[idx],
                                 np.broadcast_to(dc, m.shape).reshape(-1)[idx]]
            vals = np.zeros(idx.size, dtype=np.uint8)
            for a, row in self.special.items():
                sel = cells == a
                vals[sel] = row[dcell[sel]]
            flat[idx] = vals  # the target itself: 0 (terminal)
        return m

    def slot_rows(self, d_idx: np.ndarray) -> np.ndarray:
        """Security bits ``[i, a]`` of the pairs ``(d_idx[i], a)`` as :func:`reachavoid.grid.model.games.security_rows`."""
        d_idx = np.asarray(d_idx, dtype=np.int64)
        ar, ac = self.rc[:, 0][None, :], self.rc[:, 1][None, :]
        dr, dc = self.rc[d_idx, 0][:, None], self.rc[d_idx, 1][:, None]
        m = self.masks(ar, ac, dr, dc)
        kind, lut = self.slot_lut
        return lut.take(kind[d_idx][:, None] * 32 + m)

    @cached_property
    def slot_lut(self) -> tuple[np.ndarray, np.ndarray]:
        """``(kind of each cell, table)``: slot bits ``table[kind * 32 + direction bits]`` (cells with the
        same moves, a handful of kinds on a grid, share a row)."""
        rows, kind = np.unique(self.slot_bit, axis=0, return_inverse=True)
        masks = np.arange(32)
        lut = np.zeros((rows.shape[0], 32), dtype=np.uint16)
        for k in range(5):
            lut |= ((masks[None, :] >> k) & 1).astype(np.uint16) * rows[:, k][:, None]
        return kind.reshape(-1).astype(np.int64), lut.reshape(-1)


def _dir_of_slot(ab: Abstraction, rc: np.ndarray, stay: bool) -> np.ndarray | None:
    """Direction index of every game move slot, or None unless the moves are exactly the in-grid steps."""
    gm = np.asarray(ab.game_moves)
    valid = gm >= 0
    off = rc[np.where(valid, gm, 0)] - rc[:, None, :]
    code = np.full(gm.shape, -1, dtype=np.int64)
    for k, (sr, sc) in enumerate(STEPS if stay else STEPS[:4]):
        code[valid & (off[..., 0] == sr) & (off[..., 1] == sc)] = k
    if (code[valid] < 0).any():
        return None
    h, w = ab.partition.grid or (0, 0)
    want = np.zeros(rc.shape[0], dtype=np.int64) + (1 if stay else 0)
    for sr, sc in STEPS[:4]:
        r, c = rc[:, 0] + sr, rc[:, 1] + sc
        want += (r >= 0) & (r < h) & (c >= 0) & (c < w)
    return code if np.array_equal(valid.sum(axis=1), want) else None


def open_grid(ab: Abstraction, fp: _Fast, exact: Callable[..., np.ndarray]) -> OpenGrid | None:
    """The open-grid structure when it applies (module docstring), else None (the general path);
    ``exact`` computes the reference's security bits of given pairs (for near-ties)."""
    part = ab.partition
    sc = ab.scenario
    if part.grid is None or part.rowcol is None or part.obstacles or sc.neighbours != 4:
        return None
    h, w = part.grid
    if h * w != part.size or h * h + w * w > Q_LIMIT or part.size < 2 or band_bytes(h, w) > BAND_LIMIT:
        return None
    rc = part.rowcol.astype(np.int64) - 1
    want = np.stack([rc[:, 1] + 1, -(rc[:, 0] + 1)], axis=1).astype(float)
    if not np.array_equal(np.asarray(part.centres, dtype=float), want):
        return None
    stay = bool(sc.game_stay)
    dirs = _dir_of_slot(ab, rc, stay)
    if dirs is None:
        return None
    cell_of = np.full((h, w), -1, dtype=np.int64)
    cell_of[rc[:, 0], rc[:, 1]] = np.arange(part.size)
    t = (int(rc[ab.target, 0]), int(rc[ab.target, 1]))
    return OpenGrid(fp, h, w, t, stay, rc, cell_of, dirs.astype(np.int8), exact)


# The band (formerly its own module): The band of an open grid: exact security bits at the displacements the cone rule leaves.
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
