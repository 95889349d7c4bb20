"""The finite game that soundly abstracts the continuous one (docs/SEMANTICS.md).

Cells: squares of side h = L / resolution (L the longer side of the domain's
bounding box), cell (i, j) = [x0 + j h, x0 + (j+1) h] x [y0 + i h, y0 + (i+1) h],
index ``i * nx + j``. Each cell is represented by the box B_c = bbox(square n
domain), a superset of the points of the domain in the square.

* An **attacker cell** is a cell whose (square n domain) is not inside the open
  obstacle interior (it may contain a free point). Every free point lies in the box
  of some attacker cell.
* A **defender cell** is a cell whose box lies in the domain and misses the
  obstacles' interior, so the defender can be anywhere in it.

The players' one-period moves (tau the period):

* ``PostA(A)`` = attacker cells C with dmin(square_A, square_C) <= v_a tau: a
  translation-invariant stencil on full squares (boxes are subsets of squares, so it
  is a superset of the exact relation; obstacles are ignored, which is also outer).
* ``PostD(D)`` = defender cells C with :func:`geometry.defender_move_ok`.

Under ``speed_bound="box"`` (|u|_inf <= v) the distances of the attacker's
stencil, of touch and of the defender's move test are L-inf distances
(:mod:`reachavoid.continuous.model.boxbound`); capture stays Euclidean.

Terminal and losing sets: ``capture[A, D]`` (every pair of points within r),
``touch[A]`` (the attacker may reach the target within one period) and the guard
certificate of :mod:`reachavoid.continuous.solve.certificates`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.certificates import Guard, guard_data

__all__ = ["Grid", "Abstraction", "build_grid", "build_abstraction", "choose_tau"]


@dataclass(frozen=True)
class Grid:
    """The cells: ``boxes`` (ny * nx, 4) and the two players' cell masks."""

    x0: float
    y0: float
    h: float
    nx: int
    ny: int
    boxes: np.ndarray
    attacker: np.ndarray
    defender: np.ndarray
    scale: float
    xs: np.ndarray
    ys: np.ndarray

    @property
    def size(self) -> int:
        """The number of cells (including cells neither player uses)."""
        return self.nx * self.ny

    def cells_containing(self, x: np.ndarray, y: np.ndarray) -> list[np.ndarray]:
        """Four candidate cell indices per point (-1: none); a point lies in 1 to 4 boxes.

        The candidates are the columns j with xs[j] <= x < xs[j + 1] and j - 1 (a
        point on the line xs[j] is also in column j - 1), and the same for rows;
        each is kept only if its box contains the point.
        """
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        fj = np.searchsorted(self.xs, x, side="right").astype(np.int64) - 1  # xs[fj] <= x < xs[fj + 1]
        fi = np.searchsorted(self.ys, y, side="right").astype(np.int64) - 1
        out = []
        for di in (0, -1):
            for dj in (0, -1):
                i, j = fi + di, fj + dj
                ok = (i >= 0) & (i < self.ny) & (j >= 0) & (j < self.nx)
                c = np.where(ok, i * self.nx + j, 0)
                b = self.boxes[c]
                inside = ok & (b[..., 0] <= x) & (x <= b[..., 2]) & (b[..., 1] <= y) & (y <= b[..., 3])
                out.append(np.where(inside, c, -1))
        return out


def build_grid(sc: ContinuousScenario) -> Grid:
    """The cells of a scenario and which player may use each."""
    import shapely

    dom, _ = geo.free_space(sc)
    obs = geo.obstacle_union(sc)
    bx0, by0, bx1, by1 = dom.bounds
    h = max(bx1 - bx0, by1 - by0) / sc.resolution
    nx = max(1, math.ceil((bx1 - bx0) / h - 1e-9))
    ny = max(1, math.ceil((by1 - by0) / h - 1e-9))
    xs = bx0 + h * np.arange(nx + 1)
    ys = by0 + h * np.arange(ny + 1)
    xs[-1], ys[-1] = max(xs[-1], bx1), max(ys[-1], by1)
    jj, ii = np.meshgrid(np.arange(nx), np.arange(ny))
    squares = shapely.box(xs[jj], ys[ii], xs[jj + 1], ys[ii + 1]).ravel()
    clipped = shapely.intersection(squares, dom)
    area = shapely.area(clipped)
    boxes = np.where((area > 0)[:, None], shapely.bounds(clipped), np.nan)
    boxes = np.where(np.isnan(boxes), 0.0, boxes)
    used = area > 0
    attacker = used.copy()
    defender = used & shapely.covers(dom, shapely.box(*boxes.T))
    if obs is not None:
        shapely.prepare(obs)
        attacker &= ~shapely.contains_properly(obs, clipped)
        defender &= ~shapely.relate_pattern(shapely.box(*boxes.T), obs, "T********")
    scale = float(max(bx1 - bx0, by1 - by0))
    return Grid(float(bx0), float(by0), float(h), nx, ny, boxes, attacker, defender, scale, xs, ys)


