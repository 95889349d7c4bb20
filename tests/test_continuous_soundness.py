"""Soundness of the certified defender wins of the continuous game.

1. Against the analytic oracle (tests/continuous_oracle.py): no certified win
   where the attacker's straight run provably escapes, over >= 10,000 random start
   pairs, speed ratios v_d / v_a in {0.8, 1, 1.25}, several targets and radii.
2. Closed loop: the synthesized strategy, run in continuous time with the simplest
   controller the theorem allows (straight to the nearest point of the chosen box),
   keeps the state winning at every sampling instant and never lets an attacker
   (straight, random, greedy evasive) enter the target uncaptured.
"""

from __future__ import annotations

import numpy as np
import pytest
from continuous_cases import random_rectangle
from continuous_oracle import attacker_surely_wins, defender_surely_wins
from scenarios import some_slow
from shapely.geometry import LineString, Polygon
from shapely.ops import unary_union

from reachavoid.continuous.model.geometry import defender_move_ok, slack
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.result import solve_continuous

RATIOS = (0.8, 1.0, 1.25)


def _open(ratio: float, target: tuple[float, float], rho: float, r: float, res: int, **kw) -> ContinuousScenario:
    return ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), target=target, target_radius=rho,
                              attacker_speed=1.0, defender_speed=ratio, capture_radius=r,
                              attacker=(0.5, 0.5), defender=(9.5, 0.5), resolution=res, **kw)


