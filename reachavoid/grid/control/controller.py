"""Continuous control of one discrete transition for a single-integrator robot.

This is the only module of reachavoid that imports :mod:`cvxpy`.

Model
-----
The robot is a single integrator ``x' = u`` in the plane with the input in a set
``U`` (a box ``|u|_inf <= umax`` or a disk ``|u|_2 <= umax``), driven by a
piecewise-constant input sampled with time step ``dt``. The samples obey
``x_{k+1} = x_k + dt * u_k`` *exactly*, and the continuous trajectory between two
samples is the straight segment joining them. Hence, for a convex cell, "every
sample of a run of consecutive samples is in the cell" implies "the continuous
trajectory over that run is in the cell".

Transition program
------------------
For a move from a convex cell ``P`` to an adjacent convex cell ``Q`` (they share
a facet ``F = [v1, v2]`` of positive length), with entry step ``j``, the program
over horizon ``H`` is::

    minimise    |x_H - g|^2 + w * dt * sum_k |u_k|^2
    subject to  x_0 = x0,  x_{k+1} = x_k + dt * u_k,  u_k in U
                x_1 .. x_j      in P
                x_{j+1} .. x_H  in Q
                x_j, x_{j+1}    in the corridor C
                x_H             in Q shrunk by ``margin``

where ``g`` is the goal (by default the Chebyshev centre of ``Q``) and the
*corridor* is ``C = {x : lo <= t.x <= hi}`` with ``t`` the unit direction of the
facet and ``[lo, hi] = [t.v1 + margin, t.v2 - margin]`` (the facet shrunk by
``margin`` at both ends). All constraints are linear or second-order cone, so
the program is convex.

Soundness of the gate. Let ``n`` be the unit normal of the facet line
``L = {n.x = c}`` pointing from ``P`` to ``Q``; the controller *checks* (when
the pair is first used) that every vertex of ``P`` satisfies ``n.x <= c`` and
every vertex of ``Q`` ``n.x >= c`` (``L`` separates the cells). As ``x_j in P`` and ``x_{j+1} in Q``,
the segment ``[x_j, x_{j+1}]`` meets ``L`` at a point ``y`` (if both ends are on
``L`` take any point of the segment). ``t.y`` is a convex combination of
``t.x_j`` and ``t.x_{j+1}``, both in ``[lo, hi]``, so ``t.y in [lo, hi]``: ``y``
lies in the facet shrunk by ``margin``, hence in the relative interior of ``F``
when ``margin > 0``. ``F`` is a subset of ``P`` and of ``Q``, so by convexity
``[x_j, y]`` is in ``P`` and ``[y, x_{j+1}]`` in ``Q``. Altogether the continuous
trajectory stays in ``P`` up to the crossing point ``y``, passes through the
shrunk facet, and stays in ``Q`` afterwards: if the cells have disjoint
interiors (a partition), it never enters the interior of a third cell.

The entry step ``j`` is the smallest feasible one: ``j`` starts at a lower
bound that no input sequence can beat (the distance from ``x0`` to the facet
line and to the corridor, divided by the reach ``dt * umax`` per step in that
direction) and increases until the solver returns a solution that passes the
checks below. (A barely infeasible ``j`` may end with the iteration limit
instead of a certificate; it is skipped like an infeasible one.) The program of a
transition is built once, with ``x0``, the goal and the entry step as
:class:`cvxpy.Parameter` s (DPP): the constraints that do not apply to a sample
for the current ``j`` are relaxed by a constant ``M`` larger than any violation
a point of ``P`` or ``Q`` can have; as every sample is constrained to ``P`` or
to ``Q`` anyway, a relaxed row is never active and the feasible set is exactly
that of the program written above for that ``j``. Re-solving costs a few milliseconds.

A *stay* (``destination == source``) keeps ``x_1 .. x_H`` in ``P`` and ends in
``P`` shrunk by ``margin``.

Numerical safety. The program tightens every state constraint by ``1e-6``
(distance units) and ``umax`` by a relative ``1e-6``; the returned inputs are
projected onto ``U``, the positions are recomputed from them by the dynamics in
floating point, and every guaranteed property is then checked on the returned
arrays without tolerance (except for ``x0`` itself, which is given). A failed
check raises :class:`~reachavoid.common.errors.ControlError`.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from reachavoid.common.errors import ControlError, PartitionError, SpecError

if TYPE_CHECKING:  # pragma: no cover
    import cvxpy as cp
    import polytope

__all__ = ["ControlSettings", "ControlResult", "TransitionController"]

INPUT_SETS = ("box", "disk")
_EPS = 1e-6  # tightening of the state constraints in the program (distance units)
_EPS_U = 1e-6  # relative tightening of umax in the program
_X0_TOL = 1e-9  # tolerance on x0 being in the source cell (relative to the cell scale)
_SOLVER = "CLARABEL"  # cvxpy.CLARABEL; cvxpy itself is imported where programs are built
# Feasible programs converge in ~10-20 iterations; a barely infeasible one (the
# facet just out of reach at this entry step) can stall, so cap the iterations.
_SOLVER_OPTS: dict[str, Any] = {"max_iter": 60}
_SOLVED = ("optimal", "optimal_inaccurate")
# Statuses meaning "no solution at this entry step": try the next one.
_NOT_SOLVED = ("infeasible", "infeasible_inaccurate", "user_limit")


class _CheckFailed(Exception):
    """The a-posteriori check of a solver's solution failed."""


