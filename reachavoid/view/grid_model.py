"""The grid game (one attacker, one or several defenders) for the viewer.

The regions are the solver's winning set W at the attacker's cell: ``defender`` where
the defender (the team) wins, ``attacker`` elsewhere when the attacker's strategy on the
losing states was built and checked (the BDD and explicit engines; the game is
determined), ``no claim`` otherwise. One step of a play is the attacker's move (the
legal cell nearest to where the user points) and the in-memory strategy's answer
(:meth:`reachavoid.grid.solve.synthesis.Strategy.next`, the same answers as
``reachavoid.load_strategy(...).query(...)``); the rules of the round are
:mod:`reachavoid.grid.control.simulate`'s (``attacker_moves``, ``captured``, ``game_over``).
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np

from reachavoid.view.common import ATTACKER, DEFENDER, UNKNOWN, RequestError, point, text

__all__ = ["GridModel", "GridTeamModel", "CELL_LIMIT", "AUTOMATON_CELLS"]

#: Largest arena (cells) the viewer solves: every pair of the slice is evaluated.
CELL_LIMIT = 2000
#: The automaton is drawn for realizable arenas of up to this many cells (its current state is
#: highlighted when it has at most SUMMARY_LIMIT states, else it is drawn as its summary).
AUTOMATON_CELLS = 64


def _scene(sc: Any, part: Any) -> dict[str, Any]:
    """What the page draws of an arena: cells, obstacles, target, bounds."""
    cells = [{"name": n, "poly": np.asarray(v, float).tolist()} for n, v in zip(part.names, part.vertices)]
    obstacles = [np.asarray(v, float).tolist() for v in part.obstacle_vertices]
    pts = np.concatenate([np.asarray(v, float) for v in (*part.vertices, *part.obstacle_vertices)])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    grid = isinstance(getattr(sc.arena, "rows", None), int)
    return {"cells": cells, "obstacles": obstacles, "obstacle_names": list(part.obstacles),
            "target": {"cell": sc.target}, "bounds": [*lo.tolist(), *hi.tolist()],
            "centres": np.asarray(part.centres, float).tolist(), "step": 1.0 if grid else None,
            "semantics": sc.semantics()}


class _Cells:
    """Cell lookups shared by both grid models."""

    def __init__(self, sc: Any, part: Any) -> None:
        self.sc, self.part = sc, part
        self.names = list(part.names)
        self.hreps = [part.hrep(k) for k in range(part.size)]

    def cell(self, v: Any, what: str) -> int:
        name = text(v, what)
        try:
            return self.part.cell(name, what)
        except Exception:
            raise RequestError(f"unknown cell {name!r}", field=what) from None

    def locate(self, xy: tuple[float, float]) -> int | None:
        """The cell containing a point (None: outside every free cell)."""
        p = np.asarray(xy, float)
        for k, (a, b) in enumerate(self.hreps):
            if np.all(a @ p <= b + 1e-9):
                return k
        return None

    def nearest_move(self, legal: list[int], aim: Any) -> int:
        """The legal cell holding ``aim``, else the legal cell whose centre is nearest to it."""
        xy = point(aim, "toward")
        here = self.locate(xy)
        if here in legal:
            return int(here)
        c = np.asarray(self.part.centres, float)[legal]
        return legal[int(np.argmin(np.hypot(c[:, 0] - xy[0], c[:, 1] - xy[1])))]


class GridModel(_Cells):
    """One attacker against one defender on cells (``reachavoid.grid.model.scenario.Scenario``)."""

    kind = "grid"

    def __init__(self, sc: Any) -> None:
        from reachavoid.grid.check.verify import check
        from reachavoid.grid.model.partition import build_partition
        from reachavoid.grid.solve.synthesis import synthesize

        part = build_partition(sc)
        if part.size > CELL_LIMIT:
            raise RequestError(f"{part.size} cells: the viewer solves arenas of up to {CELL_LIMIT} cells",
                               field="arena")
        super().__init__(sc, part)
        self.res = synthesize(sc, engine="auto")
        self.report = check(self.res, "auto")  # raises VerificationError if a claim fails
        self.ab = self.res.spec.abstraction
        self.win = self.res.winning_mask()
        self.has_automaton = bool(self.res.realizable) and self.part.size <= AUTOMATON_CELLS

    @cached_property
    def automaton(self) -> Any:
        """The defender's automaton, enumerated when first asked for (None where it is not drawn)."""
        from reachavoid.grid.control.automaton import enumerate_automaton

        return enumerate_automaton(self.res) if self.has_automaton else None

    def automaton_svg(self) -> bytes:
        """The defender's automaton (Fig. 3) as SVG, node ``s<k>`` for state k."""
        from reachavoid.viz.automaton import automaton_svg

        if self.automaton is None:
            raise RequestError("no automaton here: it is drawn for realizable arenas of up to "
                               f"{AUTOMATON_CELLS} cells", field="automaton")
        return automaton_svg(self.automaton, self.sc.name)

    def describe(self) -> dict[str, Any]:
        a = self.part.cell(self.sc.attacker[0])
        d = self.res.witness.get(a, -1)
        d = d if d is not None and d >= 0 else self.part.cell(self.sc.defender[0])
        return {**_scene(self.sc, self.part), "kind": self.kind, "attacker": self.names[a],
                "defenders": [self.names[d]], "realizable": bool(self.res.realizable),
                "playable": self.res.strategy is not None, "engine": self.res.engine,
                "winning_count": int(self.win.sum()), "automaton": self.has_automaton,
                "checked": self.report.method}

    def region(self, req: dict[str, Any]) -> dict[str, Any]:
        a = self.cell(req.get("attacker"), "attacker")
        lose = ATTACKER if self.report.counter_checked else UNKNOWN
        codes = np.where(self.win[a], DEFENDER, lose)
        return {"attacker": self.names[a], "moving": 0, "codes": codes.astype(int).tolist()}

    def state_node(self, a: int, d: int) -> str | None:
        """The automaton's node of the state (a, d) (None: not among its states)."""
        from reachavoid.viz.automaton import SUMMARY_LIMIT

        if self.automaton is None or self.automaton.size > SUMMARY_LIMIT:  # a summary: no single states
            return None
        key = (self.names[a], self.names[d], a == d)
        return next((f"s{k}" for k, s in enumerate(self.automaton.states) if tuple(s) == key), None)

    def step(self, req: dict[str, Any]) -> dict[str, Any]:
        from reachavoid.grid.control.simulate import attacker_moves, captured, game_over

        a, d = self.cell(req.get("attacker"), "attacker"), self.cell((req.get("defenders") or [None])[0],
                                                                      "defenders")
        over = game_over(self.res, a, a == d, 0, 1, None)
        if over:
            return {"outcome": over, "attacker": self.names[a], "defenders": [self.names[d]]}
        if not self.win[a, d] or self.res.strategy is None:
            raise RequestError(f"the defender does not win from attacker {self.names[a]}, defender "
                               f"{self.names[d]}: the strategy has no move there", field="defenders")
        an = self.nearest_move(attacker_moves(self.ab, a), req.get("toward"))
        dn = int(self.res.strategy.next(a, d, an))
        cap = captured(self.sc.capture, a, d, an, dn)
        out = "captured" if cap else game_over(self.res, an, False, 0, 1 << 30, None)
        return {"attacker": self.names[a], "defenders": [self.names[d]], "attacker_to": self.names[an],
                "defenders_to": [self.names[dn]], "captured": cap, "outcome": out,
                "node": self.state_node(an, dn)}


