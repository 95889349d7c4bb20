"""Queries on a grid team's saved strategy (:mod:`reachavoid.teams.control.saved`), by cell name.

:class:`SavedDefendersStrategy` (one attacker, k defenders):
``query(attacker, defenders, attacker_to)`` answers the defenders' joint move after
the attacker's move, with ``TeamStrategy.next_many`` on the loaded BDDs.
:class:`SavedAttackersStrategy` (several attackers): ``query(attackers, defenders,
attackers_to)``, where an attacker out of the game is ``"captured"`` (or ``"out"``)
or ``"scored"``, answers the value-minimising joint reply of ``AttackersValue.reply`` (beyond the
exact value's size: ``Assignment.reply``, each unit playing its 1v1 or 2v1 strategy).
A bad query (unknown cell, illegal move, a state the strategy does not win, a game
already over) raises :class:`reachavoid.common.errors.QueryError`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["SavedDefendersStrategy", "SavedAttackersStrategy", "cell_index"]

_GRID = re.compile(r"^P(\d+)_(\d+)$")
_GRID_SHORT = re.compile(r"^P(\d)(\d)$")
_STATUS = {"out": 0, "captured": 0, "scored": 1}  # an attacker out of the game
_WORD = ("captured", "scored")


def _error(msg: str, field: str) -> Exception:
    from reachavoid.common.errors import QueryError

    return QueryError(msg, field=field)


def cell_index(meta: dict[str, Any], name: Any, what: str) -> int:
    """Index of a cell name (``P2_3`` and ``P23`` both work on small grids)."""
    cells = meta["cells"]
    key, grid = str(name).strip(), meta.get("grid")
    m = _GRID.match(key) or _GRID_SHORT.match(key)
    if grid and m:
        i, j = int(m.group(1)), int(m.group(2))
        key = f"P{i}{j}" if max(grid) < 10 else f"P{i}_{j}"
    if key not in cells:
        shown = ", ".join(cells[:6]) + (", ..." if len(cells) > 6 else "")
        raise _error(f"unknown cell {name!r}; valid cells: {shown}", what)
    return cells.index(key)


def _robots(values: Any, count: int, what: str) -> list[Any]:
    vals = [v.strip() for v in values.split(",")] if isinstance(values, str) else list(values)
    if len(vals) != count:
        raise _error(f"needs {count} entries (one per robot, in the spec's order), got {len(vals)}", what)
    return vals


@dataclass(frozen=True, eq=False)
class SavedDefendersStrategy:
    """One attacker against k defenders, loaded from disk (``meta``: strategy.json)."""

    meta: dict[str, Any]
    game: Any
    roots: dict[str, Any]

    @property
    def k(self) -> int:
        return int(self.meta["k"])

    @property
    def strategy(self) -> Any:
        """The in-tool :class:`~reachavoid.teams.solve.defenders.TeamStrategy` code on the loaded layers."""
        from reachavoid.teams.solve.defenders import TeamStrategy

        layers = tuple(self.roots[f"layer_{i}"] for i in range(int(self.meta["layers"])))
        return TeamStrategy(self.game, layers)

    def contains(self, a: Any, D: Any) -> np.ndarray:
        """Is each joint state (cell indices) winning for the defenders?"""
        from reachavoid.teams.solve.defenders import inside

        return inside(self.game, self.roots["winning"], np.asarray(a), np.asarray(D))

    def next_many(self, a: Any, D: Any, a_new: Any) -> np.ndarray:
        """Joint replies ``(M, k)`` by cell index (rows of -1 where none), as ``TeamStrategy.next_many``."""
        return self.strategy.next_many(a, D, a_new)

    def _state(self, attacker: Any, defenders: Any) -> tuple[int, np.ndarray]:
        a = cell_index(self.meta, attacker, "attacker")
        D = np.array([cell_index(self.meta, x, "defender") for x in _robots(defenders, self.k, "defender")])
        return a, D

    def attacker_moves(self, attacker: Any, defenders: Any) -> list[str]:
        """The attacker's legal next cells (none once the game is over)."""
        from reachavoid.teams.solve.defenders import Moves

        a, D = self._state(attacker, defenders)
        row = Moves(self.game.team).attacker(np.array([a]), D[None])[0]
        return [self.meta["cells"][c] for c in sorted({int(c) for c in row if c >= 0})]

    def next(self, attacker: Any, defenders: Any, attacker_to: Any) -> list[str]:
        """The defenders' next cells after the attacker moved from ``attacker`` to ``attacker_to``."""
        return self.query(attacker, defenders, attacker_to)["defenders_to"]

    def query(self, attacker: Any, defenders: Any, attacker_to: Any) -> dict[str, Any]:
        """JSON-ready: ``defenders_to``, ``captured``, ``game_over``, ``rank`` (module docstring)."""
        from reachavoid.teams.solve.defenders import Moves, rank_of

        names = self.meta["cells"]
        a, D = self._state(attacker, defenders)
        an = cell_index(self.meta, attacker_to, "attacker_to")
        legal = self.attacker_moves(names[a], [names[x] for x in D])
        here = f"{names[a]}/{','.join(names[x] for x in D)}"
        if not legal:
            raise _error(f"the game is over at {here} (captured, or the attacker on the target)", "attacker")
        if names[an] not in legal:
            raise _error(f"{names[a]} -> {names[an]} is not a legal attacker move (legal from {here}: "
                         f"{', '.join(legal)})", "attacker_to")
        if not bool(self.contains(np.array([a]), D[None])[0]):
            raise _error(f"the defenders do not win from {here} (a losing state: the strategy has no move "
                         f"there; it wins from {self.meta['winning_count']} joint states)", "defender")
        dn = self.next_many(np.array([a]), D[None], np.array([an]))[0]
        if (dn < 0).any():
            from reachavoid.common.errors import VerificationError

            raise VerificationError(f"the saved team strategy has no move in its winning set at {here}")
        mv = Moves(self.game.team)
        captured = bool((dn == an).any() or mv.swapped(np.array([a]), D[None], np.array([an]), dn[None])[0])
        over = captured or (an == names.index(self.meta["target"]) and self.meta["semantics"]["objective"] != "paper")
        layers = tuple(self.roots[f"layer_{i}"] for i in range(int(self.meta["layers"])))
        rank = int(rank_of(self.game, layers, np.array([a]), D[None])[0])
        return {"attacker": names[a], "defenders": [names[x] for x in D], "attacker_to": names[an],
                "defenders_to": [names[int(x)] for x in dn], "captured": captured, "game_over": bool(over),
                "rank": rank}