@dataclass(frozen=True)
class ControlSettings:
    """Sampling, horizon, input set and margins of the transition programs.

    Parameters
    ----------
    dt
        Sampling time step (> 0); the input is constant over each step.
    horizon
        Number ``H`` of steps of every program (integer >= 1).
    umax
        Bound on the input (> 0): ``|u|_inf <= umax`` for ``"box"``,
        ``|u|_2 <= umax`` for ``"disk"``.
    input_set
        ``"box"`` or ``"disk"``.
    margin
        Absolute distance (cell units, >= 0): the final position is at least this
        far inside the destination cell, and the crossing point at least this far
        from the ends of the shared facet.
    input_weight
        Weight ``w >= 0`` of the input energy ``dt * sum |u_k|^2`` in the objective.

    Raises
    ------
    SpecError
        If a field is out of range (``field`` names it).
    """

    dt: float = 0.1
    horizon: int = 30
    umax: float = 1.0
    input_set: str = "box"
    margin: float = 0.05
    input_weight: float = 1e-2

    def __post_init__(self) -> None:
        def positive(name: str, value: Any, strict: bool = True) -> None:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            ok = ok and math.isfinite(value) and (value > 0 if strict else value >= 0)
            if not ok:
                rel = "> 0" if strict else ">= 0"
                raise SpecError(f"must be a finite number {rel}, got {value!r}", field=name)

        positive("dt", self.dt)
        positive("umax", self.umax)
        positive("margin", self.margin, strict=False)
        positive("input_weight", self.input_weight, strict=False)
        if (
            not isinstance(self.horizon, (int, np.integer))
            or isinstance(self.horizon, bool)
            or self.horizon < 1
        ):
            raise SpecError(f"must be an integer >= 1, got {self.horizon!r}", field="horizon")
        if self.input_set not in INPUT_SETS:
            raise SpecError(
                f"must be one of {', '.join(map(repr, INPUT_SETS))}, got {self.input_set!r}",
                field="input_set",
            )


@dataclass(frozen=True)
class ControlResult:
    """Inputs and sampled positions of one transition (arrays are read-only).

    Attributes
    ----------
    inputs
        ``(H, 2)`` inputs ``u_0 .. u_{H-1}``, each in ``U`` exactly.
    positions
        ``(H + 1, 2)`` samples, ``positions[0] == x0`` and
        ``positions[k + 1] == positions[k] + dt * inputs[k]`` (in floating point).
    entry_step
        Index ``j`` of the last sample in the source cell: ``positions[0..j]`` are
        in the source, ``positions[j+1..H]`` in the destination, and the segment
        ``positions[j] -> positions[j+1]`` crosses the shared facet shrunk by
        ``margin``. For a stay, ``H``.
    status
        Status of the cvxpy problem that produced the inputs (``"optimal"`` or
        ``"optimal_inaccurate"``; the latter only if the checks passed).
    solve_ms
        Wall-clock milliseconds spent in :meth:`TransitionController.solve`,
        every tried entry step and the checks included.
    """

    inputs: np.ndarray
    positions: np.ndarray
    entry_step: int
    status: str
    solve_ms: float


