"""What the user writes for the continuous game: arena, target, robots, resolution.

The game itself (docs/SEMANTICS.md, "The continuous game"): two single
integrators x' = u, |u|_2 <= v_a (attacker) and |u|_2 <= v_d (defender), in the
free space F = domain minus the interiors of the obstacles; the attacker wins if
it enters the closed target region with no capture |x_a - x_d| <= r before or at
that instant. The defender observes at the instants k * tau.

Every field is validated in ``__post_init__``; a bad value raises
:class:`reachavoid.common.errors.SpecError` naming the field and what would be valid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar

from reachavoid.common.errors import SpecError

__all__ = ["ContinuousScenario", "Point", "Polygon", "MAX_RESOLUTION", "MAX_STEP_CELLS"]

Point = tuple[float, float]
Polygon = tuple[Point, ...]

#: The finest grid accepted (cells along the longer side): 160^4 state bits are 82 MB per set.
MAX_RESOLUTION = 160
#: The longest step accepted, in cell sides the faster robot covers per period (``cells_per_period``,
#: or ``max speed * tau / h``): the attacker's stencil and the defender's moves grow as its square, and
#: the solver keeps one state set per stencil width (docs/RESOURCES.md).
MAX_STEP_CELLS = 16.0


def _number(v: Any, fname: str, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SpecError(f"must be a finite number, got {v!r}", field=fname)
    if positive and not v > 0:
        raise SpecError(f"must be a positive number, got {v!r}", field=fname)
    if nonneg and not v >= 0:
        raise SpecError(f"must be a number >= 0, got {v!r}", field=fname)
    return float(v)


def _point(v: Any, fname: str) -> Point:
    if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or len(v) != 2:
        raise SpecError(f"must be a point (x, y), got {v!r}", field=fname)
    return (_number(v[0], fname), _number(v[1], fname))


def _polygon(v: Any, fname: str, *, convex: bool) -> Polygon:
    """A simple polygon with positive area (convex if asked), vertices in order."""
    from shapely.geometry import Polygon as ShapelyPolygon

    if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or len(v) < 3:
        raise SpecError(f"must be a polygon: a list of at least 3 (x, y) vertices, got {v!r}", field=fname)
    pts = tuple(_point(p, fname) for p in v)
    poly = ShapelyPolygon(pts)
    if not poly.is_valid or poly.area <= 0:
        raise SpecError("must be a simple polygon of positive area (vertices in order, no self-crossing)",
                        field=fname)
    if convex and poly.convex_hull.area - poly.area > 1e-9 * poly.area:
        raise SpecError("must be a convex polygon", field=fname)
    return pts


def _region(v: Any, fname: str) -> Point | Polygon:
    """A start: one point (x, y) or a polygon [(x, y), ...]."""
    if isinstance(v, Sequence) and len(v) == 2 and not isinstance(v[0], Sequence):
        return _point(v, fname)
    return _polygon(v, fname, convex=False)


@dataclass(frozen=True)
class ContinuousScenario:
    """A reach-avoid game between two robots in the plane.

    Parameters
    ----------
    domain
        A rectangle ``(xmin, ymin, xmax, ymax)`` or a convex polygon ``[(x, y), ...]``.
    obstacles
        Polygons (any simple polygons) removed from the free space; may be empty.
    target
        A point ``(x, y)`` (with ``target_radius`` >= 0: a closed disk) or a convex polygon.
    target_radius
        Radius of the target disk; must be 0 when ``target`` is a polygon.
    attacker_speed, defender_speed
        The speed bounds v_a and v_d (of the velocity's norm given by ``speed_bound``).
    capture_radius
        r: capture when |x_a - x_d| <= r.
    attacker, defender
        Start points ``(x, y)`` or start regions (polygons).
    defenders
        Several defenders (docs/SEMANTICS.md, "Several defenders in the continuous
        game"): one start point or region per defender, in place of ``defender``
        (giving both is an error). Any defender captures.
    defender_speeds
        With ``defenders``: one speed bound per defender (``None``: each has
        ``defender_speed``).
    resolution
        Cells along the longer side of the domain's bounding box (2 to 160).
    tau
        The sampling period; ``None``: ``cells_per_period * h / max(v_a, v_d)``.
    cells_per_period
        The automatic period's rule: how many cell sides the faster robot covers in
        one period (used only when ``tau`` is None).
    speed_bound
        ``"disk"`` (default): |u|_2 <= v for both robots; ``"box"``: |u_x|, |u_y| <= v
        (docs/SEMANTICS.md, "The box speed bound"). Capture stays Euclidean.
    slack
        The spatial slack delta > 0 of every certificate (docs/SEMANTICS.md,
        "Slack"): ``None`` means 1e-6 times the longer side of the domain's bounding
        box; set it to the robots' tracking error if that is larger. Must be < r / 2.
    """

    #: The kind of game, for code below the games (:func:`reachavoid.estimate.memmodel.is_continuous`).
    game: ClassVar[str] = "continuous"

    domain: Any
    target: Any
    attacker: Any
    defender: Any = None
    obstacles: Any = ()
    target_radius: float = 0.0
    attacker_speed: float = 1.0
    defender_speed: float = 1.0
    capture_radius: float = 0.5
    resolution: int = 32
    tau: float | None = None
    cells_per_period: float = 4.0
    speed_bound: str = "disk"
    name: str = field(default="scenario", compare=False)
    defenders: Any = None
    defender_speeds: Any = None
    slack: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "domain", self._domain(self.domain))
        obs = self.obstacles
        if isinstance(obs, (str, bytes)) or not isinstance(obs, Sequence):
            raise SpecError(f"must be a list of polygons, got {obs!r}", field="obstacles")
        set_(self, "obstacles", tuple(_polygon(o, f"obstacles[{k}]", convex=False) for k, o in enumerate(obs)))
        t = self.target
        if isinstance(t, Sequence) and len(t) == 2 and not isinstance(t[0], Sequence):
            set_(self, "target", _point(t, "target"))
        else:
            set_(self, "target", _polygon(t, "target", convex=True))
        for name in ("attacker_speed", "defender_speed", "capture_radius"):
            set_(self, name, _number(getattr(self, name), name, positive=True))
        set_(self, "target_radius", _number(self.target_radius, "target_radius", nonneg=True))
        if self.target_is_polygon and self.target_radius != 0:
            raise SpecError("must be 0 when the target is a polygon", field="target_radius")
        set_(self, "attacker", _region(self.attacker, "attacker"))
        self._robots()
        res = self.resolution
        if isinstance(res, bool) or not isinstance(res, int) or not 2 <= res <= MAX_RESOLUTION:
            raise SpecError(f"must be an integer from 2 to {MAX_RESOLUTION}, got {res!r}", field="resolution")
        if self.tau is not None:
            set_(self, "tau", _number(self.tau, "tau", positive=True))
        set_(self, "cells_per_period", _number(self.cells_per_period, "cells_per_period", positive=True))
        self._check_step()
        if not isinstance(self.speed_bound, str) or self.speed_bound not in ("disk", "box"):
            raise SpecError(f"must be 'disk' (|u|_2 <= v) or 'box' (|u_x|, |u_y| <= v), got {self.speed_bound!r}",
                            field="speed_bound")
        if self.slack is not None:
            set_(self, "slack", _number(self.slack, "slack", positive=True))
            if not self.slack < self.capture_radius / 2:
                raise SpecError(f"must be less than capture_radius / 2 = {self.capture_radius / 2:g}, "
                                f"got {self.slack!r}", field="slack")
        self._check_placement()

    def _robots(self) -> None:
        """``defender`` or ``defenders`` (exactly one), and the per-defender speeds."""
        set_ = object.__setattr__
        if (self.defender is None) == (self.defenders is None):
            raise SpecError("give exactly one of defender=(x, y) and defenders=((x1, y1), (x2, y2), ...)",
                            field="defenders" if self.defenders is not None else "defender")
        if self.defender is not None:
            set_(self, "defender", _region(self.defender, "defender"))
            if self.defender_speeds is not None:
                raise SpecError("is only for defenders=(...); one defender uses defender_speed",
                                field="defender_speeds")
            return
        ds = self.defenders
        if isinstance(ds, (str, bytes)) or not isinstance(ds, Sequence) or not ds:
            raise SpecError(f"must be a non-empty list of start points or regions, got {ds!r}", field="defenders")
        set_(self, "defenders", tuple(_region(d, f"defenders[{k}]") for k, d in enumerate(ds)))
        vs = self.defender_speeds
        if vs is not None:
            if isinstance(vs, (str, bytes)) or not isinstance(vs, Sequence) or len(vs) != len(ds):
                raise SpecError(f"must be a list of {len(ds)} speeds, one per defender, got {vs!r}",
                                field="defender_speeds")
            set_(self, "defender_speeds",
                 tuple(_number(v, f"defender_speeds[{k}]", positive=True) for k, v in enumerate(vs)))

    def cell_side(self) -> float:
        """h: the longer side of the domain's bounding box over ``resolution``."""
        xs = [p[0] for p in self.domain]
        ys = [p[1] for p in self.domain]
        return max(max(xs) - min(xs), max(ys) - min(ys)) / self.resolution

    def _check_step(self) -> None:
        """The faster robot covers at most MAX_STEP_CELLS cell sides per period."""
        if self.cells_per_period > MAX_STEP_CELLS:
            raise SpecError(f"must be at most {MAX_STEP_CELLS:g} (cell sides per period; the cost grows "
                            f"with its square), got {self.cells_per_period!r}", field="cells_per_period")
        if self.tau is None:
            return
        h = self.cell_side()
        fastest = max(self.attacker_speed, *self.speeds)
        step = fastest * self.tau / h
        if step > MAX_STEP_CELLS * (1 + 1e-9):
            raise SpecError(
                f"{self.tau:g} makes the faster robot (speed {fastest:g}) cover {step:.4g} cell sides per "
                f"period at resolution {self.resolution} (cell side {h:.4g}); at most {MAX_STEP_CELLS:g} are "
                f"supported: give tau <= {MAX_STEP_CELLS * h / fastest:.4g} (or a coarser resolution)",
                field="tau")

    @property
    def team(self) -> bool:
        """Whether the scenario has ``defenders`` (several-defender game) rather than ``defender``."""
        return self.defenders is not None

    @property
    def speeds(self) -> tuple[float, ...]:
        """The defenders' speed bounds (one entry for a single defender)."""
        if self.defenders is None:
            return (self.defender_speed,)
        return self.defender_speeds if self.defender_speeds is not None \
            else (self.defender_speed,) * len(self.defenders)

    @staticmethod
    def _domain(v: Any) -> Polygon:
        if isinstance(v, Sequence) and len(v) == 4 and not isinstance(v[0], Sequence):
            x0, y0, x1, y1 = (_number(c, "domain") for c in v)
            if not (x1 > x0 and y1 > y0):
                raise SpecError(f"a rectangle (xmin, ymin, xmax, ymax) needs xmax > xmin and ymax > ymin, got {v!r}",
                                field="domain")
            return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
        return _polygon(v, "domain", convex=True)

    def _check_placement(self) -> None:
        """Target and starts in the free space; obstacles inside the domain."""
        from reachavoid.continuous.model.geometry import free_space, target_shape

        dom, free = free_space(self)
        tgt = target_shape(self).region
        if not dom.covers(tgt):
            raise SpecError("must lie inside the domain", field="target")
        if not free.covers(tgt):
            raise SpecError("must not overlap an obstacle", field="target")
        starts = [("attacker", self.attacker)]
        if self.defenders is None:
            starts.append(("defender", self.defender))
        else:
            starts += [(f"defenders[{k}]", d) for k, d in enumerate(self.defenders)]
        for who, v in starts:
            if not free.covers(_geometry(v)):
                raise SpecError("must lie in the free space (inside the domain, outside every obstacle)",
                                field=who)

    @property
    def target_is_polygon(self) -> bool:
        """Whether the target is a convex polygon (else a disk, possibly of radius 0)."""
        return not (len(self.target) == 2 and isinstance(self.target[0], float))

    def with_options(self, **changes: Any) -> ContinuousScenario:
        """A copy with some fields changed (validated again); unknown names are errors."""
        known = {f.name for f in fields(self)}
        for key in changes:
            if key not in known:
                raise SpecError(f"unknown option {key!r}; valid: {', '.join(sorted(known))}", field=key)
        return replace(self, **changes)

    def to_json(self) -> dict[str, Any]:
        """The scenario's fields as JSON-ready values."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _geometry(v: Point | Polygon) -> Any:
    from shapely.geometry import Point as ShapelyPoint
    from shapely.geometry import Polygon as ShapelyPolygon

    if len(v) == 2 and isinstance(v[0], float):
        return ShapelyPoint(v)
    return ShapelyPolygon(v)
