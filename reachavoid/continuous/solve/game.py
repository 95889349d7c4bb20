"""The solver of the finite game: a greatest fixpoint over bit-packed state sets.

The game is Moore for the defender (it commits for the whole period before the
attacker moves): with G the terminal set (certain capture or a certificate) and S
the states whose attacker cannot touch the target within one period,

    W = nu X. G | (S & CPre(X)),
    CPre(X) = {(A, D) : exists D' in PostD(D), for all A' in PostA(A): (A', D') in X}.

A set of states is an array (attacker cells, words) of uint64: the defender cells
(index i * nx + j) are bits, so shifting a row by s bits moves every defender
cell by the flat offset s (the move masks remove what wraps around a grid row).
``for all A'`` is an erosion over the attacker's grid axes by the stencil PostA,
computed row by row of the stencil from 1-D erosions of growing width; ``exists
D'`` is a union over the defender's moves of shifted rows and'ed with the move's
mask of legal sources.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from reachavoid.common import progress
from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.solve.abstraction import Abstraction

__all__ = ["pack", "unpack", "shift_bits", "erode", "dilate", "Solution", "solve"]

ALL = np.uint64(0xFFFFFFFFFFFFFFFF)


def pack(rows: np.ndarray) -> np.ndarray:
    """Boolean rows (n, N) to uint64 words (n, ceil(N / 64)); bit k of row = word k // 64, bit k % 64."""
    rows = np.asarray(rows, bool)
    n, nbits = rows.shape
    words = -(-nbits // 64)
    b = np.packbits(rows, axis=1, bitorder="little")
    out = np.zeros((n, words * 8), np.uint8)
    out[:, : b.shape[1]] = b
    return out.view("<u8").astype(np.uint64)


def unpack(words: np.ndarray, nbits: int) -> np.ndarray:
    """The inverse of :func:`pack`."""
    w = np.ascontiguousarray(words, dtype="<u8")
    b = w.view(np.uint8).reshape(w.shape[:-1] + (-1,))
    return np.unpackbits(b, axis=-1, bitorder="little", count=nbits).astype(bool)


def shift_bits(z: np.ndarray, s: int) -> np.ndarray:
    """out bit k = z bit (k + s) along the last axis (zeros shifted in)."""
    nw = z.shape[-1]
    q, r = divmod(abs(s), 64)
    out = np.zeros_like(z)
    if q >= nw:
        return out
    r64, l64 = np.uint64(r), np.uint64(64 - r)
    if s >= 0:
        out[..., : nw - q] = z[..., q:] >> r64 if r else z[..., q:]
        if r and q + 1 < nw:
            out[..., : nw - q - 1] |= z[..., q + 1:] << l64
    else:
        out[..., q:] = z[..., : nw - q] << r64 if r else z[..., : nw - q]
        if r and q + 1 < nw:
            out[..., q + 1:] |= z[..., : nw - q - 1] >> l64
    return out


def _shift_axis(x: np.ndarray, d: int, axis: int) -> np.ndarray:
    """out[k] = x[k + d] along ``axis``, all-ones where k + d is off the grid."""
    out = np.full_like(x, ALL)
    n = x.shape[axis]
    if abs(d) >= n:
        return out
    src = [slice(None)] * x.ndim
    dst = [slice(None)] * x.ndim
    src[axis] = slice(max(0, d), min(n, n + d))
    dst[axis] = slice(max(0, -d), min(n, n - d))
    out[tuple(dst)] = x[tuple(src)]
    return out


def erode(x: np.ndarray, stencil: np.ndarray) -> np.ndarray:
    """out[i, j] = AND over (di, dj) in stencil of x[i + di, j + dj] (cells off the grid: no constraint).

    ``x`` has shape (ny, nx, words). Every row of the stencil must be an interval
    symmetric in dj (true of the attacker's disk-like stencil).
    """
    widths: dict[int, int] = {}
    for di in np.unique(stencil[:, 0]):
        dj = np.sort(stencil[stencil[:, 0] == di, 1])
        w = int(dj[-1])
        if not (dj[0] == -w and dj.size == 2 * w + 1):
            raise ValueError("stencil rows must be symmetric intervals")
        widths[int(di)] = w
    by_width = {0: x}
    acc = x
    for w in range(1, max(widths.values()) + 1):
        acc = acc & _shift_axis(x, w, 1) & _shift_axis(x, -w, 1)
        by_width[w] = acc
    out = np.full_like(x, ALL)
    for di, w in widths.items():
        out &= _shift_axis(by_width[w], di, 0)
    return out


def dilate(z: np.ndarray, flat_moves: np.ndarray, masks: np.ndarray) -> np.ndarray:
    """out[a] bit d = OR over moves k of masks[k] bit d and z[a] bit (d + flat_moves[k]).

    A move s = 64 q + r (0 <= r < 64) is a bit shift by r and a word shift by q;
    the bit shifts are computed once per distinct r on z with one zero word in
    front, and every move then costs one and/or over a word slice.
    """
    nw = z.shape[-1]
    out = np.zeros_like(z)
    zp = np.concatenate([np.zeros(z.shape[:-1] + (1,), z.dtype), z], axis=-1)
    by_r: dict[int, list[tuple[int, np.ndarray]]] = {}
    for s, m in zip(flat_moves, masks):
        q, r = divmod(int(s), 64)
        by_r.setdefault(r, []).append((q, m))
    for r, group in by_r.items():
        zr = shift_bits(zp, r)
        for q, m in group:
            lo, hi = max(0, -q - 1), min(nw, nw - q)  # output word w reads padded word w + q + 1
            if lo < hi:
                out[..., lo:hi] |= zr[..., lo + q + 1: hi + q + 1] & m[lo:hi]
    return out


def dilate_words(z: np.ndarray, flat_moves: np.ndarray, masks: np.ndarray, words: np.ndarray) -> np.ndarray:
    """:func:`dilate` computed only for the output ``words`` (returned in that order), by gathers."""
    nw = z.shape[-1]
    out = np.zeros(z.shape[:-1] + (words.size,), z.dtype)
    zp = np.concatenate([np.zeros(z.shape[:-1] + (1,), z.dtype), z, np.zeros(z.shape[:-1] + (1,), z.dtype)],
                        axis=-1)  # padded word p holds z word p - 1
    for s, m in zip(flat_moves, masks):
        mw = m[words]
        if not mw.any():
            continue
        q, r = divmod(int(s), 64)
        src = words + q + 1  # bits (64 w + s ...) start in z word w + q = padded word w + q + 1
        ok = (src >= 0) & (src <= nw)
        lo = zp[..., np.clip(src, 0, nw + 1)]
        if r:
            hi = zp[..., np.clip(src + 1, 0, nw + 1)]
            val = (lo >> np.uint64(r)) | (hi << np.uint64(64 - r))
        else:
            val = lo
        out |= np.where(ok, val, np.uint64(0)) & mw
    return out


@dataclass(frozen=True)
class DilationPlan:
    """``exists D'`` split into a separable part and an exact remainder.

    A defender cell is *regular* when its legal moves are exactly the offsets of
    the full-square disk ``rows`` (di -> largest |dj|) that land on a defender cell
    of the grid. For those, the union over moves equals a horizontal dilation
    (widths 1..w, column masks stop the flat index wrapping) followed by vertical
    shifts of whole grid rows: about 4 R shifts instead of pi R^2. The other cells
    (near obstacles, clipped boxes) use :func:`dilate` on the words that hold them.
    """

    nx: int
    rows: dict[int, int]
    colmask: dict[int, np.ndarray]
    dbits: np.ndarray
    regular: np.ndarray
    words: np.ndarray
    flat: np.ndarray
    masks: np.ndarray


def dilation_plan(ab: Abstraction) -> DilationPlan:
    """The plan of :class:`DilationPlan` for an abstraction."""
    g = ab.grid
    reach = ab.scenario.defender_speed * ab.tau
    r = int(reach / g.h) + 1
    rows: dict[int, int] = {}
    for di in range(-r, r + 1):
        w = [dj for dj in range(-r, r + 1) if g.h * np.hypot(di, dj) <= reach - geo.slack(ab.scenario)]
        if w:
            rows[di] = max(w)
    ii, jj = np.divmod(np.arange(g.size), g.nx)
    want = np.zeros((len(ab.moves), g.size), bool)
    for k, (di, dj) in enumerate(ab.moves):
        ti, tj = ii + di, jj + dj
        ok = (abs(dj) <= rows.get(int(di), -1)) & (ti >= 0) & (ti < g.ny) & (tj >= 0) & (tj < g.nx)
        want[k] = ok & g.defender & g.defender[np.where(ok, ti * g.nx + tj, 0)]
    canon = {(di, dj) for di, w in rows.items() for dj in range(-w, w + 1)}
    listed = {tuple(m) for m in ab.moves.tolist()}
    missing = [(di, dj) for di, dj in canon - listed]  # offsets legal nowhere: no regular cell would need them
    regular = g.defender & np.all(want == ab.move_mask, axis=0)
    for di, dj in missing:
        ti, tj = ii + di, jj + dj
        ok = (ti >= 0) & (ti < g.ny) & (tj >= 0) & (tj < g.nx)
        regular &= ~(ok & g.defender[np.where(ok, ti * g.nx + tj, 0)])
    irregular = g.defender & ~regular
    colmask = {dj: pack(((jj + dj >= 0) & (jj + dj < g.nx))[None, :])[0]
               for dj in range(-max(rows.values()), max(rows.values()) + 1)} if rows else {}
    words = np.unique(np.nonzero(irregular)[0] // 64)
    masks = pack(ab.move_mask & irregular[None, :]) if len(ab.moves) else np.zeros((0, 1), np.uint64)
    return DilationPlan(g.nx, rows, colmask, pack(g.defender[None, :])[0], pack(regular[None, :])[0],
                        words, ab.moves[:, 0] * g.nx + ab.moves[:, 1], masks)


def dilate_planned(z: np.ndarray, plan: DilationPlan) -> np.ndarray:
    """:func:`dilate` with the plan's separable part for regular cells."""
    zd = z & plan.dbits
    out = np.zeros_like(z)
    if plan.rows:
        horiz = {0: zd}
        acc = zd
        for w in range(1, max(plan.rows.values()) + 1):
            acc = acc | (shift_bits(zd, w) & plan.colmask[w]) | (shift_bits(zd, -w) & plan.colmask[-w])
            horiz[w] = acc
        for di, w in plan.rows.items():
            out |= shift_bits(horiz[w], di * plan.nx)
        out &= plan.regular
    if plan.words.size:
        out[..., plan.words] |= dilate_words(z, plan.flat, plan.masks, plan.words)
    return out


@dataclass(frozen=True)
class Solution:
    """The winning set (attacker cells, words) and how the fixpoint went."""

    win: np.ndarray
    terminal: np.ndarray
    iterations: int
    seconds: float


def terminal_set(ab: Abstraction) -> np.ndarray:
    """G packed: certain capture or the guard certificate, by chunks of attacker cells."""
    n = ab.grid.size
    out = np.zeros((n, -(-n // 64)), np.uint64)
    step = max(1, 2_000_000 // n)
    for s in range(0, n, step):
        progress.tick(f"terminal set (certificates): attacker cell {s} of {n}")
        rows = np.arange(s, min(n, s + step))
        out[rows] = pack(ab.cert_rows(rows))
    a, d = ab.capture_pairs()
    np.bitwise_or.at(out, (a, d // 64), np.left_shift(np.uint64(1), (d % 64).astype(np.uint64)))
    return out


def solve(ab: Abstraction) -> Solution:
    """The greatest fixpoint W = nu X. G | (S & CPre(X)) of the abstraction's game."""
    t0 = time.perf_counter()
    g = ab.grid
    n = g.size
    term = terminal_set(ab)
    dbits = pack(g.defender[None, :])[0]
    safe = g.attacker & ~ab.touch
    plan = dilation_plan(ab)
    base = np.where(safe[:, None], dbits[None, :], np.uint64(0))
    x = term | base
    amask = ~g.attacker
    it = 0
    while True:
        it += 1
        progress.tick(f"continuous fixpoint over {n} x {n} cell pairs: iteration {it}")
        xa = x.copy()
        xa[amask] = ALL
        z = erode(xa.reshape(g.ny, g.nx, -1), ab.stencil).reshape(n, -1)
        nxt = (term | (dilate_planned(z, plan) & base)) & x
        if np.array_equal(nxt, x):
            break
        x = nxt
    progress.clear()
    return Solution(x, term, it, time.perf_counter() - t0)
