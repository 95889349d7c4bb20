"""The continuous game under the box speed bound |u_x|, |u_y| <= v (speed_bound="box").

1. The closed forms of reachavoid.continuous.model.boxbound against bisection (tests/continuous_box_oracle.py).
2. The abstraction is outer for the attacker: sampled box-bounded attacker runs of one
   period (corners of the velocity square included: Euclidean speed v sqrt(2)) end in
   stencil cells and touch the target only from cells with ``touch``.
3. The defender's box moves are feasible from every vertex of the source cell, with the
   box controller.
4. Soundness against the analytic box oracle: no certified defender win that a straight
   box-bounded run contradicts, over thousands of random pairs, v_d / v_a in {0.8, 1, 1.25};
   and the disk abstraction is NOT sound for box-bounded robots (the option matters).
5. Closed loop: the certified defender under the box bound against every attacker policy,
   with the box speed bound checked continuously.
6. Bad values: the field is named, the CLI prints one line and exits 2.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from continuous_box_oracle import (
    attacker_surely_wins,
    defender_surely_wins,
    linf_to_disk,
    straight_guard_time,
)
from continuous_cases import random_rectangle

from reachavoid.common.errors import SpecError
from reachavoid.continuous.model import boxbound as bb
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.result import solve_continuous

RATIOS = (0.8, 1.0, 1.25)


def _open(ratio: float, target=(5.0, 5.0), rho=0.3, r=0.6, res=20, **kw) -> ContinuousScenario:
    return ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), target=target, target_radius=rho,
                              attacker_speed=1.0, defender_speed=ratio, capture_radius=r,
                              attacker=(0.5, 0.5), defender=(9.5, 0.5), resolution=res,
                              speed_bound="box", **kw)


def test_closed_forms_match_bisection() -> None:
    rng = np.random.default_rng(0)
    c = np.array([0.3, -0.2])
    a = rng.uniform(0, 5, 200)
    edge = [np.column_stack([a, a]), np.column_stack([a + 0.4, a]), np.column_stack([a + 1.7, -a]),
            np.column_stack([a, np.zeros_like(a)])]  # the diagonal, the side/corner switch at a - b = rho
    x = np.vstack([rng.uniform(-5, 5, (3000, 2))] + [c + e for e in edge])
    for rho in (0.0, 0.4, 1.7):
        got = bb.point_target_distance_inf(x[:, 0], x[:, 1], _tshape(c, rho))
        hi, lo = linf_to_disk(x, c, rho)
        assert np.all(got <= hi + 1e-9) and np.all(got >= lo - 1e-9)
        for slack in (0.0, 0.5, 1.3):
            t = bb.point_guard_time_box(x[:, 0], x[:, 1], (0.3, -0.2), slack, 1.7)
            assert np.allclose(t, straight_guard_time(x, c, slack, 1.7), atol=1e-8)


def _tshape(c, rho):
    from reachavoid.continuous.model.geometry import TargetShape

    return TargetShape((float(c[0]), float(c[1])), float(rho), None, False)


def test_box_bounds_hold_over_sampled_points_of_the_box() -> None:
    """The box versions bound the point values: guard time from above, target distance from below."""
    rng = np.random.default_rng(1)
    lo = rng.uniform(-4, 4, (400, 2))
    boxes = np.hstack([lo, lo + rng.uniform(0.05, 1.5, (400, 2))])
    u = rng.uniform(0, 1, (400, 64, 2))
    u[:, :4] = [[0, 0], [1, 0], [0, 1], [1, 1]]  # the vertices too
    pts = boxes[:, None, :2] + u * (boxes[:, None, 2:] - boxes[:, None, :2])
    tg = _tshape((0.2, 0.1), 0.5)
    bt = bb.guard_time_box(boxes, tg.centre, 0.4, 1.3)
    pt = bb.point_guard_time_box(pts[..., 0], pts[..., 1], tg.centre, 0.4, 1.3)
    assert np.all(pt <= bt[:, None] + 1e-12)
    bd = bb.box_target_distance_inf(boxes, tg)
    pd = bb.point_target_distance_inf(pts[..., 0], pts[..., 1], tg)
    assert np.all(bd[:, None] <= pd + 1e-12)
    assert np.any(np.isclose(bd[:, None], pd).any(axis=1) & (bd > 0))  # attained (not a loose bound)


def _box_run(rng, start: np.ndarray, va: float, tau: float, legs: int = 4) -> np.ndarray:
    """A random box-bounded polyline over tau (velocities in the square, often at its corners)."""
    dt = tau / legs
    pts = [start]
    for _ in range(legs):
        u = rng.uniform(-1, 1, 2)
        if rng.random() < 0.5:
            u = np.sign(u)  # a corner of the velocity square: Euclidean speed va sqrt(2)
        pts.append(pts[-1] + va * dt * u)
    return np.array(pts)


@pytest.mark.parametrize("tau", [None, 0.37])
def test_attacker_stencil_and_touch_are_outer(tau) -> None:
    sc = _open(1.0, target=(4.1, 5.3), rho=0.35, r=0.9, res=16, **({"tau": tau} if tau else {}))
    res = solve_continuous(sc)
    ab, g = res.abstraction, res.abstraction.grid
    offs = {(int(a), int(b)) for a, b in ab.stencil}
    rng = np.random.default_rng(3)
    cells = np.nonzero(g.attacker)[0]
    near = cells[bb.box_target_distance_inf(g.boxes[cells], _tshape(sc.target, sc.target_radius))
                 <= 1.5 * sc.attacker_speed * ab.tau]
    touched = 0
    for k in range(3000):
        a = int(rng.choice(near if k % 2 else cells))
        b = g.boxes[a]
        start = b[:2] + rng.uniform(0, 1, 2) * (b[2:] - b[:2])
        run = _box_run(rng, start, sc.attacker_speed, ab.tau)
        if k % 4 == 1:  # straight along a diagonal toward the target: the corner of the L-inf reach
            run = start + np.outer(np.linspace(0, 1, 5), sc.attacker_speed * ab.tau * np.sign(
                np.array(sc.target) - start))
        end = run[-1]
        if not (0 <= end[0] <= 10 and 0 <= end[1] <= 10):
            continue
        for c in res.cells_of(end[0], end[1], "attacker"):
            if c >= 0:
                assert (c // g.nx - a // g.nx, c % g.nx - a % g.nx) in offs
        s = np.linspace(0, 1, 50)[:, None]
        dense = np.vstack([p + s * (q - p) for p, q in zip(run[:-1], run[1:])])
        if np.min(np.hypot(*(dense - np.array(sc.target)).T)) <= sc.target_radius:
            touched += 1
            assert ab.touch[a]
    assert touched > 20
    # the stencil is the L-inf one: it reaches the diagonal corner the disk stencil misses
    k = int(np.floor(sc.attacker_speed * ab.tau / g.h)) + 1
    assert (k, k) in offs


@pytest.mark.slow
def test_defender_box_moves_are_feasible_from_every_vertex() -> None:
    from reachavoid.continuous.control.closed_loop import arena_from_scenario, box_polygon
    from reachavoid.continuous.control.controller import DefenderController

    sc = ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), obstacles=[[(4, 4), (6, 4), (6, 6), (4, 6)]],
                            target=(7.0, 6.0), target_radius=0.3, attacker=(1.0, 1.0), defender=(9.0, 1.0),
                            capture_radius=0.6, resolution=16, speed_bound="box")
    res = solve_continuous(sc)
    ab, g = res.abstraction, res.abstraction.grid
    arena = arena_from_scenario(sc)
    assert arena.norm == "box"
    ctrl = DefenderController(sc.defender_speed, ab.tau, norm="box", arena=arena)
    R = sc.defender_speed * ab.tau
    rng = np.random.default_rng(5)
    diagonal = checked = 0
    for k, (di, dj) in enumerate(ab.moves):
        src = np.nonzero(ab.move_mask[k])[0]
        for d in rng.choice(src, min(1 + (k % 2), src.size), replace=False):
            c = int(d + di * g.nx + dj)
            source, dest = box_polygon(g.boxes[d]), box_polygon(g.boxes[c])
            for v in source:
                m = ctrl.move_to_cell(v, source, dest)
                q = m.end
                assert np.all(q >= g.boxes[c, :2] - 1e-9) and np.all(q <= g.boxes[c, 2:] + 1e-9)
                assert np.max(np.abs(q - v)) <= R * (1 + 1e-9)
                assert arena.segment_free(v, q)
                checked += 1
        diagonal += int(np.hypot(di, dj) * g.h > R)  # a move the disk bound does not allow
    assert checked > 100 and diagonal > 0


@pytest.mark.parametrize("ratio", RATIOS)
def test_no_certified_box_win_where_a_straight_box_run_escapes(ratio: float) -> None:
    rng = np.random.default_rng(int(ratio * 100) + 1)
    contradicted = agree = sure = escapes = total = 0
    for target, rho, r, res, kw in [((5.0, 5.0), 0.3, 0.6, 20, {}), ((7.3, 2.1), 0.0, 0.9, 16, {}),
                                    ((2.0, 8.0), 0.5, 1.2, 16, {"tau": 0.3})]:
        result = solve_continuous(_open(ratio, target, rho, r, res, **kw))
        n = 1200
        xa = rng.uniform(0, 10, (n, 2))
        xd = np.where(rng.random((n, 1)) < 0.5, rng.uniform(0, 10, (n, 2)),
                      np.asarray(target) + rng.normal(0, 2.0, (n, 2))).clip(0, 10)
        win = result.defender_wins(xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
        escape = attacker_surely_wins(xa, xd, target, rho, r, 1.0, ratio)
        surely = defender_surely_wins(xa, xd, target, rho, r, 1.0, ratio)
        assert not (surely & escape).any()  # the oracle is consistent
        contradicted += int((win & escape).sum())
        agree += int((win & surely).sum())
        sure += int(surely.sum())
        escapes += int(escape.sum())
        total += n
        assert escape.sum() > n / 10 and win.sum() > n / 10
    assert total >= 3600 and contradicted == 0
    assert agree >= 0.9 * sure  # the guard certificate with box times decides the sure wins


def test_the_disk_abstraction_is_unsound_for_box_robots() -> None:
    """The box attacker (diagonals at v sqrt(2)) refutes certified wins of the disk game: the option matters."""
    rng = np.random.default_rng(9)
    disk = solve_continuous(_open(1.0).with_options(speed_bound="disk"))
    xa, xd = rng.uniform(0, 10, (4000, 2)), rng.uniform(0, 10, (4000, 2))
    win = disk.defender_wins(xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
    escape = attacker_surely_wins(xa, xd, (5.0, 5.0), 0.3, 0.6, 1.0, 1.0)
    assert (win & escape).sum() > 10


def test_random_box_scenarios_never_contradict_the_escape() -> None:
    rng = np.random.default_rng(2027)
    checked = 0
    for _ in range(12):
        case = random_rectangle(rng, 18, speed_bound="box")
        res = solve_continuous(case.scenario)
        xa = rng.uniform((0, 0), (case.w, case.h), (500, 2))
        xd = rng.uniform((0, 0), (case.w, case.h), (500, 2))
        win = res.defender_wins(xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
        escape = attacker_surely_wins(xa, xd, case.target, case.rho, case.r, case.va, case.vd)
        assert not (win & escape).any(), case.scenario
        checked += int(escape.sum())
    assert checked > 500


def test_certified_box_defender_wins_in_closed_loop_against_every_attacker() -> None:
    from reachavoid.continuous.control.closed_loop import simulate_certified
    from reachavoid.continuous.control.policies import ATTACKERS

    sc = ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), obstacles=[[(4, 4), (6, 4), (6, 6), (4, 6)]],
                            target=(7.0, 6.0), target_radius=0.3, attacker=(1.0, 1.0), defender=(9.0, 1.0),
                            capture_radius=0.6, defender_speed=1.25, resolution=24, speed_bound="box")
    res = solve_continuous(sc)
    rng = np.random.default_rng(0)
    P = rng.uniform(0.0, 10.0, (4000, 4))
    P = P[np.hypot(P[:, 0] - P[:, 2], P[:, 1] - P[:, 3]) > 0.7]
    args = (P[:, 0], P[:, 1], P[:, 2], P[:, 3])
    game_only = np.nonzero(res.game_wins(*args) & ~res.start_certificate(*args))[0]
    guard = np.nonzero(res.start_certificate(*args))[0]
    assert len(game_only) >= 3 and len(guard) >= 1
    fast = 0.0
    for i in list(game_only[:3]) + list(guard[:1]):
        for name in ATTACKERS:
            play = simulate_certified(res, name, P[i, :2], P[i, 2:], seed=int(i), substeps=3, horizon=12.0)
            assert play.winner == "defender", (int(i), name, play.outcome, play.end_time)
            assert play.violations == (), play.violations[:3]
            step = np.diff(play.attacker, axis=0)
            dt = np.diff(play.times)
            ok = dt > 1e-9
            assert np.all(np.max(np.abs(step[ok]), axis=1) <= sc.attacker_speed * dt[ok] * (1 + 1e-6))
            if name == "diagonal":
                fast = max(fast, float(np.max(np.hypot(*step[ok].T) / dt[ok])))
    assert fast > 1.3 * sc.attacker_speed  # the diagonal attacker really ran faster than v in the Euclidean norm


def test_box_speed_is_checked_in_the_simulator() -> None:
    from reachavoid.continuous.control.closed_loop import arena_from_scenario
    from reachavoid.continuous.control.controller import DefenderController
    from reachavoid.continuous.control.simulate import check_period

    sc = _open(1.0)
    arena = arena_from_scenario(sc)
    ctrl = DefenderController(1.0, 1.0, norm="box", arena=arena)
    motion = ctrl.guard(np.array([9.0, 1.0]), np.array([5.0, 5.0]))
    assert np.allclose(motion.end, [8.0, 2.0])  # full box speed on the diagonal: sqrt(2) per period
    diag = check_period(arena, 0, np.array([0.0, 1.0]), np.array([[1.0, 1.0], [2.0, 2.0]]), motion)
    assert diag.violations == ()
    over = check_period(arena, 0, np.array([0.0, 1.0]), np.array([[1.0, 1.0], [2.1, 1.5]]), motion)
    assert any("attacker: speed" in v for v in over.violations)


def _spec(tmp_path: Path, body: str) -> Path:
    p = tmp_path / "bad.py"
    p.write_text(f"from reachavoid import ContinuousScenario\nscenario = ContinuousScenario({body})\n")
    return p


@pytest.mark.parametrize("value", ["'hex'", "2", "None", "'Box'"])
def test_bad_speed_bound_is_one_line_exit_2(tmp_path: Path, capsys, value: str) -> None:
    from reachavoid import load_spec
    from reachavoid.cli import main

    spec = _spec(tmp_path, "domain=(0, 0, 10, 10), target=(5.0, 5.0), attacker=(1.0, 1.0), "
                           f"defender=(9.0, 1.0), speed_bound={value}")
    with pytest.raises(SpecError) as exc:
        load_spec(spec)
    assert exc.value.field == "speed_bound" and exc.value.source == str(spec)
    assert main(["synth", str(spec)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("reachavoid: error:") and "field 'speed_bound'" in err and "\n" not in err
    assert "'disk'" in err and "'box'" in err


@pytest.mark.parametrize("ratio", RATIOS)
def test_polygon_target_box_wins_never_contradict_the_escape(ratio: float) -> None:
    """A convex polygon target: the tool's L-inf bound is dist_2 / sqrt(2); the oracle samples the run."""
    from continuous_box_oracle import attacker_surely_wins_polygon

    V = [(6.0, 5.5), (7.2, 5.8), (6.8, 6.9)]
    sc = ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), target=V, attacker=(1.0, 1.0), defender=(9.0, 1.0),
                            capture_radius=0.9, defender_speed=ratio, resolution=20, speed_bound="box")
    res = solve_continuous(sc)
    rng = np.random.default_rng(int(ratio * 10))
    xa = rng.uniform(0, 10, (3000, 2))
    xd = np.where(rng.random((3000, 1)) < 0.5, rng.uniform(0, 10, (3000, 2)),
                  np.array([6.7, 6.1]) + rng.normal(0, 2.0, (3000, 2))).clip(0, 10)
    win = res.defender_wins(xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
    escape = attacker_surely_wins_polygon(xa, xd, V, sc.capture_radius, 1.0, ratio)
    assert escape.sum() > 300 and win.sum() > 300
    assert not (win & escape).any()


def test_tight_guard_under_the_box_bound_in_closed_loop() -> None:
    """Both robots on the target's diagonal, on opposite sides: the guard lemma is tight there.

    The attacker at c - (4, 4) needs the L-inf time 4 - 0.3 / sqrt(2) = 3.788; the
    defender at c + (a, a) is within r - rho = 0.3 of c from a - 0.3 / sqrt(2) on.
    Certified at a = 3.97 and the certified defender beats the diagonal run; at
    a = 4.03 not certified, and the diagonal run does beat the guard (it enters the
    disk 0.642 > r from the defender).
    """
    from reachavoid.continuous.control.closed_loop import arena_from_scenario, simulate_certified
    from reachavoid.continuous.control.controller import DefenderController
    from reachavoid.continuous.control.policies import DiagonalAttacker, GuardDefender
    from reachavoid.continuous.control.simulate import SimSettings, simulate

    sc = _open(1.0, target=(5.0, 5.0), rho=0.3, r=0.6, res=24)
    res = solve_continuous(sc)
    xa = np.array([1.0, 1.0])
    ok, late = np.array([8.97, 8.97]), np.array([9.03, 9.03])
    assert bool(res.defender_wins(*xa, *ok)) and not bool(res.defender_wins(*xa, *late))
    for name in ("diagonal", "straight", "adversarial"):
        play = simulate_certified(res, name, xa, ok, substeps=4, horizon=8.0)
        assert play.winner == "defender" and play.violations == (), (name, play.outcome)
    arena = arena_from_scenario(sc)
    tau = res.abstraction.tau
    guard = GuardDefender(DefenderController(1.0, tau, norm="box", arena=arena), arena)
    play = simulate(arena, xa, late, guard, DiagonalAttacker(), SimSettings(tau=tau, substeps=4, horizon=8.0))
    assert play.winner == "attacker" and play.violations == ()
