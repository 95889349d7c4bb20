"""Saved strategies of grid teams: ``strategy.json`` plus its data, answered without re-synthesis.

Two kinds, as ``reachavoid synth`` solves them (:mod:`reachavoid.cli.teams`):

- ``"kind": "defenders"`` (one attacker, k defenders): ``strategy.json`` holds the
  cells, the moves (and the matrix games' security bits under
  ``defender_moves="game"``), the joint encoding (each robot's bit names, the slot
  of each cell, the variable order) and ``strategy.bdd.json`` dd's JSON dump of the
  winning set and the nested layers of :class:`reachavoid.teams.solve.defenders.TeamStrategy`;
- ``"kind": "attackers"`` (several attackers): ``strategy.npz`` holds the exact value
  array of :class:`reachavoid.teams.solve.attackers.AttackersValue` (int8, one entry per
  joint state of statuses and defender cells).

:func:`load_team` rebuilds, from these files only, the objects the in-tool
strategies read (the moves, the encoding's columns, the BDD roots on a fresh CUDD
manager, the value array) and answers with the in-tool code itself
(``TeamStrategy.next_many``, ``AttackersValue.reply``): the same answers by
construction, which ``tests/test_team_saved.py`` checks on random states.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError

__all__ = ["FORMAT", "save_defenders", "save_attackers", "save_assignment", "load_team", "load_any_team"]

#: Format tag of a grid team's ``strategy.json``.
FORMAT = "reachavoid-team-strategy/1"


def _common(team: Any) -> dict[str, Any]:
    sc, ab = team.scenario, team.abstraction
    part = ab.partition
    return {"format": FORMAT, "game": "team", "scenario": sc.name, "semantics": sc.semantics(),
            "cells": list(part.names), "grid": list(part.grid) if part.grid else None,
            "target": part.names[ab.target], "moves": ab.moves.tolist(), "k": team.k, "m": team.m,
            "attacker_starts": [list(x) for x in team.attackers],
            "defender_starts": [list(x) for x in team.defenders]}


def _write_json(out: Path, meta: dict[str, Any]) -> Path:
    from reachavoid.common.staging import atomic_file

    text = json.dumps(meta) + "\n"
    return atomic_file(out / "strategy.json", lambda tmp: tmp.write_text(text))


def _dump_joint(res: Any, bdd_path: Path) -> dict[str, Any]:
    """Write a TeamResult's winning set and layers to ``bdd_path``; the meta that reads them back."""
    from reachavoid.common.bddops import dump_json
    from reachavoid.common.staging import atomic_file

    game, team = res.game, res.team
    enc = game.enc
    roots = {"winning": res.winning, **{f"layer_{i}": u for i, u in enumerate(res.strategy.layers)}}
    atomic_file(bdd_path, lambda tmp: dump_json(game.bdd, tmp, roots))
    games = team.games
    return {"realizable": bool(res.realizable), "winning_count": res.winning_count(),
            "layers": len(res.strategy.layers), "bdd_file": bdd_path.name, "players": list(game.players),
            "bits": {p: list(enc.bits[p]) for p in game.players}, "slot": enc.slot.tolist(),
            "order": sorted(game.bdd.vars, key=game.bdd.level_of_var),
            "game_moves": None if games is None else team.abstraction.game_moves.tolist(),
            "security": None if games is None else games.security.tolist()}


def save_defenders(res: Any, out: Path) -> list[Path]:
    """Write ``strategy.json`` and ``strategy.bdd.json`` of a :class:`~reachavoid.teams.solve.defenders.TeamResult`,
    or ``strategy.json`` and ``strategy.npz`` (its level array) of a
    :class:`~reachavoid.teams.solve.packed_result.PackedTeamResult` (the explicit joint engine)."""
    if hasattr(res, "level"):
        data = Path(out) / "strategy.npz"
        meta = {**_common(res.team), "kind": "defenders", **_dump_levels(res, data)}
        return [_write_json(Path(out), meta), data]
    bdd_path = Path(out) / "strategy.bdd.json"
    meta = {**_common(res.team), "kind": "defenders", **_dump_joint(res, bdd_path)}
    return [_write_json(Path(out), meta), bdd_path]


