"""Tests of reachavoid.grid.control.controller: one convex program per discrete transition.

Partitions: a 3x3 grid of unit squares, an irregular convex hexagon split into
six triangles through an interior point, and an irregular convex pentagon split
into five quadrilaterals through an interior point and its edge midpoints. The
adjacency and the shared facets are known by construction (not taken from the
controller). Start points: every vertex of the source cell pulled toward its
Chebyshev centre by a factor 0.98 (``c + 0.98 (v - c)``; the corners themselves
are on the boundary of three or more cells), and the Chebyshev centre itself.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np
import pytest
from scipy.optimize import linprog

from reachavoid.common.errors import ControlError, PartitionError, SpecError
from reachavoid.grid.control.controller import ControlResult, ControlSettings, TransitionController

pytestmark = pytest.mark.filterwarnings("error")

TOL = 1e-9
PULL = 0.98


# ------------------------------------------------------------------ partitions


class Partition(NamedTuple):
    cells: dict[str, tuple[np.ndarray, np.ndarray]]
    vertices: dict[str, np.ndarray]
    facets: dict[frozenset[str], tuple[np.ndarray, np.ndarray]]  # unordered pair -> ends


def halfspaces(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) with A x <= b of the convex polygon with counter-clockwise vertices."""
    V = np.asarray(vertices, dtype=float)
    E = np.roll(V, -1, axis=0) - V
    A = np.column_stack([E[:, 1], -E[:, 0]])  # outward normals of a CCW polygon
    b = np.einsum("ij,ij->i", A, V)
    F = np.roll(E, -1, axis=0)
    assert np.all(E[:, 0] * F[:, 1] - E[:, 1] * F[:, 0] > 0), "not strictly convex / not CCW"
    return A, b


def grid() -> Partition:
    vertices = {}
    for i, j in itertools.product(range(3), range(3)):
        x0, x1, y0, y1 = j - 0.5, j + 0.5, -i - 0.5, -i + 0.5
        vertices[f"P{i}{j}"] = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    facets = {}
    for i, j in itertools.product(range(3), range(3)):
        if j + 1 < 3:  # vertical facet x = j + 0.5
            ends = (np.array([j + 0.5, -i - 0.5]), np.array([j + 0.5, -i + 0.5]))
            facets[frozenset({f"P{i}{j}", f"P{i}{j + 1}"})] = ends
        if i + 1 < 3:  # horizontal facet y = -i - 0.5
            ends = (np.array([j - 0.5, -i - 0.5]), np.array([j + 0.5, -i - 0.5]))
            facets[frozenset({f"P{i}{j}", f"P{i + 1}{j}"})] = ends
    cells = {name: halfspaces(V) for name, V in vertices.items()}
    return Partition(cells, vertices, facets)


HEXAGON = np.array([[2.0, 0.0], [1.0, 1.7], [-1.0, 1.8], [-2.0, 0.2], [-1.2, -1.6], [1.0, -1.7]])
HEX_INNER = np.array([0.2, 0.1])
PENTAGON = np.array([[1.8, -0.4], [1.0, 1.5], [-1.1, 1.3], [-1.7, -0.6], [0.1, -1.8]])
PENT_INNER = np.array([-0.15, 0.1])


def fan() -> Partition:
    """Six triangles T0..T5: (inner, h_k, h_{k+1}); T_k and T_{k+1} share inner-h_{k+1}."""
    n = len(HEXAGON)
    vertices = {f"T{k}": np.array([HEX_INNER, HEXAGON[k], HEXAGON[(k + 1) % n]]) for k in range(n)}
    facets = {
        frozenset({f"T{k}", f"T{(k + 1) % n}"}): (HEX_INNER, HEXAGON[(k + 1) % n]) for k in range(n)
    }
    return Partition({k: halfspaces(V) for k, V in vertices.items()}, vertices, facets)


def quads() -> Partition:
    """Five quadrilaterals R0..R4: (inner, m_{k-1}, p_k, m_k), m_k = mid(p_k, p_{k+1})."""
    n = len(PENTAGON)
    mids = [(PENTAGON[k] + PENTAGON[(k + 1) % n]) / 2 for k in range(n)]
    vertices = {
        f"R{k}": np.array([PENT_INNER, mids[k - 1], PENTAGON[k], mids[k]]) for k in range(n)
    }
    facets = {frozenset({f"R{k}", f"R{(k + 1) % n}"}): (PENT_INNER, mids[k]) for k in range(n)}
    return Partition({k: halfspaces(V) for k, V in vertices.items()}, vertices, facets)


