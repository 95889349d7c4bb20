"""Matrix games of section 3.1: one finite zero-sum game per (defender, attacker) pair.

For a non-terminal pair (defender in d, attacker in a; a != d, a != target)
the rows are the defender's moves d', the columns the attacker's moves a', and
the entry is eq. (7)::

    L(a', d') = +inf                      if a' = d'   (capture)
              = 0                         if a' = x_t  (attacker reaches the target)
              = |x_a' - x_t| / |x_a' - x_d'|  otherwise

The defender maximises. The whole table is computed as numpy arrays, a block
of defender cells at a time; no Python loop runs per game. Each game gets its
pure maximin and minimax values, its security moves (maximin rows, ties kept
with a relative tolerance of 1e-9), and a saddle-point flag; the mixed value
(linear programming) is computed for single games on request.

Security moves alone (what the specification needs) take a faster path,
:func:`security_rows`: a float32 first pass, then an exact float64 re-check of
the near-ties. It returns exactly the bits of the float64 computation:

- payoffs are computed in float32 with relative error at most ``eps`` (bounded
  from the data, :func:`_f32_margin`); min and max are exact, so every float32
  row minimum ``m32_r`` and maximin ``M32`` is within ``eps`` of its float64
  value (up to the float64 rounding, far below);
- a row with ``m32_r < M32 (1 - delta)``, ``delta >= 8 eps + 1e-6``, is below
  the float64 threshold ``M (1 - 1e-9)``: not a security move; the float64
  maximin row is never dropped, so a pair with one row left has exactly that
  security move;
- ``0`` and ``inf`` are exact in both passes (the target, a capture), so a
  maximin of 0 or inf decides the ties exactly (``m_r <= M`` for every row);
- every other pair with two or more rows left (a near-tie) is recomputed in
  float64 by the formulas of the float64 table, element for element.

The float64 values themselves are within ``1e-16 R / dmin`` of the exact ones
(``R`` the coordinates' magnitude, ``dmin`` the least distance between
centres); the float32 pass runs only where ``delta < 1e-2``, which needs
``R / dmin`` below about ``10^4``, so that error stays below ``1e-12``, far
under ``delta``. Otherwise the float64 table is computed (``_MAX_DELTA``).
On grids (centres ``(column, -row)``) the pass works on squared payoffs, whose
ratios of exact integers are within 2 ulp (:class:`_GridKernel`).

On an open 4-neighbour grid :func:`security_rows` takes neither pass:
:mod:`reachavoid.grid.model.opengrid` decides most pairs by a proved rule and computes the
rest exactly, with the same bits.

Large tables are not stored: :class:`GameTable` computes a block of defender
rows on request, so the specification builds its security relations block by
block (:meth:`reachavoid.grid.solve.encoding.Encoding.pairs_blockwise`) in bounded memory.
"""

from __future__ import annotations

import csv
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property, partial
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.common.errors import SizeLimitError
from reachavoid.grid.model.abstraction import Abstraction

__all__ = ["Game", "GameTable", "build_games", "game_at", "count_note", "n_games", "TIE_RTOL", "CSV_LIMIT", "VALUES_LIMIT",
           "STORE_LIMIT", "security_rows", "require_csv_size"]

#: Relative tolerance under which two row minima are a tie (both security moves).
TIE_RTOL = 1e-9
#: Largest number of pairs written to a CSV decision table.
CSV_LIMIT = 2_000_000
_BLOCK_ENTRIES = 4_000_000
#: Pairs per block of the float32 pass (about 40 bytes each at its peak).
_FAST_ENTRIES = 1 << 21
#: Rows of the grid kernel's row minima kept per thread between blocks.
_ROW_CACHE_BYTES = 256 << 20
#: Above this margin the float32 pass would re-check too much: float64 only.
_MAX_DELTA = 1e-2
#: Largest number of pairs whose security masks a :class:`GameTable` stores (2 bytes each);
#: larger tables compute blocks of rows on request.
STORE_LIMIT = 1 << 20
#: ``build_games`` keeps the games' values by default up to this many games (non-terminal pairs).
VALUES_LIMIT = 100_000


def payoff(centres: np.ndarray, target: int, dest_d: np.ndarray, dest_a: np.ndarray) -> np.ndarray:
    """Eq. (7) for every defender destination in ``dest_d`` and attacker one in ``dest_a``.

    Returns ``L[i, j]`` for defender landing in ``dest_d[i]``, attacker in ``dest_a[j]``.
    """
    xd, xa = centres[dest_d], centres[dest_a]
    num = np.hypot(*(xa - centres[target]).T)
    same = dest_d[:, None] == dest_a[None, :]
    den = np.hypot(xa[None, :, 0] - xd[:, None, 0], xa[None, :, 1] - xd[:, None, 1])
    pay = num[None, :] / np.where(same, 1.0, den)
    pay[:, dest_a == target] = 0.0
    pay[same] = np.inf
    return pay