class GridTeamModel(_Cells):
    """One attacker against a team of defenders on cells (:mod:`reachavoid.teams`)."""

    kind = "grid-team"

    def __init__(self, sc: Any) -> None:
        from reachavoid.teams.solve.engine import synthesize_team

        res = synthesize_team(sc)
        super().__init__(sc, res.team.abstraction.partition)
        self.res = res

    def describe(self) -> dict[str, Any]:
        a = self.part.cell(self.res.team.attackers[0][0])
        w = self.res.witness.get(a)
        ds = list(w) if w is not None else [self.part.cell(d[0]) for d in self.res.team.defenders]
        return {**_scene(self.sc, self.part), "kind": self.kind, "attacker": self.names[a],
                "defenders": [self.names[d] for d in ds], "realizable": bool(self.res.realizable),
                "playable": True, "engine": "teams", "winning_count": self.res.winning_count(),
                "automaton": False}

    def region(self, req: dict[str, Any]) -> dict[str, Any]:
        a = self.cell(req.get("attacker"), "attacker")
        ds = [self.cell(v, "defenders") for v in self._defenders(req)]
        i = int(req.get("moving", 0)) if req.get("moving", 0) in range(len(ds)) else 0
        n = len(self.names)
        D = np.tile(np.asarray(ds, np.int64), (n, 1))
        D[:, i] = np.arange(n)
        win = self.res.contains(np.full(n, a), D)
        return {"attacker": self.names[a], "moving": i,
                "codes": np.where(win, DEFENDER, ATTACKER).astype(int).tolist()}

    def _defenders(self, req: dict[str, Any]) -> list[Any]:
        ds = req.get("defenders")
        if not isinstance(ds, list) or len(ds) != self.res.team.k:
            raise RequestError(f"must be a list of {self.res.team.k} cells", field="defenders")
        return ds

    def step(self, req: dict[str, Any]) -> dict[str, Any]:
        from reachavoid.grid.control.simulate import attacker_moves

        a = self.cell(req.get("attacker"), "attacker")
        ds = tuple(self.cell(v, "defenders") for v in self._defenders(req))
        names = [self.names[d] for d in ds]
        if a in ds:
            return {"outcome": "captured", "attacker": self.names[a], "defenders": names}
        if a == self.res.team.abstraction.target and self.sc.objective != "paper":
            return {"outcome": "target-reached", "attacker": self.names[a], "defenders": names}
        if not bool(self.res.contains(np.array([a]), np.array([ds]))[0]):
            raise RequestError("the team does not win from this state: the strategy has no move there",
                               field="defenders")
        an = self.nearest_move(attacker_moves(self.res.team.abstraction, a), req.get("toward"))
        dn = self.res.strategy.next(a, ds, an)
        swap = self.sc.capture == "swap" and any(x == an and y == a for x, y in zip(ds, dn))
        cap = an in dn or swap
        out = "captured" if cap else ("target-reached" if an == self.res.team.abstraction.target
                                      and self.sc.objective != "paper" else "")
        return {"attacker": self.names[a], "defenders": names, "attacker_to": self.names[an],
                "defenders_to": [self.names[x] for x in dn], "captured": cap, "outcome": out}
