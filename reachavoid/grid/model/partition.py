"""Partition: convex cells (polytope) tiling a convex domain, their adjacency and centres.

Eq. (2) of the paper: the game region P is a convex polygon split into disjoint
convex cells P_ij. Two cells are neighbours when they share a facet of positive
length; with 8-neighbour moves, cells touching at a corner only are neighbours
too. Obstacles are cells removed from both players' graphs. Grid cell (i, j)
(row i from the top, column j from the left, 1-based) is the unit square
centred at (j, -i); a general cell's centre is its Chebyshev centre.
"""

from __future__ import annotations

import functools
import itertools
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from reachavoid.common import quiet as _quiet  # noqa: F401  (silences polytope's import-time logging)
from reachavoid.common.errors import PartitionError, SpecError
from reachavoid.grid.model.scenario import GridArena, PolygonArena, Scenario

if TYPE_CHECKING:  # polytope and scipy.spatial load only for polygon arenas (0.4 s at start-up)
    import polytope as pc

__all__ = ["Partition", "build_partition", "partition_of", "grid_name", "padded"]

_TOL = 1e-9  # lengths: this fraction of the points' own extent (see _length_tol)
_ULPS = 16 * float(np.finfo(float).eps)  # plus the rounding of coordinates of their magnitude
_GRID_NAME = re.compile(r"^P(\d+)_(\d+)$")
_GRID_NAME_SHORT = re.compile(r"^P(\d)(\d)$")


def grid_name(i: int, j: int, rows: int, cols: int) -> str:
    """The paper's cell name ``P{i}{j}``, or ``P{i}_{j}`` when a side has 10 or more cells."""
    return f"P{i}_{j}" if max(rows, cols) >= 10 else f"P{i}{j}"


def padded(lists: Sequence[Sequence[int]]) -> np.ndarray:
    """Ragged integer lists as one ``int32`` array padded with -1."""
    width = max((len(x) for x in lists), default=0)
    out = np.full((len(lists), max(width, 1)), -1, dtype=np.int32)
    for k, x in enumerate(lists):
        out[k, : len(x)] = sorted(x)
    return out