PARTITIONS = {"grid": grid(), "fan": fan(), "quads": quads()}
INPUT_SETS = ("box", "disk")


def chebyshev_centre(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(A, axis=1)
    res = linprog(
        [0, 0, -1],
        A_ub=np.column_stack([A, norms]),
        b_ub=b,
        bounds=[(None, None)] * 3,
        method="highs",
    )
    assert res.status == 0
    return res.x[:2]


def start_points(part: Partition, name: str) -> list[np.ndarray]:
    c = chebyshev_centre(*part.cells[name])
    return [c + PULL * (v - c) for v in part.vertices[name]] + [c]


# ------------------------------------------------------------------ checks


def inside(part: Partition, name: str, x: np.ndarray, margin: float = 0.0) -> bool:
    A, b = part.cells[name]
    norms = np.linalg.norm(A, axis=1)
    return bool(np.all(np.atleast_2d(x) @ A.T <= b - margin * norms + TOL))


def check_inputs(res: ControlResult, s: ControlSettings, x0: np.ndarray) -> None:
    H = s.horizon
    assert res.inputs.shape == (H, 2)
    assert res.positions.shape == (H + 1, 2)
    assert np.all(np.isfinite(res.inputs))
    if s.input_set == "box":
        assert np.max(np.abs(res.inputs)) <= s.umax
    else:
        assert np.max(np.linalg.norm(res.inputs, axis=1)) <= s.umax * (1 + 1e-12)
    assert np.array_equal(res.positions[0], x0)
    step = res.positions[:-1] + s.dt * res.inputs
    np.testing.assert_allclose(res.positions[1:], step, rtol=0, atol=1e-12)
    assert res.status in ("optimal", "optimal_inaccurate")
    assert res.solve_ms > 0


def dense(positions: np.ndarray, per_segment: int = 8) -> np.ndarray:
    """Points along the piecewise-linear trajectory (the true continuous path)."""
    lam = np.linspace(0.0, 1.0, per_segment + 1)[:, None, None]
    pts = positions[:-1][None] * (1 - lam) + positions[1:][None] * lam
    return pts.reshape(-1, 2)


def check_transition(
    part: Partition, src: str, dst: str, x0: np.ndarray, res: ControlResult, s: ControlSettings
) -> None:
    check_inputs(res, s, x0)
    H, j, X = s.horizon, res.entry_step, res.positions
    assert 0 <= j < H
    assert inside(part, src, X[: j + 1]), "positions[0..j] must be in the source"
    assert inside(part, dst, X[j + 1 :]), "positions[j+1..H] must be in the destination"
    assert inside(part, dst, X[H], s.margin), "final position must be at the margin"
    # The crossing segment meets the facet line inside the facet shrunk by margin.
    f1, f2 = part.facets[frozenset({src, dst})]
    length = np.linalg.norm(f2 - f1)
    t = (f2 - f1) / length
    n = np.array([t[1], -t[0]])
    if n @ chebyshev_centre(*part.cells[src]) > n @ f1:
        n = -n  # from the source to the destination
    c = n @ f1
    a, z = X[j], X[j + 1]
    da, dz = n @ a - c, n @ z - c
    assert da <= TOL and dz >= -TOL
    lam = 0.0 if dz - da <= TOL else float(np.clip(-da / (dz - da), 0.0, 1.0))
    y = a + lam * (z - a)
    assert abs(n @ y - c) <= 1e-8
    ty = t @ (y - f1)
    assert s.margin - TOL <= ty <= length - s.margin + TOL
    if abs(dz - da) <= TOL:  # the segment lies on the line: all of it in the facet
        for p in (a, z):
            assert s.margin - TOL <= t @ (p - f1) <= length - s.margin + TOL
    # Independent of the convexity argument: the continuous path visits only src, dst.
    for p in dense(X):
        assert inside(part, src, p) or inside(part, dst, p)


@pytest.fixture(scope="module")
def controllers() -> dict[tuple[str, str], TransitionController]:
    return {
        (p, u): TransitionController(PARTITIONS[p].cells, ControlSettings(input_set=u))
        for p in PARTITIONS
        for u in INPUT_SETS
    }


# ------------------------------------------------------------------ tests


@pytest.mark.parametrize("input_set", INPUT_SETS)
@pytest.mark.parametrize("partition", list(PARTITIONS))
@pytest.mark.slow
def test_every_transition_every_start(controllers, partition, input_set):
    part = PARTITIONS[partition]
    ctrl = controllers[(partition, input_set)]
    count = expected = 0
    for pair in part.facets:
        for src, dst in itertools.permutations(sorted(pair)):
            expected += len(part.vertices[src]) + 1
            for x0 in start_points(part, src):
                res = ctrl.solve(src, dst, x0)
                check_transition(part, src, dst, x0, res, ctrl.settings)
                count += 1
    assert count == expected


@pytest.mark.parametrize("input_set", INPUT_SETS)
@pytest.mark.parametrize("partition", list(PARTITIONS))
def test_stay(controllers, partition, input_set):
    part = PARTITIONS[partition]
    ctrl = controllers[(partition, input_set)]
    s = ctrl.settings
    for name in part.cells:
        for x0 in start_points(part, name):
            res = ctrl.solve(name, name, x0)
            check_inputs(res, s, x0)
            assert res.entry_step == s.horizon
            assert inside(part, name, res.positions)
            assert inside(part, name, res.positions[-1], s.margin)


def test_shared_facet_matches_construction(controllers):
    for pname, part in PARTITIONS.items():
        ctrl = controllers[(pname, "box")]
        for pair, (f1, f2) in part.facets.items():
            src, dst = sorted(pair)
            got = ctrl.facet(src, dst)
            assert {tuple(np.round(p, 9)) for p in got} == {
                tuple(np.round(f1, 9)),
                tuple(np.round(f2, 9)),
            }


@pytest.mark.parametrize("input_set", INPUT_SETS)
def test_entry_step_is_minimal(controllers, input_set):
    # Facet x = 0.5 at distance 0.45 from x0: 4.5 steps of 0.1, so x_5 is the
    # first sample that can be in P01, i.e. j = 4.
    res = controllers[("grid", input_set)].solve("P00", "P01", np.array([0.05, 0.0]))
    assert res.entry_step == 4
    assert res.positions[4, 0] <= 0.5 <= res.positions[5, 0]


def test_goal_is_reached_when_reachable(controllers):
    ctrl = controllers[("grid", "disk")]
    goal = np.array([1.2, 0.2])
    res = ctrl.solve("P00", "P01", np.array([0.0, 0.0]), goal=goal)
    # Up to the small input-energy term of the objective.
    assert np.linalg.norm(res.positions[-1] - goal) < 1e-2


def test_receding_horizon_execution(controllers):
    """Apply the first input, re-solve from the new position: P11 then P12 only."""
    part, ctrl = PARTITIONS["grid"], controllers[("grid", "box")]
    x = start_points(part, "P11")[0]
    path = [x]
    for _ in range(40):
        src = "P12" if inside(part, "P12", x) and not inside(part, "P11", x) else "P11"
        res = ctrl.solve(src, "P12", x) if src == "P11" else ctrl.solve(src, src, x)
        x = res.positions[1]
        path.append(x)
    path = np.array(path)
    assert all(inside(part, "P11", p) or inside(part, "P12", p) for p in dense(path))
    assert inside(part, "P12", path[-1], ctrl.settings.margin)


def test_accepts_polytope_cells():
    polytope = pytest.importorskip("polytope")
    part = PARTITIONS["quads"]
    cells = {k: polytope.Polytope(A, b) for k, (A, b) in part.cells.items()}
    s = ControlSettings(input_set="disk")
    a = TransitionController(cells, s).solve("R0", "R1", start_points(part, "R0")[1])
    b = TransitionController(part.cells, s).solve("R0", "R1", start_points(part, "R0")[1])
    assert a.entry_step == b.entry_step
    np.testing.assert_allclose(a.positions, b.positions, atol=1e-6)


@pytest.mark.parametrize("input_set", INPUT_SETS)
def test_horizon_too_short_raises(input_set):
    part = PARTITIONS["grid"]
    ctrl = TransitionController(part.cells, ControlSettings(horizon=3, input_set=input_set))
    with pytest.raises(ControlError, match=r"P00 -> P01.*horizon") as info:
        ctrl.solve("P00", "P01", np.array([-0.45, 0.0]))
    assert "infeasible" in str(info.value)
    # Close to the facet the same horizon suffices.
    ctrl.solve("P00", "P01", np.array([0.45, 0.0]))


def test_stay_horizon_too_short_raises():
    ctrl = TransitionController(grid().cells, ControlSettings(horizon=1, dt=0.01))
    with pytest.raises(ControlError, match=r"P11 -> P11.*horizon"):
        ctrl.solve("P11", "P11", np.array([1.49, -1.49]))


def test_non_adjacent_and_bad_start_raise(controllers):
    ctrl = controllers[("grid", "box")]
    with pytest.raises(ControlError, match="P00 -> P11.*corner"):
        ctrl.solve("P00", "P11", np.array([0.0, 0.0]))
    with pytest.raises(ControlError, match="P00 -> P22"):
        ctrl.solve("P00", "P22", np.array([0.0, 0.0]))
    with pytest.raises(ControlError, match="not in cell P00"):
        ctrl.solve("P00", "P01", np.array([0.7, 0.0]))
    with pytest.raises(PartitionError, match="unknown cell"):
        ctrl.solve("P00", "nowhere", np.array([0.0, 0.0]))


def test_margin_larger_than_facet_raises():
    ctrl = TransitionController(grid().cells, ControlSettings(margin=0.5))
    with pytest.raises(ControlError, match="P00 -> P01"):
        ctrl.solve("P00", "P01", np.array([0.0, 0.0]))


@pytest.mark.parametrize(
    "field, value",
    [("input_set", "ellipse"), ("dt", 0.0), ("horizon", 0), ("umax", -1.0), ("margin", -0.1)],
)
def test_settings_validation(field, value):
    with pytest.raises(SpecError) as info:
        ControlSettings(**{field: value})
    assert info.value.field == field


def test_bad_cells_raise():
    with pytest.raises(PartitionError):  # unbounded strip
        TransitionController({"S": (np.array([[1.0, 0], [-1, 0], [1, 0]]), np.ones(3))})
    with pytest.raises(PartitionError):  # empty
        TransitionController({"E": (np.array([[1.0, 0], [-1, 0], [0, 1]]), -np.ones(3))})
    with pytest.raises(PartitionError):  # overlapping cells
        A = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]])
        TransitionController({"a": (A, np.ones(4)), "b": (A, np.array([2, 0, 1, 1]))}).facet(
            "a", "b"
        )


