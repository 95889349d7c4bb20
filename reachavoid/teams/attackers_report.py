"""Several attackers: plays, the sampled check of the exact value, and ``reachavoid synth``'s files."""

from __future__ import annotations

import itertools
import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.errors import SizeLimitError, SpecError, VerificationError
from reachavoid.teams.attackers import AttackersValue, resolve, solve_attackers, validate_attackers
from reachavoid.teams.model import Team
from reachavoid.teams.play import graph_distance

__all__ = ["MultiPlay", "multi_play", "check_attackers", "synth_attackers"]


@dataclass(frozen=True)
class MultiPlay:
    """Per round: attacker statuses (cell, or -1 once out) and defender cells; the final tally."""

    attackers: np.ndarray  # (T, m), -1 once out
    defenders: np.ndarray  # (T, k)
    scored: int
    captured: int
    policy: str


def multi_play(team: Team, starts: tuple[tuple[int, ...], tuple[int, ...]], reply, policy: str,
               rounds: int = 40) -> MultiPlay:
    """Attackers walk greedily toward the target; ``reply(a, d, a_new)`` gives the defenders' moves."""
    ab = team.abstraction
    n, t = ab.partition.size, ab.target
    swap = team.scenario.capture == "swap"
    dist = graph_distance(ab.moves, t)
    a0, d0 = (np.array(x, dtype=np.int64) for x in starts)
    a = resolve(n, t, a0[None], d0[None], a0[None] if swap else None, d0[None] if swap else None)[0]
    d = d0.copy()
    hist_a, hist_d = [np.where(a < n, a, -1)], [d.copy()]
    for _ in range(rounds):
        if (a >= n).all():
            break
        a_new = a.copy()
        for i in np.nonzero(a < n)[0]:
            cand = ab.moves[a[i]][ab.moves[a[i]] >= 0]
            a_new[i] = cand[np.argmin(dist[cand])]
        d_new = np.array(reply(a, d, a_new), dtype=np.int64)
        was = a < n  # drawn in the cell where it was captured or scored, then -1
        a = resolve(n, t, a_new[None], d_new[None], a[None] if swap else None, d[None] if swap else None)[0]
        d = d_new
        hist_a.append(np.where(was, a_new, -1))
        hist_d.append(d.copy())
    return MultiPlay(np.array(hist_a), np.array(hist_d), int((a == n + 1).sum()), int((a == n).sum()), policy)


def check_attackers(sol: AttackersValue, samples: int = 500, seed: int = 0) -> dict[str, Any]:
    """Re-check the value on sampled states by explicit enumeration of joint moves.

    For each sampled resolved state: the number scored is at most its value; the
    value equals ``max_{a'} min_{d'}`` of the next values (the fixpoint
    equation, computed here move by move); and the defenders' reply keeps the
    value from rising for every joint attacker move. Raises on a violation.
    """
    team = sol.team
    ab = team.abstraction
    n, t = ab.partition.size, ab.target
    swap = team.scenario.capture == "swap"
    rng = random.Random(seed)
    flat = sol.value.reshape(-1)
    total = int(np.prod(sol.value.shape, dtype=np.float64))
    count = min(samples, total)
    checked = 0
    for _ in range(count):
        a = np.array([rng.randrange(n + 2) for _ in range(team.m)], dtype=np.int64)
        d = np.array([rng.randrange(n) for _ in range(team.k)], dtype=np.int64)
        a = resolve(n, t, a[None], d[None])[0]
        v = int(flat[sol.index(a[None], d[None])[0]])
        if int((a == n + 1).sum()) > v:
            raise VerificationError(f"{team.scenario.name}: a state's value is below its score")
        opts = [ab.moves[x][ab.moves[x] >= 0] if x < n else np.array([x]) for x in a]
        att = np.array(list(itertools.product(*opts)), dtype=np.int64)
        dfd = np.array(list(itertools.product(*(ab.moves[x][ab.moves[x] >= 0] for x in d))), dtype=np.int64)
        an = np.repeat(att, len(dfd), axis=0)
        dn = np.tile(dfd, (len(att), 1))
        old_a = np.repeat(a[None], len(an), 0) if swap else None
        old_d = np.repeat(d[None], len(an), 0) if swap else None
        vals = flat[sol.index(resolve(n, t, an, dn, old_a, old_d), dn)].reshape(len(att), len(dfd))
        if int(vals.min(axis=1).max()) != v:
            raise VerificationError(f"{team.scenario.name}: the value is not a fixpoint at a sampled state")
        for x in att:
            rep = np.array(sol.reply(a, d, x), dtype=np.int64)
            if not all((ab.moves[y] == z).any() for y, z in zip(d, rep)):
                raise VerificationError(f"{team.scenario.name}: the defenders' reply is illegal")
            nx = resolve(n, t, x[None], rep[None], a[None] if swap else None, d[None] if swap else None)
            if int(flat[sol.index(nx, rep[None])[0]]) > v:
                raise VerificationError(f"{team.scenario.name}: the defenders' reply lets the value rise")
            checked += 1
    return {"method": "sampled explicit", "states": count, "attacker_moves": checked}


