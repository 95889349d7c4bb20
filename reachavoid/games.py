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
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from reachavoid.abstraction import Abstraction
from reachavoid.errors import SizeLimitError

__all__ = ["Game", "GameTable", "build_games", "game_at", "count_note", "n_games", "TIE_RTOL", "CSV_LIMIT", "VALUES_LIMIT"]

#: Relative tolerance under which two row minima are a tie (both security moves).
TIE_RTOL = 1e-9
#: Largest number of pairs written to a CSV decision table.
CSV_LIMIT = 2_000_000
_BLOCK_ENTRIES = 4_000_000
#: ``build_games`` keeps the games' values by default up to this many pairs.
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
    need = np.unique(rows[rv])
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
    security
        ``(N, N)`` bit masks indexed ``[d, a]``: bit r set when
        ``abstraction.game_moves[d, r]`` is a security move; 0 for terminal pairs.
    maximin, minimax
        ``(N, N)`` float32 values (NaN for terminal pairs), or ``None`` when the
        table was built without them.
    n_games
        Number of games solved (non-terminal pairs).
    """

    abstraction: Abstraction
    security: np.ndarray
    maximin: np.ndarray | None
    minimax: np.ndarray | None
    n_games: int

    def is_terminal(self, d: int, a: int) -> bool:
        """Is (d, a) a pair without a game (captured, or the attacker on the target)?"""
        return a == d or a == self.abstraction.target

    def security_cells(self, d: int, a: int) -> list[int]:
        """Destination cells of the defender's security moves at pair (d, a)."""
        bits = int(self.security[d, a])
        return [int(c) for r, c in enumerate(self.abstraction.game_moves[d]) if c >= 0 and bits >> r & 1]

    def game(self, defender: str, attacker: str, mixed: bool = False) -> Game:
        """The full game at one pair, by cell names (:func:`game_at`)."""
        return game_at(self.abstraction, defender, attacker, mixed)

    def count_note(self) -> str:
        """How many games were solved, against the paper's count nm(nm-2)."""
        return count_note(self.abstraction)

    def write_csv(self, path: str | Path) -> int:
        """Write the decision table (the generated eq. (17)); returns the number of rows."""
        part = self.abstraction.partition
        n = part.size
        if self.n_games > CSV_LIMIT:
            raise SizeLimitError(f"{self.n_games} pairs: the CSV table is written up to {CSV_LIMIT}")
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        rows = 0
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["defender", "attacker", "security_moves", "maximin", "minimax", "saddle_point"])
            for d in range(n):
                for a in range(n):
                    if self.is_terminal(d, a):
                        continue
                    moves = "|".join(part.names[c] for c in self.security_cells(d, a))
                    vals = ["", "", ""]
                    if self.maximin is not None and self.minimax is not None:
                        lo, hi = float(self.maximin[d, a]), float(self.minimax[d, a])
                        vals = [f"{lo:.6g}", f"{hi:.6g}", str(lo == hi)]
                    w.writerow([part.names[d], part.names[a], moves, *vals])
                    rows += 1
        tmp.replace(path)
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


def build_games(abstraction: Abstraction, keep_values: bool | None = None) -> GameTable:
    """Solve the matrix game of every non-terminal pair, vectorized by blocks.

    ``keep_values`` (default: up to ``VALUES_LIMIT`` pairs) keeps the maximin
    and minimax arrays, which only the CSV table shows (they double the time);
    the security masks are always kept.
    """
    part = abstraction.partition
    n, t = part.size, abstraction.target
    moves = abstraction.game_moves
    k = moves.shape[1]
    if keep_values is None:
        keep_values = n * n <= VALUES_LIMIT
    security = np.zeros((n, n), dtype=np.uint16)
    maximin = np.full((n, n), np.nan, dtype=np.float32) if keep_values else None
    minimax = np.full((n, n), np.nan, dtype=np.float32) if keep_values else None
    step = max(1, _BLOCK_ENTRIES // max(1, n * k))
    a_all = np.arange(n)
    for lo in range(0, n, step):
        d_idx = np.arange(lo, min(n, lo + step))
        mx, mn, bits = _block(part.centres, moves, t, d_idx, with_minimax=keep_values)
        security[lo : lo + len(d_idx)] = bits
        if maximin is not None and minimax is not None and mn is not None:
            maximin[lo : lo + len(d_idx)] = mx
            minimax[lo : lo + len(d_idx)] = mn
    terminal = np.zeros((n, n), dtype=bool)
    terminal[a_all, a_all] = True
    terminal[:, t] = True
    security[terminal] = 0
    if maximin is not None and minimax is not None:
        maximin[terminal] = np.nan
        minimax[terminal] = np.nan
    return GameTable(abstraction, security, maximin, minimax, n_games=int(n * n - terminal.sum()))