@dataclass(frozen=True, eq=False)
class SavedAttackersStrategy:
    """Several attackers against k defenders: the exact value, loaded from disk."""

    meta: dict[str, Any]
    value: Any  # an AttackersValue on the loaded array (kind "attackers"), or None
    assignment: Any = None  # an Assignment on the loaded unit strategies (kind "assignment"), or None

    @property
    def k(self) -> int:
        return int(self.meta["k"])

    @property
    def m(self) -> int:
        return int(self.meta["m"])

    def reply(self, a: Any, d: Any, a_new: Any) -> tuple[int, ...]:
        """The joint reply by statuses and cell indices, as ``AttackersValue.reply`` (or ``Assignment.reply``:
        a unit whose strategy has no move from this state raises QueryError)."""
        if self.value is not None:
            return self.value.reply(a, d, a_new)
        try:
            return self.assignment.reply(a, d, a_new)
        except KeyError as exc:
            raise _error(f"a unit of the assignment does not win from this state ({exc.args[0]}); the "
                         "assignment's guarantee holds from the spec's starts", "defender") from None

    def _statuses(self, values: Any, what: str) -> np.ndarray:
        n = len(self.meta["cells"])
        out = [n + _STATUS[v.strip()] if isinstance(v, str) and v.strip() in _STATUS else cell_index(self.meta, v, what)
               for v in _robots(values, self.m, what)]
        return np.array(out, dtype=np.int64)

    def next(self, attackers: Sequence[Any], defenders: Sequence[Any], attackers_to: Sequence[Any]) -> list[str]:
        """The defenders' next cells."""
        return self.query(attackers, defenders, attackers_to)["defenders_to"]

    def query(self, attackers: Any, defenders: Any, attackers_to: Any) -> dict[str, Any]:
        """JSON-ready: ``defenders_to``, the attackers' statuses after the round, ``value`` (at most that
        many attackers score from the state asked; for an assignment ``bound``, from the spec's starts),
        ``game_over``."""
        from reachavoid.teams.solve.attackers import resolve

        names, n = self.meta["cells"], len(self.meta["cells"])
        t = names.index(self.meta["target"])
        a, an = self._statuses(attackers, "attacker"), self._statuses(attackers_to, "attacker_to")
        d = np.array([cell_index(self.meta, x, "defender") for x in _robots(defenders, self.k, "defender")])
        if not np.array_equal(resolve(n, t, a[None], d[None])[0], a):
            raise _error("an attacker given by its cell is already captured (on a defender) or scored (on the "
                         "target): give it as 'out' or 'scored'", "attacker")
        moves = np.asarray(self.meta["moves"], dtype=np.int64).reshape(n, -1)
        for i, (x, y) in enumerate(zip(a, an)):
            ok = y == x if x >= n else bool(y < n and (moves[x] == y).any())
            if not ok:
                show = lambda c: names[c] if c < n else _WORD[c - n]  # noqa: E731
                raise _error(f"attacker {i + 1}: {show(x)} -> {show(y)} is not a legal move", "attacker_to")
        if (a >= n).all():
            raise _error("the game is over: every attacker is out or has scored", "attacker")
        dn = np.array(self.reply(a, d, an), dtype=np.int64)
        swap = self.meta["semantics"]["capture"] == "swap"
        after = resolve(n, t, an[None], dn[None], a[None] if swap else None, d[None] if swap else None)[0]
        claim = {"bound": int(self.meta["bound"])} if self.value is None else \
            {"value": int(self.value.value.reshape(-1)[self.value.index(a[None], d[None])[0]])}
        word = lambda c: names[c] if c < n else _WORD[c - n]  # noqa: E731
        return {"attackers": [word(x) for x in a], "defenders": [names[x] for x in d],
                "attackers_to": [word(x) for x in an], "defenders_to": [names[int(x)] for x in dn],
                "attackers_after": [word(x) for x in after], **claim, "game_over": bool((after >= n).all())}
