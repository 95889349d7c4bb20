"""Explicit check of a rank certificate of the whole winning set, vectorized over (N, N) arrays.

Written from the round of docs/SEMANTICS.md and the abstraction's arrays alone
(``ab.moves``, ``ab.game_moves``, ``games.security``, ``ab.target``,
``ab.initial``); it imports no solver, no BDD and none of the other checks. A
*certificate* is a claimed winning set ``W`` and integer ranks, as arrays
indexed ``[k, a, d]`` of shape ``(P, N, N)`` (``P = 2`` planes for the capture
flag under ``capture="swap"``, ``P = 1`` under ``"same-cell"``, where the
state ``(a, d)`` is captured iff ``a == d``). With ``Lose`` the complement of
``W`` among all typed states, ``CPre``/``APre`` the predecessors of
docs/SEMANTICS.md (over legal moves; a defender reply is legal only if the
next state is safe), the check establishes:

- *defender side*, reachability (``paper``, ``capture``): every state of ``W``
  is safe, has rank 0 iff it is a goal (captured) state, and a state of rank
  ``r > 0`` is in ``CPre({s in W : rank(s) < r})``. Safety (``reach-avoid``):
  ``W <= Safe`` and ``W <= CPre(W)``;
- *attacker side*, safety: a state of ``Lose`` of attacker rank 0 is unsafe
  (the attacker stands on the target uncaptured), one of rank ``i > 0`` is in
  ``APre({s in Lose : rank(s) < i})``. Reachability: ``Lose`` holds no goal
  state and ``Lose <= APre(Lose)``;
- the reported verdict of every attacker start agrees with ``W``.

Why this certifies ``W`` (docs/SEMANTICS.md, "The rank check"): ranks are
integers and drop strictly along every play the certificate's player steers,
so the play reaches rank 0 (the goal, or the attacker on the target), or the
opponent runs out of legal moves and loses; the closure conditions keep the
play inside the claimed set forever.

Both predecessors are one min-max: with ``Q(s)`` the rank on the claimed set
and ``+BIG`` off it, ``V(s) = max over legal a' of min over legal d' of
Q(s')`` (``+BIG`` for no legal reply, ``-BIG`` for no attacker move) and
``CPre({Q < r})`` is ``{V < r}``; ``APre`` is its dual, ``-V`` of ``-Q``. The
work rests on one identity: from an uncaptured state off the target the value
of a free defender's reply depends on ``(a', d)`` only, so ``min over d'`` is
one pass over the ``(a', d)`` array (column gathers) and ``max over a'`` one
pass over its rows (row gathers). The exceptions - the target row, captured
states and, under swap capture, the pairs where the attacker steps onto the
defender's cell (``k'`` then also depends on ``a``) - are recomputed from the
round itself, state by state (:func:`_exact`). The game-guided defender's
replies depend on ``(d, a)`` through the security bits; they are masked per
game row.

Cost and memory: attacker rows are processed in blocks of about
``_BLOCK_ENTRIES`` pairs; the defender rows ``F[a', .]`` a block needs are
kept in a sliding window, so each is computed once per side. Per side that is
``K_d`` column gathers and ``K_a`` row gathers over the ``P N^2`` values (a
free defender; ``K_g`` and ``K_a K_g`` for the game-guided one), in int16 when
every rank fits, and a few ``(rows, N)`` working arrays beyond the
certificate. Measured on 2 shared cores (``bench/rankcheck.py``): at 64x64
(16.8 million pairs) 0.3 s with a free defender, 0.7 s game-guided; at
128x128 with 10% obstacles (217 million states) 5-8 s free, about 12 s
game-guided; 40-70 MB beyond the certificate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from reachavoid.common.errors import VerificationError

if TYPE_CHECKING:
    from reachavoid.grid.model.abstraction import Abstraction
    from reachavoid.grid.model.games import GameTable

__all__ = ["RankReport", "check_ranks"]

#: Entries of one ``(rows, N)`` working array of a block (4 MB of int16).
_BLOCK_ENTRIES = 1 << 21
_I32 = np.int32
#: Width of the column tiles of the game-guided defender's inner loop.
_COLUMNS = 512


@dataclass(frozen=True)
class RankReport:
    """What the rank check certified.

    Attributes
    ----------
    states
        Typed states classified (winning plus losing): ``P * N * N``.
    transitions
        Attacker moves ``(state, a')`` from those states, each checked against
        every defender reply.
    strategy_checked, counter_checked
        The defender side (``W`` is winning) and the attacker side (its
        complement is losing) were checked; both together certify ``W``.
    """

    states: int
    transitions: int
    strategy_checked: bool
    counter_checked: bool


class _Round:
    """The round of docs/SEMANTICS.md on the abstraction's arrays."""

    def __init__(self, ab: Abstraction, games: GameTable | None) -> None:
        sc = ab.scenario
        self.name = sc.name
        self.names = ab.partition.names
        self.n = ab.partition.size
        self.t = ab.target
        self.objective = sc.objective
        self.swap = sc.capture == "swap"
        self.planes = 2 if self.swap else 1
        self.paper = sc.objective == "paper"
        self.safety = sc.objective in ("reach-avoid", "capture")
        self.reach = sc.objective in ("paper", "capture")
        self.moves = ab.moves.astype(np.intp)
        self.game = sc.defender_moves == "game"
        self.game_moves = ab.game_moves.astype(np.intp)
        self.security = np.zeros((0, 0), dtype=np.uint16)
        if self.game:
            if games is None:
                raise ValueError("defender_moves='game' needs the game table (games=None given)")
            self.security = games.security
        self.starts_a = ab.initial("attacker")
        self.starts_d = np.array(ab.initial("defender"), dtype=np.intp)

    def where(self, a: int, d: int, k: int = 0) -> str:
        """A state by cell names, for messages."""
        flag = ", capture flag set" if self.swap and k else ""
        return f"attacker {self.names[a]}, defender {self.names[d]}{flag}"

    def fail(self, claim: str, a: int, d: int, k: int, why: str) -> VerificationError:
        """The error refuting ``claim`` at state ``(a, d, k)``."""
        return VerificationError(f"{self.name}: rank check: {claim} refuted at {self.where(a, d, k)}: {why}")

    def plane(self, k: np.ndarray) -> np.ndarray:
        """Array plane of a capture flag (always 0 under same-cell capture)."""
        return k.astype(np.intp) if self.swap else np.zeros(k.shape, dtype=np.intp)


class _Values:
    """``Q`` of a claim: rank on the claimed set, ``BIG`` off it; negated for the attacker.

    ``sign=+1`` (defender): ``Q = rank`` on W and ``BIG`` outside. ``sign=-1``
    (attacker): ``Q = -rank`` on Lose and ``-BIG`` on W, so that the attacker's
    ``min over a' of max over d'`` is ``-V`` with the defender's ``V``.
    ``rank=None`` stands for rank 0 everywhere. ``BIG`` is the largest value of
    ``dtype``: int16 when every rank lies strictly between -BIG and BIG (half the
    memory traffic), else int32 (wider ranks are clipped, which keeps every
    strict comparison that holds after clipping true before it).
    """

    def __init__(self, win: np.ndarray, rank: np.ndarray | None, sign: int, dtype=None) -> None:
        self.win, self.rank, self.sign = win, rank, sign
        self.dtype = np.dtype(_value_dtype(rank, win, sign) if dtype is None else dtype)
        self.big = int(np.iinfo(self.dtype).max)
        self.off = self.dtype.type(self.big * sign)

    def _of(self, w: np.ndarray, r: np.ndarray | None, out: np.ndarray | None = None) -> np.ndarray:
        """``Q`` from membership ``w`` and ranks ``r`` of the same states."""
        out = np.empty(w.shape, dtype=self.dtype) if out is None else out
        if r is None:
            out.fill(0)
        elif self.sign > 0:
            np.copyto(out, _narrow(r, self.big - 1), casting="unsafe")
        else:
            np.negative(_narrow(r, self.big - 1), out=out, casting="unsafe")
        np.copyto(out, self.off, where=~w if self.sign > 0 else w)
        return out

    def rows(self, k: int, rows: np.ndarray | slice, out: np.ndarray | None = None) -> np.ndarray:
        """``Q[k, rows, :]``, int32 (into ``out`` if given)."""
        if isinstance(rows, np.ndarray) and len(rows) and rows[-1] - rows[0] + 1 == len(rows):
            rows = slice(int(rows[0]), int(rows[-1]) + 1)  # sorted and contiguous: a view, no copy
        return self._of(self.win[k, rows], None if self.rank is None else self.rank[k, rows], out)

    def at(self, k: np.ndarray, a: np.ndarray, d: np.ndarray) -> np.ndarray:
        """``Q[k, a, d]`` at states given as index arrays."""
        return self._of(self.win[k, a, d], None if self.rank is None else self.rank[k, a, d])


def _value_dtype(rank: np.ndarray | None, win: np.ndarray, sign: int) -> type:
    """int16 if every rank on the claimed set lies strictly inside int16's range, else int32."""
    small = int(np.iinfo(np.int16).max)
    if rank is None or rank.size == 0 or (rank.dtype.itemsize == 1 and rank.dtype.kind in "iu"):
        return np.int16
    step = max(1, _BLOCK_ENTRIES // max(rank.shape[2], 1))
    for k in range(rank.shape[0]):  # the values off the set are no claim: skip them, block by block
        for lo in range(0, rank.shape[1], step):
            r, w = rank[k, lo : lo + step], win[k, lo : lo + step]
            inside = w if sign > 0 else ~w
            if not (-small < int(r.min(where=inside, initial=0)) and int(r.max(where=inside, initial=0)) < small):
                return np.int32
    return np.int16


def _narrow(r: np.ndarray, top: int) -> np.ndarray:
    """Ranks clipped to ``[-top, top]`` unless their type (or ``top``, int16's) already bounds them."""
    if top < int(np.iinfo(np.int32).max) - 1 or (r.dtype.itemsize < 4 or r.dtype == np.int32):
        return r
    return np.clip(r, -top, top)


def _replies(rd: _Round, a: np.ndarray, d: np.ndarray, stop: np.ndarray, on_t: np.ndarray) -> np.ndarray:
    """Legal defender destinations per state, padded with -1 (round step 4, without safety)."""
    free = rd.moves[d]
    if rd.game:
        bits = rd.security[d, a].astype(np.int64)
        rows = np.arange(rd.game_moves.shape[1])
        guided = np.where((bits[:, None] >> rows) & 1 == 1, rd.game_moves[d], -1)
        width = max(free.shape[1], guided.shape[1])
        free, guided = _pad(free, width), _pad(guided, width)
        live = np.where(on_t[:, None], free, guided)
    else:
        live = free
    held = np.full_like(live, -1)
    held[:, 0] = d
    return np.where(stop[:, None], held, live)


def _pad(x: np.ndarray, width: int) -> np.ndarray:
    """``x`` padded with -1 columns to ``width``."""
    return np.concatenate([x, np.full((len(x), width - x.shape[1]), -1, dtype=x.dtype)], axis=1)


def _options(rd: _Round, a: np.ndarray, d: np.ndarray, k: np.ndarray) -> tuple:
    """Round steps 1-4 at explicit states: (attacker moves, defender replies, stop, captured)."""
    cap = k if rd.swap else a == d
    on_t = (a == rd.t) & ~cap
    stop = cap | ((a == rd.t) & (not rd.paper))
    att = np.where((cap | (a == rd.t))[:, None], -1, rd.moves[a])
    att[:, 0] = np.where(cap | (a == rd.t), a, att[:, 0])
    return att, _replies(rd, a, d, stop, on_t), stop, cap


def _exact(rd: _Round, q: _Values, a: np.ndarray, d: np.ndarray, k: np.ndarray) -> np.ndarray:
    """``V = max over legal a' of min over legal d' of Q(s')`` state by state (round steps 1-5).

    Returns one row per state and one column per attacker move slot (``-BIG``
    where the slot holds no move); ``V`` is the maximum of a row.
    """
    att, dfd, stop, cap = _options(rd, a, d, k)
    big = q.big
    out = np.full(att.shape, -big, dtype=np.int64)
    for c in range(att.shape[1]):
        an = att[:, c]
        best = np.full(len(a), big, dtype=np.int64)
        for j in range(dfd.shape[1]):
            dn = dfd[:, j]
            ok = (an >= 0) & (dn >= 0)
            kn = k | (an == dn) | (rd.swap & (an == d) & (dn == a))
            kn = np.where(stop, k, kn)
            caught = kn if rd.swap else an == dn
            if rd.safety:
                ok &= ~((an == rd.t) & ~caught)
            ai, di = np.where(ok, an, 0), np.where(ok, dn, 0)
            val = np.where(ok, q.at(rd.plane(kn), ai, di), big)
            np.minimum(best, val, out=best)
        out[:, c] = np.where(an >= 0, best, -big)
    return out


class _Scratch:
    """Working arrays reused from block to block (fresh 30 MB arrays cost their page faults each time)."""

    def __init__(self) -> None:
        self.flat: dict[str, np.ndarray] = {}

    def get(self, name: str, shape: tuple[int, ...], dtype=_I32) -> np.ndarray:
        """A working array of ``shape`` (contents undefined), reusing the buffer ``name``."""
        size = int(np.prod(shape))
        buf = self.flat.get(name)
        if buf is None or buf.size < size or buf.dtype != dtype:
            buf = self.flat[name] = np.empty(size, dtype=dtype)
        return buf[:size].reshape(shape)


def _landing(rd: _Round, q: _Values, need: np.ndarray, ws: _Scratch) -> np.ndarray:
    """``L[i, d'] = Q(need[i], d', k')`` of an uncaptured move pair off the swap, ``BIG`` if unsafe.

    ``k' = (a' == d')``; column ``N`` is the padding ``BIG`` that move slot -1 reads.
    """
    land = ws.get("land", (len(need), rd.n + 1), q.dtype)
    q.rows(0, need, out=land[:, : rd.n])
    land[:, rd.n] = q.big
    i = np.arange(len(need))
    if rd.swap:  # landing on the attacker's new cell captures: plane 1
        land[i, need] = q.at(np.ones(len(need), dtype=np.intp), need, need)
    if rd.safety:  # the attacker on the target uncaptured: no legal reply lands there
        for row in np.nonzero(need == rd.t)[0]:
            keep = land[row, rd.t]
            land[row, : rd.n] = q.big
            land[row, rd.t] = keep
    return land


def _tiles(rd: _Round) -> tuple[int, int]:
    """``(count, width)`` of the column tiles of the defender rows: one for a free defender.

    The game-guided inner loop gathers rows of ``width`` entries; stored tile by
    tile, its working set stays in cache (measured 2x faster than strided).
    """
    width = _COLUMNS if rd.game else max(rd.n, 1)
    return -(-rd.n // width), width


def _reply_rows(rd: _Round, land: np.ndarray, out: np.ndarray, ws: _Scratch) -> None:
    """Defender-side rows ``F[tile, ., a', d]`` from landing rows, by column gathers over ``d'``.

    Free defender: ``F[0, 0, a', d] = min over j of L[a', moves[d, j]]``. Game-guided:
    ``F[tile, r, a', d] = L[a', game_moves[d, r]]``, one per game row (masked per state later).
    """
    if rd.game:
        width = out.shape[-1]
        for j in range(out.shape[0]):
            cols = rd.game_moves[j * width : (j + 1) * width]
            for r in range(rd.game_moves.shape[1]):
                np.take(land, cols[:, r], axis=1, out=out[j, r, :, : len(cols)], mode="wrap")
        return
    body = out[0, 0]
    np.take(land, rd.moves[:, 0], axis=1, out=body, mode="wrap")
    tmp = ws.get("tmp", body.shape, land.dtype)
    for j in range(1, rd.moves.shape[1]):
        np.take(land, rd.moves[:, j], axis=1, out=tmp, mode="wrap")
        np.minimum(body, tmp, out=body)


def _span(idx: np.ndarray) -> slice | np.ndarray:
    """A slice for sorted contiguous indices (a view, no copy), else the indices."""
    if len(idx) and idx[-1] - idx[0] + 1 == len(idx):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


class _Window:
    """The rows ``F[., ., a', .]`` of the last block, reused by the next one (consecutive blocks share a').

    Each row is computed once per side, so blocks can be small without
    repeating the column gathers of their neighbours' rows. Rows are stored
    per column tile: shape ``(tiles, depth, rows + 1, width)``.
    """

    def __init__(self, rd: _Round, q: _Values, ws: _Scratch) -> None:
        self.rd, self.q, self.ws = rd, q, ws
        self.depth = rd.game_moves.shape[1] if rd.game else 1
        self.tiles, self.width = _tiles(rd)
        self.cells = np.zeros(0, dtype=np.intp)
        self.rows: np.ndarray | None = None
        self.flip = 0

    def get(self, need: np.ndarray) -> np.ndarray:
        """``F`` for the sorted cells ``need``; row ``len(need)`` (the last) reads ``-BIG``."""
        rd, q = self.rd, self.q
        self.flip ^= 1
        shape = (self.tiles, self.depth, len(need) + 1, self.width)
        out = self.ws.get(f"window{self.flip}", shape, q.dtype)
        kept = np.isin(need, self.cells)
        if self.rows is not None and kept.any():
            old = _span(np.searchsorted(self.cells, need[kept]))
            out[:, :, _span(np.nonzero(kept)[0])] = self.rows[:, :, old]
        where = _span(np.nonzero(~kept)[0])
        fresh = need[~kept]
        if len(fresh):
            land = _landing(rd, q, fresh, self.ws)
            if isinstance(where, slice):
                _reply_rows(rd, land, out[:, :, where], self.ws)
            else:
                part = np.empty((*shape[:2], len(fresh), shape[3]), dtype=q.dtype)
                _reply_rows(rd, land, part, self.ws)
                out[:, :, where] = part
        out[:, :, -1] = -q.big
        self.cells, self.rows = need, out
        return out


def _free_live(rd: _Round, rows: np.ndarray, slot: np.ndarray, v: np.ndarray, ws: _Scratch) -> None:
    """V on regular live states of a block into ``v``, free defender: max over a' of row gathers."""
    best = rows[0, 0]
    np.take(best, slot[:, 0], axis=0, out=v, mode="wrap")  # (without out, take is 10x slower here)
    row = ws.get("row", v.shape, v.dtype)
    for c in range(1, slot.shape[1]):
        np.take(best, slot[:, c], axis=0, out=row, mode="wrap")
        np.maximum(v, row, out=v)


def _game_live(rd: _Round, rows: np.ndarray, slot: np.ndarray, v: np.ndarray, lo: int, ws: _Scratch) -> None:
    """V on regular live states of a block into ``v``, game-guided defender (row r allowed by bit r of (d, a)).

    Column tile by column tile; a barred row reads ``BIG`` through ``max(F_r, bar_r)``,
    ``bar_r`` being ``BIG`` where bit r is clear and ``-BIG`` where it is set.
    """
    width = rows.shape[-1]
    for j in range(rows.shape[0]):
        d = j * width
        w = min(rd.n, d + width) - d
        sec = ws.get("sec", (len(v), w), rd.security.dtype)
        sec[...] = rd.security[d : d + w, lo : lo + len(v)].T  # sec[a - lo, d] = security[d, a]
        _game_tile(rows[j, :, :, :w], slot, sec, v[:, d : d + w], ws)


def _game_tile(rows: np.ndarray, slot: np.ndarray, sec: np.ndarray, v: np.ndarray, ws: _Scratch) -> None:
    """``v = max over a' of min over the security rows r of F_r[a']`` on one column tile."""
    big = np.iinfo(v.dtype).max
    bar = [ws.get(f"bar{r}", v.shape, v.dtype) for r in range(rows.shape[0])]
    for r, b in enumerate(bar):
        b.fill(-big)
        np.copyto(b, big, where=(sec & sec.dtype.type(1 << r)) == 0)
    v.fill(-big)
    best, buf = ws.get("best", v.shape, v.dtype), ws.get("row", v.shape, v.dtype)
    for c in range(slot.shape[1]):
        has = slot[:, c] >= 0
        best.fill(big)
        for r, b in enumerate(bar):
            np.take(rows[r], slot[:, c], axis=0, out=buf, mode="wrap")
            np.minimum(best, np.maximum(buf, b, out=buf), out=best)
        best[~has] = -big
        np.maximum(v, best, out=v)


def _irregular(rd: _Round, lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
    """Plane-0 states of rows ``lo..hi-1`` the dense formula does not cover (see the module docstring)."""
    cells = np.arange(lo, hi)
    if rd.swap:  # the attacker may step onto the defender's cell: k' depends on a too
        a = np.repeat(cells, rd.moves.shape[1])
        d = rd.moves[lo:hi].ravel()
        a, d = a[d >= 0], d[d >= 0]
    else:  # captured
        a, d = cells, cells
    if lo <= rd.t < hi:  # the attacker on the target: it stays
        a = np.concatenate([a, np.full(rd.n, rd.t)])
        d = np.concatenate([d, np.arange(rd.n)])
    return a, d


def _block_value(rd: _Round, q: _Values, lo: int, hi: int, ws: _Scratch, window: _Window) -> np.ndarray:
    """``V`` on every state with attacker cell in ``lo..hi-1``: shape ``(P, hi - lo, N)``."""
    moves = rd.moves[lo:hi]
    need = np.flatnonzero(np.bincount(moves[moves >= 0], minlength=rd.n))  # np.unique imports numpy.ma
    pos = np.full(rd.n + 1, -1, dtype=np.intp)
    pos[need] = np.arange(len(need))
    slot = pos[moves]  # -1 (an empty slot) reads the last row
    rows = window.get(need)
    out = ws.get("value", (rd.planes, hi - lo, rd.n), q.dtype)
    if rd.game:
        _game_live(rd, rows, slot, out[0], lo, ws)
    else:
        _free_live(rd, rows, slot, out[0], ws)
    if rd.swap:  # captured: absorbing and safe, V(s) = Q(s)
        q.rows(1, slice(lo, hi), out=out[1])
    a, d = _irregular(rd, lo, hi)
    out[0, a - lo, d] = _exact(rd, q, a, d, np.zeros(len(a), dtype=bool)).max(axis=1)
    return out


def _values(rd: _Round, q: _Values, step: int):
    """``(lo, hi, V)`` block by block, in order (so that the window's rows carry over)."""
    ws = _Scratch()
    window = _Window(rd, q, ws)
    for lo in range(0, rd.n, step):
        hi = min(rd.n, lo + step)
        yield lo, hi, _block_value(rd, q, lo, hi, ws, window)


@dataclass(frozen=True, eq=False)
class _Side:
    """One player's claim: its set, its ranks, and how ``V`` must compare with them.

    ``strict``: ranks drop (``V < rank``, rank 0 the base case); otherwise the
    set is closed (``V <= 0`` with all ranks 0).
    """

    claim: str
    attacker: bool
    values: _Values
    rank: np.ndarray | None

    @property
    def strict(self) -> bool:
        """Ranks are given (they must drop), else the set must be closed."""
        return self.rank is not None


def _defender_bad(rd: _Round, side: _Side, v: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """States of W in the block whose claim fails (``V`` of the defender's values)."""
    w = side.values.win[:, lo:hi]
    if side.rank is None:  # safety: W <= CPre(W)
        return w & (v > 0)
    r = _narrow(side.rank[:, lo:hi], side.values.big - 1)
    bad = w & ((r <= 0) | (v >= r))
    # goal (captured) states are absorbing: they need rank 0 exactly
    if rd.swap:
        bad[1] = w[1] & (r[1] != 0)
    else:
        i = np.arange(hi - lo)
        bad[0, i, lo + i] = w[0, i, lo + i] & (r[0, i, lo + i] != 0)
    return bad


def _attacker_bad(rd: _Round, side: _Side, v: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """States of Lose in the block whose claim fails (``v`` is ``-U``, from the negated values)."""
    lose = ~side.values.win[:, lo:hi]
    if side.rank is None:  # reachability: Lose <= APre(Lose), i.e. U <= 0
        return lose & (v < 0)
    r = _narrow(side.rank[:, lo:hi], side.values.big - 1)
    bad = lose & ((r <= 0) | (v <= -r))
    if lo <= rd.t < hi:  # rank 0 is right where the attacker stands on the target uncaptured
        row = bad[0, rd.t - lo]
        unsafe = np.ones(rd.n, dtype=bool)
        unsafe[rd.t] = rd.swap
        row &= ~(unsafe & (r[0, rd.t - lo] == 0))
    return bad


def _explain(rd: _Round, side: _Side, k: int, a: int, d: int) -> str:
    """Why the claim at one state fails, from the round itself."""
    r = 0 if side.rank is None else int(side.rank[k, a, d])
    one = np.array([a]), np.array([d]), np.array([bool(k)])
    slots = _exact(rd, side.values, *one)[0]
    moves = _options(rd, *one)[0][0]
    cap = bool(k) if rd.swap else a == d
    if not side.attacker:
        if not side.strict:
            c = int(np.argmax(slots))
            return f"the attacker's move to {rd.names[moves[c]]} has no legal defender reply into W"
        if cap or r <= 0:
            return f"rank {r}: rank 0 is for goal (captured) states, and only for them"
        c = int(np.argmax(slots))
        got = "no legal reply into W" if slots[c] >= side.values.big else f"best reply rank {slots[c]}"
        return f"rank {r}, but after the attacker's move to {rd.names[moves[c]]}: {got}"
    if side.strict and r <= 0:
        return f"attacker rank {r}: rank 0 is for the attacker on the target uncaptured, and only for it"
    if slots.max() <= -side.values.big:
        return "the attacker has no legal move"
    need = f"of attacker rank < {r}" if side.strict else "losing"
    return f"every attacker move has a legal defender reply to a state that is not {need}"


def _check_side(rd: _Round, side: _Side, step: int) -> None:
    """One player's claim, block by block."""
    for lo, hi, v in _values(rd, side.values, step):
        _check_block(rd, side, v, lo, hi)


def _check_block(rd: _Round, side: _Side, v: np.ndarray, lo: int, hi: int) -> None:
    """Raise on the first state of the block whose claim fails."""
    bad = (_attacker_bad if side.attacker else _defender_bad)(rd, side, v, lo, hi)
    if bad.any():
        k, i, d = (int(x) for x in np.unravel_index(int(np.argmax(bad)), bad.shape))
        raise rd.fail(side.claim, lo + i, d, k, _explain(rd, side, k, lo + i, d))


def _validate(rd: _Round, win: np.ndarray, ranks: dict[str, np.ndarray | None]) -> None:
    """Shapes and types of the certificate's arrays (a programming error, not a refuted claim)."""
    shape = (rd.planes, rd.n, rd.n)
    if win.shape != shape or win.dtype != np.bool_:
        raise ValueError(f"win must be a bool array of shape {shape} ([k, a, d]); got {win.dtype} {win.shape}")
    for name, r in ranks.items():
        if r is not None and (r.shape != shape or not np.issubdtype(r.dtype, np.integer)):
            raise ValueError(f"{name} must be an integer array of shape {shape}; got {r.dtype} {r.shape}")


def _sides(rd: _Round, win: np.ndarray, strategy_rank, attacker_rank) -> list[_Side]:
    """The claims to check; ranks that carry no information here must be None or 0 on their set."""
    if rd.objective == "reach-avoid" and strategy_rank is not None:
        if (win & (strategy_rank != 0)).any():
            raise ValueError("reach-avoid is a safety game: strategy_rank must be None (or 0 on W)")
        strategy_rank = None
    if rd.reach and attacker_rank is not None:
        if (~win & (attacker_rank != 0)).any():
            raise ValueError(f"{rd.objective}: attacker_rank must be None (or 0 on the losing set)")
        attacker_rank = None
    out = []
    if not rd.reach or strategy_rank is not None:
        out.append(_Side("strategy", False, _Values(win, strategy_rank, 1), strategy_rank))
    if rd.reach or attacker_rank is not None:
        out.append(_Side("counterstrategy", True, _Values(win, attacker_rank, -1), attacker_rank))
    return out


def _check_sets(rd: _Round, win: np.ndarray, sides: list[_Side]) -> None:
    """``W <= Safe`` (defender side, safety objectives) and ``Lose /\\ Goal`` empty (reachability)."""
    if rd.safety and any(not s.attacker for s in sides):
        unsafe = np.ones(rd.n, dtype=bool)
        unsafe[rd.t] = rd.swap  # (t, t) is captured under same-cell capture
        hit = np.nonzero(win[0, rd.t] & unsafe)[0]
        if hit.size:
            raise rd.fail("strategy", rd.t, int(hit[0]), 0, "a claimed winning state is unsafe")
    if rd.reach and any(s.attacker for s in sides):
        lost = ~win[1] if rd.swap else np.diag(~win[0])
        if lost.any():
            first = int(np.argmax(lost))
            a, d = divmod(first, rd.n) if rd.swap else (first, first)
            raise rd.fail("counterstrategy", a, d, 1, "a captured state is claimed losing")


def _check_witness(rd: _Round, win: np.ndarray, witness: dict[int, int]) -> None:
    """The verdict per attacker start agrees with W at the initial states ``(a0, d0, a0 == d0)``."""
    if set(witness) != set(rd.starts_a):
        raise VerificationError(f"{rd.name}: rank check: the verdicts do not cover exactly the attacker's starts")
    ds = rd.starts_d
    for a0, d0 in witness.items():
        caught = ds == a0
        ok = win[rd.plane(caught), a0, ds]
        if rd.safety:
            ok &= ~((a0 == rd.t) & ~caught)
        if d0 >= 0 and d0 not in ds:
            raise rd.fail("initial witness", a0, d0, int(a0 == d0), "not a defender start")
        if d0 >= 0 and not ok[int(np.argmax(ds == d0))]:
            raise rd.fail("initial witness", a0, d0, int(a0 == d0), "not a safe state of W")
        if d0 < 0 and ok.any():
            d = int(ds[np.argmax(ok)])
            raise rd.fail("initial verdict", a0, d, int(a0 == d), "reported lost, but this start is in W")


def _transitions(rd: _Round) -> int:
    """Legal attacker moves from every typed state (one from captured states and the target row)."""
    n, deg = rd.n, (rd.moves >= 0).sum(axis=1).astype(np.int64)
    off_t = int(deg.sum() - deg[rd.t])
    if rd.swap:
        return n * n + off_t * n + n
    return off_t * (n - 1) + (n - 1) + n


def check_ranks(
    ab: Abstraction,
    games: GameTable | None,
    win: np.ndarray,
    strategy_rank: np.ndarray | None = None,
    attacker_rank: np.ndarray | None = None,
    witness: dict[int, int] | None = None,
) -> RankReport:
    """Certify a claimed winning set and its ranks; raises :class:`VerificationError` on the first refuted claim.

    Parameters
    ----------
    ab, games
        The abstraction (its scenario gives objective, capture and defender
        moves) and, for ``defender_moves="game"``, the decision table.
    win
        Bool ``(P, N, N)`` indexed ``[k, a, d]``: the claimed winning set W.
    strategy_rank
        Int ``(P, N, N)``, for ``paper``/``capture``: rank 0 on goal states of
        W, and from rank ``r > 0`` every legal attacker move has a legal reply
        into W of rank ``< r``. None under ``reach-avoid`` (checks ``W <= CPre(W)``);
        None under a reachability objective leaves the defender side unchecked.
    attacker_rank
        Int ``(P, N, N)``, for ``reach-avoid``: rank 0 where the attacker stands
        on the target uncaptured, from rank ``i > 0`` some legal attacker move
        sends every legal reply to a losing state of rank ``< i``. None (or 0)
        under ``paper``/``capture`` (checks ``Lose <= APre(Lose)``); None under
        ``reach-avoid`` leaves the attacker side unchecked.
    witness
        Attacker start -> a winning defender start, or -1 (none wins); None: not checked.

    Returns
    -------
    RankReport
        The numbers of states and attacker moves checked, and which sides were.
    """
    rd = _Round(ab, games)
    _validate(rd, win, {"strategy_rank": strategy_rank, "attacker_rank": attacker_rank})
    sides = _sides(rd, win, strategy_rank, attacker_rank)
    if witness is not None:
        _check_witness(rd, win, witness)
    _check_sets(rd, win, sides)
    step = max(1, _BLOCK_ENTRIES // max(rd.n, 1))
    for side in sides:
        _check_side(rd, side, step)
    return RankReport(
        states=rd.planes * rd.n * rd.n,
        transitions=_transitions(rd),
        strategy_checked=any(not s.attacker for s in sides),
        counter_checked=any(s.attacker for s in sides),
    )