@dataclass(frozen=True)
class _Cell:
    name: str
    A: np.ndarray  # rows of unit norm
    b: np.ndarray
    vertices: np.ndarray  # counter-clockwise
    centre: np.ndarray  # Chebyshev centre
    radius: float  # Chebyshev radius
    scale: float  # 1 + max |vertex coordinate|


@dataclass(frozen=True)
class _Facet:
    v1: np.ndarray
    v2: np.ndarray
    t: np.ndarray  # unit direction v1 -> v2
    n: np.ndarray  # unit normal, from source to destination
    c: float  # facet line: n.x == c
    lo: float  # corridor: lo <= t.x <= hi (facet shrunk by margin)
    hi: float


@dataclass
class _Program:
    problem: cp.Problem
    x0: cp.Parameter
    goal: cp.Parameter
    inputs: cp.Variable
    relax_p: cp.Parameter | None = None
    relax_q: cp.Parameter | None = None
    relax_g: cp.Parameter | None = None
    big_m: float = 0.0


class TransitionController:
    """Convex programs steering a single integrator along discrete transitions.

    Caches one cvxpy Problem per transition up to translation (on a grid, one per
    move direction); the entry step is a parameter of it (see the module
    docstring for the formulation and why it is sound).

    Parameters
    ----------
    cells
        Cell name -> convex polygon, either ``(A, b)`` with ``A x <= b``
        (``A`` of shape ``(m, 2)``) or an object with attributes ``A`` and ``b``
        such as :class:`polytope.Polytope`. Every cell must be bounded with a
        non-empty interior. Cells are assumed to have disjoint interiors; the
        controller checks this for each pair it is asked to move between.
    settings
        Time step, horizon, input set and margins.
    lazy
        Build (and check) each cell when it is first used instead of all now:
        for cells already checked elsewhere (a :class:`reachavoid.grid.model.partition.Partition`),
        of which a simulation visits a few (5 linear programs a cell).

    Raises
    ------
    PartitionError
        If a cell is malformed, unbounded or has an empty interior (with ``lazy``:
        when that cell is first used).
    """

    def __init__(
        self,
        cells: Mapping[str, polytope.Polytope] | Mapping[str, tuple[np.ndarray, np.ndarray]],
        settings: ControlSettings = ControlSettings(),
        lazy: bool = False,
    ) -> None:
        if not isinstance(settings, ControlSettings):
            raise SpecError(
                f"must be a ControlSettings, got {type(settings).__name__}", field="settings"
            )
        self.settings = settings
        self._given = {str(name): cell for name, cell in cells.items()}
        if not self._given:
            raise PartitionError("no cells given", field="cells")
        self._cells: dict[str, _Cell] = {}
        if not lazy:  # every cell checked now; lazy: each when first used (5 LPs a cell)
            for name in self._given:
                self._cells[name] = _make_cell(name, self._given[name])
        self._facets: dict[tuple[str, str], _Facet] = {}
        self._programs: dict[bytes, _Program] = {}

    @property
    def cell_names(self) -> tuple[str, ...]:
        """Names of the cells, in the order given."""
        return tuple(self._given)

    def vertices(self, name: str) -> np.ndarray:
        """Counter-clockwise vertices ``(k, 2)`` of cell ``name``."""
        return self._cell(name, "name").vertices.copy()

    def chebyshev_centre(self, name: str) -> np.ndarray:
        """Chebyshev centre of cell ``name`` (the default goal of moves into it)."""
        return self._cell(name, "name").centre.copy()

    def facet(self, source: str, destination: str) -> np.ndarray:
        """Shared facet ``[[x1, y1], [x2, y2]]`` of two adjacent cells.

        Raises
        ------
        ControlError
            If the cells share no facet of positive length.
        PartitionError
            If a name is unknown or the cells overlap.
        """
        f = self._facet(source, destination)
        return np.array([f.v1, f.v2])

    def solve(
        self, source: str, destination: str, x0: np.ndarray, *, goal: np.ndarray | None = None
    ) -> ControlResult:
        """Inputs moving the robot from ``x0`` in ``source`` into ``destination``.

        Guarantees (checked on the returned arrays): the inputs are in ``U``; the
        positions follow the sampled dynamics from ``x0``; ``positions[1..j]`` are
        in ``source``, ``positions[j+1..H]`` in ``destination``, ``positions[j]``
        and ``positions[j+1]`` in the corridor of the shared facet (so the
        continuous trajectory crosses from ``source`` to ``destination`` through
        the facet shrunk by ``margin`` and visits no other cell); the final
        position is in ``destination`` at distance >= ``margin`` from its
        boundary. ``j`` is the smallest feasible entry step (see the module
        docstring for the one exception). For a stay
        (``destination == source``) all positions are in ``source`` and the last
        one at the margin.

        Parameters
        ----------
        source, destination
            Cell names; equal for a stay, else the cells must share a facet of
            positive length.
        x0
            Current position, in ``source`` (up to ``1e-9`` relative).
        goal
            Point the final position is pulled to; default the Chebyshev centre
            of ``destination``.

        Raises
        ------
        ControlError
            If the transition is impossible (cells not adjacent, facet shorter
            than ``2 * margin``, destination thinner than the margin, ``x0``
            outside ``source``), infeasible within the horizon (horizon or umax
            too small), or the solver fails. The message names the transition and
            the status.
        PartitionError
            If a name is unknown or the two cells overlap.
        """
        start = time.perf_counter()
        src = self._cell(source, "source")
        dst = self._cell(destination, "destination")
        move = f"{source} -> {destination}"
        x0 = self._start(src, dst, x0, move)
        prog, origin = self._program(source, destination)
        prog.x0.value = x0 - origin
        prog.goal.value = (dst.centre if goal is None else np.asarray(goal, dtype=float).reshape(2)) - origin
        if source == destination:
            return self._stay(prog, src, x0, move, start)
        return self._cross(prog, src, dst, x0, move, start)

    def _start(self, src: Any, dst: Any, x0: Any, move: str) -> np.ndarray:
        """``x0`` as a 2-vector in ``src``, and a destination with a point at the margin (else ControlError)."""
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        if x0.shape != (2,) or not np.all(np.isfinite(x0)):
            raise ControlError(f"transition {move}: x0 must be a finite 2-vector, got {x0!r}")
        if np.max(src.A @ x0 - src.b) > _X0_TOL * src.scale:
            raise ControlError(f"transition {move}: x0={x0.tolist()} is not in cell {src.name}")
        if dst.radius <= self.settings.margin + 2 * _EPS:
            raise ControlError(
                f"transition {move}: cell {dst.name} (inradius {dst.radius:.3g}) "
                f"has no point at margin {self.settings.margin} from its boundary"
            )
        return x0

    def _stay(self, prog: Any, src: Any, x0: np.ndarray, move: str, start: float) -> ControlResult:
        """A stay: every position in the cell, the last one at the margin."""
        s = self.settings
        status = self._run(prog, move)
        if status in _SOLVED:
            try:
                return self._result(prog, src, src, None, s.horizon, x0, status, move, start)
            except _CheckFailed as exc:
                raise ControlError(f"transition {move}: status {status} but {exc}") from None
        raise ControlError(
            f"transition {move}: status {status}: horizon H={s.horizon} with umax={s.umax}, "
            f"dt={s.dt} is too small to reach the margin {s.margin} of {src.name} "
            f"from x0={x0.tolist()}"
        )

    def _cross(self, prog: Any, src: Any, dst: Any, x0: np.ndarray, move: str, start: float) -> ControlResult:
        """A crossing: the smallest feasible entry step j, tried from the facet's lower bound up."""
        s = self.settings
        H = s.horizon
        f = self._facet(src.name, dst.name)
        tried: list[str] = []
        M = prog.big_m
        assert prog.relax_p is not None and prog.relax_q is not None
        assert prog.relax_g is not None
        for j in range(self._entry_lower_bound(f, x0), H):
            # Sample k (1..H) is row k-1 of relax_p/relax_q; sample k (0..H) row k of relax_g.
            rp = np.full(prog.relax_p.shape, M)
            rp[:j] = 0.0
            rq = np.full(prog.relax_q.shape, M)
            rq[j:] = 0.0
            rg = np.full(prog.relax_g.shape, M)
            rg[j : j + 2] = 0.0
            prog.relax_p.value, prog.relax_q.value, prog.relax_g.value = rp, rq, rg
            status = self._run(prog, move, j)
            if status in _SOLVED:
                try:
                    return self._result(prog, src, dst, f, j, x0, status, move, start)
                except _CheckFailed as exc:
                    status = f"{status} but {exc}"
            tried.append(f"j={j}: {status}")
        raise ControlError(
            f"transition {move}: infeasible: horizon H={H} with umax={s.umax}, dt={s.dt} "
            f"is too small for this transition from x0={x0.tolist()} (entry steps tried: "
            f"{'; '.join(tried) if tried else 'none, the facet is out of reach'})"
        )

    # ------------------------------------------------------------------ internals

    def _cell(self, name: str, field: str) -> _Cell:
        if name not in self._cells:
            if name not in self._given:
                known = ", ".join(list(self._given)[:20])
                raise PartitionError(f"unknown cell {name!r} (known: {known})", field=field)
            self._cells[name] = _make_cell(name, self._given[name])
        return self._cells[name]

    def _facet(self, source: str, destination: str) -> _Facet:
        key = (source, destination)
        if key in self._facets:
            return self._facets[key]
        P = self._cell(source, "source")
        Q = self._cell(destination, "destination")
        move = f"{source} -> {destination}"
        if source == destination:
            raise ControlError(f"transition {move}: a stay has no facet")
        scale = max(P.scale, Q.scale)
        tol = 1e-9 * scale
        pts = _vertices(np.vstack([P.A, Q.A]), np.concatenate([P.b, Q.b]), tol)
        if len(pts) < 2:
            what = "touch at a corner only" if len(pts) == 1 else "do not touch"
            raise ControlError(
                f"transition {move}: cells {what}; they must share a facet of positive length"
            )
        # Endpoints: the two points farthest apart.
        d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
        i1, i2 = np.unravel_index(int(np.argmax(d)), d.shape)
        v1, v2 = pts[i1], pts[i2]
        length = float(d[i1, i2])
        t = (v2 - v1) / length
        n = np.array([t[1], -t[0]])
        if n @ P.centre > n @ v1:
            n = -n
        c = float(n @ v1)
        if (
            np.max(np.abs(pts @ n - c)) > tol * 10
            or np.max(P.vertices @ n) > c + 10 * tol
            or (np.min(Q.vertices @ n) < c - 10 * tol)
        ):
            raise PartitionError(
                f"cells {source} and {destination} overlap (their intersection is not a segment)",
                field="cells",
            )
        m = self.settings.margin
        if length <= 2 * m + 4 * _EPS:
            raise ControlError(
                f"transition {move}: the shared facet (length {length:.3g}) is too short "
                f"for margin {m}"
            )
        f = _Facet(v1=v1, v2=v2, t=t, n=n, c=c, lo=float(t @ v1) + m, hi=float(t @ v2) - m)
        self._facets[key] = f
        return f

    def _entry_lower_bound(self, f: _Facet, x0: np.ndarray) -> int:
        """Smallest j not ruled out by the reach ``dt * umax`` per step.

        ``x_{j+1}`` must satisfy ``n.x >= c`` and ``x_j`` must be in the corridor;
        in ``k`` steps ``w.x`` changes by at most ``k * dt * umax * |w|_*``
        (``|.|_1`` for the box, ``|.|_2`` for the disk).
        """
        s = self.settings

        def steps(dist: float, w: np.ndarray) -> int:
            dual = float(np.abs(w).sum()) if s.input_set == "box" else float(np.linalg.norm(w))
            reach = s.dt * s.umax * (1 - _EPS_U) * dual
            return max(0, math.ceil(dist / reach - 1e-9)) if dist > 0 else 0

        # The program asks for n.x_{j+1} >= c + eps and lo + eps <= t.x_j <= hi - eps.
        cross = steps(f.c + _EPS - float(f.n @ x0), f.n) - 1
        tx = float(f.t @ x0)
        lateral = steps(max(f.lo + _EPS - tx, tx - f.hi + _EPS, 0.0), f.t)
        return max(0, cross, lateral)

    def _program(self, source: str, destination: str) -> tuple[_Program, np.ndarray]:
        """The program of a transition and its origin: it is built in coordinates centred on the
        source's Chebyshev centre, so transitions that are translates of each other (on a grid,
        every move of one direction) share one program; its parameters are given relative to
        the origin, and the result is rebuilt and checked in the cells' own coordinates."""
        P = self._cell(source, "source")
        o = P.centre
        Q = None if source == destination else self._cell(destination, "destination")
        f = None if Q is None else _shifted_facet(self._facet(source, destination), o)
        cells = (_shifted_cell(P, o), None if Q is None else _shifted_cell(Q, o))
        key = _shape_key(cells, f)
        if key not in self._programs:
            self._programs[key] = self._build(cells[0], cells[1], f)
        return self._programs[key], o

    def _build(self, P: _Cell, Q: _Cell | None, f: _Facet | None) -> _Program:
        import cvxpy as cp  # heavy (about 1.3 s): only where a program is built

        s = self.settings
        H = s.horizon
        X = cp.Variable((H + 1, 2), name="x")
        U = cp.Variable((H, 2), name="u")
        x0 = cp.Parameter(2, name="x0")
        goal = cp.Parameter(2, name="goal")
        ub = s.umax * (1 - _EPS_U)
        cons = [X[0] == x0, X[1:] == X[:-1] + s.dt * U]
        if s.input_set == "box":
            cons += [U <= ub, U >= -ub]
        else:
            cons.append(cp.norm(U, 2, axis=1) <= ub)
        obj = cp.sum_squares(X[H] - goal) + s.input_weight * s.dt * cp.sum_squares(U)
        if Q is None or f is None:
            cons += [
                X[1:] @ P.A.T <= np.tile(P.b - _EPS, (H, 1)),
                X[H] @ P.A.T <= P.b - s.margin - _EPS,
            ]
            prob = cp.Problem(cp.Minimize(obj), cons)
            assert prob.is_dpp()
            return _Program(prob, x0, goal, U)
        # Relaxation M: larger than any violation, by a point of P or Q, of a
        # constraint of P, of Q or of the corridor, so a relaxed row is never active.
        V = np.vstack([P.vertices, Q.vertices])
        viol = [V @ P.A.T - P.b, V @ Q.A.T - Q.b, f.lo - V @ f.t, V @ f.t - f.hi]
        M = 1.0 + max(float(np.max(v)) for v in viol)
        rp = cp.Parameter((H, len(P.b)), nonneg=True, name="relax_p")
        rq = cp.Parameter((H, len(Q.b)), nonneg=True, name="relax_q")
        rg = cp.Parameter((H + 1, 2), nonneg=True, name="relax_gate")
        tx = X @ f.t
        cons += [
            X[1:] @ P.A.T <= np.tile(P.b - _EPS, (H, 1)) + rp,
            X[1:] @ Q.A.T <= np.tile(Q.b - _EPS, (H, 1)) + rq,
            tx <= f.hi - _EPS + rg[:, 0],
            -tx <= -(f.lo + _EPS) + rg[:, 1],
            X[H] @ Q.A.T <= Q.b - s.margin - _EPS,
        ]
        prob = cp.Problem(cp.Minimize(obj), cons)
        assert prob.is_dpp()
        return _Program(prob, x0, goal, U, rp, rq, rg, M)

    def _run(self, prog: _Program, move: str, j: int | None = None) -> str:
        import cvxpy as cp

        at = "" if j is None else f" (entry step {j})"
        try:
            with warnings.catch_warnings():
                # The status says it; the result is checked independently anyway.
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                prog.problem.solve(solver=_SOLVER, **_SOLVER_OPTS)
        except cp.error.SolverError as exc:
            raise ControlError(f"transition {move}{at}: status solver_error: {exc}") from exc
        status = str(prog.problem.status)
        if status not in _SOLVED + _NOT_SOLVED:
            raise ControlError(f"transition {move}{at}: status {status}")
        return status

    def _result(
        self,
        prog: _Program,
        P: _Cell,
        Q: _Cell,
        f: _Facet | None,
        j: int,
        x0: np.ndarray,
        status: str,
        move: str,
        start: float,
    ) -> ControlResult:
        s = self.settings
        H = s.horizon
        raw = prog.inputs.value
        if raw is None:
            raise ControlError(f"transition {move}: status {status} but no solution returned")
        u = _project_inputs(np.asarray(raw, dtype=float), s.umax, s.input_set)
        x = np.empty((H + 1, 2))
        x[0] = x0
        for k in range(H):
            x[k + 1] = x[k] + s.dt * u[k]
        problems = []
        if np.max(P.A @ x0 - P.b) > _X0_TOL * P.scale:  # pragma: no cover - checked earlier
            problems.append("x0 not in source")
        if j >= 1 and np.max(x[1 : j + 1] @ P.A.T - P.b) > 0:
            problems.append(f"positions[1..{j}] not in {P.name}")
        if j < H and np.max(x[j + 1 :] @ Q.A.T - Q.b) > 0:
            problems.append(f"positions[{j + 1}..{H}] not in {Q.name}")
        if np.max(x[H] @ Q.A.T - (Q.b - s.margin)) > 0:
            problems.append(f"final position not at margin {s.margin} inside {Q.name}")
        if f is not None:
            tg = x[j : j + 2] @ f.t
            if np.min(tg) < f.lo or np.max(tg) > f.hi:
                problems.append("crossing outside the shrunk facet")
        if problems:
            raise _CheckFailed("the solution fails its checks: " + "; ".join(problems))
        u.setflags(write=False)
        x.setflags(write=False)
        ms = (time.perf_counter() - start) * 1e3
        return ControlResult(inputs=u, positions=x, entry_step=j, status=status, solve_ms=ms)


