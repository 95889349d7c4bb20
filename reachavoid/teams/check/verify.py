"""Independent checks of joint synthesis (k defenders against one attacker).

The explicit check re-implements the round of docs/SEMANTICS.md ("Teams") on
enumerated states with the abstraction's move arrays and the decision table,
not with the BDD relations of :mod:`reachavoid.teams.solve.joint`:

- strategy: from every claimed winning state and every legal attacker move,
  the strategy's joint reply is legal for every defender and ends in a capture
  or in a claimed winning state that is safe; under ``paper``/``capture`` the
  closed loop has no cycle of uncaptured states, so every play is captured;
- counterstrategy: from every state claimed losing, the attacker's move is
  legal and every legal joint reply leaves the state uncaptured and losing;
  under ``reach-avoid`` the closed loop has no cycle before the attacker stands
  on the target.

The counterstrategy is checked whether or not the game is realizable, so
together the two certify the whole winning set. Above ``CHECK_LIMIT``
evaluations, :func:`check_symbolic` recomputes every iterate of the fixpoint
with omega's own quantifiers (``exist``/``forall`` on explicit conjunctions, the
defenders in the opposite order, not the engine's ``and_exists`` chain).
"""

from __future__ import annotations

import itertools

import numpy as np

from reachavoid.common.errors import VerificationError
from reachavoid.teams.check.result import TeamCheck
from reachavoid.teams.solve.defenders import TeamResult

__all__ = ["CHECK_LIMIT", "TeamCheck", "check_team", "check_symbolic"]

#: Largest number of (state, attacker move, joint reply) triples checked explicitly.
CHECK_LIMIT = 20_000_000


class _Round:
    """Legal moves and outcomes of a round on explicit joint states."""

    def __init__(self, res: TeamResult):
        team = res.team
        sc = team.scenario
        self.ab = team.abstraction
        self.games = team.games
        self.n = self.ab.partition.size
        self.k = team.k
        self.t = self.ab.target
        self.paper = sc.objective == "paper"
        self.reach = sc.objective in ("paper", "capture")
        self.swap = sc.capture == "swap"

    def index(self, a, D) -> np.ndarray:
        idx = np.asarray(a, dtype=np.int64)
        for i in range(self.k):
            idx = idx * self.n + np.asarray(D)[:, i]
        return idx

    def attacker(self, a) -> np.ndarray:
        """(M, K) legal attacker moves in uncaptured states (on the target under paper: stay)."""
        mv = self.ab.moves[a].astype(np.int64)
        on = a == self.t
        mv[on] = -1
        if self.paper:
            mv[on, 0] = a[on]
        return mv

    def legal(self, a, d, dn) -> np.ndarray:
        """Is ``dn`` a legal move of a defender in cell ``d`` in an uncaptured state with attacker ``a``?"""
        free = (self.ab.moves[d] == dn[:, None]).any(axis=1)
        if self.games is None:
            return free
        rows = self.ab.game_moves[d]
        bits = self.games.security[d, a].astype(np.int64)
        sec = ((bits[:, None] >> np.arange(rows.shape[1])) & 1).astype(bool) & (rows >= 0)
        guided = (sec & (rows == dn[:, None])).any(axis=1)
        return np.where(a == self.t, free, guided)

    def caught(self, a, D, an, Dn) -> np.ndarray:
        hit = (Dn == an[:, None]).any(axis=1)
        if self.swap:
            hit |= ((D == an[:, None]) & (Dn == a[:, None])).any(axis=1)
        return hit


def _fail(res: TeamResult, what: str, a: int, D, detail: str) -> VerificationError:
    names = res.team.abstraction.partition.names
    where = f"attacker {names[a]}, defenders " + ", ".join(names[int(x)] for x in D)
    return VerificationError(f"{res.team.scenario.name}: {what} refuted at {where}: {detail}")


def _acyclic(n_nodes: int, src: np.ndarray, dst: np.ndarray) -> bool:
    """No cycle in the graph: peel nodes without successors until none is left."""
    if (src == dst).any():
        return False
    outdeg = np.bincount(src, minlength=n_nodes)
    order = np.argsort(dst, kind="stable")
    s_by_d, d_sorted = src[order], dst[order]
    start = np.searchsorted(d_sorted, np.arange(n_nodes + 1))
    frontier = np.nonzero(outdeg == 0)[0]
    removed = 0
    while frontier.size:
        removed += frontier.size
        preds = np.concatenate([s_by_d[start[x] : start[x + 1]] for x in frontier.tolist()])
        if preds.size == 0:
            break
        np.subtract.at(outdeg, preds, 1)
        cand = np.unique(preds)
        frontier = cand[outdeg[cand] == 0]
    return removed == n_nodes


