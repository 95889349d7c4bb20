"""Plain geometry of the continuous game, shared by the controller, the policies and the simulator.

An :class:`Arena` holds what the robots' motion is checked against: a convex
domain, polygonal obstacles (only their *interiors* are forbidden, so a robot
may slide along an edge), a target (a disk of centre ``c`` and radius ``rho >= 0``
or a convex polygon), the capture radius ``r`` and both speed bounds, with the
norm of the speed bound (``"disk"``: ``|u|_2 <= v``; ``"box"``: ``|u|_inf <= v``).
It does not depend on :class:`reachavoid.continuous` scenario classes; build one
from any scenario with :func:`make_arena`.

Closed forms used here (and by :mod:`reachavoid.continuous.control.simulate`):

* a point moving linearly ``x(s) = a + s (b - a)``, ``s in [0, 1]``, is within
  ``rho`` of ``c`` iff ``|w + s d|^2 <= rho^2`` with ``w = a - c``, ``d = b - a``:
  a quadratic inequality in ``s`` whose smallest root in ``[0, 1]`` is the
  *first* time of entry (:func:`first_disk_entry`);
* the first ``s`` at which the segment enters a convex polygon
  ``{x : A x <= b}`` is the Cyrus-Beck clipping parameter
  (:func:`first_polygon_entry`).

Floating point: every predicate that asks for "no obstacle interior" tests the
obstacle shrunk by ``tol`` (``1e-9`` times the arena's scale by default), so a
segment lying on an obstacle edge up to round-off is accepted, and one entering
the interior deeper than ``tol`` is rejected.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from reachavoid.common.errors import SpecError

__all__ = [
    "NORMS",
    "Arena",
    "make_arena",
    "halfspaces",
    "first_disk_entry",
    "first_polygon_entry",
    "speed_norm",
]

NORMS = ("disk", "box")
#: Relative tolerance of the geometric predicates (times the arena's scale).
REL_TOL = 1e-9


def speed_norm(v: np.ndarray, norm: str) -> np.ndarray:
    """Norm of the speed bound along the last axis: ``|v|_2`` (disk) or ``|v|_inf`` (box)."""
    v = np.asarray(v, dtype=float)
    return np.max(np.abs(v), axis=-1) if norm == "box" else np.linalg.norm(v, axis=-1)


def halfspaces(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` with unit rows of the convex polygon with these vertices (either orientation).

    Raises
    ------
    SpecError
        If the polygon has fewer than three vertices, is degenerate or is not convex.
    """
    V = _ccw(np.asarray(vertices, dtype=float))
    E = np.roll(V, -1, axis=0) - V
    lengths = np.linalg.norm(E, axis=1)
    if len(V) < 3 or np.any(lengths <= 0):
        raise SpecError(f"a convex polygon needs >= 3 distinct vertices, got {V.tolist()}")
    N = np.column_stack([E[:, 1], -E[:, 0]]) / lengths[:, None]  # outward for ccw
    b = np.einsum("ij,ij->i", N, V)
    scale = 1.0 + float(np.max(np.abs(V)))
    if np.max(V @ N.T - b[None, :]) > 1e-9 * scale:
        raise SpecError(f"polygon is not convex: {V.tolist()}")
    return N, b


def _ccw(V: np.ndarray) -> np.ndarray:
    if V.ndim != 2 or V.shape[1] != 2 or not np.all(np.isfinite(V)):
        raise SpecError(f"a polygon must be a finite (k, 2) array of vertices, got shape {V.shape}")
    if len(V) >= 2 and np.allclose(V[0], V[-1]):
        V = V[:-1]
    x, y = V[:, 0], V[:, 1]
    area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    if area2 == 0:
        raise SpecError(f"polygon has zero area: {V.tolist()}")
    return V if area2 > 0 else V[::-1].copy()


