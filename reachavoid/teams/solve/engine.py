"""Solving a team of defenders against one attacker: the engine chosen (BDDs or bit-packed) and the pipeline.

The BDD engine is :mod:`reachavoid.teams.solve.defenders` over :mod:`reachavoid.teams.solve.joint`; the
explicit one :mod:`reachavoid.teams.solve.packed_result` over :mod:`reachavoid.teams.solve.packed`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from reachavoid.grid.model.scenario import Scenario
from reachavoid.teams.model.team import Team, team_of
from reachavoid.teams.solve.defenders import TeamCounter, TeamResult, TeamStrategy
from reachavoid.teams.solve.joint import JointGame, build_joint

__all__ = ["solve_team", "synthesize_team", "team_engine"]


def _witness(game: JointGame, win: Any) -> dict[int, tuple[int, ...] | None]:
    team, enc = game.team, game.enc
    n = enc.part.size
    init = win
    for i, p in enumerate(game.players[1:]):
        mask = np.zeros(n, dtype=bool)
        mask[team.initial("defenders", i)] = True
        init &= enc.in_set(p, mask)
    out: dict[int, tuple[int, ...] | None] = {}
    for a0 in team.initial("attackers", 0).tolist():
        u = init & enc.cell("a", a0)
        if u == game.bdd.false:
            out[a0] = None
            continue
        pick = next(enc.aut.pick_iter(u, care_vars=list(game.players)))
        out[a0] = tuple(int(enc.cell_of_slot[pick[p]]) for p in game.players[1:])
    return out


def team_engine(team: Team, form: str | None = None) -> str:
    """``explicit`` (bit-packed, :mod:`reachavoid.teams.solve.packed`) where it applies and no CPre form is asked, else ``bdd``."""
    from reachavoid.teams.solve.packed import packed_supported

    return "explicit" if form is None and packed_supported(team) else "bdd"


def solve_team(team: Team, form: str | None = None, progress: Callable | None = None,
               engine: str | None = None) -> Any:
    """Solve the joint game of a team with one attacker (``engine``: ``bdd``, ``explicit``, default by :func:`team_engine`).

    Returns a :class:`TeamResult` (BDDs) or a
    :class:`~reachavoid.teams.solve.packed_result.PackedTeamResult` (the same queries).
    """
    engine = engine or team_engine(team, form)
    if engine not in ("bdd", "explicit"):
        raise ValueError(f"unknown joint engine {engine!r}; valid: bdd, explicit")
    if engine == "explicit":
        from reachavoid.teams.solve.packed import packed_supported
        from reachavoid.teams.solve.packed_result import solve_packed_team

        if form is not None or not packed_supported(team):
            raise ValueError("the explicit joint engine takes free defenders with same-cell capture, "
                             "one attacker and at most 2**25 joint positions, and no CPre form")

        return solve_packed_team(team, progress)
    t0 = time.perf_counter()
    game = build_joint(team)
    t1 = time.perf_counter()
    seq = game.fixpoint(form, progress)
    win = seq[-1]
    if game.safety:
        layers: tuple = (win,)
        rings = tuple([game.typed & ~game.safe] + [x & ~y for x, y in zip(seq, seq[1:])])
        targets = tuple([game.bdd.false] + seq[:-1])
    else:
        layers = tuple(seq)
        rings, targets = (game.typed & ~win,), (win,)
    t2 = time.perf_counter()
    witness = _witness(game, win)
    realizable = all(w is not None for w in witness.values())
    return TeamResult(
        game=game, realizable=realizable, winning=win, strategy=TeamStrategy(game, layers),
        counter=TeamCounter(game, rings, targets), witness=witness, iterates=tuple(seq),
        timings={"relations": t1 - t0, "solve": t2 - t1, "initial": time.perf_counter() - t2},
    )


def synthesize_team(sc: Scenario, form: str | None = None, progress: Callable | None = None,
                    engine: str | None = None) -> Any:
    """The whole pipeline for a scenario with ``defenders=(...)`` and one attacker (timed)."""
    t = time.perf_counter()
    team = team_of(sc)
    _ = team.games
    built = time.perf_counter() - t
    res = solve_team(team, form, progress, engine)
    res.timings["abstraction_and_games"] = built
    return res
