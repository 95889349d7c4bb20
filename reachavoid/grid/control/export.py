"""Strategies that leave the tool: save, load, and answer next-move queries by cell name.

:func:`save_strategy` writes two files next to each other:

- ``<stem>.bdd.json``: the BDDs, through dd's own dump (``dd.cudd.BDD.dump`` in
  its JSON format, which holds several named roots and the variable order; the
  other format of dd 0.6.0, DDDMP, holds a single root per file):
  ``sys_eff`` (``SysTrans /\\ Safe'``), ``env_trans``, ``winning`` and the
  strategy's nested layers ``layer_0 .. layer_{L-1}``;
- ``<stem>.json``: everything else a query needs: the cell names, the target,
  the move lists and cell centres (for the move preference of
  :mod:`reachavoid.grid.solve.preference`), the semantics, and the encoding, that is the
  BDD variables of each player and how a cell maps to their values (the slot
  number of each cell and the bit names, least significant first, for the
  ``integer`` encoding; one proposition per cell for ``onehot``), plus the
  variable order; for arenas of up to :data:`TABLE_LIMIT` cells also a plain
  table ``"attacker/defender" -> {attacker's new cell: defender's move}`` over
  every winning uncaptured state and every legal attacker move.

:func:`load_strategy` reads them into a :class:`SavedStrategy` on a fresh CUDD
manager; its :meth:`SavedStrategy.next` answers exactly what the in-tool
:meth:`reachavoid.grid.solve.synthesis.Strategy.next` answers (same layers, same candidate
order), without re-synthesis. A bad query (unknown cell, illegal attacker
move, a state the defender does not win) raises :class:`QueryError`.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.common.bddops import dump_json, load_json
from reachavoid.common.errors import QueryError, SpecError, VerificationError

__all__ = ["FORMAT", "TABLE_LIMIT", "QueryError", "SavedStrategy", "save_strategy", "load_strategy"]

#: Format tag of ``strategy.json``.
FORMAT = "reachavoid-strategy/1"
#: Arenas of up to this many cells also get the plain JSON move table.
TABLE_LIMIT = 100

_REQUIRED = ("cells", "grid", "target", "moves", "centres", "layers", "bdd_file", "encoding",
             "semantics", "realizable", "winning_count")
_GRID = re.compile(r"^P(\d+)_(\d+)$")
_GRID_SHORT = re.compile(r"^P(\d)(\d)$")


def _encoding_json(spec) -> dict[str, Any]:
    enc = spec.encoding
    out: dict[str, Any] = {"name": enc.name, "with_flag": bool(enc.with_flag),
                           "order": sorted(enc.bdd.vars, key=enc.bdd.level_of_var)}
    if enc.name == "integer":
        out["bits"] = {p: list(enc.bits[p]) for p in ("a", "d")}
        out["slot"] = [int(x) for x in enc.slot]
    else:
        out["props"] = {p: list(enc.props[p]) for p in ("a", "d")}
    return out


def _table(res) -> dict[str, dict[str, str | None]]:
    """``"A/D" -> {A': D'}`` over the winning uncaptured states (small arenas)."""
    ab = res.spec.abstraction
    names = ab.partition.names
    win = res.winning_mask()
    a, d = np.nonzero(win & ~np.eye(len(names), dtype=bool))
    keep = (a != ab.target) | (res.scenario.objective == "paper")
    a, d = a[keep], d[keep]
    out: dict[str, dict[str, str | None]] = {}
    moves = ab.moves
    for c in range(moves.shape[1]):
        an = np.where(a == ab.target, a if c == 0 else -1, moves[a, c])
        has = an >= 0
        dn = res.strategy.next_many(a[has], d[has], an[has])
        for x, y, z, w in zip(a[has], d[has], an[has], dn):
            out.setdefault(f"{names[x]}/{names[y]}", {})[names[z]] = names[w] if w >= 0 else None
    return out


def _atomic(path: Path, write) -> None:
    from reachavoid.common.staging import atomic_file

    atomic_file(path, write)


def _json_text(meta: dict[str, Any]) -> str:
    """``meta`` as JSON, one top-level key per line.

    ``json.dumps`` with ``indent`` runs the pure-Python encoder (0.8 s on the
    7 MB file of a 256x256 grid); each value dumped flat uses the C encoder.
    """
    body = ",\n".join(f" {json.dumps(k)}: {json.dumps(v)}" for k, v in meta.items())
    return "{\n" + body + "\n}\n"


def save_strategy(res, out: Path, stem: str = "strategy") -> list[Path]:
    """Write ``<stem>.json`` and ``<stem>.bdd.json`` under ``out`` (module docstring).

    Parameters
    ----------
    res
        A :class:`~reachavoid.grid.solve.synthesis.SynthesisResult` with a strategy (engine ``fixpoint``).
    out
        The output folder (it must exist).
    stem
        File name stem.

    Returns
    -------
    list of pathlib.Path
        The two files written.
    """
    strat = res.strategy
    if strat is None:
        raise ValueError("save_strategy needs a result with a strategy (engine 'fixpoint')")
    spec = res.spec
    ab = spec.abstraction
    part = ab.partition
    bdd_path = out / f"{stem}.bdd.json"
    roots = {"sys_eff": strat.sys_eff, "env_trans": spec.env_trans, "winning": res.winning}
    roots.update({f"layer_{i}": u for i, u in enumerate(strat.layers)})
    _atomic(bdd_path, lambda tmp: dump_json(spec.encoding.bdd, tmp, roots))  # dd's format, no shelve
    meta: dict[str, Any] = {
        "format": FORMAT,
        "scenario": res.scenario.name,
        "semantics": res.scenario.semantics(),
        "realizable": bool(res.realizable),
        "cells": list(part.names),
        "grid": list(part.grid) if part.grid else None,
        "target": part.names[ab.target],
        "moves": ab.moves.tolist(),
        "centres": np.asarray(part.centres, dtype=float).tolist(),
        "layers": len(strat.layers),
        "bdd_file": bdd_path.name,
        "encoding": _encoding_json(spec),
        "winning_count": res.winning_count(),
    }
    if part.size <= TABLE_LIMIT:
        meta["table"] = _table(res)
    json_path = out / f"{stem}.json"
    text = _json_text(meta)
    _atomic(json_path, lambda tmp: tmp.write_text(text))
    return [json_path, bdd_path]


@dataclass(frozen=True, eq=False)
class SavedStrategy:
    """A strategy loaded from disk; queries by cell name (:meth:`next`) or index.

    Attributes
    ----------
    meta
        The content of ``strategy.json``.
    bdd
        The ``dd.cudd.BDD`` manager holding ``roots``.
    roots
        ``sys_eff``, ``env_trans``, ``winning`` and ``layer_i``.
    """

    meta: dict[str, Any]
    bdd: Any
    roots: dict[str, Any]

    @property
    def cells(self) -> list[str]:
        return self.meta["cells"]

    @property
    def semantics(self) -> dict[str, Any]:
        return self.meta["semantics"]

    def cell(self, name: str, what: str = "cell") -> int:
        """Index of a cell name (``P2_3`` and ``P23`` both work on small grids)."""
        index = self._index()
        key = str(name).strip()
        grid = self.meta.get("grid")
        m = _GRID.match(key) or _GRID_SHORT.match(key)
        if grid and m:
            i, j = int(m.group(1)), int(m.group(2))
            key = f"P{i}{j}" if max(grid) < 10 else f"P{i}_{j}"
        if key not in index:
            shown = ", ".join(self.cells[:6]) + (", ..." if len(self.cells) > 6 else "")
            raise QueryError(f"unknown cell {name!r}; valid cells: {shown}", field=what)
        return index[key]

    def _index(self) -> dict[str, int]:
        cached = self.__dict__.get("_index_cache")
        if cached is None:
            cached = {n: k for k, n in enumerate(self.cells)}
            object.__setattr__(self, "_index_cache", cached)
        return cached

    def columns(self, player: str, cells: Any, primed: bool = False) -> dict[str, np.ndarray]:
        """Values of the player's BDD variables with the player in ``cells``."""
        enc = self.meta["encoding"]
        cells = np.asarray(cells, dtype=np.int64)
        tick = "'" if primed else ""
        if enc["name"] == "integer":
            slot = np.asarray(enc["slot"], dtype=np.int64)[cells]
            return {b + tick: ((slot >> i) & 1).astype(bool) for i, b in enumerate(enc["bits"][player])}
        return {v + tick: cells == k for k, v in enumerate(enc["props"][player])}

    def _state(self, a, d, k, primed: bool = False) -> dict[str, np.ndarray]:
        cols = {**self.columns("a", a, primed), **self.columns("d", d, primed)}
        if self.meta["encoding"]["with_flag"]:
            cols["k'" if primed else "k"] = np.asarray(k, dtype=bool)
        return cols

    def _eval(self, root: str, cols: dict[str, np.ndarray]) -> np.ndarray:
        from reachavoid.common.bddops import evaluate

        return evaluate(self.bdd, self.roots[root], cols)

    def is_winning(self, attacker: str, defender: str) -> bool:
        """Does the defender win from this pair (before the attacker's move)?"""
        a, d = self.cell(attacker, "attacker"), self.cell(defender, "defender")
        return bool(self._eval("winning", self._state([a], [d], [a == d]))[0])

    def attacker_moves(self, attacker: str, defender: str) -> list[str]:
        """The attacker's legal next cells from a pair."""
        a, d = self.cell(attacker, "attacker"), self.cell(defender, "defender")
        cand = sorted({int(c) for c in self.meta["moves"][a] if c >= 0} | {a})
        n = len(cand)
        cols = {**self._state(np.full(n, a), np.full(n, d), np.full(n, a == d)),
                **self.columns("a", np.array(cand), primed=True)}
        ok = self._eval("env_trans", cols)
        return [self.cells[c] for c, y in zip(cand, ok) if y]

    def next(self, attacker: str, defender: str, attacker_to: str) -> str:
        """The defender's next cell after the attacker moved from ``attacker`` to ``attacker_to``."""
        return self.query(attacker, defender, attacker_to)["defender_to"]

    def query(self, attacker: str, defender: str, attacker_to: str) -> dict[str, Any]:
        """The answer as a JSON-ready dict: ``defender_to``, ``captured``, ``game_over``, ``rank``.

        ``rank`` is the strategy layer of the state before the move (for the
        objectives ``paper`` and ``capture`` a bound on the rounds to capture;
        always 0 for ``reach-avoid``). The state is ``(attacker, defender)`` with
        the capture flag ``attacker == defender``, as :meth:`Strategy.next` assumes.

        Raises
        ------
        QueryError
            Unknown cell, an illegal attacker move, or a state the defender does not win.
        """
        a, d = self.cell(attacker, "attacker"), self.cell(defender, "defender")
        an = self.cell(attacker_to, "attacker_to")
        names = self.cells
        legal = self.attacker_moves(names[a], names[d])
        if names[an] not in legal:
            raise QueryError(f"{names[a]} -> {names[an]} is not a legal attacker move "
                             f"(legal from {names[a]}/{names[d]}: {', '.join(legal) or 'none'})",
                             field="attacker_to")
        if not self.is_winning(names[a], names[d]):
            raise QueryError(f"the defender does not win from attacker {names[a]}, defender "
                             f"{names[d]} (a losing state: the strategy has no move there; "
                             f"it wins from {self.meta['winning_count']} pairs)", field="defender")
        dn, kp, rank = self._answer(a, d, an)
        target = self.cells.index(self.meta["target"])
        captured = bool(kp or dn == an)
        over = captured or (an == target and self.semantics["objective"] != "paper")
        return {"attacker": names[a], "defender": names[d], "attacker_to": names[an],
                "defender_to": names[dn], "captured": captured, "game_over": bool(over), "rank": rank}

    def _answer(self, a: int, d: int, an: int) -> tuple[int, bool, int]:
        from reachavoid.grid.solve.preference import preferred

        k = np.array([a == d])
        layers = [f"layer_{i}" for i in range(self.meta["layers"])]
        here = self._state([a], [d], k)
        rank = next(i for i, r in enumerate(layers) if self._eval(r, here)[0])
        goal = layers[rank - 1] if rank > 0 else layers[-1]
        moves = [[int(c) for c in self.meta["moves"][d]] + [d]]
        cand = preferred(np.array(moves), np.asarray(self.meta["centres"]), np.array([an]),
                         self.cells.index(self.meta["target"]))[0]
        flags = (False, True) if self.meta["encoding"]["with_flag"] else (None,)
        for dn in (int(x) for x in cand if x >= 0):
            for kp in flags:
                cols = {**here, **self.columns("a", [an], True), **self.columns("d", [dn], True)}
                if kp is not None:
                    cols["k'"] = np.array([kp])
                if self._eval("sys_eff", cols)[0] and self._eval(goal, self._state([an], [dn], [bool(kp)]))[0]:
                    return dn, bool(kp), rank
        raise VerificationError(f"the saved strategy has no move in its winning set at attacker "
                                f"{self.cells[a]} -> {self.cells[an]}, defender {self.cells[d]}")