@dataclass(frozen=True)
class Arena:
    """Domain, obstacles, target, capture radius and speed bounds (see the module docstring).

    Build it with :func:`make_arena`, which validates every field.
    """

    domain: np.ndarray
    obstacles: tuple[np.ndarray, ...]
    target_centre: np.ndarray
    target_radius: float
    target_polygon: np.ndarray | None
    capture_radius: float
    attacker_speed: float
    defender_speed: float
    norm: str = "disk"
    _cache: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @cached_property
    def scale(self) -> float:
        """``1 + max |coordinate|`` of the domain: the unit of the tolerances."""
        return 1.0 + float(np.max(np.abs(self.domain)))

    @property
    def tol(self) -> float:
        """Absolute tolerance of the geometric predicates."""
        return REL_TOL * self.scale

    @cached_property
    def _domain_hs(self) -> tuple[np.ndarray, np.ndarray]:
        return halfspaces(self.domain)

    @cached_property
    def _target_hs(self) -> tuple[np.ndarray, np.ndarray] | None:
        return None if self.target_polygon is None else halfspaces(self.target_polygon)

    @cached_property
    def _shrunk_obstacles(self) -> tuple[Any, ...]:
        import shapely
        from shapely.geometry import Polygon

        out = []
        for ob in self.obstacles:
            g = Polygon(ob).buffer(-self.tol, join_style="mitre")
            if not g.is_empty:
                shapely.prepare(g)
                out.append(g)
        return tuple(out)

    # ------------------------------------------------------------ predicates

    def in_domain(self, p: np.ndarray) -> bool:
        """``p`` in the (closed) domain, up to :attr:`tol`."""
        A, b = self._domain_hs
        return bool(np.max(A @ np.asarray(p, float) - b) <= self.tol)

    def in_domain_many(self, P: np.ndarray) -> np.ndarray:
        """:meth:`in_domain` for each row of ``P`` (``(n, 2)``)."""
        A, b = self._domain_hs
        return np.asarray(np.max(np.asarray(P, float) @ A.T - b, axis=1) <= self.tol)

    def segments_free(self, a: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """:meth:`segment_free` for the segments from ``a`` to each row of ``ends``."""
        ok = self.in_domain_many(ends) & self.in_domain(a)
        if self._shrunk_obstacles:
            ok = np.array([bool(k) and self.segment_free(a, e) for k, e in zip(ok, ends)])
        return ok

    def in_target(self, p: np.ndarray) -> bool:
        """``p`` in the closed target (disk or polygon)."""
        p = np.asarray(p, float)
        if self._target_hs is None:
            return bool(np.linalg.norm(p - self.target_centre) <= self.target_radius)
        A, b = self._target_hs
        return bool(np.max(A @ p - b) <= 0.0)

    def target_gap(self, p: np.ndarray) -> float:
        """Euclidean distance from ``p`` to the target (0 inside)."""
        p = np.asarray(p, float)
        if self._target_hs is None:
            return max(0.0, float(np.linalg.norm(p - self.target_centre)) - self.target_radius)
        from shapely.geometry import Point, Polygon

        return float(Polygon(self.target_polygon).distance(Point(p)))

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """The segment ``[a, b]`` is in the domain and meets no obstacle interior."""
        if not (self.in_domain(a) and self.in_domain(b)):  # the domain is convex
            return False
        if not self._shrunk_obstacles:
            return True
        from shapely.geometry import LineString, Point

        a, b = np.asarray(a, float), np.asarray(b, float)
        geom = Point(a) if np.array_equal(a, b) else LineString([a, b])
        return not any(ob.intersects(geom) for ob in self._shrunk_obstacles)

    def polygon_free(self, vertices: np.ndarray) -> bool:
        """The convex hull of ``vertices`` meets no obstacle interior."""
        if not self._shrunk_obstacles:
            return True
        from shapely.geometry import MultiPoint

        hull = MultiPoint([tuple(v) for v in np.asarray(vertices, float)]).convex_hull
        return not any(ob.intersects(hull) for ob in self._shrunk_obstacles)

    def first_target_entry(self, a: np.ndarray, b: np.ndarray) -> float | None:
        """Smallest ``s in [0, 1]`` with ``a + s (b - a)`` in the target, or ``None``."""
        if self._target_hs is None:
            return first_disk_entry(a, b, self.target_centre, self.target_radius)
        A, bb = self._target_hs
        return first_polygon_entry(a, b, A, bb)

    # ------------------------------------------------------------ shortest paths

    def shortest_path(self, p: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Shortest free polyline from ``p`` to ``goal`` (visibility graph, networkx).

        The nodes are the obstacle vertices pushed outward by ``100 * tol`` (so
        that legs touching a corner stay outside the interior) and the two ends;
        an edge joins two nodes whose segment is free. Returns the ``(k, 2)``
        waypoints from ``p`` to ``goal``.

        Raises
        ------
        SpecError
            If ``goal`` is not reachable from ``p`` in the free space.
        """
        import networkx as nx

        p, goal = np.asarray(p, float), np.asarray(goal, float)
        if self.segment_free(p, goal):
            return np.array([p, goal])
        G, nodes = self._visibility_graph()
        G = G.copy()
        pts = list(nodes) + [p, goal]
        s, t = len(nodes), len(nodes) + 1
        for k in (s, t):
            for i, q in enumerate(nodes):
                if self.segment_free(pts[k], q):
                    G.add_edge(k, i, weight=float(np.linalg.norm(pts[k] - q)))
        try:
            route = nx.shortest_path(G, s, t, weight="weight")
        except (nx.NetworkXNoPath, nx.NodeNotFound):
            raise SpecError(
                f"no free path from {p.tolist()} to {goal.tolist()}", field="obstacles"
            ) from None
        return np.array([pts[i] for i in route])

    def _visibility_graph(self) -> tuple[Any, list[np.ndarray]]:
        if "vis" not in self._cache:
            import networkx as nx

            nodes = [q for ob in self.obstacles for q in _pushed_vertices(ob, 100 * self.tol)]
            nodes = [q for q in nodes if self.in_domain(q)]
            G = nx.Graph()
            G.add_nodes_from(range(len(nodes)))
            for i in range(len(nodes)):
                for k in range(i + 1, len(nodes)):
                    if self.segment_free(nodes[i], nodes[k]):
                        G.add_edge(i, k, weight=float(np.linalg.norm(nodes[i] - nodes[k])))
            self._cache["vis"] = (G, nodes)
        return self._cache["vis"]


def _pushed_vertices(polygon: np.ndarray, eps: float) -> list[np.ndarray]:
    """Vertices of a polygon moved ``eps`` outward along the bisector of their two edges."""
    V = _ccw(np.asarray(polygon, float))
    out = []
    for i in range(len(V)):
        e1 = V[i] - V[i - 1]
        e2 = V[(i + 1) % len(V)] - V[i]
        n1 = np.array([e1[1], -e1[0]]) / np.linalg.norm(e1)
        n2 = np.array([e2[1], -e2[0]]) / np.linalg.norm(e2)
        n = n1 + n2
        n = n / np.linalg.norm(n) if np.linalg.norm(n) > 1e-12 else n1
        out.append(V[i] + eps * 4 * n)
    return out


def first_disk_entry(a: np.ndarray, b: np.ndarray, c: np.ndarray, rho: float) -> float | None:
    """Smallest ``s in [0, 1]`` with ``|a + s (b - a) - c| <= rho``, or ``None`` (closed form)."""
    w = np.asarray(a, float) - np.asarray(c, float)
    d = np.asarray(b, float) - np.asarray(a, float)
    c0 = float(w @ w) - rho * rho
    if c0 <= 0:
        return 0.0
    qa, qb = float(d @ d), 2.0 * float(w @ d)
    if qa == 0.0:
        return None
    disc = qb * qb - 4 * qa * c0
    if disc < 0:
        return None
    # Smaller root, in the cancellation-free form.
    sq = math.sqrt(disc)
    s = (2 * c0) / (-qb + sq) if -qb + sq > 0 else math.inf
    return s if 0.0 <= s <= 1.0 else None


def first_polygon_entry(
    a: np.ndarray, b: np.ndarray, A: np.ndarray, bb: np.ndarray
) -> float | None:
    """Smallest ``s in [0, 1]`` with ``A (a + s (b - a)) <= bb``, or ``None`` (Cyrus-Beck)."""
    a = np.asarray(a, float)
    d = np.asarray(b, float) - a
    lo, hi = 0.0, 1.0
    for row, rhs in zip(A, bb):
        num = float(rhs - row @ a)  # need s * (row . d) <= num
        den = float(row @ d)
        if den == 0.0:
            if num < 0:
                return None
        elif den > 0:
            hi = min(hi, num / den)
        else:
            lo = max(lo, num / den)
        if lo > hi:
            return None
    return lo


def _polygon_arg(value: Any, name: str) -> np.ndarray:
    try:
        V = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SpecError(f"must be a list of (x, y) vertices, got {value!r}", field=name) from None
    if V.ndim != 2 or V.shape[1] != 2 or len(V) < 3 or not np.all(np.isfinite(V)):
        raise SpecError(f"must be >= 3 finite (x, y) vertices, got {value!r}", field=name)
    try:
        return _ccw(V)
    except SpecError as exc:
        raise SpecError(exc.detail, field=name) from None


def _positive(value: Any, name: str, strict: bool = True) -> float:
    ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
    ok = ok and math.isfinite(float(value)) and (value > 0 if strict else value >= 0)
    if not ok:
        raise SpecError(f"must be a finite number {'> 0' if strict else '>= 0'}, got {value!r}",
                        field=name)
    return float(value)


def make_arena(
    domain: ArrayLike,
    target: ArrayLike,
    *,
    target_radius: float = 0.0,
    obstacles: Sequence[ArrayLike] = (),
    capture_radius: float,
    attacker_speed: float,
    defender_speed: float,
    norm: str = "disk",
) -> Arena:
    """Validated :class:`Arena`.

    Parameters
    ----------
    domain
        ``(xmin, ymin, xmax, ymax)`` or the vertices of a convex polygon.
    target
        A centre ``(x, y)`` (disk of radius ``target_radius``) or the vertices of a
        convex polygon (then ``target_radius`` is ignored).
    obstacles
        Polygons (lists of vertices); convex or not.
    capture_radius, attacker_speed, defender_speed
        ``r >= 0``, ``v_a > 0``, ``v_d > 0``.
    norm
        ``"disk"`` (``|u|_2 <= v``) or ``"box"`` (``|u|_inf <= v``).

    Raises
    ------
    SpecError
        Naming the field, for any value out of range.
    """
    D = _domain(domain)
    obs = tuple(_polygon_arg(o, f"obstacles[{i}]") for i, o in enumerate(obstacles))
    if norm not in NORMS:
        raise SpecError(f"must be one of {NORMS}, got {norm!r}", field="norm")
    centre, rho, poly = _target(target, target_radius)
    return Arena(
        domain=D,
        obstacles=obs,
        target_centre=centre,
        target_radius=rho,
        target_polygon=poly,
        capture_radius=_positive(capture_radius, "capture_radius", strict=False),
        attacker_speed=_positive(attacker_speed, "attacker_speed"),
        defender_speed=_positive(defender_speed, "defender_speed"),
        norm=norm,
    )


def _domain(domain: ArrayLike) -> np.ndarray:
    """The domain's vertices: a rectangle ``(xmin, ymin, xmax, ymax)`` or a convex polygon."""
    flat = np.asarray(domain, dtype=float) if _is_flat(domain) else None
    if flat is not None and flat.shape == (4,):
        x0, y0, x1, y1 = (float(v) for v in flat)
        if not (x1 > x0 and y1 > y0 and np.all(np.isfinite(flat))):
            raise SpecError(f"rectangle needs xmin < xmax and ymin < ymax, got {domain!r}",
                            field="domain")
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    D = _polygon_arg(domain, "domain")
    try:
        halfspaces(D)
    except SpecError as exc:
        raise SpecError(exc.detail, field="domain") from None
    return D


def _target(target: ArrayLike, target_radius: float) -> tuple[np.ndarray, float, np.ndarray | None]:
    """(centre, radius, polygon): a disk ``(x, y)`` of ``target_radius``, or a convex polygon (radius 0)."""
    if _is_flat(target) and np.asarray(target, dtype=float).shape == (2,):
        return np.asarray(target, dtype=float), _positive(target_radius, "target_radius", strict=False), None
    poly = _polygon_arg(target, "target")
    return poly.mean(axis=0), 0.0, poly


def _is_flat(value: Any) -> bool:
    try:
        return np.asarray(value, dtype=float).ndim == 1
    except (TypeError, ValueError):
        return False