def _ties(vals: np.ndarray, best: np.ndarray) -> np.ndarray:
    """``vals`` equal to ``best`` up to TIE_RTOL (infinities tie only with themselves)."""
    finite = np.isfinite(vals) & np.isfinite(best)
    with np.errstate(invalid="ignore"):
        close = np.abs(np.where(finite, vals - best, 0.0)) <= TIE_RTOL * np.abs(np.where(finite, best, 0.0))
    return (vals == best) | (finite & close)


def _cells(x: np.ndarray, n: int) -> np.ndarray:
    """The distinct cells (integers in ``0..n-1``) of ``x``, ascending: ``np.unique(x)`` without
    its import of ``numpy.ma`` (20-40 ms of a command's start)."""
    return np.flatnonzero(np.bincount(x.ravel(), minlength=n))


def _block(centres, moves, target, d_idx, with_minimax: bool = True):
    """Values and security masks of the games at all pairs (d, a), d in ``d_idx``.

    Uses that a row minimum depends only on (defender destination, attacker
    cell): ``min_c L(d', G(a)_c)``; and a column maximum only on (defender
    cell, attacker destination). Returns ``(maximin, minimax, security bits)``, the bits
    as in :attr:`GameTable.security`.
    """
    n, k = moves.shape
    rows = moves[d_idx]  # (nd, K)
    rv = rows >= 0
    need = _cells(rows[rv], n)
    if need.size == 0:  # no defender of the block has a move: no rows, no security moves
        none = np.full((len(d_idx), n), -np.inf)
        minimax = np.where((moves >= 0).any(axis=1)[None, :], -np.inf, np.inf) * np.ones((len(d_idx), 1))
        return none, (minimax if with_minimax else None), np.zeros((len(d_idx), n), dtype=np.uint16)
    pos = np.zeros(n, dtype=np.int64)
    pos[need] = np.arange(need.size)
    lrows = payoff(centres, target, need, np.arange(n))  # (n_need, N)
    cv = moves >= 0  # (N, K): valid attacker moves of every cell a
    cols = np.where(cv, moves, 0)
    lcols = np.ascontiguousarray(lrows.T)  # (N, n_need): row gathers below are contiguous
    rmin_t = np.full((n, need.size), np.inf)
    for c in range(k):
        np.minimum(rmin_t, np.where(cv[:, c][:, None], lcols[cols[:, c]], np.inf), out=rmin_t)
    rmin = np.ascontiguousarray(rmin_t.T)  # (n_need, N)
    # maximin[d, a] = max_r rmin[G_r(d), a], one contiguous row gather per move slot r
    # (no (nd, K, N) array); the security bit r is set where row r ties with the maximin:
    # vals <= maximin always, so one comparison with a threshold (relative tolerance
    # for finite values; infinities tie only with themselves)
    at = pos[np.where(rv, rows, need[0] if need.size else 0)]  # (nd, K) rows of rmin
    maximin = np.full((len(d_idx), n), -np.inf)
    for r in range(k):
        g = rmin[at[:, r]]
        np.maximum(maximin, g if rv[:, r].all() else np.where(rv[:, r][:, None], g, -np.inf), out=maximin)
    fin = np.isfinite(maximin)
    thr = maximin.copy()
    thr[fin] -= TIE_RTOL * np.abs(maximin[fin])
    bits = np.zeros((len(d_idx), n), dtype=np.uint16)
    for r in range(k):
        bits |= ((rmin[at[:, r]] >= thr) & rv[:, r][:, None]).astype(np.uint16) << np.uint16(r)
    if not with_minimax:
        return maximin, None, bits
    cmax = np.where(rv[:, :, None], lrows[pos[np.where(rv, rows, 0)]], -np.inf).max(axis=1)
    minimax = np.full((len(d_idx), n), np.inf)
    for c in range(k):
        np.minimum(minimax, np.where(cv[:, c], cmax[:, cols[:, c]], np.inf), out=minimax)
    return maximin, minimax, bits


def _pay(cx: np.ndarray, cy: np.ndarray, num: np.ndarray, target: int, dp: np.ndarray, ap: np.ndarray) -> np.ndarray:
    """Eq. (7) elementwise, ``L(ap[i], dp[i])``, by the float64 operations of :func:`payoff`.

    ``cx, cy`` are the centres' coordinates, ``num[a] = hypot(x_a - x_t)`` as :func:`payoff` computes it.
    """
    dp, ap = np.broadcast_arrays(dp, ap)
    same = dp == ap
    den = np.hypot(cx[ap] - cx[dp], cy[ap] - cy[dp])
    den[same] = 1.0
    pay = num[ap] / den
    pay[ap == target] = 0.0
    pay[same] = np.inf
    return pay