@pytest.mark.parametrize("ratio", RATIOS)
def test_no_certified_win_where_the_straight_run_escapes(ratio: float) -> None:
    rng = np.random.default_rng(int(ratio * 100))
    total = contradicted = agree = 0
    for target, rho, r, res, kw in [((5.0, 5.0), 0.3, 0.6, 24, {}), ((7.3, 2.1), 0.0, 0.9, 16, {}),
                                    ((2.0, 8.0), 0.5, 1.2, 20, {"cells_per_period": 4.0}),
                                    ((6.1, 6.7), 0.2, 0.5, 16, {"tau": 0.15})]:
        res_ = solve_continuous(_open(ratio, target, rho, r, res, **kw))
        n = 1200
        xa = rng.uniform(0, 10, (n, 2))
        xd = np.where(rng.random((n, 1)) < 0.5, rng.uniform(0, 10, (n, 2)),
                      np.asarray(target) + rng.normal(0, 2.0, (n, 2))).clip(0, 10)
        win = res_.defender_wins(xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
        escape = attacker_surely_wins(xa, xd, target, rho, r, 1.0, ratio)
        contradicted += int((win & escape).sum())
        agree += int((win & defender_surely_wins(xa, xd, target, rho, r, 1.0, ratio)).sum())
        total += n
        assert escape.sum() > n / 10 and win.sum() > n / 10  # both outcomes occur
    assert total >= 4800 and contradicted == 0
    assert agree > 0


@pytest.mark.parametrize("ratio", RATIOS)
def test_no_certified_win_where_a_free_straight_run_escapes(ratio: float) -> None:
    """With obstacles the escape is a valid reference when the attacker's segment to the target is free."""
    sc = ContinuousScenario(**WALLED, defender_speed=ratio, resolution=24)
    res = solve_continuous(sc)
    blocked = unary_union([Polygon(o) for o in sc.obstacles])
    rng = np.random.default_rng(11)
    xa, xd = rng.uniform(0, 10, (4000, 2)), rng.uniform(0, 10, (4000, 2))
    free = ~np.array([blocked.relate_pattern(LineString([p, sc.target]), "T********") for p in xa])
    free &= res.in_free_space(xd[:, 0], xd[:, 1]) & res.in_free_space(xa[:, 0], xa[:, 1])
    xa, xd = xa[free], xd[free]
    win = res.defender_wins(xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
    escape = attacker_surely_wins(xa, xd, sc.target, sc.target_radius, sc.capture_radius, 1.0, ratio)
    assert escape.sum() > 100 and win.sum() > 100
    assert not (win & escape).any()


def _seg_point_dist(p: np.ndarray, q: np.ndarray, c: np.ndarray) -> float:
    d = q - p
    t = 0.0 if not d.any() else float(np.clip(np.dot(c - p, d) / np.dot(d, d), 0, 1))
    return float(np.linalg.norm(p + t * d - c))


def _attacker_step(policy: str, xa, xd, c, va, dt, rng, blocked=None):
    if policy == "straight":
        heading = c - xa
    elif policy == "random":
        heading = rng.normal(size=2)
    else:  # greedy evasive: the heading that best trades distance to the target against the defender's
        angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        cand = xa + va * dt * np.stack([np.cos(angles), np.sin(angles)], 1)
        score = np.linalg.norm(cand - c, axis=1) - 0.7 * np.linalg.norm(cand - xd, axis=1)
        heading = cand[np.argmin(score)] - xa
    n = np.linalg.norm(heading)
    step = va * dt * heading / n if n > 0 else heading
    step = step if np.linalg.norm(step) <= np.linalg.norm(c - xa) else c - xa
    new = np.clip(xa + step, 0.0, 10.0)
    if blocked is not None and blocked.relate_pattern(LineString([xa, new]), "T********"):
        return xa  # it would enter an obstacle: it waits
    return new


def _first_action(res, xa, xd):
    """The game's action and defender cell from cells containing the points (no start certificate)."""
    for a in res.cells_of(*xa, "attacker"):
        for d in res.cells_of(*xd, "defender"):
            if a >= 0 and d >= 0 and res.in_win(a, d):
                return res.defender_move(int(a), int(d)), int(d)
    raise AssertionError("not a game win")


def _play(res, xa, xd, policy, rng, periods=120, sub=12) -> str:
    sc = res.scenario
    c = np.array(sc.target)
    tau = res.abstraction.tau
    blocked = unary_union([Polygon(o) for o in sc.obstacles]) if sc.obstacles else None
    action, d = _first_action(res, xa, xd)
    guard = action.mode == "guard"
    for _ in range(periods):
        if guard:
            aim = c
        elif action.mode == "captured":
            assert np.linalg.norm(xa - xd) <= sc.capture_radius
            return "captured"
        else:
            b = np.array(action.box)
            aim = np.clip(xd, b[:2], b[2:])
            assert np.linalg.norm(aim - xd) <= sc.defender_speed * tau + 1e-9
        vel = (aim - xd) / tau if not guard else (aim - xd) / max(np.linalg.norm(aim - xd) / sc.defender_speed, tau)
        for _ in range(sub):
            na = _attacker_step(policy, xa, xd, c, sc.attacker_speed, tau / sub, rng, blocked)
            nd = xd + vel * tau / sub if not guard or np.linalg.norm(aim - xd) > np.linalg.norm(vel) * tau / sub \
                else aim
            if np.linalg.norm(na - nd) <= sc.capture_radius:
                return "captured"
            if _seg_point_dist(xa, na, c) <= sc.target_radius:
                return "attacker"
            if blocked is not None:
                assert not blocked.relate_pattern(LineString([xd, nd]), "T********"), "defender hit an obstacle"
            xa, xd = na, nd
        if not guard:
            assert defender_move_ok(res.abstraction.grid.boxes[d], action.box, sc.defender_speed, tau,
                                    sc.obstacles, slack=slack(sc)), "the strategy chose an illegal move"
            d = action.cell
            cells = [int(a) for a in res.cells_of(*xa, "attacker") if a >= 0]
            assert cells, "the attacker left every attacker cell"
            assert all(bool(res.in_win(a, d)) for a in cells), "the state left the winning set"
            action = res.defender_move(cells[-1], d)
            guard = action.mode == "guard"
    return "timeout"


WALLED = dict(domain=(0.0, 0.0, 10.0, 10.0), obstacles=[[(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)],
                                                    [(1.0, 6.5), (3.0, 6.5), (3.0, 7.0), (1.0, 7.0)]],
              target=(7.0, 6.0), target_radius=0.3, capture_radius=0.8, attacker=(1.0, 1.0), defender=(3.0, 5.0))


@pytest.mark.parametrize("ratio", some_slow(RATIOS, 1))
def test_closed_loop_strategy_never_loses(ratio: float) -> None:
    res = solve_continuous(ContinuousScenario(**WALLED, defender_speed=ratio, resolution=24))
    rng = np.random.default_rng(7)
    xa, xd = rng.uniform(0, 10, (6000, 2)), rng.uniform(0, 10, (6000, 2))
    game = res.game_wins(xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
    moving = [k for k in np.nonzero(game)[0] if _first_action(res, xa[k], xd[k])[0].mode == "move"]
    pick = moving[:10]  # starts where the game's moves, not a certificate, decide the first periods
    assert len(pick) == 10
    outcomes = [_play(res, xa[k].copy(), xd[k].copy(), pol, rng) for k in pick
                for pol in ("straight", "random", "greedy")]
    assert "attacker" not in outcomes
    assert outcomes.count("captured") > 0


def test_random_open_scenarios_never_contradict_the_escape() -> None:
    """Random rectangles, targets, radii, speeds, resolutions and periods (small grids)."""
    rng = np.random.default_rng(2026)
    checked = 0
    for _ in range(24):
        case = random_rectangle(rng, 22)  # stencils wider than the grid too
        res = solve_continuous(case.scenario)
        xa = rng.uniform((0, 0), (case.w, case.h), (600, 2))
        xd = rng.uniform((0, 0), (case.w, case.h), (600, 2))
        win = res.defender_wins(xa[:, 0], xa[:, 1], xd[:, 0], xd[:, 1])
        escape = attacker_surely_wins(xa, xd, case.target, case.rho, case.r, case.va, case.vd)
        assert not (win & escape).any(), case.scenario
        checked += int(escape.sum())
    assert checked > 1000
