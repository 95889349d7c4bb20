"""Tests of reachavoid.grid.control.simulate: the closed loop of the symbolic defender and the controller.

1. Every transition of every shipped spec has a feasible transition program from
   the source cell's corners (pulled 2% toward the centre) and its centre, and the
   samples stay in the source until they cross into the destination, where they
   end (checked here with the partition's H-representation, independently of the
   simulator's own plan check).
2. Example 1 with the paper's two attacker paths (Fig. 4), under semantics where
   the defender wins: the simulated defender follows the enumerated automaton.
3. 200 random realizable scenarios: no plan violation, never "target-reached",
   and capture within the reachability game's rank under ``paper``/``capture``.
4. The counterstrategy on unrealizable scenarios: the attacker escapes forever
   under ``paper`` and reaches the target under ``reach-avoid``.
"""

from __future__ import annotations

import gc
import json
from pathlib import Path

import numpy as np
import pytest

from reachavoid.common.errors import SpecError
from reachavoid.grid.control.automaton import enumerate_automaton
from reachavoid.grid.control.controller import ControlSettings, TransitionController
from reachavoid.grid.control.simulate import (
    ATTACKER_POLICIES,
    OUTCOMES,
    Trajectory,
    _Locator,
    _violations,
    controller_for,
    simulate,
)
from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.grid.model.partition import grid_name, partition_of
from reachavoid.grid.model.scenario import GridArena, Scenario
from reachavoid.grid.solve.synthesis import SynthesisResult, synthesize
from reachavoid.specfile import load_spec

pytestmark = pytest.mark.filterwarnings("error")

SPECS = Path(__file__).resolve().parent.parent / "specs"
SHIPPED = ("example1", "corridor8", "warehouse_obstacles", "hexagon")
PAPER_PATHS = (
    ("P11", "P12", "P22", "P32", "P33"),  # Fig. 4(a)
    ("P11", "P21", "P31", "P21", "P22"),  # Fig. 4(b)
)
TOL = 1e-9
PULL = 0.98


@pytest.fixture(autouse=True)
def _collect_cycles():
    """Collect cyclic garbage after each test, so a dd.cudd finalization problem
    (see :func:`spec_error`) fails the test that caused it."""
    yield
    gc.collect()


def spec(name: str) -> Scenario:
    return load_spec(SPECS / f"{name}.py")


def settings_of(sc: Scenario) -> ControlSettings:
    return ControlSettings(
        dt=sc.dt, horizon=sc.horizon, umax=sc.umax, input_set=sc.input_set, margin=sc.margin
    )


def spec_error(fn, *args, match: str | None = None, **kwargs) -> SpecError:
    """The SpecError raised by ``fn(*args, **kwargs)``, with no reference cycle left behind.

    ``pytest.raises(...) as info`` keeps the traceback, whose frames hold the
    synthesis results; the cycle frame -> info -> traceback -> frame is then freed
    by the garbage collector, which may finalize a ``dd.cudd`` manager before its
    nodes ("Still N nodes referenced upon shutdown", an unraisable exception).
    """
    with pytest.raises(SpecError, match=match) as info:
        fn(*args, **kwargs)
    err = info.value
    del info
    err.__traceback__ = None
    return err