def _all_states(r: _Round) -> tuple[np.ndarray, np.ndarray]:
    s = np.arange(r.n ** (r.k + 1), dtype=np.int64)
    digits = []
    for _ in range(r.k + 1):
        digits.append(s % r.n)
        s = s // r.n
    digits.reverse()
    return digits[0], np.stack(digits[1:], axis=1)


def _check_strategy(res: TeamResult, r: _Round, win: np.ndarray, a, D) -> int:
    cap = (D == a[:, None]).any(axis=1)
    live = win & ~cap & ((a != r.t) | r.paper)
    idx = np.nonzero(live)[0]
    att = r.attacker(a[idx])
    src, dst, count = [], [], 0
    for c in range(att.shape[1]):
        rows = idx[att[:, c] >= 0]
        if rows.size == 0:
            continue
        an = att[att[:, c] >= 0, c]
        dn = res.strategy.next_many(a[rows], D[rows], an)
        count += rows.size
        bad = (dn < 0).any(axis=1)
        for i in range(r.k):
            bad |= ~r.legal(a[rows], D[rows, i], np.where(dn[:, i] < 0, 0, dn[:, i]))
        if bad.any():
            j = int(np.argmax(bad))
            raise _fail(res, "strategy", int(a[rows[j]]), D[rows[j]], f"illegal joint reply {dn[j]} to {an[j]}")
        caught = r.caught(a[rows], D[rows], an, dn)
        nxt = r.index(an, dn)
        unsafe = (an == r.t) & (not r.paper)
        out = ~caught & (~win[nxt] | unsafe)
        if out.any():
            j = int(np.argmax(out))
            raise _fail(res, "strategy", int(a[rows[j]]), D[rows[j]], f"reply {dn[j]} to {an[j]} leaves W")
        src.append(rows[~caught])
        dst.append(nxt[~caught])
    if r.reach and src and not _acyclic(len(win), np.concatenate(src), np.concatenate(dst)):
        raise VerificationError(f"{res.team.scenario.name}: the closed loop has a cycle without capture")
    return count


def _replies(r: _Round, a, D) -> np.ndarray:
    """``(M, C, k)`` every joint legal reply (-1 rows where a defender has no such move)."""
    cand = [np.concatenate([r.ab.moves[D[:, i]], r.ab.game_moves[D[:, i]]], axis=1).astype(np.int64)
            for i in range(r.k)]
    for i, c in enumerate(cand):
        for j in range(c.shape[1]):
            ok = (c[:, j] >= 0) & r.legal(a, D[:, i], np.where(c[:, j] < 0, 0, c[:, j]))
            c[:, j] = np.where(ok, c[:, j], -1)
    combos = list(itertools.product(*(range(c.shape[1]) for c in cand)))
    return np.stack([np.stack([cand[i][:, t[i]] for i in range(r.k)], axis=1) for t in combos], axis=1)


def _check_counter(res: TeamResult, r: _Round, win: np.ndarray, a, D) -> int:
    assert res.counter is not None
    cap = (D == a[:, None]).any(axis=1)
    lost = ~win & ~cap & ((a != r.t) | r.paper)
    idx = np.nonzero(lost)[0]
    if idx.size == 0:
        return 0
    an = res.counter.next_many(a[idx], D[idx])
    att = r.attacker(a[idx])
    bad = ~((att == an[:, None]) & (att >= 0)).any(axis=1)
    if bad.any():
        j = int(np.argmax(bad))
        raise _fail(res, "counterstrategy", int(a[idx[j]]), D[idx[j]], f"illegal attacker move {an[j]}")
    reps = _replies(r, a[idx], D[idx])
    src, dst = [], []
    for c in range(reps.shape[1]):
        dn = reps[:, c]
        ok = (dn >= 0).all(axis=1)
        rows = np.nonzero(ok)[0]
        g = idx[rows]
        caught = r.caught(a[g], D[g], an[rows], dn[rows])
        nxt = r.index(an[rows], dn[rows])
        escaped = caught | win[nxt]
        if escaped.any():
            j = int(np.argmax(escaped))
            raise _fail(res, "counterstrategy", int(a[g[j]]), D[g[j]], f"reply {dn[rows[j]]} wins for the defenders")
        src.append(g)
        dst.append(nxt)
    if not r.reach and src and not _acyclic(len(win), np.concatenate(src), np.concatenate(dst)):
        raise VerificationError(f"{res.team.scenario.name}: the attacker's closed loop has a cycle off the target")
    return int(idx.size * reps.shape[1])