def _exact_bits(fp: _Fast, d: np.ndarray, a: np.ndarray, cand: np.ndarray) -> np.ndarray:
    """Security bits of the pairs ``(d[i], a[i])`` in float64, as :func:`_block` computes them.

    ``cand[i, r]``: row r may be a security move (the others are below the maximin);
    only those rows are computed.
    """
    n = fp.moves.shape[0]
    i, r = np.nonzero(cand)
    # a row minimum depends on (d', a) only: neighbouring defenders share them
    keys, inv = np.unique(fp.moves[d[i], r].astype(np.int64) * n + a[i], return_inverse=True)
    dk, ak = np.divmod(keys, n)
    cols = fp.moves[ak]
    cv = cols >= 0
    pay = _pay(fp.cx, fp.cy, fp.num, fp.target, dk[:, None], np.where(cv, cols, 0))
    rmin = np.full(cand.shape, -np.inf)
    rmin[i, r] = np.where(cv, pay, np.inf).min(axis=1)[inv.reshape(-1)]
    maximin = rmin.max(axis=1)
    thr = maximin.copy()
    fin = np.isfinite(maximin)
    thr[fin] -= TIE_RTOL * np.abs(maximin[fin])
    keep = (rmin >= thr[:, None]) & cand
    return (keep.astype(np.uint16) << np.arange(fp.moves.shape[1], dtype=np.uint16)).sum(axis=1, dtype=np.uint16)


@dataclass(frozen=True, eq=False)
class _Fast:
    """What the float32 pass needs: centred float32 centres, distances to the target, the margin."""

    centres: np.ndarray  # float64, as given (for the exact re-check)
    cx: np.ndarray
    cy: np.ndarray
    num: np.ndarray  # float64 distances to the target, as payoff() computes them
    c32: np.ndarray  # (N, 2) float32, centred
    num32: np.ndarray  # (N,) float32 distance of every cell to the target
    moves: np.ndarray
    target: int
    delta: float  # relative margin of the float32 pass (>= 1: float64 only)
    cache: threading.local = field(default_factory=threading.local, repr=False)  # per-thread rows
    grid: _GridKernel | None = None  # the gather-free pass on grids (set by _fast)
    open: Any = None  # reachavoid.grid.model.opengrid.OpenGrid: the rule and band of an open grid (set by _fast)


_U32 = float(np.finfo(np.float32).eps) / 2  # unit roundoff of float32


def _f32_margin(centres: np.ndarray, c32: np.ndarray) -> float:
    """``delta`` of the module docstring: 8 times a bound on the float32 relative error, plus 1e-6.

    With coordinates off by at most ``E`` after rounding to float32 and distinct
    centres at least ``dmin`` apart, a float32 distance is off by at most
    ``2 sqrt(2) E / dmin + 3 u`` relatively (``u`` = 2^-24), a payoff (a ratio
    of two distances) by twice that plus ``u``.
    """
    err = float(np.abs(c32.astype(np.float64) - centres).max(initial=0.0))
    scale = 0.0
    if err > 0:
        from scipy.spatial import cKDTree  # only for inexact coordinates (polygon arenas)

        dist, _ = cKDTree(centres).query(centres, k=2)
        dmin = float(dist[:, 1].min()) if len(centres) > 1 else 1.0
        if dmin <= 0:
            return 1.0
        scale = 2 * np.sqrt(2) * err / dmin
    eps = 2 * (scale + 3 * _U32) + _U32
    return 8 * eps + 1e-6


def _fast(ab: Abstraction) -> _Fast:
    part = ab.partition
    centres = np.asarray(part.centres, dtype=np.float64)
    centred = centres - centres.mean(axis=0) if len(centres) else centres
    # exact coordinates (grids) stay uncentred: integers are exact in float32, differences too
    base = centres if np.array_equal(centres.astype(np.float32).astype(np.float64), centres) else centred
    c32 = base.astype(np.float32)
    d = c32 - c32[ab.target]
    num32 = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
    num = np.hypot(*(centres - centres[ab.target]).T)
    cx, cy = np.ascontiguousarray(centres[:, 0]), np.ascontiguousarray(centres[:, 1])
    fp = _Fast(centres, cx, cy, num, c32, num32, np.asarray(ab.game_moves), ab.target, _f32_margin(base, c32))
    object.__setattr__(fp, "grid", _grid_kernel(fp, ab))
    from reachavoid.grid.model.opengrid import open_grid

    object.__setattr__(fp, "open", open_grid(ab, fp, _exact_bits))
    return fp