def load_strategy(path: str | os.PathLike) -> Any:
    """Load a strategy saved by :func:`save_strategy` (``strategy.json`` or its folder).

    A continuous ``synth`` output (``"game": "continuous"`` in strategy.json) loads as a
    :class:`reachavoid.continuous.control.strategy.SavedContinuousStrategy`
    (:mod:`reachavoid.continuous.control.saved`); a team's (``"team"``, ``"continuous-team"``) as
    :func:`reachavoid.teams.control.saved.load_any_team` says; a grid one as a :class:`SavedStrategy`.

    Raises
    ------
    SpecError
        The path holds no saved strategy, or the files are not what :func:`save_strategy` writes.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "strategy.json"
    src = str(p)
    try:
        meta = json.loads(p.read_text())
    except FileNotFoundError:
        from reachavoid.continuous.control.saved import missing_reason

        raise SpecError(missing_reason(p), source=src) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SpecError(f"cannot read the saved strategy: {exc}", source=src) from None
    if isinstance(meta, dict) and meta.get("game") in ("team", "continuous-team"):  # several robots
        from reachavoid.teams.control.saved import load_any_team

        return load_any_team(meta, p)
    if isinstance(meta, dict) and meta.get("game") == "continuous":  # the robots' game
        from reachavoid.continuous.control import saved

        if meta.get("format") != saved.FORMAT:
            raise SpecError(f"not a saved continuous strategy (expected format {saved.FORMAT!r})", source=src)
        return saved.load_continuous(meta, p)
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise SpecError(f"not a saved strategy (expected format {FORMAT!r})", source=src)
    missing = [k for k in _REQUIRED if k not in meta]
    if missing or not isinstance(meta["encoding"], dict) or "order" not in meta["encoding"]:
        raise SpecError(f"a damaged saved strategy: missing {', '.join(missing) or 'encoding.order'}; "
                        "run `reachavoid synth` again", source=src)
    import dd.cudd as cudd

    bdd = cudd.BDD()
    order = meta["encoding"]["order"]
    bdd.declare(*order)
    bdd.reorder({v: i for i, v in enumerate(order)})
    bdd.configure(reordering=False)
    bdd_file = p.with_name(meta["bdd_file"])
    try:
        roots = load_json(bdd_file, bdd)
    except Exception as exc:  # dd raises what its parser meets; all of it means a bad file
        raise SpecError(f"cannot load the BDDs: {exc}", source=str(bdd_file)) from None
    want = ["sys_eff", "env_trans", "winning"] + [f"layer_{i}" for i in range(int(meta["layers"]))]
    if any(k not in roots for k in want):
        raise SpecError(f"a damaged BDD file: it lacks {', '.join(k for k in want if k not in roots)}",
                        source=str(bdd_file))
    return SavedStrategy(meta=meta, bdd=bdd, roots=roots)