def _dump_levels(res: Any, data: Path) -> dict[str, Any]:
    """Write a packed result's level array to ``data``; the meta that reads its sets back as level ranges."""
    from reachavoid.common.staging import atomic_file

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fd:  # a file object: numpy would append ".npz" to a name
            np.savez_compressed(fd, level=res.level, pos=res.game.pos)

    atomic_file(data, write)
    ranges = [[int(x.lo), int(x.hi)] for x in (res.winning, *res.strategy.layers)]
    return {"realizable": bool(res.realizable), "winning_count": res.winning_count(), "engine": "explicit",
            "layers": len(res.strategy.layers), "data_file": data.name, "ranges": ranges}


def save_assignment(asg: Any, out: Path) -> list[Path]:
    """Write ``strategy.json`` and the units' BDDs (``strategy_1v1.bdd.json``, ``strategy_2v1.bdd.json``)
    of an :class:`~reachavoid.teams.solve.assignment.Assignment` (several attackers beyond the exact value)."""
    out = Path(out)
    units = {"solo": _dump_unit(asg.solo, out / "strategy_1v1"),
             "pair": None if asg.pair is None else _dump_unit(asg.pair, out / "strategy_2v1")}
    meta = {**_common(asg.team), "kind": "assignment", "bound": int(asg.bound),
            "units": [[list(map(int, dfd)), int(i)] for dfd, i in asg.units], "unit_teams": units,
            "unit_semantics": asg.solo.team.scenario.semantics()}
    return [_write_json(out, meta), *(out / (u.get("bdd_file") or u["data_file"]) for u in units.values() if u is not None)]


def _dump_unit(res: Any, stem: Path) -> dict[str, Any]:
    """A unit's strategy beside ``stem``: its level array (explicit joint engine) or its BDDs."""
    if hasattr(res, "level"):
        return _dump_levels(res, stem.with_name(stem.name + ".npz"))
    return _dump_joint(res, stem.with_name(stem.name + ".bdd.json"))


def save_attackers(sol: Any, out: Path) -> list[Path]:
    """Write ``strategy.json`` and ``strategy.npz`` of an :class:`~reachavoid.teams.solve.attackers.AttackersValue`."""
    from reachavoid.common.staging import atomic_file

    data = Path(out) / "strategy.npz"

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fd:  # a file object: numpy would append ".npz" to a name
            np.savez_compressed(fd, value=sol.value)

    atomic_file(data, write)
    meta = {**_common(sol.team), "kind": "attackers", "data_file": data.name,
            "start_value": int(sol.start_value), "value_shape": list(sol.value.shape)}
    return [_write_json(Path(out), meta), data]


def _team_view(meta: dict[str, Any]) -> Any:
    """What :class:`reachavoid.teams.solve.defenders.Moves` and ``AttackersValue.reply`` read of a Team."""
    names = list(meta["cells"])
    moves = np.asarray(meta["moves"], dtype=np.int64).reshape(len(names), -1)
    sem = meta["semantics"]
    gm = meta.get("game_moves")
    ab = SimpleNamespace(target=names.index(meta["target"]), moves=moves,
                         game_moves=None if gm is None else np.asarray(gm, dtype=np.int64),
                         partition=SimpleNamespace(names=names, size=len(names)))
    games = None if meta.get("security") is None else SimpleNamespace(
        security=np.asarray(meta["security"], dtype=np.int64))
    sc = SimpleNamespace(objective=sem["objective"], capture=sem["capture"], stay=sem["stay"],
                         name=meta["scenario"])
    return SimpleNamespace(abstraction=ab, scenario=sc, games=games, k=int(meta["k"]), m=int(meta["m"]))