def choose_tau(sc: ContinuousScenario, h: float) -> float:
    """The period: ``sc.tau`` if given, else ``cells_per_period * h / max(v_a, v_d)``."""
    if sc.tau is not None:
        return float(sc.tau)
    return sc.cells_per_period * h / max(sc.attacker_speed, sc.defender_speed)


@dataclass(frozen=True)
class Abstraction:
    """The finite game: cells, moves, and the terminal and losing sets.

    ``stencil``: the attacker's offsets (di, dj). ``moves``: the defender's offsets,
    with ``move_mask[k]`` (cells,) the defender cells from which offset k is a legal
    move. ``touch`` (cells,): the attacker may reach the target within one period;
    ``guard`` the certificate's data.
    """

    scenario: ContinuousScenario
    grid: Grid
    tau: float
    stencil: np.ndarray
    moves: np.ndarray
    move_mask: np.ndarray
    touch: np.ndarray
    guard: Guard

    def capture_rows(self, rows: np.ndarray) -> np.ndarray:
        """capture[a, d] for attacker cells ``rows``: every point pair within r."""
        g = self.grid
        out = geo.dmax_box_box_sq(g.boxes[rows, None, :], g.boxes[None, :, :]) \
            <= (self.scenario.capture_radius - geo.slack(self.scenario)) ** 2
        return out & g.attacker[rows, None] & g.defender[None, :]

    def terminal_rows(self, rows: np.ndarray) -> np.ndarray:
        """Won states for attacker cells ``rows``: certain capture or the guard certificate."""
        return self.capture_rows(rows) | self.cert_rows(rows)

    def cert_rows(self, rows: np.ndarray) -> np.ndarray:
        """The guard certificate for attacker cells ``rows`` (all defender cells)."""
        g = self.grid
        cert = self.guard.holds(rows[:, None], np.arange(g.size)[None, :])
        return cert & g.attacker[rows, None] & g.defender[None, :]

    def capture_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """All (attacker cell, defender cell) with certain capture, by grid offsets.

        Boxes lie in their squares, so a pair can only qualify when the squares'
        offset is within r / h + 1 in each axis; only those offsets are tested.
        """
        g = self.grid
        r = self.scenario.capture_radius
        delta = geo.slack(self.scenario)
        k = int(r / g.h) + 1
        ii, jj = np.divmod(np.arange(g.size), g.nx)
        out_a, out_d = [], []
        for di in range(-k, k + 1):
            for dj in range(-k, k + 1):
                ti, tj = ii + di, jj + dj
                ok = g.attacker & (ti >= 0) & (ti < g.ny) & (tj >= 0) & (tj < g.nx)
                a = np.nonzero(ok)[0]
                d = ti[a] * g.nx + tj[a]
                keep = g.defender[d] & (geo.dmax_box_box_sq(g.boxes[a], g.boxes[d])
                                        <= (r - delta) ** 2)
                out_a.append(a[keep])
                out_d.append(d[keep])
        return np.concatenate(out_a), np.concatenate(out_d)

    def parameters(self) -> dict[str, Any]:
        """The abstraction's parameters, JSON-ready."""
        g = self.grid
        sc = self.scenario
        return {
            "cell_side_h": g.h, "nx": g.nx, "ny": g.ny, "tau": self.tau,
            "attacker_cells": int(g.attacker.sum()), "defender_cells": int(g.defender.sum()),
            "states": int(g.attacker.sum()) * int(g.defender.sum()),
            "attacker_stencil": len(self.stencil), "defender_moves": len(self.moves),
            "attacker_step_cells": sc.attacker_speed * self.tau / g.h,
            "defender_step_cells": sc.defender_speed * self.tau / g.h,
            "guard_centre": list(self.guard.centre), "guard_rho": self.guard.rho,
            "speed_bound": sc.speed_bound, "slack": geo.slack(sc), "time_slack": geo.time_slack(sc),
        }