# ---------------------------------------------------------------------- geometry


def _project_inputs(u: np.ndarray, umax: float, input_set: str) -> np.ndarray:
    """Project each row of ``u`` onto U (the solver may violate it by round-off)."""
    if input_set == "box":
        return np.clip(u, -umax, umax)
    norms = np.linalg.norm(u, axis=1)
    over = norms > umax
    u = u.copy()
    # Scale slightly below umax so that the floating-point norm is <= umax.
    u[over] *= (umax * (1 - 1e-12) / norms[over])[:, None]
    return u


def _vertices(A: np.ndarray, b: np.ndarray, tol: float) -> np.ndarray:
    """Vertices of ``{x : A x <= b}`` (rows of unit norm), counter-clockwise.

    Pairwise intersections of the boundary lines that satisfy every constraint
    up to ``tol``, merged within ``tol``. A segment yields its two ends, a point
    one vertex, an empty set none.
    """
    pts: list[np.ndarray] = []
    m = len(b)
    for i in range(m):
        for k in range(i + 1, m):
            G = np.array([A[i], A[k]])
            det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
            if abs(det) < 1e-12:
                continue
            p = np.linalg.solve(G, np.array([b[i], b[k]]))
            if np.all(A @ p - b <= tol):
                if not any(np.linalg.norm(p - q) <= 10 * tol for q in pts):
                    pts.append(p)
    if not pts:
        return np.zeros((0, 2))
    V = np.array(pts)
    mid = V.mean(axis=0)
    order = np.argsort(np.arctan2(V[:, 1] - mid[1], V[:, 0] - mid[0]))
    return V[order]