def _rmin32(fp: _Fast, need: np.ndarray) -> np.ndarray:
    """``R[j, a] = min_c L32(need_j, g_c(a))`` (float32), plus a last row of -inf (no move)."""
    n, k = fp.moves.shape
    c = fp.c32
    pay = np.empty((n + 1, need.size), dtype=np.float32)  # pay[a', j]; row n: no move (+inf)
    dx = c[:, 0, None] - c[need, 0][None, :]
    dy = c[:, 1, None] - c[need, 1][None, :]
    np.multiply(dx, dx, out=dx)
    dx += dy * dy
    del dy
    np.sqrt(dx, out=dx)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(fp.num32[:, None], dx, out=pay[:n])
    del dx
    pay[fp.target, :] = 0.0
    pay[need, np.arange(need.size)] = np.inf
    pay[n] = np.inf
    cols = np.where(fp.moves >= 0, fp.moves, n)
    rmin = pay[cols[:, 0]]
    tmp = np.empty_like(rmin)
    for slot in range(1, k):
        np.take(pay, cols[:, slot], axis=0, out=tmp)
        np.minimum(rmin, tmp, out=rmin)
    del pay, tmp
    out = np.empty((need.size + 1, n), dtype=np.float32)
    out[:-1] = rmin.T
    out[-1] = -np.inf
    return out


def _rmin_cached(fp: _Fast, need: np.ndarray) -> np.ndarray:
    """:func:`_rmin32` rows, reusing those of this thread's previous block.

    Consecutive blocks of defender rows share most of their destinations (a
    block of ``B`` cells of a grid of width ``W`` moves to about ``B + 2 W``
    cells): each row is computed once, not up to three times.
    """
    prev = getattr(fp.cache, "rows", None)
    out = np.empty((need.size + 1, fp.moves.shape[0]), dtype=np.float32)
    out[-1] = -np.inf
    have = np.zeros(need.size, dtype=bool)
    if prev is not None:
        keys, vals = prev
        at = np.minimum(np.searchsorted(keys, need), keys.size - 1)
        have = keys[at] == need
        out[:-1][have] = vals[at[have]]
    if not have.all():
        out[:-1][~have] = _rmin32(fp, need[~have])[:-1]
    fp.cache.rows = (need, out[:-1])
    return out


def _fast_bits(fp: _Fast, d_idx: np.ndarray) -> np.ndarray:
    """Security bits ``(len(d_idx), N)`` by the float32 pass and the exact re-check (module docstring)."""
    n, k = fp.moves.shape
    rows = fp.moves[d_idx]
    rv = rows >= 0
    need = _cells(rows[rv], n)
    pos = np.zeros(n, dtype=np.int64)
    pos[need] = np.arange(need.size)
    rmin = _rmin_cached(fp, need)
    at = np.where(rv, pos[np.where(rv, rows, 0)], need.size)  # rows of rmin; need.size: no move
    vals = [rmin[at[:, r]] for r in range(k)]
    del rmin
    best = vals[0].copy()
    for v in vals[1:]:
        np.maximum(best, v, out=best)
    thr = best * np.float32(1 - fp.delta)
    plain = ~((best > 0) & (best < np.inf))  # 0, inf, -inf: exact ties
    thr[plain] = best[plain]
    bits = np.zeros(best.shape, dtype=np.uint16)
    for r, v in enumerate(vals):
        bits |= (v >= thr).astype(np.uint16) << np.uint16(r)
    bits &= (rv.astype(np.uint16) << np.arange(k, dtype=np.uint16)).sum(axis=1, dtype=np.uint16)[:, None]
    redo = (bits & (bits - np.uint16(1))).astype(bool) & ~plain  # two or more rows left
    i, a = np.nonzero(redo)
    if i.size:
        b = bits[i, a]
        cand = ((b[:, None] >> np.arange(k, dtype=np.uint16)) & 1).astype(bool)
        bits[i, a] = _exact_bits(fp, d_idx[i], a, cand)
    return bits


