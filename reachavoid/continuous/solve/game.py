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

__all__ = ["pack", "unpack", "shift_bits", "shift_into", "erode", "dilate", "Solution", "solve"]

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
    return shift_into(np.empty_like(z), z, s)


def shift_into(out: np.ndarray, z: np.ndarray, s: int, tmp: np.ndarray | None = None) -> np.ndarray:
    """:func:`shift_bits` written into ``out`` (not ``z``), with ``tmp`` (z's shape) as scratch; returns ``out``."""
    nw = z.shape[-1]
    q, r = divmod(abs(s), 64)
    if q >= nw:
        out.fill(0)
        return out
    r64, l64 = np.uint64(r), np.uint64(64 - r)
    if s >= 0:
        dst, src = out[..., : nw - q], z[..., q:]
        out[..., nw - q:] = 0
    else:
        dst, src = out[..., q:], z[..., : nw - q]
        out[..., :q] = 0
    if not r:
        dst[...] = src
        return out
    if s >= 0:
        np.right_shift(src, r64, out=dst)
    else:
        np.left_shift(src, r64, out=dst)
    if q + 1 < nw:
        t = (np.empty_like(z) if tmp is None else tmp)[..., : nw - q - 1]
        if s >= 0:
            np.left_shift(z[..., q + 1:], l64, out=t)
            out[..., : nw - q - 1] |= t
        else:
            np.right_shift(z[..., : nw - q - 1], l64, out=t)
            out[..., q + 1:] |= t
    return out


def _row_widths(stencil: np.ndarray) -> dict[int, int]:
    """di -> w for a stencil whose every row di is the interval [-w, w] of dj."""
    widths: dict[int, int] = {}
    for di in np.unique(stencil[:, 0]):
        dj = np.sort(stencil[stencil[:, 0] == di, 1])
        w = int(dj[-1])
        if not (dj[0] == -w and dj.size == 2 * w + 1):
            raise ValueError("stencil rows must be symmetric intervals")
        widths[int(di)] = w
    return widths


def erode(x: np.ndarray, stencil: np.ndarray) -> np.ndarray:
    """out[i, j] = AND over (di, dj) in stencil of x[i + di, j + dj] (cells off the grid: no constraint).

    ``x`` has shape (ny, nx, ...). Every row of the stencil must be an interval
    symmetric in dj (true of the attacker's disk-like stencil). The horizontal
    erosions of growing width and the vertical shifts are and'ed in place on slices.
    """
    widths = _row_widths(stencil)
    ny, nx = x.shape[0], x.shape[1]
    need = set(widths.values())
    top = max(need)
    by_width = {0: x}
    acc = x.copy()
    for w in range(1, top + 1):
        if w < nx:
            acc[:, : nx - w] &= x[:, w:]
            acc[:, w:] &= x[:, : nx - w]
        if w in need:
            by_width[w] = acc if w == top else acc.copy()
    out = np.full_like(x, ALL)
    for di, w in widths.items():
        if abs(di) < ny:
            out[max(0, -di): ny - max(0, di)] &= by_width[w][max(0, di): ny - max(0, -di)]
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


def _or_shifted(out: np.ndarray, z: np.ndarray, s: int, buf: np.ndarray, tmp: np.ndarray) -> None:
    """out |= shift_bits(z, s): on word slices when s is a whole number of words, else through ``buf``."""
    nw = z.shape[-1]
    q, r = divmod(abs(s), 64)
    if r:
        out |= shift_into(buf, z, s, tmp)
    elif q < nw:
        if s >= 0:
            out[..., : nw - q] |= z[..., q:]
        else:
            out[..., q:] |= z[..., : nw - q]


def dilate_planned(z: np.ndarray, plan: DilationPlan) -> np.ndarray:
    """:func:`dilate` with the plan's separable part for regular cells (shifts into two scratch planes)."""
    zd = z & plan.dbits
    out = np.zeros_like(z)
    if plan.rows:
        buf, tmp = np.empty_like(z), np.empty_like(z)
        top = max(plan.rows.values())
        need = set(plan.rows.values())
        horiz = {0: zd}
        acc = zd.copy()
        for w in range(1, top + 1):
            for sw in (w, -w):
                shift_into(buf, zd, sw, tmp)
                buf &= plan.colmask[sw]
                acc |= buf
            if w in need:
                horiz[w] = acc if w == top else acc.copy()
        for di, w in plan.rows.items():
            _or_shifted(out, horiz[w], di * plan.nx, buf, tmp)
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


def _slab(changed: np.ndarray, ny: int, reach: int) -> tuple[int, int, int, int]:
    """Grid rows [i0, i1) that may change next (changed rows grown by the stencil's reach) and the rows [r0, r1) read."""
    rows = np.nonzero(changed.any(axis=1))[0]
    i0, i1 = max(0, int(rows[0]) - reach), min(ny, int(rows[-1]) + reach + 1)
    return i0, i1, max(0, i0 - reach), min(ny, i1 + reach)


def solve(ab: Abstraction) -> Solution:
    """The greatest fixpoint W = nu X. G | (S & CPre(X)) of the abstraction's game.

    Each round recomputes only the grid rows of attacker cells within the stencil's
    reach of a row that changed in the round before (a row's next value depends only
    on the rows its stencil reads); the others keep their value.
    """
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
    reach = int(np.max(np.abs(ab.stencil[:, 0]))) if len(ab.stencil) else 0
    changed = np.ones((g.ny, g.nx), bool)
    it = 0
    while changed.any():
        it += 1
        progress.tick(f"continuous fixpoint over {n} x {n} cell pairs: iteration {it}")
        i0, i1, r0, r1 = _slab(changed, g.ny, reach)
        xa = x[r0 * g.nx: r1 * g.nx].copy()
        xa[amask[r0 * g.nx: r1 * g.nx]] = ALL
        z = erode(xa.reshape(r1 - r0, g.nx, -1), ab.stencil)[i0 - r0: i1 - r0].reshape((i1 - i0) * g.nx, -1)
        rows = slice(i0 * g.nx, i1 * g.nx)
        nxt = (term[rows] | (dilate_planned(z, plan) & base[rows])) & x[rows]
        changed = np.zeros((g.ny, g.nx), bool)
        changed[i0:i1] = np.any(nxt != x[rows], axis=1).reshape(i1 - i0, g.nx)
        x[rows] = nxt
    progress.clear()
    return Solution(x, term, it, time.perf_counter() - t0)