class _Columns:
    """The joint encoding's ``columns`` (:meth:`reachavoid.grid.solve.encoding.IntegerEncoding.columns`) from its JSON."""

    def __init__(self, bits: dict[str, list[str]], slot: list[int]) -> None:
        self.bits, self.slot = bits, np.asarray(slot, dtype=np.int64)

    def columns(self, player: str, cells: Any, primed: bool = False) -> dict[str, np.ndarray]:
        s = self.slot[np.asarray(cells)]
        return {(b + "'" if primed else b): ((s >> i) & 1).astype(bool) for i, b in enumerate(self.bits[player])}


def _need(meta: dict[str, Any], keys: tuple[str, ...], src: str) -> None:
    missing = [k for k in keys if k not in meta]
    if missing:
        raise SpecError(f"a damaged saved strategy: missing {', '.join(missing)}; run `reachavoid synth` again",
                        source=src)


def load_team(meta: dict[str, Any], path: Path) -> Any:
    """The saved team strategy of a loaded grid team ``strategy.json`` (module docstring)."""
    from reachavoid.teams.control.saved_query import SavedAttackersStrategy, SavedDefendersStrategy

    src = str(path)
    _need(meta, ("kind", "cells", "target", "moves", "semantics", "k", "m", "scenario"), src)
    if meta["kind"] == "defenders" and meta.get("engine") == "explicit":
        _need(meta, ("layers", "data_file", "ranges", "winning_count"), src)
        game, roots = _levels(meta, path)
        return SavedDefendersStrategy(meta, game, roots)
    if meta["kind"] == "defenders":
        _need(meta, ("players", "bits", "slot", "order", "layers", "bdd_file", "winning_count"), src)
        game, roots = _joint(meta, path)
        return SavedDefendersStrategy(meta, game, roots)
    if meta["kind"] == "attackers":
        _need(meta, ("data_file",), src)
        return SavedAttackersStrategy(meta, _value(meta, path))
    if meta["kind"] == "assignment":
        _need(meta, ("bound", "units", "unit_teams", "unit_semantics"), src)
        return SavedAttackersStrategy(meta, None, _assignment(meta, path))
    raise SpecError(f"a damaged saved strategy: unknown kind {meta['kind']!r}", source=src, field="kind")


def _joint(meta: dict[str, Any], path: Path) -> tuple[Any, dict[str, Any]]:
    """The duck-typed JointGame (team, enc, players, bdd) and the BDD roots, on a fresh manager."""
    import dd.cudd as cudd

    from reachavoid.common.bddops import load_json

    bdd = cudd.BDD()
    bdd.declare(*meta["order"])
    bdd.reorder({v: i for i, v in enumerate(meta["order"])})
    bdd.configure(reordering=False)
    bdd_file = path.with_name(str(meta["bdd_file"]))
    try:
        roots = load_json(bdd_file, bdd)
    except Exception as exc:  # dd raises what its parser meets; all of it means a bad file
        raise SpecError(f"cannot load the BDDs: {exc}", source=str(bdd_file)) from None
    want = ["winning"] + [f"layer_{i}" for i in range(int(meta["layers"]))]
    if any(k not in roots for k in want):
        raise SpecError(f"a damaged BDD file: it lacks {', '.join(k for k in want if k not in roots)}",
                        source=str(bdd_file))
    players = tuple(meta["players"])
    game = SimpleNamespace(team=_team_view(meta), enc=_Columns(meta["bits"], meta["slot"]),
                           players=players, bdd=bdd, k=len(players) - 1)
    return game, roots