def check_team(res: TeamResult) -> TeamCheck:
    """Check a joint synthesis result explicitly; above ``CHECK_LIMIT`` symbolically (BDD engine) or
    as a rank certificate (:func:`reachavoid.teams.check.rankcheck.check_team_ranks`, explicit engine)."""
    r = _Round(res)
    states = r.n ** (r.k + 1)
    replies = int(np.prod([max(r.ab.moves.shape[1], r.ab.game_moves.shape[1]) for _ in range(r.k)]))
    if states * r.ab.moves.shape[1] * replies > CHECK_LIMIT:
        if res.bdd_nodes() is None:  # the explicit engine: its levels are a rank certificate
            from reachavoid.teams.check.rankcheck import check_team_ranks

            return check_team_ranks(res)
        return check_symbolic(res)
    a, D = _all_states(r)
    win = res.contains(a, D)
    cap = (D == a[:, None]).any(axis=1)
    if (cap & ~win).any():
        raise VerificationError(f"{res.team.scenario.name}: a captured state is not winning")
    for a0, d0 in res.witness.items():
        if d0 is not None and not win[r.index(np.array([a0]), np.array([d0]))[0]]:
            raise _fail(res, "initial witness", a0, d0, "not in the winning set")
    trans = _check_strategy(res, r, win, a, D)
    trans += _check_counter(res, r, win, a, D)
    return TeamCheck("explicit", states, trans, True, True)


def _cpre_omega(res: TeamResult, z):
    """Mealy CPre with omega's ``exist``/``forall`` on explicit conjunctions (for the symbolic check).

    The defenders are quantified in the opposite order to the engine's
    ``and_exists`` chain, each after conjoining its whole allowed relation with
    the attacker's move relation, so no intermediate of the engine is reused.
    """
    g = res.game
    aut = g.enc.aut
    bdd = g.bdd
    env = bdd.false
    for rel in g.att_rels:
        env |= rel
    swap = bdd.false
    if res.team.scenario.capture == "swap":
        from reachavoid.teams.solve.joint import _equal

        for p in g.players[1:]:
            swap |= _equal(g.enc, "a", p, pp=True) & _equal(g.enc, p, "a", pp=True)
    nxt = aut.replace_with_primed(list(g.players), z)
    if res.team.scenario.defender_moves == "free":
        reply = nxt | swap
        for i, p in enumerate(g.players[1:]):
            reply = aut.exist([p + "'"], g.allowed[i] & reply)
        out = g.live & aut.forall(["a'"], ~env | reply)
    else:  # the replies depend on a: one attacker move at a time keeps the sets over (a, d, d')
        out = g.live
        for rel in g.att_rels:
            r = aut.exist(["a'"], rel & (nxt | swap))
            for i, p in enumerate(g.players[1:]):
                r = aut.exist([p + "'"], g.allowed[i] & r)
            out &= ~aut.exist(["a'"], rel) | r
    stay = aut.replace_with_primed(list(g.players[1:]), z)
    for i, p in enumerate(g.players[1:]):
        stay = aut.exist([p + "'"], g.free[i] & stay)
    out |= g.live_target & stay
    return (out | (g.captured & z)) & g.typed


def check_symbolic(res: TeamResult) -> TeamCheck:
    """Every iterate of the fixpoint recomputed with :func:`_cpre_omega`; raises on a difference."""
    g = res.game
    seq = res.iterates
    base = g.typed & g.safe
    name = res.team.scenario.name
    first = base if g.safety else base & g.goal
    if seq[0] != first:
        raise VerificationError(f"{name}: the first iterate is not the objective's start set")
    for i, z in enumerate(seq):
        pre = _cpre_omega(res, z)
        want = z & pre if g.safety else z | (base & pre)
        expect = seq[i + 1] if i + 1 < len(seq) else z
        if want != expect:
            raise VerificationError(f"{name}: iterate {i + 1} differs from its recomputation with omega quantifiers")
    if seq[-1] != res.winning:
        raise VerificationError(f"{name}: the winning set is not the last iterate")
    return TeamCheck("symbolic", res.states(), len(seq), True, True)
