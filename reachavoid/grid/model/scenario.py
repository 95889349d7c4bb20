"""What the user writes: arenas, scenarios, and loading them from ``specs/*.py``.

A spec file is plain Python that binds a module-level ``scenario``
(:class:`Scenario`). It may also bind ``expected_realizable`` (bool), an outcome
the tests confirm with an independent solver.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

from reachavoid.common.errors import SpecError

__all__ = [
    "GridArena",
    "PolygonArena",
    "Arena",
    "Scenario",
    "OPTIONS",
]

#: The semantic options of a scenario and their valid values (docs/SEMANTICS.md).
OPTIONS: dict[str, tuple[Any, ...]] = {
    "neighbours": (4, 8),
    "stay": (True, False),
    "game_stay": (True, False),
    "capture": ("same-cell", "swap"),
    "objective": ("reach-avoid", "paper", "capture"),
    "defender_moves": ("game", "free"),
    "encoding": ("integer", "onehot"),
    "input_set": ("box", "disk"),
}


@dataclass(frozen=True)
class GridArena:
    """An ``rows`` x ``cols`` grid of unit squares; cell (i, j) is centred at (j, -i).

    ``obstacles`` are cell names removed from both players' graphs.
    """

    rows: int
    cols: int
    obstacles: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("rows", "cols"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= 4096:
                raise SpecError(f"must be an integer from 1 to 4096, got {v!r}", field=f"arena.{name}")
        if self.rows * self.cols < 2:
            raise SpecError("a grid needs at least 2 cells", field="arena")
        object.__setattr__(self, "obstacles", _names(self.obstacles, "arena.obstacles"))


@dataclass(frozen=True)
class PolygonArena:
    """Convex polygons (name -> vertices in order) that tile a convex domain.

    ``obstacles`` name polygons that are removed from both players' graphs.
    """

    polygons: tuple[tuple[str, tuple[tuple[float, float], ...]], ...]
    obstacles: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "obstacles", _names(self.obstacles, "arena.obstacles"))


class Arena:
    """Constructors for arenas that are not grids."""

    @staticmethod
    def from_polygons(
        polygons: Mapping[str, Sequence[Sequence[float]]], obstacles: Iterable[str] = ()
    ) -> PolygonArena:
        """Named convex polygons, each a sequence of (x, y) vertices in order."""
        if not isinstance(polygons, Mapping) or len(polygons) < 2:
            raise SpecError("give a mapping of at least 2 cell names to vertex lists", field="arena")
        items = []
        for name, verts in polygons.items():
            if not isinstance(name, str) or not name:
                raise SpecError(f"cell names must be non-empty strings, got {name!r}", field="arena")
            try:
                pts = tuple((float(x), float(y)) for x, y in verts)
            except (TypeError, ValueError):
                raise SpecError(
                    f"cell {name}: vertices must be (x, y) pairs of numbers", field="arena"
                ) from None
            if len(pts) < 3:
                raise SpecError(f"cell {name}: a polygon needs at least 3 vertices", field="arena")
            items.append((name, pts))
        return PolygonArena(tuple(items), tuple(obstacles))


def _names(value: Any, fname: str) -> tuple[str, ...]:
    if isinstance(value, str):
        return (value,)
    try:
        out = tuple(value)
    except TypeError:
        raise SpecError(f"must be a cell name or a collection of names, got {value!r}", field=fname) from None
    if not all(isinstance(v, str) for v in out):
        raise SpecError(f"cell names must be strings, got {value!r}", field=fname)
    return tuple(sorted(set(out)))


def _team(value: Any, fname: str) -> tuple[tuple[str, ...], ...]:
    """One initial set per robot: a tuple or list whose entries are cell names or collections."""
    if not isinstance(value, (tuple, list)):
        raise SpecError(
            f"must be a tuple with one entry per robot (a cell name or a set of cells), got {value!r}",
            field=fname,
        )
    if not value:
        raise SpecError("needs at least one robot", field=fname)
    out = tuple(_names(v, f"{fname}[{i}]") for i, v in enumerate(value))
    for i, names in enumerate(out):
        if not names:
            raise SpecError("needs at least one initial cell", field=f"{fname}[{i}]")
    return out


#: The longest controller horizon (steps of ``dt`` per transition) accepted.
MAX_HORIZON = 400


@dataclass(frozen=True)
class Scenario:
    """A reach-avoid scenario: arena, target, initial cells and the semantic options.

    See ``docs/SEMANTICS.md`` for the exact meaning of every option. ``attacker``
    and ``defender`` may be one cell name or a collection of names. ``dt``,
    ``horizon``, ``umax``, ``input_set`` and ``margin`` configure the continuous
    controller (single integrators, x' = u, u in U).

    ``defenders`` (``attackers``) replaces ``defender`` (``attacker``) for a team:
    one entry per robot, each a cell name or a collection of names; giving both
    is an error. Teams are solved by :mod:`reachavoid.teams`.

    ``assumptions`` and ``guarantees`` are extra GR(1) formulas (strings) over
    the players' cells, the named ``regions`` and ``captured``; they join the
    built-in objective (:mod:`reachavoid.grid.model.formulas`, docs/gr1.md).
    """

    arena: GridArena | PolygonArena
    target: str
    attacker: Any = None
    defender: Any = None
    neighbours: int = 4
    stay: bool = True
    game_stay: bool = False
    capture: str = "same-cell"
    objective: str = "reach-avoid"
    defender_moves: str = "game"
    encoding: str = "integer"
    dt: float = 0.1
    horizon: int = 40
    umax: float = 1.0
    input_set: str = "box"
    margin: float = 0.05
    defenders: Any = None
    attackers: Any = None
    assumptions: Any = ()
    guarantees: Any = ()
    regions: Any = None
    name: str = field(default="scenario", compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.arena, (GridArena, PolygonArena)):
            raise SpecError(
                "must be GridArena(rows=..., cols=...) or Arena.from_polygons({...})",
                field="arena",
            )
        if not isinstance(self.target, str):
            raise SpecError(f"must be one cell name, got {self.target!r}", field="target")
        for who in ("attacker", "defender"):
            if getattr(self, who + "s") is not None:  # a team (reachavoid.teams)
                if getattr(self, who) is not None:
                    raise SpecError(
                        f"give either {who}=... (one robot) or {who}s=(...) (one entry per robot), not both",
                        field=who + "s",
                    )
                object.__setattr__(self, who + "s", _team(getattr(self, who + "s"), who + "s"))
                continue
            if getattr(self, who) is None:
                raise SpecError(f"give {who}=... (initial cells) or {who}s=(...) (one entry per robot)", field=who)
            names = _names(getattr(self, who), who)
            if not names:
                raise SpecError("needs at least one initial cell", field=who)
            object.__setattr__(self, who, names)
        for opt, valid in OPTIONS.items():
            v = getattr(self, opt)
            if not any(v == w and type(v) is type(w) for w in valid):
                raise SpecError(
                    f"{v!r} is not valid; choose one of {', '.join(map(repr, valid))}", field=opt
                )
        if self.game_stay and not self.stay:
            raise SpecError("game_stay=True needs stay=True", field="game_stay")
        for opt in ("dt", "umax", "margin"):
            v = getattr(self, opt)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not v > 0:
                raise SpecError(f"must be a positive number, got {v!r}", field=opt)
        if not isinstance(self.horizon, int) or isinstance(self.horizon, bool) or not 2 <= self.horizon <= MAX_HORIZON:
            raise SpecError(f"must be an integer from 2 to {MAX_HORIZON} (controller steps per transition; "
                            f"each transition's program grows with it), got {self.horizon!r}", field="horizon")
        self._formulas()

    def _formulas(self) -> None:
        """Validate (parse) the GR(1) formulas and store them as tuples of strings."""
        from reachavoid.grid.model.formulas import Regions, parse_all

        regions = self.regions if isinstance(self.regions, Regions) else Regions(self.regions)
        object.__setattr__(self, "regions", regions)
        for side in ("assumptions", "guarantees"):
            parse_all(getattr(self, side), regions, side)
            value = getattr(self, side)
            object.__setattr__(self, side, (value,) if isinstance(value, str) else tuple(value))
        if (self.assumptions or self.guarantees) and (self.defenders is not None or self.attackers is not None):
            raise SpecError("assumptions and guarantees are for one attacker and one defender, not teams",
                            field="assumptions" if self.assumptions else "guarantees")

    def with_options(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again); unknown names are errors."""
        known = {f.name for f in fields(self)}
        for key in changes:
            if key not in known:
                raise SpecError(
                    f"unknown option {key!r}; valid: {', '.join(sorted(known))}", field=key
                )
        return replace(self, **changes)

    def square(self, side: int) -> Scenario:
        """The same options on an open ``side`` x ``side`` grid (the memory model's largest-grid search)."""
        return replace(self, arena=GridArena(side, side))

    def semantics(self) -> dict[str, Any]:
        """The semantic options, as a JSON-ready dict."""
        return {k: getattr(self, k) for k in OPTIONS if k != "input_set"}