def _levels(meta: dict[str, Any], path: Path) -> tuple[Any, dict[str, Any]]:
    """The team view and the sets of a packed strategy (level ranges over the saved level array)."""
    from reachavoid.teams.solve.rankset import RankSet

    data = path.with_name(str(meta["data_file"]))
    try:
        with np.load(data, allow_pickle=False) as z:
            level, pos = np.asarray(z["level"]), np.asarray(z["pos"])
    except FileNotFoundError:
        raise SpecError("the data file is missing (synth writes it beside strategy.json)", source=str(data)) from None
    except Exception as exc:  # numpy's reader raises what it meets; all of it means a bad file
        raise SpecError(f"cannot read the data file: {exc}", source=str(data)) from None
    team = _team_view(meta)
    ranges = meta["ranges"]
    if level.ndim != team.k + 1 or len(pos) != team.abstraction.partition.size or len(ranges) != int(meta["layers"]) + 1:
        raise SpecError(f"a damaged data file: level has shape {level.shape}", source=str(data))
    sets = [RankSet(level, pos, int(lo), int(hi)) for lo, hi in ranges]
    roots = {"winning": sets[0], **{f"layer_{i}": u for i, u in enumerate(sets[1:])}}
    return SimpleNamespace(team=team, k=team.k), roots


def _value(meta: dict[str, Any], path: Path) -> Any:
    from reachavoid.teams.solve.attackers import AttackersValue

    data = path.with_name(str(meta["data_file"]))
    try:
        with np.load(data, allow_pickle=False) as z:
            value = np.asarray(z["value"])
    except FileNotFoundError:
        raise SpecError("the data file is missing (synth writes it beside strategy.json)", source=str(data)) from None
    except Exception as exc:  # numpy's reader raises what it meets; all of it means a bad file
        raise SpecError(f"cannot read the data file: {exc}", source=str(data)) from None
    team = _team_view(meta)
    n, m, k = team.abstraction.partition.size, team.m, team.k
    if value.shape != (n + 2,) * m + (n,) * k:
        raise SpecError(f"a damaged data file: value has shape {value.shape}", source=str(data))
    return AttackersValue(team, value, int(meta.get("start_value", 0)), ((), ()), 0)


def load_any_team(meta: dict[str, Any], path: Path) -> Any:
    """A grid team's (:func:`load_team`) or a continuous team's saved strategy
    (:func:`reachavoid.continuous.control.team_saved.load_continuous_team`), format checked."""
    if meta.get("game") == "continuous-team":
        from reachavoid.continuous.control import team_saved

        if meta.get("format") != team_saved.FORMAT:
            raise SpecError(f"not a saved continuous team strategy (expected format {team_saved.FORMAT!r})",
                            source=str(path))
        return team_saved.load_continuous_team(meta, path)
    if meta.get("format") != FORMAT:
        raise SpecError(f"not a saved team strategy (expected format {FORMAT!r})", source=str(path))
    return load_team(meta, path)


def _assignment(meta: dict[str, Any], path: Path) -> Any:
    """An :class:`~reachavoid.teams.solve.assignment.Assignment` whose units answer with the loaded strategies."""
    from reachavoid.teams.solve.assignment import Assignment
    from reachavoid.teams.solve.defenders import TeamStrategy

    units: dict[str, Any] = {}
    for key, k in (("solo", 1), ("pair", 2)):
        sub = meta["unit_teams"].get(key)
        if sub is None:
            units[key] = None
            continue
        one = {**meta, **sub, "semantics": meta["unit_semantics"], "k": k, "m": 1}
        if one.get("engine") == "explicit":
            _need(one, ("layers", "data_file", "ranges"), str(path))
            game, roots = _levels(one, path)
        else:
            _need(one, ("players", "bits", "slot", "order", "layers", "bdd_file"), str(path))
            game, roots = _joint(one, path)
        layers = tuple(roots[f"layer_{i}"] for i in range(int(one["layers"])))
        units[key] = SimpleNamespace(strategy=TeamStrategy(game, layers))
    chosen = tuple((tuple(int(j) for j in dfd), int(i)) for dfd, i in meta["units"])
    return Assignment(_team_view(meta), (), (), np.zeros((0, 0), bool), (), chosen, int(meta["bound"]),
                      int(meta["bound"]), units["solo"], units["pair"])