def attacker_stencil(h: float, reach: float, margin: float) -> np.ndarray:
    """Offsets (di, dj) of squares within distance ``reach`` (+ ``margin``) of square (0, 0) (outer)."""
    r = int(math.floor(reach / h + 1e-6)) + 1
    d = np.arange(-r, r + 1)
    di, dj = np.meshgrid(d, d, indexing="ij")
    gap = h * np.hypot(np.maximum(np.abs(di) - 1, 0), np.maximum(np.abs(dj) - 1, 0))
    keep = gap <= reach + margin
    return np.stack([di[keep], dj[keep]], 1)


def defender_moves(grid: Grid, reach: float, obs: Any, norm: str = "disk",
                   slack: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The defender's offsets and, per offset, the cells from which it is legal (``norm``: the speed bound).

    A move is legal when its worst vertex is within ``reach - slack`` (default
    ``EPS * grid.scale``; the abstraction passes the scenario's delta).
    """
    slack = geo.EPS * grid.scale if slack is None else slack
    from reachavoid.continuous.model.boxbound import dmax_to_box_inf

    worst = dmax_to_box_inf if norm == "box" else geo.dmax_to_box
    r = int(math.floor(reach / grid.h)) + 1
    ii, jj = np.divmod(np.arange(grid.size), grid.nx)
    offsets, masks = [], []
    for di in range(-r, r + 1):
        for dj in range(-r, r + 1):
            ti, tj = ii + di, jj + dj
            ok = grid.defender & (ti >= 0) & (ti < grid.ny) & (tj >= 0) & (tj < grid.nx)
            tgt = np.where(ok, ti * grid.nx + tj, 0)
            ok &= grid.defender[tgt]
            src = np.nonzero(ok)[0]
            dist = worst(grid.boxes[src], grid.boxes[tgt[src]])
            src = src[dist <= reach - slack]
            if obs is not None and src.size:
                src = src[_hulls_clear_near(grid.boxes[src], grid.boxes[tgt[src]], obs)]
            if src.size:
                m = np.zeros(grid.size, bool)
                m[src] = True
                offsets.append((di, dj))
                masks.append(m)
    return np.array(offsets, np.int64).reshape(-1, 2), np.array(masks).reshape(-1, grid.size)


def _hulls_clear_near(b: np.ndarray, c: np.ndarray, obs: Any) -> np.ndarray:
    """conv(b u c) misses the obstacles' interior; exact test only where the union's bbox meets theirs."""
    import shapely

    lo = np.minimum(b[:, :2], c[:, :2])
    hi = np.maximum(b[:, 2:], c[:, 2:])
    near = np.zeros(len(b), bool)
    for ox0, oy0, ox1, oy1 in shapely.bounds(shapely.get_parts(obs)):
        near |= (lo[:, 0] < ox1) & (hi[:, 0] > ox0) & (lo[:, 1] < oy1) & (hi[:, 1] > oy0)
    out = np.ones(len(b), bool)
    if near.any():
        pts = np.concatenate([geo.box_corners(b[near]), geo.box_corners(c[near])], 1)
        out[near] = geo.hulls_clear(pts, obs)
    return out


def touch_vector(grid: Grid, sc: ContinuousScenario, tau: float) -> np.ndarray:
    """touch[a]: from some point of box a the attacker can reach the target within tau."""
    from reachavoid.continuous.model.boxbound import box_target_distance_inf
    from reachavoid.continuous.solve.certificates import box_target_distance

    dist = box_target_distance_inf if sc.speed_bound == "box" else box_target_distance
    d = dist(grid.boxes, geo.target_shape(sc))
    return d <= sc.attacker_speed * tau + geo.slack(sc)


def build_abstraction(sc: ContinuousScenario) -> Abstraction:
    """The finite game of a continuous scenario."""
    grid = build_grid(sc)
    tau = choose_tau(sc, grid.h)
    obs = geo.obstacle_union(sc)
    if sc.speed_bound == "box":
        from reachavoid.continuous.model.boxbound import attacker_stencil_inf

        stencil = attacker_stencil_inf(grid.h, sc.attacker_speed * tau, geo.slack(sc))
    else:
        stencil = attacker_stencil(grid.h, sc.attacker_speed * tau, geo.slack(sc))
    moves, masks = defender_moves(grid, sc.defender_speed * tau, obs, sc.speed_bound, geo.slack(sc))
    return Abstraction(
        scenario=sc, grid=grid, tau=tau, stencil=stencil, moves=moves, move_mask=masks,
        touch=touch_vector(grid, sc, tau),
        guard=guard_data(sc, grid.boxes, grid.defender, grid.scale, obs),
    )