def test_results_are_read_only(controllers):
    res = controllers[("grid", "box")].solve("P00", "P01", np.array([0.0, 0.0]))
    with pytest.raises(ValueError):
        res.inputs[0, 0] = 5.0
    with pytest.raises(AttributeError):
        res.entry_step = 3  # type: ignore[misc]


def test_lazy_controller_checks_each_cell_when_used():
    """lazy=True: the same programs as the eager controller; a bad cell is refused when first used."""
    part = PARTITIONS["quads"]
    s = ControlSettings()
    a = TransitionController(part.cells, s, lazy=True).solve("R0", "R1", start_points(part, "R0")[1])
    b = TransitionController(part.cells, s).solve("R0", "R1", start_points(part, "R0")[1])
    assert a.entry_step == b.entry_step
    np.testing.assert_allclose(a.positions, b.positions, atol=1e-9)
    strip = (np.array([[1.0, 0], [-1, 0], [1, 0]]), np.ones(3))  # unbounded
    ctrl = TransitionController({**part.cells, "S": strip}, s, lazy=True)
    assert "S" in ctrl.cell_names
    with pytest.raises(PartitionError):
        ctrl.vertices("S")


def test_translated_transitions_share_one_program():
    """Moves of one direction on a grid are translates: one program, results translated alike."""
    ctrl = TransitionController(grid().cells, ControlSettings())
    first = ctrl.solve("P00", "P01", np.array([0.1, 0.2]))
    second = ctrl.solve("P21", "P22", np.array([1.1, -1.8]))
    assert len(ctrl._programs) == 1
    assert first.entry_step == second.entry_step
    assert np.allclose(second.positions - first.positions, [1.0, -2.0], atol=1e-7)
    ctrl.solve("P11", "P11", np.array([1.0, -1.0]))
    ctrl.solve("P12", "P02", np.array([2.0, -1.0]))
    assert len(ctrl._programs) == 3  # a stay and an upward move are other shapes
