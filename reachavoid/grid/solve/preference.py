"""Purposeful safe moves: the order in which the defender's strategy tries its moves.

A positional strategy may answer with any move that keeps the state winning
(for a reachability objective: any move into the next lower layer). Which one
it picks does not change the guarantee, but it changes what a play looks like:
trying the moves in a fixed compass order made a 12x12 defender shuttle between
two cells while the attacker walked around. The strategy therefore tries the
candidate cells in the order :func:`preferred` gives:

1. closest to the attacker's new cell (centre distance): close in on it;
2. then closest to the target: guard it;
3. then the abstraction's move order (counter-clockwise from east, then stay).

**Guarantee.** The order only selects among the moves the strategy's test
accepts (``SysTrans /\\ Safe'`` into the required layer), so every answer is
still a winning move: the winning set, the layers and the independent checks
are unchanged. The tests compare every answer with an independent solver.
"""

from __future__ import annotations

import numpy as np

__all__ = ["preferred"]


def preferred(cand: np.ndarray, centres: np.ndarray, a_new: np.ndarray, target: int) -> np.ndarray:
    """Each row of ``cand`` (cells, -1 padded) sorted by the preference of the module docstring.

    Parameters
    ----------
    cand
        ``(M, K)`` candidate defender cells per query, -1 for none.
    centres
        ``(N, 2)`` cell centres.
    a_new
        ``(M,)`` the attacker's new cell per query.
    target
        The target cell.

    Returns
    -------
    numpy.ndarray
        ``(M, K)``: the same cells per row, reordered; the -1 entries last.
    """
    cand = np.asarray(cand, dtype=np.int64)
    if cand.size == 0:
        return cand
    safe = np.where(cand >= 0, cand, 0)
    to_att = np.linalg.norm(centres[safe] - centres[np.asarray(a_new)][:, None, :], axis=2)
    to_target = np.linalg.norm(centres[safe] - centres[target][None, None, :], axis=2)
    big = np.inf
    to_att = np.where(cand >= 0, np.round(to_att, 9), big)
    to_target = np.where(cand >= 0, np.round(to_target, 9), big)
    slot = np.broadcast_to(np.arange(cand.shape[1]), cand.shape)
    order = np.lexsort((slot, to_target, to_att), axis=-1)
    return np.take_along_axis(cand, order, axis=1)
