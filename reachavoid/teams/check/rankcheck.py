"""Explicit check of the explicit joint engine's rank certificate (k free defenders, one attacker).

Written from the round of docs/SEMANTICS.md ("Teams") and the abstraction's
move array (``ab.moves``, ``ab.target``, the initial sets) alone; it imports no
solver and no BDD. The certificate is the result's level array, read over
cells ``[a, d1, ..., dk]``: for ``paper``/``capture`` ``W = {level < TOP}`` with
``rho = level`` on it; for ``reach-avoid`` ``W = {level = TOP}`` and
``sigma = level`` on ``Lose``, the complement. The conditions and the proof
that they make W exactly the winning set are those of the one-defender rank
check (docs/SEMANTICS.md, "The rank check"), with ``d`` read as the tuple of
defenders: both predecessors are one min-max ``V(s) = max over a' of min over
joint d' of Q(a', d')``, and a free defender's reply does not depend on ``a``,
so the minimum is taken one defender axis at a time (``k`` passes of column
gathers) and the maximum over the attacker's rows (one pass of row gathers).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachavoid.common.errors import VerificationError

__all__ = ["check_team_ranks"]


class _Round:
    """The joint states over cells and their kinds."""

    def __init__(self, team: Any) -> None:
        ab = team.abstraction
        self.team, self.moves, self.t = team, ab.moves.astype(np.int64), int(ab.target)
        self.n, self.k = int(ab.partition.size), int(team.k)
        self.objective = team.scenario.objective
        ax = [np.arange(self.n).reshape((1,) * i + (self.n,) + (1,) * (self.k - i)) for i in range(self.k + 1)]
        cap = np.zeros((self.n,) * (self.k + 1), dtype=bool)
        for x in ax[1:]:
            cap |= ax[0] == x
        self.captured = cap
        self.on_target = np.broadcast_to(ax[0] == self.t, cap.shape) & ~cap
        self.safe = ~self.on_target if self.objective != "paper" else np.ones_like(cap)


def _fold(q: np.ndarray, moves: np.ndarray, axis: int, empty: int, pick: Any) -> np.ndarray:
    """``pick`` (min or max) of ``q`` moved along ``axis`` over the legal moves; ``empty`` where none."""
    pad: list[tuple[int, int]] = [(0, 0)] * q.ndim
    pad[axis] = (0, 1)
    qp = np.pad(q, pad, constant_values=empty)  # index n: no such move
    acc = np.empty_like(q)
    for j in range(moves.shape[1]):
        col = np.where(moves[:, j] >= 0, moves[:, j], q.shape[axis])
        if j == 0:
            np.take(qp, col, axis=axis, out=acc)
        else:
            pick(acc, np.take(qp, col, axis=axis), out=acc)
    return acc


def _replies(rd: _Round, q: np.ndarray, big: int) -> np.ndarray:
    """``M(a', d) = min over joint legal replies d' of q(a', d')`` (+big if some defender has none)."""
    m = q
    for axis in range(1, rd.k):
        m = _fold(m, rd.moves, axis, big, np.minimum)
    if rd.k == 1:
        return _fold(m, rd.moves, 1, big, np.minimum)
    # the last defender's axis is gathered as the one before it: a gather along the last axis is slow
    m = np.ascontiguousarray(np.swapaxes(m, rd.k - 1, rd.k))
    m = _fold(m, rd.moves, rd.k - 1, big, np.minimum)
    return np.ascontiguousarray(np.swapaxes(m, rd.k - 1, rd.k))


def _value(rd: _Round, q: np.ndarray, big: int) -> np.ndarray:
    """``V(s)``: the defenders' guaranteed ``q`` after one round (the state's own ``q`` if captured)."""
    m = _replies(rd, q, big)
    v = _fold(m, rd.moves, 0, -big, np.maximum)  # max over the attacker's moves: none gives -big
    if rd.objective == "paper":  # on the target the attacker stays
        v[rd.t] = m[rd.t]
    else:
        v[rd.on_target] = big
    return np.where(rd.captured, q, v)


def _fail(rd: _Round, bad: np.ndarray, what: str) -> VerificationError:
    s = tuple(int(x) for x in np.argwhere(bad)[0])
    names = rd.team.abstraction.partition.names
    where = f"attacker {names[s[0]]}, defenders " + ", ".join(names[x] for x in s[1:])
    return VerificationError(f"{rd.team.scenario.name}: rank certificate refuted at {where}: {what}")


def _reach(rd: _Round, win: np.ndarray, rank: np.ndarray, big: int) -> None:
    """``paper``/``capture``: rho is 0 exactly on the captured states and drops under CPre; Lose <= APre(Lose).

    One pass: ``V < big`` iff the state is in ``CPre(W)``, as ``q < big`` exactly on W.
    """
    for bad, what in ((rd.captured & ~win, "a captured state is not winning"),
                      (win & ~rd.safe, "a winning state is unsafe"),
                      (win & (rank == 0) & ~rd.captured, "an uncaptured state of rank 0")):
        if bad.any():
            raise _fail(rd, bad, what)
    v = _value(rd, np.where(win, rank, rank.dtype.type(big)), big)
    if (bad := win & ~rd.captured & (v >= rank)).any():
        raise _fail(rd, bad, "the defenders cannot reach a smaller rank")
    if (bad := ~win & rd.safe & (v < big)).any():
        raise _fail(rd, bad, "a losing state is in CPre(W)")


def _safety(rd: _Round, win: np.ndarray, rank: np.ndarray, big: int) -> None:
    """``reach-avoid``: W <= Safe /\\ CPre(W); sigma 0 only off Safe and dropping under APre.

    One pass: with ``q = sigma`` on Lose and ``big`` on W, ``A = min over a' of max
    over d' of q`` is ``big`` iff the state is in ``CPre(W)``.
    """
    if (bad := win & ~rd.safe).any():
        raise _fail(rd, bad, "a winning state is unsafe")
    if (bad := ~win & (rank == 0) & rd.safe).any():
        raise _fail(rd, bad, "a safe losing state of rank 0")
    att = -_value(rd, -np.where(win, rank.dtype.type(big), rank), big)
    if (bad := win & ~rd.captured & (att < big)).any():
        raise _fail(rd, bad, "the defenders cannot stay in W")
    if (bad := ~win & (rank > 0) & (att >= rank)).any():
        raise _fail(rd, bad, "the attacker cannot reach a smaller rank")


def _witness(rd: _Round, res: Any, win: np.ndarray) -> None:
    team = rd.team
    starts = [team.initial("defenders", i) for i in range(rd.k)]
    for a0 in team.initial("attackers", 0).tolist():
        w = res.witness.get(a0, "missing")
        some = bool(win[(a0,) + np.ix_(*starts)].any())
        ok = (w is None and not some) or (w not in (None, "missing") and all(
            x in s for x, s in zip(w, starts)) and bool(win[(a0, *w)]))
        if not ok:
            raise VerificationError(f"{team.scenario.name}: the initial verdict of attacker start "
                                    f"{team.abstraction.partition.names[a0]} disagrees with W")
    if res.realizable != all(res.witness.get(a) is not None for a in team.initial("attackers", 0).tolist()):
        raise VerificationError(f"{team.scenario.name}: the realizability verdict disagrees with W")


def check_team_ranks(res: Any) -> Any:
    """Check a :class:`~reachavoid.teams.solve.packed_result.PackedTeamResult`; raises VerificationError."""
    from reachavoid.teams.check.result import TeamCheck

    rd = _Round(res.team)
    pos = res.game.pos
    same = len(pos) == res.level.shape[0] and bool((pos == np.arange(len(pos))).all())
    level = res.level if same else res.level[np.ix_(*([pos] * (rd.k + 1)))]
    top = int(np.iinfo(level.dtype).max)
    big = top
    win = (level == top) if rd.objective == "reach-avoid" else (level != top)
    (_safety if rd.objective == "reach-avoid" else _reach)(rd, win, level, big)
    _witness(rd, res, win)
    trans = int(np.count_nonzero(rd.moves >= 0)) * rd.n ** rd.k
    return TeamCheck("rank", int(win.size), trans, True, True)