@dataclass(frozen=True, eq=False)
class Partition:
    """Free cells of an arena with their geometry and adjacency.

    Attributes
    ----------
    names
        Free cell names; a cell's index is its position here.
    vertices
        Counter-clockwise vertices of each free cell, ``(m_i, 2)`` arrays.
    centres
        ``(N, 2)`` centres used by the matrix games (eq. (7)).
    facet, corner
        ``(N, K)`` neighbour indices padded with -1, ascending: cells sharing a
        facet of positive length; cells touching at a corner only.
    obstacles, obstacle_vertices
        Removed cells.
    domain
        Counter-clockwise vertices of the convex domain.
    grid
        ``(rows, cols)`` for grid arenas, else ``None``; ``rowcol`` then holds the
        1-based ``(i, j)`` of every free cell.
    """

    names: tuple[str, ...]
    vertices: tuple[np.ndarray, ...]
    centres: np.ndarray
    facet: np.ndarray
    corner: np.ndarray
    obstacles: tuple[str, ...]
    obstacle_vertices: tuple[np.ndarray, ...]
    domain: np.ndarray
    grid: tuple[int, int] | None = None
    rowcol: np.ndarray | None = None

    @property
    def size(self) -> int:
        """Number of free cells."""
        return len(self.names)

    @functools.cached_property
    def index(self) -> dict[str, int]:
        """Cell name -> index."""
        return {n: k for k, n in enumerate(self.names)}

    @functools.cached_property
    def _grid_flat(self) -> np.ndarray:
        """Row-major positions ``(i - 1) * cols + (j - 1)`` of the free cells of a grid (ascending)."""
        assert self.grid is not None and self.rowcol is not None
        rc = self.rowcol.astype(np.int64)
        return (rc[:, 0] - 1) * self.grid[1] + (rc[:, 1] - 1)

    def _grid_cell(self, name: str) -> int | None:
        """Index of a grid cell name by arithmetic (no name table: a 1024x1024 grid has 10^6 names)."""
        m = _GRID_NAME.match(name) or _GRID_NAME_SHORT.match(name)
        if self.grid is None or self.rowcol is None or not m:
            return None
        i, j = int(m.group(1)), int(m.group(2))
        if not (1 <= i <= self.grid[0] and 1 <= j <= self.grid[1]):
            return None
        flat = (i - 1) * self.grid[1] + (j - 1)
        k = int(np.searchsorted(self._grid_flat, flat))
        found = k < self.size and int(self._grid_flat[k]) == flat and self.names[k] == name
        return k if found else None

    def cell(self, name: str, fieldname: str = "cell") -> int:
        """Index of a free cell; accepts ``P2_3`` for ``P23`` on small grids and vice versa."""
        key = self._canonical(name)
        quick = self._grid_cell(key) if isinstance(key, str) else None
        if quick is not None:
            return quick
        if key in self.index:
            return self.index[key]
        if key in self.obstacles:
            raise SpecError(f"{name} is an obstacle, not a free cell", field=fieldname)
        shown = ", ".join(self.names[:6]) + (", ..." if self.size > 6 else "")
        extent = f" (grid {self.grid[0]}x{self.grid[1]})" if self.grid else ""
        raise SpecError(f"unknown cell {name!r}{extent}; valid cells: {shown}", field=fieldname)

    def _canonical(self, name: str) -> str:
        if self.grid is None or not isinstance(name, str):
            return name
        m = _GRID_NAME.match(name) or _GRID_NAME_SHORT.match(name)
        if not m:
            return name
        return grid_name(int(m.group(1)), int(m.group(2)), *self.grid)

    def hrep(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` with cell k = {x : A x <= b}, rows of A of unit length."""
        return _hrep(self.vertices[k])

    def polytope(self, k: int) -> pc.Polytope:
        """Cell k as a :class:`polytope.Polytope`."""
        import polytope as pc

        a, b = self.hrep(k)
        return pc.Polytope(a, b)

    def neighbours(self, k: int, corners: bool = False) -> list[int]:
        """Neighbour indices of cell k (facet, plus corner contacts if asked)."""
        out = [int(x) for x in self.facet[k] if x >= 0]
        if corners:
            out += [int(x) for x in self.corner[k] if x >= 0]
        return sorted(out)


def _hrep(verts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    edges = np.roll(verts, -1, axis=0) - verts
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return normals, np.einsum("ij,ij->i", normals, verts)


def build_partition(scenario: Scenario) -> Partition:
    """The partition of a scenario's arena, with the target and initial cells checked."""
    part = partition_of(scenario.arena)
    part.cell(scenario.target, "target")
    for who in ("attacker", "defender"):
        for name in getattr(scenario, who) or ():
            part.cell(name, who)
        for i, names in enumerate(getattr(scenario, who + "s", None) or ()):  # teams
            for name in names:
                part.cell(name, f"{who}s[{i}]")
    return part


@functools.lru_cache(maxsize=16)
def partition_of(arena: GridArena | PolygonArena) -> Partition:
    """Build (and cache) the partition of an arena."""
    if isinstance(arena, GridArena):
        return _grid(arena)
    return _polygons(arena)


def _grid(arena: GridArena) -> Partition:
    rows, cols = arena.rows, arena.cols
    ii, jj = np.meshgrid(np.arange(1, rows + 1), np.arange(1, cols + 1), indexing="ij")
    sep = grid_name(1, 1, rows, cols)[2:-1]  # "" or "_" (the same names as grid_name, built in bulk)
    names_all = [f"P{i}{sep}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
    obst = _grid_obstacles(arena)
    keep = np.ones(rows * cols, dtype=bool)
    keep[sorted(obst)] = False
    free = np.nonzero(keep)[0].astype(np.int64)
    if free.size < 2:
        raise SpecError("fewer than 2 free cells remain", field="arena.obstacles")
    slot = np.full(rows * cols, -1, dtype=np.int64)
    slot[free] = np.arange(free.size)
    fi, fj = ii.ravel()[free], jj.ravel()[free]

    def shifted(di: int, dj: int) -> np.ndarray:
        ni, nj = fi + di, fj + dj
        ok = (ni >= 1) & (ni <= rows) & (nj >= 1) & (nj <= cols)
        out = np.full(free.size, -1, dtype=np.int64)
        out[ok] = slot[(ni[ok] - 1) * cols + (nj[ok] - 1)]
        return out

    def stack(offsets: list[tuple[int, int]]) -> np.ndarray:
        nb = np.stack([shifted(*o) for o in offsets], axis=1)
        nb = np.where(nb < 0, np.iinfo(np.int64).max, nb)
        nb.sort(axis=1)
        nb = np.where(nb == np.iinfo(np.int64).max, -1, nb)
        keep = (nb >= 0).any(axis=0)
        return (nb[:, keep] if keep.any() else nb[:, :1]).astype(np.int32)

    facet = stack([(-1, 0), (0, -1), (0, 1), (1, 0)])
    corner = stack([(-1, -1), (-1, 1), (1, -1), (1, 1)])
    centres = np.stack([fj, -fi], axis=1).astype(float)
    square = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    verts = centres[:, None, :] + square[None, :, :]
    obst_sorted = sorted(obst)
    ocentres = np.stack([jj.ravel()[obst_sorted], -ii.ravel()[obst_sorted]], axis=1).astype(float)
    domain = np.array([[0.5, -rows - 0.5], [cols + 0.5, -rows - 0.5], [cols + 0.5, -0.5], [0.5, -0.5]])
    return Partition(
        names=tuple(names_all) if not obst else tuple(names_all[k] for k in free.tolist()),
        vertices=tuple(verts),
        centres=centres,
        facet=facet,
        corner=corner,
        obstacles=tuple(names_all[k] for k in obst_sorted),
        obstacle_vertices=tuple(ocentres[:, None, :] + square[None, :, :]),
        domain=domain,
        grid=(rows, cols),
        rowcol=np.stack([fi, fj], axis=1).astype(np.int32),
    )


def _grid_obstacles(arena: GridArena) -> set[int]:
    """The lattice indices of the obstacle cells (either name form), refusing a name off the grid."""
    rows, cols = arena.rows, arena.cols
    obst = set()
    for name in arena.obstacles:
        m = _GRID_NAME.match(name) or _GRID_NAME_SHORT.match(name)
        i, j = (int(m.group(1)), int(m.group(2))) if m else (0, 0)
        if not (1 <= i <= rows and 1 <= j <= cols):
            raise SpecError(
                f"obstacle {name!r} is not a cell of the {rows}x{cols} grid "
                f"(valid: P11 .. {grid_name(rows, cols, rows, cols)})",
                field="arena.obstacles",
            )
        obst.add((i - 1) * cols + j - 1)
    return obst


def _area(v: np.ndarray) -> float:
    """Signed area (CCW positive), taken about the first vertex: exact to rounding of the cell's
    own size, not of its distance from the origin."""
    x, y = (v - v[0]).T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _length_tol(v: np.ndarray) -> float:
    """Lengths at or below this are zero for the points ``v``: a fraction ``_TOL`` of their own
    extent, plus the rounding of coordinates of their magnitude (never an absolute number)."""
    extent = float(np.ptp(v, axis=0).max())
    return _TOL * extent + _ULPS * float(np.abs(v).max())


def _heights(v: np.ndarray, tol: float) -> np.ndarray:
    """Signed height of vertex k+1 above the chord from vertex k to vertex k+2 (positive: a
    left turn); ``-inf`` where the chord is shorter than ``tol`` (the boundary turns back)."""
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    chord = np.linalg.norm(e + np.roll(e, -1, axis=0), axis=1)
    return np.where(chord > tol, cross / np.where(chord > tol, chord, 1.0), -np.inf)


def _winds_once(v: np.ndarray) -> bool:
    """Does the CCW boundary turn through one full circle (not a star that winds twice)?"""
    e = np.roll(v, -1, axis=0) - v
    f = np.roll(e, -1, axis=0)
    turn = np.arctan2(e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0], np.einsum("ij,ij->i", e, f))
    return round(float(turn.sum()) / (2 * np.pi)) == 1


def _convex_ccw(name: str, pts: tuple[tuple[float, float], ...]) -> np.ndarray:
    """The vertices of a convex cell, counter-clockwise, repeated and collinear ones dropped.

    Every tolerance is relative to the cell's own extent (``_length_tol``), so a thin cell far
    from the origin keeps its corners; a cell with no area is refused by name.
    """
    v = np.asarray(pts, dtype=float)
    if not np.all(np.isfinite(v)):
        raise PartitionError(f"cell {name} has a coordinate that is not a finite number", field="arena")
    tol = _length_tol(v)
    v = v[np.linalg.norm(v - np.roll(v, -1, axis=0), axis=1) > tol]  # repeated consecutive vertices
    if len(v) < 3:
        distinct = "1 distinct vertex" if len(v) <= 1 else f"{len(v)} distinct vertices"
        raise PartitionError(
            f"cell {name} has {distinct} (points within {tol:.2g} of each other are one point); "
            "a cell needs at least 3 and a positive area",
            field="arena",
        )
    extent = float(np.ptp(v, axis=0).max())
    h = _heights(v, tol)
    if abs(_area(v)) <= tol * extent or np.count_nonzero(np.abs(h) > tol) < 3:
        raise PartitionError(
            f"cell {name} has no area (its vertices lie within {tol:.2g} of a line); "
            "a cell needs a positive area",
            field="arena",
        )
    if _area(v) < 0:
        v = v[::-1]
        h = _heights(v, tol)
    if np.any(h < -tol) or not _winds_once(v):
        raise PartitionError(
            f"cell {name} is not convex (vertices must be listed in order around a convex polygon)",
            field="arena",
        )
    return v[np.roll(h > tol, 1)]  # drop collinear vertices: vertex k+1 lies on the chord k..k+2


def _clip(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """Intersection of two convex CCW polygons (Sutherland-Hodgman)."""
    out = subject
    a_all, b_all = _hrep(clip)
    for a, b in zip(a_all, b_all):
        if len(out) == 0:
            break
        s = out @ a - b
        nxt = []
        for k in range(len(out)):
            p, q = out[k], out[(k + 1) % len(out)]
            sp, sq = s[k], s[(k + 1) % len(out)]
            if sp <= 0:
                nxt.append(p)
            if (sp < 0 < sq) or (sq < 0 < sp):
                nxt.append(p + (q - p) * (sp / (sp - sq)))
        out = np.array(nxt) if nxt else np.zeros((0, 2))
    return out


def _shared_length(p: np.ndarray, q: np.ndarray, tol: float) -> float:
    """Length of the common part of the boundaries of two interior-disjoint convex polygons."""
    best = 0.0
    for k in range(len(p)):
        a, b = p[k], p[(k + 1) % len(p)]
        d = b - a
        length = float(np.hypot(*d))
        u = d / length
        n = np.array([-u[1], u[0]])
        for m in range(len(q)):
            c, e = q[m], q[(m + 1) % len(q)]
            if abs(float((c - a) @ n)) > tol or abs(float((e - a) @ n)) > tol:
                continue
            t0, t1 = sorted((float((c - a) @ u), float((e - a) @ u)))
            best = max(best, min(t1, length) - max(t0, 0.0))
    return best


def _touch(p: np.ndarray, q: np.ndarray, tol: float) -> bool:
    """Do two convex polygons share at least one boundary point?"""
    for v, other in ((p, q), (q, p)):
        a, b = _hrep(other)
        if np.any(np.all(v @ a.T - b <= tol, axis=1)):
            return True
    return False


def _chebyshev_centre(v: np.ndarray) -> np.ndarray:
    """Chebyshev centre of a convex cell, solved in the cell's own frame (origin at its first
    vertex, extent 1): polytope's absolute tolerances (1e-7) then meet a cell of size 1, so a
    cell of size 1e-8 or far from the origin gets its centre too."""
    import polytope as pc

    origin, extent = v[0], float(np.ptp(v, axis=0).max())
    return origin + extent * np.asarray(pc.Polytope(*_hrep((v - origin) / extent)).chebXc, dtype=float)


def _adjacency(names: list[str], polys: list[np.ndarray], areas: np.ndarray, tol: float,
               scale: float) -> tuple[list[list[int]], list[list[int]]]:
    """Facet and corner neighbours of every polygon; overlapping cells are refused."""
    n = len(polys)
    lo = np.array([v.min(axis=0) for v in polys])
    hi = np.array([v.max(axis=0) for v in polys])
    facet: list[list[int]] = [[] for _ in range(n)]
    corner: list[list[int]] = [[] for _ in range(n)]
    for i, j in itertools.combinations(range(n), 2):
        if np.any(lo[i] > hi[j] + tol) or np.any(lo[j] > hi[i] + tol):
            continue
        inter = _clip(polys[i], polys[j])
        if len(inter) >= 3 and _area(inter) > 1e-7 * min(areas[i], areas[j]):
            raise PartitionError(
                f"cells {names[i]} and {names[j]} overlap (area {_area(inter):.3g}); "
                "cells must have disjoint interiors",
                field="arena",
            )
        if _shared_length(polys[i], polys[j], tol * 10) > 1e-6 * scale:
            facet[i].append(j)
            facet[j].append(i)
        elif _touch(polys[i], polys[j], tol * 10):
            corner[i].append(j)
            corner[j].append(i)
    return facet, corner


def _polygons(arena: PolygonArena) -> Partition:
    from scipy.spatial import ConvexHull

    names = [n for n, _ in arena.polygons]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise PartitionError(f"cell names repeat: {', '.join(sorted(dup))}", field="arena")
    for o in arena.obstacles:
        if o not in names:
            raise SpecError(
                f"obstacle {o!r} is not one of the polygons ({', '.join(names)})",
                field="arena.obstacles",
            )
    polys = [_convex_ccw(n, pts) for n, pts in arena.polygons]
    allpts = np.concatenate(polys)
    scale = float(np.ptp(allpts, axis=0).max())
    tol = _length_tol(allpts)
    hull = allpts[ConvexHull(allpts).vertices]
    areas = np.array([_area(v) for v in polys])
    n = len(polys)
    facet, corner = _adjacency(names, polys, areas, tol, scale)
    gap = _area(hull) - float(areas.sum())
    if gap > 1e-7 * _area(hull):
        raise PartitionError(
            f"the cells do not tile a convex domain: they leave {gap:.3g} of the area of "
            "their convex hull uncovered (a gap, or a non-convex domain)",
            field="arena",
        )
    obst = set(arena.obstacles)
    free = [k for k in range(n) if names[k] not in obst]
    if len(free) < 2:
        raise SpecError("fewer than 2 free cells remain", field="arena.obstacles")
    remap = {k: s for s, k in enumerate(free)}
    centres = np.array([_chebyshev_centre(polys[k]) for k in free], dtype=float)
    return Partition(
        names=tuple(names[k] for k in free),
        vertices=tuple(polys[k] for k in free),
        centres=centres,
        facet=padded([[remap[x] for x in facet[k] if x in remap] for k in free]),
        corner=padded([[remap[x] for x in corner[k] if x in remap] for k in free]),
        obstacles=tuple(names[k] for k in range(n) if names[k] in obst),
        obstacle_vertices=tuple(polys[k] for k in range(n) if names[k] in obst),
        domain=hull,
    )