def _shifted_cell(P: _Cell, o: np.ndarray) -> _Cell:
    """Cell ``P`` translated by ``-o``."""
    return replace(P, b=P.b - P.A @ o, vertices=P.vertices - o, centre=P.centre - o)


def _shifted_facet(f: _Facet, o: np.ndarray) -> _Facet:
    """Facet ``f`` translated by ``-o``."""
    return _Facet(v1=f.v1 - o, v2=f.v2 - o, t=f.t, n=f.n, c=f.c - float(f.n @ o),
                  lo=f.lo - float(f.t @ o), hi=f.hi - float(f.t @ o))


def _shape_key(cells: tuple[_Cell, _Cell | None], f: _Facet | None) -> bytes:
    """Everything a program is built from, rounded to 1e-9 (equal keys: the same program)."""
    parts = [np.array([len(cells)], float)]
    for c in cells:
        if c is not None:
            parts += [np.array(c.A.shape, float), c.A.ravel(), c.b, c.vertices.ravel()]
    if f is not None:
        parts += [f.v1, f.v2, f.t, f.n, np.array([f.c, f.lo, f.hi])]
    return np.round(np.concatenate(parts), 9).tobytes()


def _make_cell(name: str, cell: Any) -> _Cell:
    from scipy.optimize import linprog

    if hasattr(cell, "A") and hasattr(cell, "b"):
        A, b = cell.A, cell.b
    else:
        try:
            A, b = cell
        except (TypeError, ValueError):
            raise PartitionError(
                f"cell {name!r} must be (A, b) or have attributes A and b, "
                f"got {type(cell).__name__}",
                field=name,
            ) from None
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    if A.ndim != 2 or A.shape[1] != 2 or A.shape[0] != b.shape[0] or A.shape[0] < 3:
        raise PartitionError(
            f"cell {name!r}: A must be (m, 2) with m >= 3 and b (m,), got A {A.shape}, b {b.shape}",
            field=name,
        )
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
        raise PartitionError(f"cell {name!r}: A and b must be finite", field=name)
    norms = np.linalg.norm(A, axis=1)
    if np.any(norms <= 1e-12):
        raise PartitionError(f"cell {name!r}: A has a zero row", field=name)
    A = A / norms[:, None]
    b = b / norms
    # Chebyshev ball: max r s.t. a_i.c + r <= b_i (rows of unit norm), r <= 1e12.
    res = linprog(
        c=[0.0, 0.0, -1.0],
        A_ub=np.hstack([A, np.ones((len(b), 1))]),
        b_ub=b,
        bounds=[(None, None), (None, None), (0.0, 1e12)],
        method="highs",
    )
    if res.status != 0:
        raise PartitionError(f"cell {name!r} is empty (linprog: {res.message})", field=name)
    centre, radius = res.x[:2], float(res.x[2])
    # Bounded iff the normals positively span the plane: no direction d != 0
    # with A d <= 0. Test the four axis directions' extents with LPs.
    for d in ([1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]):
        r = linprog(c=-np.array(d), A_ub=A, b_ub=b, bounds=[(None, None)] * 2, method="highs")
        if r.status != 0:
            raise PartitionError(f"cell {name!r} is unbounded", field=name)
    scale = 1.0 + float(np.max(np.abs(centre))) + radius
    V = _vertices(A, b, 1e-9 * scale)
    scale = 1.0 + float(np.max(np.abs(V)))
    if radius <= 1e-9 * scale or len(V) < 3:
        raise PartitionError(f"cell {name!r} has an empty interior", field=name)
    return _Cell(name, A, b, V, centre, radius, scale)