@dataclass(frozen=True, eq=False)
class _GridKernel:
    """The float32 pass on a grid whose centres are ``(column, -row)``: no gathers.

    With squared payoffs ``L^2 = |a' - t|^2 / |a' - d'|^2`` (the same order, so
    the same maximin rows and a margin ``(1 - delta)^2``), the payoffs of one
    defender destination ``d'`` against every attacker cell are one product of
    two images, the squared distances to the target (padded with +inf off the
    grid and on obstacles) and a window of the table ``1 / (dr^2 + dc^2)``; the
    attacker's row minimum is then a minimum of shifted windows, one per move
    offset. Integer coordinates make every squared distance exact in float32,
    so each payoff is within 2 ulp.
    """

    fp: _Fast
    h: int
    w: int
    img: np.ndarray  # (N,) image index (row-major h x w) of every cell
    cell_of_img: np.ndarray  # (h*w,) cell of every image index, -1 on obstacles
    num2: np.ndarray  # (h+2, w+2) float32
    inv2: np.ndarray  # (2h+3, 2w+3) float32, centred at (h+1, w+1)
    offsets: tuple[tuple[int, int], ...]  # the attacker's game moves
    cache: threading.local = field(default_factory=threading.local, repr=False)

    def rmin_row(self, d: int) -> np.ndarray:
        """``min_c L^2(d', g_c(a))`` over every image cell ``a`` (flat, float32), for ``d' = d``."""
        h, w = self.h, self.w
        r0, c0 = divmod(int(self.img[d]), w)
        with np.errstate(invalid="ignore"):  # 0 * inf where d' is the target: the capture below
            pay = self.num2 * self.inv2[h - r0 : 2 * h + 2 - r0, w - c0 : 2 * w + 2 - c0]
        pay[r0 + 1, c0 + 1] = np.inf  # capture
        (dr, dc), *rest = self.offsets
        out = pay[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w].copy()
        for dr, dc in rest:
            np.minimum(out, pay[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w], out=out)
        return out.reshape(-1)

    def rows(self, need: np.ndarray) -> dict[int, np.ndarray]:
        """Row minima of the cells ``need``, reusing this thread's earlier rows.

        Blocks come in row-major order (a strip of one grid row at a time), and
        a strip needs the rows of the grid rows above and below it: rows are
        kept from the lowest grid row of ``need`` on (about three grid rows),
        up to ``_ROW_CACHE_BYTES`` per thread, so each is computed about once.
        """
        prev: dict[int, np.ndarray] = getattr(self.cache, "rows", {})
        got = {d: prev[d] if d in prev else self.rmin_row(d) for d in need.tolist()}
        lo = int(self.img[need].min()) // self.w if need.size else 0
        cap = max(need.size, _ROW_CACHE_BYTES // (4 * self.h * self.w))
        for d, row in prev.items():
            if len(got) >= cap:
                break
            if d not in got and int(self.img[d]) // self.w >= lo:
                got[d] = row
        self.cache.rows = got
        return got


def _grid_kernel(fp: _Fast, ab: Abstraction) -> _GridKernel | None:
    """The grid kernel when it applies: centres ``(column, -row)``, and every cell's game
    moves exactly its free neighbours at a fixed set of offsets."""
    part = ab.partition
    if part.grid is None or part.rowcol is None or part.size == 0:
        return None
    h, w = part.grid
    rc = part.rowcol.astype(np.int64) - 1
    if not np.array_equal(part.centres, np.stack([rc[:, 1] + 1, -(rc[:, 0] + 1)], axis=1).astype(float)):
        return None
    moves = fp.moves
    valid = moves >= 0
    dest = np.where(valid, moves, 0)
    offs = {(int(a), int(b)) for a, b in (rc[dest] - rc[:, None, :])[valid].tolist()}
    img = rc[:, 0] * w + rc[:, 1]
    cell_of_img = np.full(h * w, -1, dtype=np.int64)
    cell_of_img[img] = np.arange(part.size)
    want = np.zeros(valid.sum(axis=1).shape, dtype=np.int64)
    for dr, dc in offs:  # every free neighbour at an offset must be a move of the cell
        r, c = rc[:, 0] + dr, rc[:, 1] + dc
        inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        want += inside & (cell_of_img[np.where(inside, r * w + c, 0)] >= 0)
    if not offs or not np.array_equal(want, valid.sum(axis=1)):
        return None
    t = rc[ab.target]
    num2 = np.full((h + 2, w + 2), np.inf, dtype=np.float32)
    num2[rc[:, 0] + 1, rc[:, 1] + 1] = ((rc - t) ** 2).sum(axis=1)
    rr = np.arange(-(h + 1), h + 2)[:, None]
    cc = np.arange(-(w + 1), w + 2)[None, :]
    with np.errstate(divide="ignore"):
        inv2 = (1.0 / (rr * rr + cc * cc).astype(np.float32)).astype(np.float32)
    return _GridKernel(fp, h, w, img, cell_of_img, num2, inv2, tuple(sorted(offs)))


def _grid_bits(gk: _GridKernel, d_idx: np.ndarray) -> np.ndarray:
    """Security bits ``(len(d_idx), N)`` by the grid kernel and the exact re-check."""
    fp = gk.fp
    k = fp.moves.shape[1]
    rows = fp.moves[d_idx]
    cache = gk.rows(_cells(rows[rows >= 0], fp.moves.shape[0]))
    c2 = np.float32((1 - fp.delta) ** 2)
    out = np.zeros((d_idx.size, fp.moves.shape[0]), dtype=np.uint16)
    redo_i: list[np.ndarray] = []
    redo_a: list[np.ndarray] = []
    size = gk.h * gk.w
    dtype = np.uint8 if k <= 8 else np.uint16
    best, thr = np.empty(size, dtype=np.float32), np.empty(size, dtype=np.float32)
    hit = np.empty(size, dtype=bool)
    bits, spare = np.empty(size, dtype=dtype), np.empty(size, dtype=dtype)
    identity = gk.img.size == size and bool((gk.img == np.arange(size)).all())
    for i, mv in enumerate(rows.tolist()):
        slots = [(r, cache[x]) for r, x in enumerate(mv) if x >= 0]
        if not slots:
            continue
        if len(slots) > 1:
            np.maximum(slots[0][1], slots[1][1], out=best)
        else:
            np.copyto(best, slots[0][1])
        for _, v in slots[2:]:
            np.maximum(best, v, out=best)
        np.multiply(best, c2, out=thr)
        for j, (r, v) in enumerate(slots):  # bit r: row r within the margin of the maximin
            np.greater_equal(v, thr, out=hit)
            np.left_shift(hit, r, out=bits if j == 0 else spare, dtype=dtype)
            if j:
                np.bitwise_or(bits, spare, out=bits)
        np.subtract(bits, dtype(1), out=spare)
        np.bitwise_and(spare, bits, out=spare)
        many = np.flatnonzero(spare != 0)  # two rows or more (nonzero on bool: 10x faster than on uint8)
        if many.size:
            b = best[many]
            many = many[(b > 0) & (b < np.inf) & (gk.cell_of_img[many] >= 0)]
            redo_i.append(np.full(many.size, i))
            redo_a.append(gk.cell_of_img[many])
        out[i] = bits if identity else bits[gk.img]
    if redo_i:
        ri, ra = np.concatenate(redo_i), np.concatenate(redo_a)
        if ri.size:
            b = out[ri, ra]
            cand = ((b[:, None] >> np.arange(k, dtype=np.uint16)) & 1).astype(bool)
            out[ri, ra] = _exact_bits(fp, d_idx[ri], ra, cand)
    return out


def _exact_rows(fp: _Fast, d_idx: np.ndarray) -> np.ndarray:
    """Security bits of whole rows in float64 (the margin is too wide for the float32 pass)."""
    return _block(fp.centres, fp.moves, fp.target, d_idx, with_minimax=False)[2]


def security_rows(fp: _Fast, d_idx: np.ndarray) -> np.ndarray:
    """Security bits ``[i, a]`` of the pairs ``(d_idx[i], a)``, 0 at terminal pairs."""
    d_idx = np.asarray(d_idx, dtype=np.int64)
    n = fp.moves.shape[0]
    if d_idx.size == 0:
        return np.zeros((0, n), dtype=np.uint16)
    out = np.empty((d_idx.size, n), dtype=np.uint16)
    step = max(1, _FAST_ENTRIES // max(1, n))
    if fp.open is not None:
        kernel: Callable[[np.ndarray], np.ndarray] = fp.open.slot_rows
    elif fp.delta >= _MAX_DELTA:
        kernel = partial(_exact_rows, fp)
    elif fp.grid is not None:
        kernel = partial(_grid_bits, fp.grid)
    else:
        kernel = partial(_fast_bits, fp)
    for lo in range(0, d_idx.size, step):
        out[lo : lo + step] = kernel(d_idx[lo : lo + step])
    out[:, fp.target] = 0
    out[np.arange(d_idx.size), d_idx] = 0
    return out


@dataclass(frozen=True)
class Game:
    """One matrix game; rows and columns are named by destination cells."""

    defender: str
    attacker: str
    rows: tuple[str, ...]
    cols: tuple[str, ...]
    matrix: np.ndarray
    maximin: float
    minimax: float
    security_moves: tuple[str, ...]
    saddle_point: bool
    mixed_value: float | None = None

    def to_json(self) -> dict:
        """JSON-ready dict; infinity is the string ``"inf"``."""

        def num(x: float):
            return "inf" if x == np.inf else ("-inf" if x == -np.inf else round(float(x), 6))

        out = {
            "defender": self.defender,
            "attacker": self.attacker,
            "rows": list(self.rows),
            "cols": list(self.cols),
            "matrix": [[num(x) for x in row] for row in self.matrix],
            "maximin": num(self.maximin),
            "minimax": num(self.minimax),
            "security_moves": list(self.security_moves),
            "saddle_point": self.saddle_point,
        }
        if self.mixed_value is not None:
            out["mixed_value"] = num(self.mixed_value)
        return out


def mixed_value(matrix: np.ndarray) -> float:
    """Value of the mixed extension for the maximising row player (a supremum).

    A column with an infinite entry is worth +inf to the defender as soon as it
    puts any weight on that row, so the supremum is the LP value of the game
    restricted to the all-finite columns (+inf when there are none).
    """
    from scipy.optimize import linprog  # only for --mixed: keeps `games` fast to start

    finite = matrix[:, np.isfinite(matrix).all(axis=0)]
    if finite.shape[1] == 0:
        return float("inf")
    m, n = finite.shape
    # variables (p_1..p_m, v): maximise v s.t. p^T A[:, c] >= v, sum p = 1, p >= 0
    res = linprog(
        c=np.r_[np.zeros(m), -1.0],
        A_ub=np.c_[-finite.T, np.ones(n)],
        b_ub=np.zeros(n),
        A_eq=np.r_[np.ones(m), 0.0][None, :],
        b_eq=[1.0],
        bounds=[(0, None)] * m + [(None, None)],
        method="highs",
    )
    if res.status != 0:
        raise RuntimeError(f"mixed-value LP failed: {res.message}")
    return float(-res.fun)


@dataclass(frozen=True, eq=False)
class GameTable:
    """The decision table: security moves of every non-terminal pair.

    Attributes
    ----------
    stored
        ``(N, N)`` bit masks indexed ``[d, a]`` (see :attr:`security`) when the
        table is stored (up to ``STORE_LIMIT`` pairs, or with values), else ``None``:
        :meth:`security_rows` then computes blocks of rows on request.
    maximin, minimax
        ``(N, N)`` float32 values (NaN for terminal pairs), or ``None`` when the
        table was built without them.
    n_games
        Number of games solved (non-terminal pairs).
    """

    abstraction: Abstraction
    stored: np.ndarray | None
    maximin: np.ndarray | None
    minimax: np.ndarray | None
    n_games: int

    @cached_property
    def _kernel(self) -> _Fast:
        return _fast(self.abstraction)

    @cached_property
    def security(self) -> np.ndarray:
        """``(N, N)`` bit masks indexed ``[d, a]``: bit r set when
        ``abstraction.game_moves[d, r]`` is a security move; 0 for terminal pairs.

        For a table that is not stored this computes (and keeps) all ``N^2``
        masks, 2 bytes each: large callers use :meth:`security_rows` instead.
        """
        if self.stored is not None:
            return self.stored
        return self.security_rows(np.arange(self.abstraction.partition.size))

    def security_rows(self, d_idx: np.ndarray) -> np.ndarray:
        """The bit masks ``[i, a]`` of the defender cells ``d_idx`` against every attacker cell.

        Rows of the stored table, or computed by :func:`security_rows` (memory
        of the rows asked for); safe to call from a worker thread.
        """
        if self.stored is not None:
            return self.stored[np.asarray(d_idx, dtype=np.int64)]
        return security_rows(self._kernel, d_idx)

    def open_grid(self) -> Any:
        """The structure of an open grid (:class:`reachavoid.grid.model.opengrid.OpenGrid`), or None: the general path."""
        return self._kernel.open

    def is_terminal(self, d: int, a: int) -> bool:
        """Is (d, a) a pair without a game (captured, or the attacker on the target)?"""
        return a == d or a == self.abstraction.target

    def security_cells(self, d: int, a: int) -> list[int]:
        """Destination cells of the defender's security moves at pair (d, a)."""
        bits = int(self.security_rows(np.array([d]))[0, a])
        return [int(c) for r, c in enumerate(self.abstraction.game_moves[d]) if c >= 0 and bits >> r & 1]

    def game(self, defender: str, attacker: str, mixed: bool = False) -> Game:
        """The full game at one pair, by cell names (:func:`game_at`)."""
        return game_at(self.abstraction, defender, attacker, mixed)

    def count_note(self) -> str:
        """How many games were solved, against the paper's count nm(nm-2)."""
        return count_note(self.abstraction)

    def write_csv(self, path: str | Path) -> int:
        """Write the decision table (the generated eq. (17)) through a temporary file and a
        rename; returns the number of rows."""
        from reachavoid.common.staging import atomic_file

        require_csv_size(self.abstraction)
        rows = [0]

        def write(tmp: Path) -> None:
            with tmp.open("w", newline="") as fh:
                rows[0] = self._write_rows(csv.writer(fh))

        atomic_file(path, write)
        return rows[0]

    def _write_rows(self, w: Any) -> int:
        part = self.abstraction.partition
        n = part.size
        w.writerow(["defender", "attacker", "security_moves", "maximin", "minimax", "saddle_point"])
        gm = self.abstraction.game_moves
        t = self.abstraction.target
        rows = 0
        for d in range(n):
            row = self.security_rows(np.array([d]))[0]
            for a in range(n):
                if a == d or a == t:  # terminal: no game (is_terminal, without the name lookup)
                    continue
                bits = int(row[a])
                moves = "|".join(part.names[c] for r, c in enumerate(gm[d]) if c >= 0 and bits >> r & 1)
                vals = ["", "", ""]
                if self.maximin is not None and self.minimax is not None:
                    lo, hi = float(self.maximin[d, a]), float(self.minimax[d, a])
                    vals = [f"{lo:.6g}", f"{hi:.6g}", str(lo == hi)]
                w.writerow([part.names[d], part.names[a], moves, *vals])
                rows += 1
        return rows


def game_at(ab: Abstraction, defender: str, attacker: str, mixed: bool = False) -> Game:
    """The full game at one pair of cells, by name; needs no table (one small matrix)."""
    part = ab.partition
    d, a = part.cell(defender, "defender"), part.cell(attacker, "attacker")
    if a == d or a == ab.target:
        why = "captured" if a == d else "the attacker is on the target"
        raise ValueError(f"no game at defender {defender}, attacker {attacker}: {why}")
    rows = [int(x) for x in ab.game_moves[d] if x >= 0]
    cols = [int(x) for x in ab.game_moves[a] if x >= 0]
    matrix = payoff(part.centres, ab.target, np.array(rows, dtype=np.int64), np.array(cols, dtype=np.int64))
    rmin = matrix.min(axis=1) if cols else np.full(len(rows), np.inf)
    maximin = float(rmin.max()) if rows else -np.inf
    minimax = float(matrix.max(axis=0).min()) if rows and cols else (np.inf if rows else -np.inf)
    secure = _ties(rmin, np.array(maximin)) if rows else np.zeros(0, dtype=bool)
    return Game(
        defender=part.names[d],
        attacker=part.names[a],
        rows=tuple(part.names[x] for x in rows),
        cols=tuple(part.names[x] for x in cols),
        matrix=matrix,
        maximin=maximin,
        minimax=minimax,
        security_moves=tuple(part.names[x] for r, x in enumerate(rows) if secure[r]),
        saddle_point=bool(maximin == minimax),
        mixed_value=mixed_value(matrix) if mixed and rows and cols else None,
    )


def require_csv_size(ab: Abstraction) -> None:
    """Refuse (:class:`SizeLimitError`) a CSV decision table of more than ``CSV_LIMIT`` games."""
    if n_games(ab) > CSV_LIMIT:
        raise SizeLimitError(f"{n_games(ab)} pairs: the CSV table is written up to {CSV_LIMIT}")


def n_games(ab: Abstraction) -> int:
    """Number of non-terminal pairs: N^2 minus the N captured and the N on-target pairs, plus (t, t)."""
    n = ab.partition.size
    return n * n - 2 * n + 1


def count_note(ab: Abstraction) -> str:
    """How many games there are, against the paper's count nm(nm-2)."""
    part = ab.partition
    count = n_games(ab)
    cells = part.size + len(part.obstacles)
    paper = cells * (cells - 2)
    text = f"{count} games solved"
    if count != paper:
        text += (
            f"; the paper's nm(nm-2) = {paper} counts {cells} cells, removes the {cells} pairs "
            f"with both players in one cell and the {cells} with the attacker on the target, "
            "and so removes the pair (target, target) twice (+1)"
        )
        if part.obstacles:
            text += f"; here {len(part.obstacles)} obstacle cells are not in the game"
    return text


def build_games(abstraction: Abstraction, keep_values: bool | None = None, store: bool | None = None) -> GameTable:
    """Solve the matrix game of every non-terminal pair, vectorized by blocks.

    ``keep_values`` (default: up to ``VALUES_LIMIT`` games) keeps the maximin
    and minimax arrays, which only the CSV table shows (they double the time,
    and the float64 path computes them). Without them the security masks come
    from the float32 pass with exact re-checks (module docstring): computed
    now and stored when ``store`` (default: up to ``STORE_LIMIT`` pairs), else
    computed block by block when asked for (:meth:`GameTable.security_rows`).
    """
    part = abstraction.partition
    n = part.size
    count = n * n - 2 * n + 1 if n else 0
    if keep_values is None:  # (by games, as report.py's games.csv limit counts them)
        keep_values = count <= VALUES_LIMIT
    if store is None:
        store = keep_values or n * n <= STORE_LIMIT
    if keep_values:
        return _valued_table(abstraction)
    table = GameTable(abstraction, None, None, None, n_games=count)
    if store:
        return GameTable(abstraction, table.security_rows(np.arange(n)), None, None, n_games=count)
    return table


def _valued_table(abstraction: Abstraction) -> GameTable:
    """The table with its float64 maximin and minimax values (the reference computation)."""
    part = abstraction.partition
    n, t = part.size, abstraction.target
    moves = abstraction.game_moves
    k = moves.shape[1]
    security = np.zeros((n, n), dtype=np.uint16)
    maximin = np.full((n, n), np.nan, dtype=np.float32)
    minimax = np.full((n, n), np.nan, dtype=np.float32)
    step = max(1, _BLOCK_ENTRIES // max(1, n * k))
    a_all = np.arange(n)
    for lo in range(0, n, step):
        d_idx = np.arange(lo, min(n, lo + step))
        mx, mn, bits = _block(part.centres, moves, t, d_idx, with_minimax=True)
        security[lo : lo + len(d_idx)] = bits
        maximin[lo : lo + len(d_idx)] = mx
        minimax[lo : lo + len(d_idx)] = mn
    terminal = np.zeros((n, n), dtype=bool)
    terminal[a_all, a_all] = True
    terminal[:, t] = True
    security[terminal] = 0
    maximin[terminal] = np.nan
    minimax[terminal] = np.nan
    return GameTable(abstraction, security, maximin, minimax, n_games=int(n * n - terminal.sum()))
