"""The grid game of docs/SEMANTICS.md as bit-packed masks and moves over positions.

Positions: on a grid arena the lattice index ``(i - 1) * cols + (j - 1)`` of
every cell, free or not, so that every move of a given direction is one
constant offset and the pulls of :mod:`reachavoid.grid.solve.explicit.bits` are shifts;
on a polygon arena the cell index itself. Positions that are not free cells
are never typed.

A state is ``(k, a, d)``: plane ``k`` is the capture flag under ``swap``
capture (two planes), and there is one plane under ``same-cell`` capture,
where a state is captured iff ``a == d``. Every set of states is a packed
``uint64`` array of shape ``(planes, L, words(L))``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachavoid.grid.model.abstraction import Abstraction
from reachavoid.grid.model.games import GameTable
from reachavoid.grid.solve.explicit.bits import Move, pack, words

__all__ = ["Model", "build_model"]


@dataclass(frozen=True, eq=False)
class Model:
    """Everything the fixpoints need, built once per scenario.

    Attributes
    ----------
    pos
        ``(N,)`` position of each cell; ``L`` positions in all.
    att, free
        The attacker's and the defender's ordinary moves (the same graph) (one :class:`Move` per
        direction on a grid, per move slot elsewhere).
    guided, security
        Game-guided defender: its game moves, and per move the packed set of
        pairs ``(a, d)`` where it is a security move (empty lists for a free
        defender).
    typed, safe, goal, stop, live, target_row
        Packed state sets: typed states; safe ones; the defender's goal
        (captured); absorbing ones (captured, or the attacker on the target
        unless the objective is ``paper``); states where the attacker moves;
        and, under ``paper``, the uncaptured states with the attacker on the
        target (it stays, the defender moves freely).
    diagonal
        Packed ``a == d`` over one plane.
    adjacent
        ``(M, 2)`` cell pairs ``(a, d)`` where a swap capture is possible
        (each may move to the other's cell); empty without swap capture.
    """

    ab: Abstraction
    games: GameTable | None
    pos: np.ndarray
    size: int
    planes: int
    att: tuple[Move, ...]
    free: tuple[Move, ...]
    guided: tuple[Move, ...]
    security: tuple[np.ndarray, ...]
    typed: np.ndarray
    safe: np.ndarray
    goal: np.ndarray
    stop: np.ndarray
    live: np.ndarray
    target_row: np.ndarray
    diagonal: np.ndarray
    adjacent: np.ndarray

    @property
    def swap(self) -> bool:
        return self.planes == 2

    @property
    def objective(self) -> str:
        return self.ab.scenario.objective


def _positions(ab: Abstraction) -> tuple[np.ndarray, int]:
    part = ab.partition
    if part.grid is not None and part.rowcol is not None:
        rows, cols = part.grid
        rc = part.rowcol.astype(np.int64)
        return (rc[:, 0] - 1) * cols + (rc[:, 1] - 1), rows * cols
    return np.arange(part.size, dtype=np.int64), part.size


def _directions(table: np.ndarray, pos: np.ndarray, size: int, grid: bool) -> list[tuple[np.ndarray, np.ndarray]]:
    """Moves of a ``(N, K)`` destination table over positions: ``(dest, slot)`` per direction.

    ``slot[c]`` is the column of ``table`` holding cell c's move of that
    direction (-1 if it has none). On a grid one direction is one offset of
    the position; elsewhere one direction is one column of the table.
    """
    n, k = table.shape
    valid = table >= 0
    if grid:
        off = np.where(valid, pos[np.maximum(table, 0)] - pos[:, None], 0)
        keys = sorted(set(off[valid].tolist()))
    else:
        keys = list(range(k))
    out = []
    for key in keys:
        hit = (valid & (off == key)) if grid else (valid & (np.arange(k)[None, :] == key))
        slot = np.where(hit.any(axis=1), np.argmax(hit, axis=1), -1)
        dest = np.full(size, -1, dtype=np.int64)
        has = slot >= 0
        dest[pos[has]] = pos[table[np.nonzero(has)[0], slot[has]]]
        out.append((dest, slot))
    return out


class _Sets:
    """The primitive packed sets of one plane: typed pairs, the diagonal, the target's row."""

    def __init__(self, pos: np.ndarray, size: int, target: int) -> None:
        free = np.zeros(size, dtype=bool)
        free[pos] = True
        self.free_row = pack(free[None, :])[0]
        self.typed = np.zeros((size, words(size)), dtype=np.uint64)
        self.typed[pos] = self.free_row
        self.diagonal = np.zeros_like(self.typed)
        self.diagonal[pos, pos >> 6] = np.uint64(1) << (pos & 63).astype(np.uint64)
        self.target_row = np.zeros_like(self.typed)
        self.target_row[pos[target]] = self.free_row


def _security(ab: Abstraction, games: GameTable, pos: np.ndarray, size: int, grid: bool) -> tuple:
    """Game moves per direction, and where each is a security move, as packed ``[a, d]`` sets."""
    moves, masks = [], []
    for dest, slot in _directions(ab.game_moves, pos, size, grid):
        bit = np.zeros((len(pos), len(pos)), dtype=bool)  # [d, a]
        has = slot >= 0
        rows = np.nonzero(has)[0]
        bit[rows] = (games.security[rows] >> slot[has][:, None].astype(games.security.dtype)) & 1
        moves.append(Move.of(dest))
        dense = np.zeros((len(pos), size), dtype=bool)
        dense[:, pos] = bit.T
        packed = np.zeros((size, words(size)), dtype=np.uint64)
        packed[pos] = pack(dense)
        masks.append(packed)
    return tuple(moves), tuple(masks)


def build_model(ab: Abstraction, games: GameTable | None) -> Model:
    """The explicit model of a scenario (``games`` for a game-guided defender)."""
    sc = ab.scenario
    pos, size = _positions(ab)
    grid = ab.partition.grid is not None
    swap = sc.capture == "swap"
    paper = sc.objective == "paper"
    base = _Sets(pos, size, ab.target)
    typed = np.stack([base.typed] * (2 if swap else 1))
    captured = np.stack([np.zeros_like(base.typed), base.typed]) if swap else base.diagonal[None]
    on_target = np.broadcast_to(base.target_row, typed.shape) & ~captured
    stop = captured | (on_target if not paper else 0)
    guided, security = ((), ())
    if sc.defender_moves == "game":
        if games is None:
            raise ValueError("defender_moves='game' needs the game table")
        guided, security = _security(ab, games, pos, size, grid)
    moves = tuple(Move.of(dest) for dest, _ in _directions(ab.moves, pos, size, grid))
    return Model(
        ab=ab, games=games, pos=pos, size=size, planes=typed.shape[0], att=moves, free=moves,
        guided=guided, security=security, typed=typed,
        safe=typed & ~on_target if sc.objective in ("reach-avoid", "capture") else typed.copy(),
        goal=captured.copy(), stop=stop, live=typed & ~stop & ~on_target,
        target_row=on_target.copy() if paper else np.zeros_like(typed),
        diagonal=base.diagonal,
        adjacent=_adjacent(ab) if swap else np.zeros((0, 2), dtype=np.int64),
    )


def _adjacent(ab: Abstraction) -> np.ndarray:
    """Cell pairs ``(a, d)``, ``a != d``, each of which has a move to the other's cell."""
    n = ab.partition.size
    table = np.concatenate([ab.moves, ab.game_moves], axis=1)
    a = np.repeat(np.arange(n), table.shape[1])
    d = table.reshape(-1).astype(np.int64)
    keep = (d >= 0) & (d != a)
    a, d = a[keep], d[keep]
    back = (table[d] == a[:, None]).any(axis=1)
    # (return_counts: np.unique's plain path imports numpy.ma, 20-40 ms of a command's start)
    pairs = np.unique(np.stack([a[back], d[back]], axis=1), axis=0, return_counts=True)[0]
    return pairs.astype(np.int64)
