"""Sets of cell pairs as bit-packed numpy arrays, and the two pulls the game needs.

A set over pairs ``(a, d)`` of positions is a ``uint64`` array of shape
``(rows, words)``: row ``a``, with bit ``d % 64`` of word ``d // 64`` standing
for ``d`` (little-endian bit order, as ``np.packbits(..., bitorder="little")``
viewed as ``uint64``). Union, intersection and complement are word-wise; the
only non-trivial operations are the pulls along one player's moves:

- :func:`pull_columns`: ``Y[a, d] = X[a, f(d)]`` for a defender move ``f``;
- :func:`pull_rows`: ``Y[a, d] = X[g(a), d]`` for an attacker move ``g``.

A move that is a constant offset of the position (``f(d) = d + s`` wherever it
is defined, as on a grid) is a bit shift or a row slice; any other move is a
gather (unpacked for columns). Positions where the move is undefined give 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Move", "words", "pack", "unpack", "pull_columns", "pull_rows", "count"]



def words(n: int) -> int:
    """Words of 64 bits holding ``n`` bits."""
    return (n + 63) // 64


def pack(mask: np.ndarray) -> np.ndarray:
    """Boolean ``(..., n)`` to packed ``(..., words(n))`` ``uint64``."""
    mask = np.asarray(mask, dtype=bool)
    n = mask.shape[-1]
    pad = words(n) * 64 - n
    if pad:
        mask = np.concatenate([mask, np.zeros(mask.shape[:-1] + (pad,), dtype=bool)], axis=-1)
    return np.ascontiguousarray(np.packbits(mask, axis=-1, bitorder="little")).view(np.uint64)


def unpack(x: np.ndarray, n: int) -> np.ndarray:
    """Packed ``(..., words)`` to boolean ``(..., n)``."""
    raw = np.ascontiguousarray(x).view(np.uint8)
    return np.unpackbits(raw, axis=-1, count=n, bitorder="little").view(bool)


def count(x: np.ndarray) -> int:
    """Number of set bits."""
    return int(np.bitwise_count(x).sum(dtype=np.int64))


@dataclass(frozen=True, eq=False)
class Move:
    """One move of a player over positions: ``dest[p]`` (-1 where undefined).

    ``shift`` is the constant offset ``dest[p] - p`` when there is one (then the
    pulls are shifts), else None. ``src`` is the packed set of positions where
    the move is defined (for column pulls), ``rows`` the same as a boolean
    vector (for row pulls).
    """

    dest: np.ndarray
    shift: int | None
    src: np.ndarray
    rows: np.ndarray

    @classmethod
    def of(cls, dest: np.ndarray) -> Move:
        dest = np.asarray(dest, dtype=np.int64)
        ok = dest >= 0
        offsets = set((dest[ok] - np.nonzero(ok)[0]).tolist())
        shift = offsets.pop() if len(offsets) == 1 else (0 if not offsets else None)
        return cls(dest, shift, pack(ok[None, :])[0], ok)


def _shift_bits(x: np.ndarray, s: int) -> np.ndarray:
    """``y`` with bit ``i`` = bit ``i + s`` of ``x`` along the last axis (0 beyond the ends)."""
    w = x.shape[-1]
    y = np.zeros_like(x)
    q, r = divmod(abs(s), 64)
    if q >= w:
        return y
    if s >= 0:
        if r == 0:
            y[..., : w - q] = x[..., q:]
        else:
            np.right_shift(x[..., q:], np.uint64(r), out=y[..., : w - q])
            y[..., : w - q - 1] |= x[..., q + 1:] << np.uint64(64 - r)
    else:
        if r == 0:
            y[..., q:] = x[..., : w - q]
        else:
            np.left_shift(x[..., : w - q], np.uint64(r), out=y[..., q:])
            y[..., q + 1:] |= x[..., : w - q - 1] >> np.uint64(64 - r)
    return y


def pull_columns(x: np.ndarray, move: Move, n: int) -> np.ndarray:
    """``Y[..., a, d] = X[..., a, move(d)]`` where the move is defined at ``d``, else 0."""
    if move.shift is not None:
        y = _shift_bits(x, move.shift)
    else:
        dense = unpack(x, n)
        y = pack(dense[..., np.maximum(move.dest, 0)])
    y &= move.src
    return y


def pull_rows(x: np.ndarray, move: Move, r0: int = 0, r1: int | None = None,
              fill: int = 0) -> np.ndarray:
    """Rows ``r0 .. r1`` (default all) of ``Y[..., a, :] = X[..., move(a), :]``, ``fill`` where the move is undefined."""
    n = x.shape[-2]
    r1 = n if r1 is None else r1
    if move.shift is None:
        y = x[..., np.maximum(move.dest[r0:r1], 0), :]
    else:
        s = move.shift
        y = np.full(x.shape[:-2] + (r1 - r0, x.shape[-1]), np.uint64(fill), dtype=x.dtype)
        lo, hi = max(r0, -s), min(r1, n - s)
        if hi > lo:
            y[..., lo - r0:hi - r0, :] = x[..., lo + s:hi + s, :]
    y[..., ~move.rows[r0:r1], :] = fill
    return y