def inside(A: np.ndarray, b: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Which rows of ``pts`` satisfy ``A x <= b`` up to TOL."""
    return np.all(np.atleast_2d(pts) @ A.T <= b + TOL, axis=1)


# ------------------------------------------------------------------ 1. transitions


@pytest.mark.parametrize("name", [*SHIPPED[::3], *(pytest.param(n, marks=pytest.mark.slow) for n in SHIPPED[1:3])])
def test_every_transition_is_feasible_and_stays_in_its_cells(name):
    sc = spec(name)
    ab = build_abstraction(sc)
    part = ab.partition
    hrep = {n: part.hrep(k) for k, n in enumerate(part.names)}
    ctrl = TransitionController(hrep, settings_of(sc))
    checked = 0
    for c, src in enumerate(part.names):
        centre = part.centres[c]
        starts = [centre + PULL * (v - centre) for v in part.vertices[c]] + [centre]
        for dst_index in ab.moves[c]:
            if dst_index < 0:
                continue
            dst = part.names[dst_index]
            (Ap, bp), (Aq, bq) = hrep[src], hrep[dst]
            for x0 in starts:
                res = ctrl.solve(src, dst, x0)
                x = res.positions
                assert np.allclose(x[0], x0)
                in_p, in_q = inside(Ap, bp, x), inside(Aq, bq, x)
                if src == dst:
                    assert in_p.all(), (src, x0)
                    continue
                j = res.entry_step
                # in P up to the entry step, in Q from the next sample on, ends in Q
                assert in_p[: j + 1].all(), (src, dst, x0)
                assert in_q[j + 1 :].all(), (src, dst, x0)
                assert not in_q[:j].any(), (src, dst, x0)  # crosses once, at j
                # the crossing segment lies in P union Q: where it leaves P it is in Q
                p, q = x[j], x[j + 1]
                ts = np.linspace(0.0, 1.0, 101)[:, None]
                seg = p + ts * (q - p)
                assert (inside(Ap, bp, seg) | inside(Aq, bq, seg)).all(), (src, dst, x0)
                checked += 1
    assert checked > 0


# ------------------------------------------------------------------ 2. the paper's paths


@pytest.fixture(scope="module")
def example1() -> Scenario:
    return spec("example1")


@pytest.mark.parametrize(
    "options",
    [
        {"objective": "reach-avoid", "defender_moves": "free"},
        {"objective": "reach-avoid", "stay": False},  # game-guided defender
    ],
    ids=["free", "game-nostay"],
)
@pytest.mark.parametrize("path", PAPER_PATHS, ids=["fig4a", "fig4b"])
def test_paper_paths_follow_the_automaton(example1, options, path):
    res = synthesize(example1.with_options(**options))
    assert res.realizable
    expected = enumerate_automaton(res).run(list(path))
    tr = simulate(res, policy="path", attacker_path=path)
    assert tr.plan_violations == 0
    assert list(tr.defender_cells) == expected
    assert list(tr.plan) == expected
    assert tr.attacker_cells == path[: len(expected)]
    assert tr.outcome != "target-reached"
    assert tr.outcome == ("path-ended" if len(expected) == len(path) else "captured")
    assert tr.plan[0] == "P31"


# ------------------------------------------------------------------ 3. random scenarios


def random_scenario(rng: np.random.Generator, index: int) -> Scenario:
    rows, cols = (int(x) for x in rng.integers(3, 7, size=2))
    cells = [grid_name(i, j, rows, cols) for i in range(1, rows + 1) for j in range(1, cols + 1)]
    perm = rng.permutation(len(cells))
    n_obstacles = int(rng.integers(0, len(cells) // 6 + 1))
    obstacles = tuple(cells[i] for i in perm[:n_obstacles])
    free = [cells[i] for i in perm[n_obstacles:]]
    target, others = free[0], free[1:]
    stay = bool(rng.integers(2))
    return Scenario(
        arena=GridArena(rows, cols, obstacles),
        target=target,
        attacker=tuple(rng.choice(others, size=int(rng.integers(1, 3)), replace=False)),
        defender=tuple(rng.choice(others, size=int(rng.integers(1, 4)), replace=False)),
        neighbours=4,
        stay=stay,
        game_stay=stay and bool(rng.integers(2)),
        capture=str(rng.choice(["same-cell", "swap"])),
        objective=str(rng.choice(["reach-avoid", "paper", "capture"])),
        defender_moves=str(rng.choice(["game", "free"])),
        encoding="integer",
        dt=0.2,
        horizon=10,  # centre to centre is 5 steps at umax = 1
        name=f"random{index}",
    )


_GRID_CONTROLLERS: dict[tuple[int, int, ControlSettings], TransitionController] = {}


def grid_controller(sc: Scenario) -> TransitionController:
    """One controller per grid size over all its cells: a transition program depends
    only on its two cells, so scenarios that differ in obstacles share the cache."""
    assert isinstance(sc.arena, GridArena)
    key = (sc.arena.rows, sc.arena.cols, settings_of(sc))
    if key not in _GRID_CONTROLLERS:
        part = partition_of(GridArena(sc.arena.rows, sc.arena.cols))
        cells = {n: part.hrep(k) for k, n in enumerate(part.names)}
        _GRID_CONTROLLERS[key] = TransitionController(cells, settings_of(sc))
    return _GRID_CONTROLLERS[key]


def legal_play(res: SynthesisResult, tr: Trajectory) -> None:
    """The attacker's discrete sequence is a legal play and the outcome matches it."""
    ab = res.spec.abstraction
    part = ab.partition
    idx = [part.cell(n) for n in tr.attacker_plan]
    for a, b in zip(idx, idx[1:]):
        if a == ab.target:
            assert b == a
        else:
            assert b in ab.moves[a]
    a, d = tr.attacker_plan[-1], tr.plan[-1]
    if tr.outcome == "captured":
        swapped = tr.rounds > 0 and (a, d) == (tr.plan[-2], tr.attacker_plan[-2])
        assert a == d or (res.scenario.capture == "swap" and swapped)


MAX_ROUNDS = 30


@pytest.mark.parametrize("n_random", [40, pytest.param(200, marks=pytest.mark.slow)])
def test_random_realizable_scenarios_are_never_lost(n_random: int):
    rng = np.random.default_rng(20240601)
    outcomes: dict[str, int] = {}
    done = tried = 0
    while done < n_random:
        tried += 1
        assert tried < 20 * n_random, "too few realizable scenarios"
        sc = random_scenario(rng, tried)
        res = synthesize(sc)
        if not res.realizable:
            continue
        policy = str(rng.choice(["straight", "random", "greedy"]))
        start = str(rng.choice(sc.attacker))
        tr = simulate(
            res,
            policy=policy,
            seed=done,
            max_rounds=MAX_ROUNDS,
            attacker_start=start,
            controller=grid_controller(sc),
        )
        info = (sc, policy, start, tr.attacker_plan, tr.plan, tr.outcome)
        assert tr.plan_violations == 0, info
        assert tr.outcome != "target-reached", info
        assert tr.fallback_moves == 0, info
        assert tr.defender_cells == tr.plan and tr.attacker_cells == tr.attacker_plan, info
        assert tr.attacker_cells[0] == start
        legal_play(res, tr)
        if sc.objective != "reach-avoid" and res.iterations <= MAX_ROUNDS:
            # rank-decreasing reachability strategy: capture within the layers
            assert tr.outcome in ("captured", "attacker-stuck"), info
        outcomes[tr.outcome] = outcomes.get(tr.outcome, 0) + 1
        done += 1
    assert done == n_random
    assert outcomes.get("captured", 0) > 0 and outcomes.get("time-limit", 0) > 0


# ------------------------------------------------------------------ 4. counterstrategy


def no_capture(tr: Trajectory, swap: bool) -> bool:
    a, d = tr.attacker_plan, tr.plan
    same = any(x == y for x, y in zip(a, d))
    swapped = swap and any((a[i + 1], d[i + 1]) == (d[i], a[i]) for i in range(len(a) - 1))
    return not same and not swapped


def test_counter_escapes_forever_under_paper(example1):
    res = synthesize(example1)  # as shipped: objective paper, unrealizable
    assert not res.realizable
    tr = simulate(res, policy="counter", max_rounds=25)
    assert tr.outcome == "time-limit"
    assert tr.rounds == 25
    assert no_capture(tr, swap=False)
    assert tr.plan_violations == 0
    assert tr.fallback_moves == tr.rounds  # the defender never re-enters its winning set


@pytest.mark.parametrize(
    "name, options",
    [
        ("example1", {"objective": "reach-avoid"}),
        ("warehouse_obstacles", {"defender_moves": "game"}),  # swap capture
        ("hexagon", {}),  # polygon cells
    ],
)
def test_counter_reaches_the_target_under_reach_avoid(name, options):
    sc = spec(name).with_options(**options)
    res = synthesize(sc)
    assert sc.objective == "reach-avoid" and not res.realizable
    tr = simulate(res, policy="counter", max_rounds=60)
    assert tr.outcome == "target-reached"
    assert tr.attacker_cells[-1] == sc.target
    assert no_capture(tr, swap=sc.capture == "swap")
    assert tr.plan_violations == 0


def test_counter_needs_an_unrealizable_scenario():
    res = synthesize(spec("corridor8"))
    assert res.realizable
    err = spec_error(
        simulate, res, policy="counter", match='policy "counter" needs an unrealizable'
    )
    assert err.field == "attacker_policy"


# ------------------------------------------------------------------ API and checks


@pytest.fixture(scope="module")
def free1(example1) -> SynthesisResult:
    return synthesize(example1.with_options(objective="reach-avoid", defender_moves="free"))


def test_unknown_policy_names_the_field_and_choices(free1):
    err = spec_error(simulate, free1, policy="teleport")
    assert err.field == "attacker_policy"
    for p in ATTACKER_POLICIES:
        assert repr(p) in str(err)


def test_illegal_path_step_is_named(free1):
    path = ["P11", "P12", "P23"]
    err = spec_error(simulate, free1, policy="path", attacker_path=path, match=r"step 2 \(P12 ")
    assert err.field == "attacker_path" and "is not a legal move" in str(err)
    spec_error(simulate, free1, policy="path", attacker_path=["P11", "P99"], match="unknown cell")
    spec_error(simulate, free1, policy="path", match="non-empty")
    spec_error(simulate, free1, policy="path", attacker_path=["P12"], attacker_start="P11")
    no_stay = synthesize(free1.scenario.with_options(stay=False))
    spec_error(simulate, no_stay, policy="path", attacker_path=["P11", "P11"], match="step 1")


def test_path_must_stay_on_the_target_under_paper(example1):
    res = synthesize(example1.with_options(defender_moves="free", stay=False))
    path = ["P11", "P12", "P13", "P23", "P22"]
    spec_error(
        simulate, res, policy="path", attacker_path=path, match="step 4.*stays on the target"
    )


def test_corner_moves_are_refused(example1):
    res = synthesize(example1.with_options(neighbours=8, objective="reach-avoid"))
    assert spec_error(simulate, res, policy="straight").field == "neighbours"


def test_trajectory_structure_and_json(free1):
    tr = simulate(free1, policy="path", attacker_path=PAPER_PATHS[0])
    H = free1.scenario.horizon
    T = len(tr.times)
    assert tr.attacker_xy.shape == tr.defender_xy.shape == (T, 2)
    assert np.allclose(np.diff(tr.times), free1.scenario.dt)
    assert tr.round_starts[0] == 0 and tr.round_starts[-1] == T - 1
    assert len(tr.round_starts) == tr.rounds + 1 == len(tr.plan) == len(tr.attacker_cells)
    assert len(tr.step_solve_ms) == 2 * tr.rounds
    part = free1.spec.abstraction.partition
    assert np.allclose(tr.attacker_xy[0], part.centres[part.cell("P11")])
    assert np.allclose(tr.defender_xy[0], part.centres[part.cell("P31")])
    for r, (s, e) in enumerate(zip(tr.round_starts, tr.round_starts[1:])):
        assert H < e - s <= 2 * H + 1
        # the defender holds still until the attacker has entered its new cell
        moving = np.nonzero(np.any(tr.defender_xy[s + 1 : e + 1] != tr.defender_xy[s], axis=1))[0]
        first = s + 1 + int(moving[0])  # first sample after the defender started
        A, b = part.hrep(part.cell(tr.attacker_plan[r + 1]))
        assert inside(A, b, tr.attacker_xy[first - 1]).all()
    with pytest.raises(ValueError):
        tr.attacker_xy[0, 0] = 1.0
    data = json.loads(json.dumps(tr.to_json()))
    for key in (
        "outcome",
        "attacker_cells",
        "defender_cells",
        "plan",
        "plan_violations",
        "step_solve_ms",
        "policy",
        "scenario",
    ):
        assert key in data
    assert data["scenario"] == "example1" and data["policy"] == "path"
    assert data["outcome"] in OUTCOMES


@pytest.mark.slow
def test_policies_are_deterministic_and_start_at_the_witness(free1):
    for policy in ("straight", "random", "greedy"):
        a = simulate(free1, policy=policy, seed=3, max_rounds=12)
        b = simulate(free1, policy=policy, seed=3, max_rounds=12)
        assert a.attacker_plan == b.attacker_plan and a.plan == b.plan
        assert a.plan_violations == 0 and a.outcome != "target-reached"
        assert a.plan[0] == "P31" and a.attacker_plan[0] == "P11"
    straight = simulate(free1, policy="straight")
    assert straight.attacker_plan[:3] == ("P11", "P12", "P13")  # BFS, east first on ties


def test_explicit_starts_and_time_limit(free1):
    tr = simulate(free1, policy="random", max_rounds=5, defender_start="P13", attacker_start="P31")
    assert tr.attacker_plan[0] == "P31" and tr.plan[0] == "P13"
    assert tr.outcome in ("time-limit", "captured", "target-reached")
    assert tr.rounds <= 5 and tr.plan_violations == 0
    spec_error(simulate, free1, max_rounds=-1, match="max_rounds")


def test_shared_controller_must_match(free1):
    shared = controller_for(free1)
    a = simulate(free1, policy="greedy", controller=shared)
    b = simulate(free1, policy="greedy", controller=shared)
    assert a.attacker_plan == b.attacker_plan
    other = free1.scenario.with_options(horizon=12)
    err = spec_error(simulate, free1, controller=controller_for(synthesize(other)))
    assert err.field == "controller"


def test_plan_check_counts_deviations():
    part = partition_of(GridArena(3, 3))
    loc = _Locator([part.hrep(k) for k in range(part.size)])
    p11, p12, p13 = (part.cell(n) for n in ("P11", "P12", "P13"))
    c11, c12 = part.centres[p11], part.centres[p12]
    line = np.linspace(c11, c12, 11)
    assert _violations(loc, line, p11, p12) == 0
    assert _violations(loc, line[:3], p11, p12) == 1  # never entered P12
    back = np.vstack([line, line[::-1][4:8]])  # enters P12, then returns to P11
    assert _violations(loc, back, p11, p12) == 1
    detour = np.vstack([line[:4], [[1.4, -0.4]], part.centres[[p13, p12]]])
    assert _violations(loc, detour, p11, p12) == 1  # through P13
    assert _violations(loc, np.vstack([c11, c11 + 0.1]), p11, p11) == 0
    assert _violations(loc, np.vstack([c11, [5.0, 5.0]]), p11, p11) == 1


def test_plan_check_follows_the_segments_between_samples():
    def hrep(v):
        v = np.asarray(v, dtype=float)
        e = np.roll(v, -1, axis=0) - v
        A = np.column_stack([e[:, 1], -e[:, 0]])
        A /= np.linalg.norm(A, axis=1, keepdims=True)
        return A, np.einsum("ij,ij->i", A, v)

    square = hrep([[0, 0], [1, 0], [1, 1], [0, 1]])
    wedge = hrep([[1, 0.4], [2, 0.5], [1, 0.6]])  # shares x = 1, 0.4 <= y <= 0.6
    loc = _Locator([square, wedge])
    through_facet = np.array([[0.5, 0.5], [0.9, 0.5], [1.1, 0.5], [1.5, 0.5]])
    assert _violations(loc, through_facet, 0, 1) == 0
    # both samples are in their cells, the segment between them crosses x = 1 at y = 0.725
    cutting = np.array([[0.5, 0.5], [0.9, 0.95], [1.1, 0.5], [1.5, 0.5]])
    assert _violations(loc, cutting, 0, 1) == 1
