"""The continuous game's robots: per-period controller, continuous-time simulator, closed loop.

Known answers come from analysis and from shapely, never from the code under test:

* (M1) of the cell move is decided here by shapely distances from the
  source's vertices and from dense samples of the source to the destination;
* the capture instants of linear motions are checked against a brute-force
  fine sampling;
* the closed-loop tests use the two analytic criteria of the open plane
  (issue 9): the guard criterion ``(|c - x_d| - (r - rho))^+ / v_d <=
  (|c - x_a| - rho) / v_a`` (the defender surely wins, here with the analytic
  guard strategy driven by the controller, against every attacker policy),
  and the straight-escape criterion ``|p(t) - x_d| > v_d t + r`` up to the
  arrival (the straight attacker surely wins against every defender policy).
  Both are computed below from their formulas alone.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial import ConvexHull
from shapely.geometry import Point, Polygon

from reachavoid.common.errors import ControlError
from reachavoid.continuous.control.controller import DefenderController, Motion
from reachavoid.continuous.control.policies import (
    AdversarialAttacker,
    CellChaserDefender,
    ChaserDefender,
    EvasiveAttacker,
    GuardDefender,
    RandomAttacker,
    StraightAttacker,
)
from reachavoid.continuous.control.simulate import (
    SimSettings,
    check_period,
    first_capture,
    simulate,
)
from reachavoid.continuous.model.arena import make_arena

SQUARE = (0.0, 0.0, 10.0, 10.0)


def _convex(rng: np.random.Generator, centre: np.ndarray, size: float) -> np.ndarray:
    pts = centre + rng.uniform(-size, size, size=(8, 2))
    return pts[ConvexHull(pts).vertices]


def _m1_oracle(D: np.ndarray, C: np.ndarray, rng: np.random.Generator) -> float:
    """max over the vertices and 200 random points of D of the Euclidean distance to C (shapely)."""
    PC = Polygon(C)
    w = rng.dirichlet(np.ones(len(D)), size=200)
    pts = np.vstack([D, w @ D])
    return max(PC.distance(Point(p)) for p in pts)


# ---------------------------------------------------------------- controller: cell move


@pytest.mark.slow
def test_cell_move_precondition_and_feasibility_on_random_convex_pairs() -> None:
    rng = np.random.default_rng(1)
    accepted = rejected = 0
    for _ in range(60):
        D = _convex(rng, rng.uniform(2, 8, 2), rng.uniform(0.1, 0.6))
        C = _convex(rng, D.mean(axis=0) + rng.normal(0, 0.8, 2), rng.uniform(0.1, 0.6))
        worst = _m1_oracle(D, C, rng)
        R = worst * rng.choice([0.7, 0.999, 1.0, 1.001, 1.5])
        tau = float(rng.uniform(0.1, 1.0))
        ctrl = DefenderController(R / tau, tau)
        vertex_worst = max(Polygon(C).distance(Point(v)) for v in D)
        assert vertex_worst >= worst - 1e-12  # the maximum is at a vertex (convexity)
        if vertex_worst > R * (1 + 1e-6):
            with pytest.raises(ControlError, match=r"\(M1\)"):
                ctrl.check_cell_move(D, C)
            rejected += 1
            continue
        if vertex_worst < R * (1 - 1e-6) or R == worst:
            ctrl.check_cell_move(D, C)
        else:
            continue  # within round-off of the boundary: either answer is right
        accepted += 1
        w = rng.dirichlet(np.ones(len(D)), size=5)
        for p in np.vstack([D, w @ D]):  # every vertex (the worst cases) and interior points
            goal = rng.uniform(0, 10, 2) if rng.random() < 0.5 else None
            m = ctrl.move_to_cell(p, D, C, goal=goal, t0=1.5)
            q = m.end
            assert Polygon(C).distance(Point(q)) <= 1e-8
            assert np.linalg.norm(q - p) <= R * (1 + 1e-9)
            assert m.times[0] == 1.5 and m.times[-1] == 1.5 + tau
            assert np.all(np.diff(m.times) >= 0)
            legs = np.linalg.norm(np.diff(m.points, axis=0), axis=1)
            assert np.all(legs <= ctrl.speed * np.diff(m.times) * (1 + 1e-9) + 1e-15)
    assert accepted >= 15 and rejected >= 10


def test_cell_move_tight_reach_from_the_worst_vertex() -> None:
    D = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])
    C = D + np.array([1.5, 0.5])
    R = Polygon(C).distance(Point(0.0, 0.0))  # the worst vertex is (0, 0): (M1) is tight
    ctrl = DefenderController(R, 1.0)
    m = ctrl.move_to_cell(np.array([0.0, 0.0]), D, C)
    assert np.linalg.norm(m.end) <= R * (1 + 1e-9)
    assert Polygon(C).distance(Point(m.end)) <= 1e-9
    with pytest.raises(ControlError, match=r"\(M1\)"):
        DefenderController(R * (1 - 1e-6), 1.0).move_to_cell(np.array([0.0, 0.0]), D, C)


def test_cell_move_box_norm_respects_the_box_bound() -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        D = _convex(rng, rng.uniform(2, 8, 2), 0.3)
        C = _convex(rng, D.mean(axis=0) + rng.normal(0, 0.5, 2), 0.3)
        ctrl = DefenderController(1.0, 1.0, norm="box")
        try:
            ctrl.check_cell_move(D, C)
        except ControlError:
            # (M1) refused: then some vertex is farther than 1 in the box norm from C,
            # i.e. the square of half-side 1 around it misses C.
            far = [v for v in D if not Polygon(C).intersects(Point(v).buffer(1.0, cap_style=3))]
            assert far
            continue
        for p in D:
            q = ctrl.move_to_cell(p, D, C).end
            assert np.max(np.abs(q - p)) <= 1.0 + 1e-9
            assert Polygon(C).distance(Point(q)) <= 1e-8


def test_cell_move_refuses_obstacles_and_positions_outside_the_source() -> None:
    arena = make_arena(SQUARE, (9.0, 9.0), obstacles=[[(1.7, 0.5), (1.8, 0.5), (1.8, 1.5),
                                                        (1.7, 1.5)]],
                       capture_radius=0.5, attacker_speed=1.0, defender_speed=1.0)
    ctrl = DefenderController(1.0, 1.0, arena=arena)
    D = np.array([[1.0, 0.8], [1.5, 0.8], [1.5, 1.2], [1.0, 1.2]])
    C = D + np.array([0.9, 0.0])  # (M1) holds, the hull covers the obstacle
    with pytest.raises(ControlError, match=r"\(M2\)"):
        ctrl.check_cell_move(D, C)
    ctrl.check_cell_move(D, D + np.array([0.0, 0.9]))  # away from the obstacle
    with pytest.raises(ControlError, match="outside the domain"):
        ctrl.check_cell_move(D, D + np.array([0.0, -0.9]))
    with pytest.raises(ControlError, match="not in the source"):
        ctrl.move_to_cell(np.array([1.6, 1.0]), D, D + np.array([0.0, 0.9]))
    with pytest.raises(ControlError):
        ctrl.guard(np.array([1.5, 1.0]), np.array([2.5, 1.0]))  # through the obstacle


def test_guard_runs_at_full_speed_along_the_segment_and_holds() -> None:
    rng = np.random.default_rng(3)
    ctrl = DefenderController(1.3, 0.4)
    R = 1.3 * 0.4
    for _ in range(30):
        p, a = rng.uniform(0, 10, 2), rng.uniform(0, 10, 2)
        if rng.random() < 0.3:
            a = p + rng.normal(0, 0.2, 2)
        m = ctrl.guard(p, a, t0=2.0)
        q = m.end
        dist = float(np.linalg.norm(a - p))
        assert np.linalg.norm(q - p) == pytest.approx(min(R, dist), abs=1e-7)
        # on the segment [p, a]
        cross = (q - p)[0] * (a - p)[1] - (q - p)[1] * (a - p)[0]
        assert abs(cross) <= 1e-9 * (1 + dist)
        # full speed: the distance to the aim at any instant is max(0, |a - p| - v s)
        for s in np.linspace(0, 0.4, 9):
            x = m.position(2.0 + s)
            assert np.linalg.norm(a - x) <= max(0.0, dist - 1.3 * s) + 1e-6
    held = ctrl.guard(np.array([5.0, 5.0]), np.array([5.1, 5.0]), hold=0.2)
    assert np.linalg.norm(held.end - np.array([5.0, 5.0])) <= 1e-3
    # Region mode: the end point stays in the given convex region, within the reach.
    K = np.array([[4.0, 4.0], [5.2, 4.0], [5.2, 6.0], [4.0, 6.0]])
    for a in (np.array([9.0, 5.0]), np.array([5.1, 9.0]), np.array([4.5, 4.5])):
        q = ctrl.guard(np.array([5.0, 5.0]), a, region=K).end
        assert Polygon(K).distance(Point(q)) <= 1e-8 and np.linalg.norm(q - 5.0) <= R * (1 + 1e-7)
        # the minimiser of |q - a| over the reach disk within K (checked by dense sampling)
        ang, rad = np.meshgrid(np.linspace(0, 2 * np.pi, 361), np.linspace(0, R, 101))
        pts = np.column_stack([5 + (rad * np.cos(ang)).ravel(), 5 + (rad * np.sin(ang)).ravel()])
        pts = pts[(pts[:, 0] <= 5.2) & (pts[:, 0] >= 4.0)]
        assert np.linalg.norm(q - a) <= np.min(np.linalg.norm(pts - a, axis=1)) + 1e-6


# ---------------------------------------------------------------- simulator: continuous checks


def test_first_capture_matches_brute_force_sampling() -> None:
    rng = np.random.default_rng(5)
    s = np.linspace(0.0, 1.0, 20_001)
    checked = 0
    for _ in range(300):
        wa, wb = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        r = float(rng.uniform(0.1, 1.0))
        first, dmin = first_capture(wa, wb, r)
        dist = np.linalg.norm(wa[None] + s[:, None] * (wb - wa)[None], axis=1)
        # sampling over-estimates the minimum by at most |wb - wa| * (step / 2)
        assert float(dist.min()) - 2e-4 <= dmin <= float(dist.min()) + 1e-12
        inside = np.nonzero(dist <= r)[0]
        if dist.min() < r - 1e-4:
            assert first is not None and abs(first - s[inside[0]]) <= 1e-4
            checked += 1
        elif dmin > r + 1e-9:
            assert first is None and inside.size == 0
    assert checked > 50


def test_check_period_capture_matches_dense_sampling_of_both_polylines() -> None:
    # Random attacker polylines (own breakpoints) against random defender motions
    # (other breakpoints): the merged closed-form check against 20,001 samples.
    arena = make_arena(SQUARE, (9.9, 9.9), capture_radius=0.4, attacker_speed=3.0,
                       defender_speed=3.0)
    rng = np.random.default_rng(9)
    ts = np.linspace(0.0, 1.0, 20_001)
    found = 0
    for _ in range(150):
        a_t = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 3)]))
        a_p = np.cumsum(np.vstack([rng.uniform(3, 7, (1, 2)), rng.normal(0, 0.4, (4, 2))]), axis=0)
        d_t = np.array([0.0, float(rng.uniform(0.2, 0.9)), 1.0])
        d0 = a_p[0] + rng.normal(0, 0.7, 2)
        d1 = d0 + rng.normal(0, 0.5, 2)
        motion = Motion(d_t, np.array([d0, d1, d1]), "guard", "exact", 0.0)
        chk = check_period(arena, 0, a_t, a_p, motion)
        A = np.column_stack([np.interp(ts, a_t, a_p[:, 0]), np.interp(ts, a_t, a_p[:, 1])])
        D = np.column_stack([np.interp(ts, d_t, motion.points[:, 0]),
                             np.interp(ts, d_t, motion.points[:, 1])])
        dist = np.linalg.norm(A - D, axis=1)
        hit = np.nonzero(dist <= 0.4)[0]
        if dist.min() < 0.4 - 1e-3:
            assert chk.capture is not None and abs(chk.capture - ts[hit[0]]) <= 1e-4
            found += 1
        elif dist.min() > 0.4 + 1e-3:
            assert chk.capture is None
    assert found >= 30


def _hold(p: np.ndarray, t0: float, tau: float) -> Motion:
    T = np.array([t0, t0 + tau])
    return Motion(T, np.array([p, p]), "stay", "exact", 0.0)


def test_capture_between_samples_is_found_and_ties_go_to_the_defender() -> None:
    # The attacker passes the defender between two sub-step samples: the samples
    # are 1.6 apart from it, the continuous minimum is 0.1 <= r.
    arena = make_arena(SQUARE, (9.5, 9.5), capture_radius=0.5, attacker_speed=4.0,
                       defender_speed=1.0)
    a_t = np.array([0.0, 1.0])
    a_p = np.array([[4.0, 5.0], [6.0, 5.0]])
    chk = check_period(arena, 0, a_t, a_p, _hold(np.array([5.0, 5.1]), 0.0, 1.0))
    # first |(4 + 2t - 5, -0.1)| <= 0.5: t = (1 - sqrt(0.24)) / 2
    assert chk.capture == pytest.approx((1 - 0.24**0.5) / 2, abs=1e-12)
    assert chk.min_distance == pytest.approx(0.1)
    # Tie: capture and entry at the same instant t = 2 (exact binary fractions).
    arena = make_arena(SQUARE, (5.0, 5.0), target_radius=0.0, capture_radius=0.5,
                       attacker_speed=1.0, defender_speed=1.0)
    st = SimSettings(tau=0.25, substeps=1, horizon=5.0)
    for offset, winner in ((0.0, "defender"), (1.0 / 64, "attacker")):
        d0 = np.array([5.0, 5.5 + offset])
        play = simulate(arena, np.array([3.0, 5.0]), d0,
                        lambda obs, d0=d0: _hold(d0, obs.time, 0.25), StraightAttacker(), st)
        assert play.winner == winner and play.end_time == 2.0
        assert not play.violations


def test_speed_and_obstacle_checks_catch_bad_trajectories() -> None:
    arena = make_arena(SQUARE, (9.0, 9.0), obstacles=[[(4.0, 4.0), (6.0, 4.0), (6.0, 6.0),
                                                        (4.0, 6.0)]],
                       capture_radius=0.3, attacker_speed=1.0, defender_speed=1.0)
    hold = _hold(np.array([1.0, 9.0]), 0.0, 1.0)
    fast = check_period(arena, 0, np.array([0.0, 1.0]), np.array([[1.0, 1.0], [2.5, 1.0]]), hold)
    assert any("attacker: speed" in v for v in fast.violations)
    through = check_period(arena, 0, np.array([0.0, 0.5, 1.0]),
                           np.array([[3.8, 5.0], [4.2, 5.0], [4.2, 5.0]]), hold)
    assert any("attacker: leg" in v for v in through.violations)
    outside = check_period(arena, 0, np.array([0.0, 1.0]), np.array([[0.2, 1.0], [-0.3, 1.0]]),
                           hold)
    assert any("attacker: leg" in v for v in outside.violations)
    d_fast = Motion(np.array([0.0, 0.5, 1.0]), np.array([[1.0, 9.0], [2.0, 9.0], [2.0, 9.0]]),
                    "guard", "exact", 0.0)
    ok = np.array([[1.0, 1.0], [1.5, 1.0]])
    assert any("defender: speed" in v
               for v in check_period(arena, 0, np.array([0.0, 1.0]), ok, d_fast).violations)
    late = check_period(arena, 0, np.array([0.0, 0.9]), ok, hold)
    assert any("plan times" in v for v in late.violations)
    clean = check_period(arena, 0, np.array([0.0, 1.0]), ok, hold)
    assert clean.violations == ()


# ---------------------------------------------------------------- closed loop (analytic oracles)


def _guard_slack(xa, xd, c, va, vd, r, rho) -> float:
    """Attacker's arrival time minus the defender's guard time (>= 0: defender surely wins)."""
    t_d = max(0.0, float(np.linalg.norm(c - xd)) - (r - rho)) / vd
    t_a = (float(np.linalg.norm(c - xa)) - rho) / va
    return t_a - t_d


def _escape_margin(xa, xd, c, va, vd, r, rho) -> float:
    """min over the straight run of |p(t) - x_d| - v_d t - r (> 0: the straight attacker wins)."""
    L = float(np.linalg.norm(c - xa)) - rho
    t = np.linspace(0.0, L / va, 4001)
    p = xa + (va * t)[:, None] * ((c - xa) / np.linalg.norm(c - xa))
    return float(np.min(np.linalg.norm(p - xd, axis=1) - vd * t - r))


def _random_games(kind: str, count: int, seed: int):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        c = rng.uniform(3.0, 7.0, 2)
        r = float(rng.uniform(0.5, 1.0))
        rho = float(rng.choice([0.0, 0.3 * r]))
        vd = float(rng.choice([0.8, 1.0, 1.25]))
        xa, xd = rng.uniform(0.0, 10.0, 2), rng.uniform(0.0, 10.0, 2)
        if np.linalg.norm(xa - xd) <= r + 0.05 or np.linalg.norm(xa - c) <= rho + 0.05:
            continue
        args = (xa, xd, c, 1.0, vd, r, rho)
        if kind == "guard" and _guard_slack(*args) >= 0.05:
            out.append(args)
        if kind == "escape" and _escape_margin(*args) >= 0.02:
            out.append(args)
    return out


ATTACKER_POLICIES = (
    lambda: StraightAttacker(),
    lambda: EvasiveAttacker(headings=16),
    lambda: RandomAttacker(seed=11),
    lambda: AdversarialAttacker(headings=32),
)


@pytest.mark.slow
def test_guard_defender_wins_against_every_attacker_where_the_guard_criterion_holds() -> None:
    tau = 0.25
    played = 0
    for k, (xa, xd, c, va, vd, r, rho) in enumerate(_random_games("guard", 24, seed=21)):
        arena = make_arena(SQUARE, c, target_radius=rho, capture_radius=r, attacker_speed=va,
                           defender_speed=vd)
        ctrl = DefenderController(vd, tau, arena=arena)
        horizon = (float(np.linalg.norm(c - xa)) - rho) / va + 2.0
        st = SimSettings(tau=tau, substeps=4, horizon=horizon)
        for make in ATTACKER_POLICIES:
            attacker = make()
            play = simulate(arena, xa, xd, GuardDefender(ctrl, arena), attacker, st)
            assert play.winner == "defender", (k, attacker.name, play.outcome, play.end_time)
            assert play.violations == (), play.violations[:3]
            played += 1
    assert played == 96


@pytest.mark.slow
def test_straight_attacker_wins_against_every_defender_where_it_escapes_every_reach() -> None:
    tau = 0.25
    played = 0
    for k, (xa, xd, c, va, vd, r, rho) in enumerate(_random_games("escape", 30, seed=22)):
        arena = make_arena(SQUARE, c, target_radius=rho, capture_radius=r, attacker_speed=va,
                           defender_speed=vd)
        ctrl = DefenderController(vd, tau, arena=arena)
        st = SimSettings(tau=tau, substeps=4, horizon=20.0)
        defenders = [GuardDefender(ctrl, arena), ChaserDefender(ctrl, arena)]
        if k % 3 == 0:
            defenders.append(CellChaserDefender(ctrl, arena, h=0.1))
        for defender in defenders:
            play = simulate(arena, xa, xd, defender, StraightAttacker(), st)
            assert play.winner == "attacker", (k, type(defender).__name__, play.outcome)
            assert play.violations == (), play.violations[:3]
            assert play.end_time == pytest.approx((np.linalg.norm(c - xa) - rho) / va, abs=1e-9)
            played += 1
    assert played >= 70


def test_play_serializes_to_json_with_its_checks() -> None:
    arena = make_arena(SQUARE, (7.0, 6.0), target_radius=0.3, capture_radius=0.6,
                       attacker_speed=1.0, defender_speed=1.0)
    ctrl = DefenderController(1.0, 0.5, arena=arena)
    play = simulate(arena, np.array([1.0, 1.0]), np.array([9.0, 1.0]),
                    CellChaserDefender(ctrl, arena, h=0.25), EvasiveAttacker(),
                    SimSettings(tau=0.5, substeps=3, horizon=6.0))
    data = json.loads(json.dumps(play.to_json()))
    assert data["winner"] == play.winner and data["outcome"] in ("capture", "target", "timeout")
    assert all(data["checks"].values()) and len(data["solve_ms"]) == len(data["modes"]) >= 1
    assert set(data["modes"]) == {"cell"}
    assert len(data["times"]) == len(data["attacker"]) == len(data["defender"])
    assert data["times"][-1] == pytest.approx(data["end_time"])


def test_plot_and_gif_of_a_play_are_written(tmp_path) -> None:
    from reachavoid.viz.continuous import animate_play, plot_play, write_play

    arena = make_arena(SQUARE, [(6.6, 5.6), (7.4, 5.6), (7.4, 6.4), (6.6, 6.4)],
                       obstacles=[[(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]],
                       capture_radius=0.6, attacker_speed=1.0, defender_speed=1.0)
    ctrl = DefenderController(1.0, 0.5, arena=arena)
    play = simulate(arena, np.array([1.0, 1.0]), np.array([9.0, 1.0]),
                    GuardDefender(ctrl, arena), StraightAttacker(),
                    SimSettings(tau=0.5, substeps=2, horizon=12.0))
    assert play.violations == ()
    # Guard criterion for a polygon target of circumradius 0.57 <= r: the defender is
    # at the centre after |(7, 6) - (9, 1)| = 5.39 s (a free segment), the attacker
    # needs at least its distance 7.25 to the square.
    assert play.winner == "defender"
    fig = plot_play(play, arena, path=tmp_path / "play.png")
    assert fig.axes and (tmp_path / "play.png").stat().st_size > 1000
    gif = animate_play(play, arena, tmp_path / "play.gif", max_frames=8)
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    paths = write_play(play, arena, tmp_path / "out", stem="guard", gif=False)
    assert json.loads(paths["json"].read_text())["winner"] == "defender"
    assert paths["png"].exists() and "gif" not in paths
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # atomic: no temp left


# ---------------------------------------------------------------- closed loop around obstacles

OBSTACLES = (
    [(3.0, 3.0), (5.0, 3.0), (5.0, 5.0), (3.0, 5.0)],
    [(6.0, 6.5), (8.5, 6.5), (8.5, 7.0), (6.0, 7.0)],
)


def _geodesic(a: np.ndarray, b: np.ndarray) -> tuple[float, np.ndarray]:
    """Shortest path length and waypoints among the obstacles (own visibility graph, Dijkstra)."""
    from scipy.sparse.csgraph import dijkstra
    from shapely.geometry import LineString

    polys = [Polygon(o) for o in OBSTACLES]
    nodes = [np.asarray(a, float), np.asarray(b, float)]
    nodes += [np.array(v, float) for o in OBSTACLES for v in o]

    def visible(p: np.ndarray, q: np.ndarray) -> bool:
        seg = LineString([p, q])
        return not any(seg.relate_pattern(P, "T********") for P in polys)

    n = len(nodes)
    W = np.zeros((n, n))
    for i in range(n):
        for k in range(i + 1, n):
            if visible(nodes[i], nodes[k]):
                W[i, k] = W[k, i] = float(np.linalg.norm(nodes[i] - nodes[k])) or 1e-300
    dist, pred = dijkstra(W, indices=0, return_predecessors=True)
    route, j = [1], 1
    while j != 0:
        j = int(pred[j])
        route.append(j)
    return float(dist[1]), np.array([nodes[i] for i in route[::-1]])


def _obstacle_games(kind: str, count: int, seed: int):
    rng = np.random.default_rng(seed)
    free = [Polygon(o).buffer(0.05) for o in OBSTACLES]
    out = []
    while len(out) < count:
        c = rng.uniform(1.0, 9.0, 2)
        r, rho, vd = 0.8, 0.2, float(rng.choice([0.8, 1.0, 1.25]))
        xa, xd = rng.uniform(0.0, 10.0, 2), rng.uniform(0.0, 10.0, 2)
        if any(P.intersects(Point(c).buffer(rho + 0.05)) or P.contains(Point(xa))
               or P.contains(Point(xd)) for P in free):
            continue
        if np.linalg.norm(xa - xd) <= r + 0.05 or np.linalg.norm(xa - c) <= rho + 0.05:
            continue
        ga, path_a = _geodesic(xa, c)
        gd, _ = _geodesic(xd, c)
        if kind == "guard":
            # Lemma: the defender on its shortest path is within r - rho of c after
            # (gd - (r - rho))^+ / vd; the attacker needs >= (ga - rho) / va (disk free).
            if (ga - rho) / 1.0 - max(0.0, gd - (r - rho)) / vd >= 0.1:
                out.append((xa, xd, c, vd, r, rho))
        else:
            # The attacker along its shortest path stays out of every Euclidean reach.
            seg = np.linalg.norm(np.diff(path_a, axis=0), axis=1)
            s = np.linspace(0.0, ga - rho, 3001)
            cum = np.concatenate([[0.0], np.cumsum(seg)])
            P = np.column_stack([np.interp(s, cum, path_a[:, 0]), np.interp(s, cum, path_a[:, 1])])
            if np.min(np.linalg.norm(P - xd, axis=1) - vd * s - r) >= 0.05 and len(path_a) > 2:
                out.append((xa, xd, c, vd, r, rho))
    return out


@pytest.mark.slow
def test_closed_loop_around_obstacles_against_geodesic_criteria() -> None:
    tau = 0.25
    for k, (xa, xd, c, vd, r, rho) in enumerate(_obstacle_games("guard", 8, seed=31)):
        arena = make_arena(SQUARE, c, target_radius=rho, obstacles=OBSTACLES, capture_radius=r,
                           attacker_speed=1.0, defender_speed=vd)
        ctrl = DefenderController(vd, tau, arena=arena)
        st = SimSettings(tau=tau, substeps=3, horizon=_geodesic(xa, c)[0] + 1.0)
        attackers = [StraightAttacker(), EvasiveAttacker(headings=12), RandomAttacker(seed=k)]
        if k % 2 == 0:
            attackers.append(AdversarialAttacker(headings=16))
        for attacker in attackers:
            play = simulate(arena, xa, xd, GuardDefender(ctrl, arena), attacker, st)
            assert play.winner == "defender", (k, attacker.name, play.outcome, play.end_time)
            assert play.violations == (), play.violations[:3]
    for k, (xa, xd, c, vd, r, rho) in enumerate(_obstacle_games("escape", 8, seed=32)):
        arena = make_arena(SQUARE, c, target_radius=rho, obstacles=OBSTACLES, capture_radius=r,
                           attacker_speed=1.0, defender_speed=vd)
        ctrl = DefenderController(vd, tau, arena=arena)
        st = SimSettings(tau=tau, substeps=3, horizon=20.0)
        for defender in (GuardDefender(ctrl, arena), ChaserDefender(ctrl, arena)):
            play = simulate(arena, xa, xd, defender, StraightAttacker(), st)
            assert play.winner == "attacker", (k, type(defender).__name__, play.outcome)
            assert play.violations == (), play.violations[:3]
            assert play.end_time == pytest.approx(_geodesic(xa, c)[0] - rho, abs=1e-5)


def test_adversarial_bend_lookahead_keeps_the_guard_criterion_sound() -> None:
    # The one-bend lookahead only adds candidates; from guard-criterion starts it
    # must still lose (a quick re-check with the option on).
    for xa, xd, c, va, vd, r, rho in _random_games("guard", 4, seed=23):
        arena = make_arena(SQUARE, c, target_radius=rho, capture_radius=r, attacker_speed=va,
                           defender_speed=vd)
        ctrl = DefenderController(vd, 0.25, arena=arena)
        st = SimSettings(tau=0.25, substeps=2,
                         horizon=(float(np.linalg.norm(c - xa)) - rho) / va + 1.0)
        play = simulate(arena, xa, xd, GuardDefender(ctrl, arena),
                        AdversarialAttacker(headings=24, bend=True), st)
        assert play.winner == "defender" and play.violations == ()