def _exact(team: Team) -> tuple[AttackersValue | None, str]:
    try:
        return solve_attackers(team), ""
    except SizeLimitError as exc:
        return None, str(exc)


def synth_attackers(team: Team, st: Any, pictures: bool = True) -> dict[str, Any]:
    """Exact value (where it fits), assignment bound (one start cell per robot), files and summary lines.

    ``st`` is the staged output folder (:class:`reachavoid.staging.Staged`);
    summary.json is written last and lists the files.
    """
    out = st.dir
    from reachavoid.teams.assignment import assign

    validate_attackers(team)
    names = team.abstraction.partition.names
    sc = team.scenario
    sol, why = _exact(team)
    try:
        asg = assign(team)
    except SpecError as exc:
        if sol is None:
            raise
        asg, why_asg = None, exc.detail
    data: dict[str, Any] = {
        "scenario": sc.name, "cells": team.abstraction.partition.size, "target": sc.target,
        "attackers": team.m, "defenders": team.k, "semantics": sc.semantics(),
        "attacker_starts": [list(x) for x in team.attackers], "defender_starts": [list(x) for x in team.defenders],
    }
    lines = [f"{sc.name}: {team.m} attackers against {team.k} defenders (reach-avoid scoring)"]
    if sol is not None:
        chk = check_attackers(sol)
        a0, d0 = sol.starts
        data["exact"] = {"value": sol.start_value, "iterations": sol.iterations, "check": chk,
                         "starts": {"attackers": [names[x] for x in a0], "defenders": [names[x] for x in d0]},
                         "timings": sol.timings}
        lines.append(f"  exact value: at most {sol.start_value} of {team.m} attackers score "
                     f"(defenders start in {', '.join(names[x] for x in d0)}; checked: {chk['method']})")
    else:
        data["exact"] = {"value": None, "why": why}
        lines.append(f"  exact value: not computed ({why})")
    if asg is not None:
        data["assignment"] = {
            "bound": asg.bound, "bound_1v1": asg.bound_1v1,
            "units": [{"defenders": [_robot(team, "defenders", j) for j in u], "attacker": _robot(team, "attackers", i)}
                      for u, i in asg.units],
            "beats_1v1": [[int(j) for j in np.nonzero(asg.beats[i])[0]] for i in range(team.m)],
            "pincers": [list(p) for p in asg.pincers], "timings": asg.timings,
        }
        lines.append(f"  assignment bound: at most {asg.bound} score ({len(asg.units)} attackers covered; "
                     f"1v1 matching alone: {asg.bound_1v1}; pincers found: {len(asg.pincers)})")
    else:
        data["assignment"] = {"bound": None, "why": why_asg}
    files: dict[str, str] = {}
    if sol is not None:  # the exact value's strategy: `reachavoid next`, load_strategy
        from reachavoid.teams.saved import save_attackers

        save_attackers(sol, out)
        files["strategy"] = "strategy.json"
    elif asg is not None:  # beyond the exact value: the assignment's units
        from reachavoid.teams.saved import save_assignment

        save_assignment(asg, out)
        files["strategy"] = "strategy.json"
    if sol is not None or asg is not None:
        play = multi_play(team, sol.starts if sol is not None else (asg.starts_a, asg.starts_d),  # type: ignore[union-attr]
                          sol.reply if sol is not None else asg.reply,  # type: ignore[union-attr]
                          "defenders: exact optimal strategy" if sol is not None else "defenders: assignment")
        data["play"] = {"policy": play.policy + "; attackers: greedy toward the target",
                        "scored": play.scored, "captured": play.captured, "rounds": len(play.attackers) - 1}
        if pictures:
            files.update(_pictures(team, play, asg, out))
    data["outputs"] = files
    st.write_last("summary.json", data)
    lines.append(f"  files: {st.out}/ (" + ", ".join(data["files"]) + ")")
    return {**data, "_lines": lines}


def _robot(team: Team, who: str, i: int) -> str:
    """A robot by its initial cells (joined by |)."""
    return "|".join(getattr(team, who)[i])


def _pictures(team: Team, play: MultiPlay, asg, out: Path) -> dict[str, str]:
    from reachavoid.viz import save
    from reachavoid.viz.teams import animate_play, plot_matching, plot_play

    part = team.abstraction.partition
    files = {}
    p = out / "play.png"
    save(plot_play(part, team.scenario.target, play.attackers, play.defenders,
                   title=f"{team.scenario.name}: {play.scored} scored, {play.captured} captured"), p)
    files["play_png"] = p.name
    p = out / "play.gif"
    animate_play(part, team.scenario.target, play.attackers, play.defenders, p, title=team.scenario.name)
    files["play_gif"] = p.name
    if asg is not None:
        edges = [(int(j), int(i)) for i, j in zip(*np.nonzero(asg.beats))]
        fig = plot_matching([f"d{j + 1} {part.names[x]}" for j, x in enumerate(asg.starts_d)],
                            [f"a{i + 1} {part.names[x]}" for i, x in enumerate(asg.starts_a)],
                            edges, asg.pincers, asg.units, title=f"assignment: at most {asg.bound} score")
        p = out / "matching.png"
        save(fig, p)
        files["matching_png"] = p.name
    return files
