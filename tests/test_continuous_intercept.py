"""The interception certificate (docs/SEMANTICS.md, "Interception (dominance regions)").

Known answers come from analysis written here, not from the module: the straight-run
bound (a certified pair must have (|x - x_d| - r) / v_d <= |x - x_a| / v_a at every
target point x, else the attacker running straight to x wins), Isaacs' point-capture
dominance AP0 (bisector / Apollonius disk, written from the textbook formulas), and
closed-loop plays in the continuous-time simulator against every attacker policy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reachavoid.continuous.control.closed_loop import arena_from_scenario
from reachavoid.continuous.control.intercept import (
    InterceptDefender,
    closing_rate,
    project_convex,
    project_path,
)
from reachavoid.continuous.control.policies import ATTACKERS
from reachavoid.continuous.control.simulate import SimSettings, simulate
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.dominance import dominance_slack, intercept_data, point_intercept

SQUARE = (0.0, 0.0, 10.0, 10.0)


def _sc(vd: float, r: float, rho: float = 0.3, tau: float = 0.05, **kw) -> ContinuousScenario:
    opts = dict(domain=SQUARE, target=(7.0, 6.0), target_radius=rho, attacker=(1.0, 1.0),
                defender=(7.0, 6.0), capture_radius=r, defender_speed=vd, resolution=16, tau=tau)
    opts.update(kw)
    return ContinuousScenario(**opts)


def _target_points(sc: ContinuousScenario) -> np.ndarray:
    """Points covering the target: its boundary densely, and its interior."""
    if sc.target_is_polygon:
        v = np.asarray(sc.target, float)
        w = np.roll(v, -1, axis=0)
        s = np.linspace(0, 1, 200)[:, None, None]
        return (v + s * (w - v)).reshape(-1, 2)
    t = np.linspace(0, 2 * math.pi, 720, endpoint=False)
    pts = [np.column_stack([np.cos(t), np.sin(t)]) * rr for rr in (sc.target_radius, sc.target_radius / 2, 0.0)]
    return np.vstack(pts) + np.asarray(sc.target)


def _straight_run_bound(sc: ContinuousScenario, P: np.ndarray) -> np.ndarray:
    """No target point is reached by a straight-running attacker before the defender can be within r."""
    X = _target_points(sc)
    ta = np.hypot(X[None, :, 0] - P[:, None, 0], X[None, :, 1] - P[:, None, 1]) / sc.attacker_speed
    td = (np.hypot(X[None, :, 0] - P[:, None, 2], X[None, :, 1] - P[:, None, 3]) - sc.capture_radius) \
        / sc.defender_speed
    return np.all(td <= ta, axis=1)


def _ap0(sc: ContinuousScenario, P: np.ndarray) -> np.ndarray:
    """Isaacs' point-capture dominance of a disk target (bisector for equal speeds, else Apollonius)."""
    xa, ya, xd, yd = P.T
    (cx, cy), rho = sc.target, sc.target_radius
    al = sc.attacker_speed / sc.defender_speed
    if al == 1:
        lhs = (xa - xd) * cx + (ya - yd) * cy + np.hypot(xa - xd, ya - yd) * rho
        return lhs < (xa ** 2 + ya ** 2 - xd ** 2 - yd ** 2) / 2
    ox, oy = (xa - al * al * xd) / (1 - al * al), (ya - al * al * yd) / (1 - al * al)
    return np.hypot(ox - cx, oy - cy) > al * np.hypot(xa - xd, ya - yd) / (1 - al * al) + rho


def _pairs(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(0.0, 10.0, (n, 4))


@pytest.mark.parametrize("vd", [1.0, 1.25, 1.5])
@pytest.mark.parametrize("r,rho", [(0.3, 0.3), (0.6, 0.7), (0.06, 0.3)])
def test_certified_pairs_never_exceed_the_straight_run_bound(vd: float, r: float, rho: float) -> None:
    sc = _sc(vd, r, rho)
    P = _pairs(3000, 11)
    ok = point_intercept(sc, 0.05, *P.T)
    assert ok.sum() > 300
    assert np.all(_straight_run_bound(sc, P[ok]))


def test_polygon_target_never_exceeds_the_straight_run_bound() -> None:
    sc = _sc(1.25, 0.3, 0.0, target=((6.5, 5.5), (7.8, 5.9), (7.2, 6.8), (6.4, 6.4)))
    P = _pairs(3000, 12)
    ok = point_intercept(sc, 0.05, *P.T)
    assert ok.sum() > 300
    assert np.all(_straight_run_bound(sc, P[ok]))


@pytest.mark.parametrize("vd", [1.0, 1.25, 1.5])
def test_small_capture_radius_certifies_most_of_isaacs_region(vd: float) -> None:
    # r = 0.05 > v_a tau = 0.025: the virtual capture radius is just under 0.025
    sc = _sc(vd, 0.05, 0.3, tau=0.025)
    P = _pairs(4000, 13)
    ok = point_intercept(sc, 0.025, *P.T)
    ap0 = _ap0(sc, P)
    assert (ok & ap0).sum() >= 0.95 * ap0.sum()
    assert np.all(_straight_run_bound(sc, P[ok]))


@pytest.mark.parametrize("change", [dict(capture_radius=0.05, defender_speed=1.0), dict(defender_speed=0.9),
                                    dict(speed_bound="box")])
def test_limits_claim_nothing(change: dict) -> None:
    # r = v_a tau exactly at equal speeds (a tie); a slower defender; the box bound
    sc = _sc(1.25, 0.3).with_options(**change)
    P = _pairs(500, 14)
    assert not point_intercept(sc, 0.05, *P.T).any()


def test_dash_mode_applies_exactly_when_the_defender_is_faster() -> None:
    from reachavoid.continuous.solve.dominance import mode_holds

    P = _pairs(2000, 22)
    for vd, dash in ((1.0, False), (1.25, True), (1.5, True)):
        sc = _sc(vd, 0.05)  # r = v_a tau: the direct mode's capture would be a tie
        assert not mode_holds(sc, 0.05, *P.T, "direct").any()
        assert intercept_data(sc, 0.05, "dash").applicable == dash
        ok = mode_holds(sc, 0.05, *P.T, "dash")
        assert (ok.sum() > 500) == dash
        assert np.all(_straight_run_bound(sc, P[ok]))
        if dash:  # the dash mode keeps 3 sigma from the target: it is inside the direct mode's region for r' > r
            bigger = mode_holds(sc.with_options(capture_radius=0.2), 0.05, *P.T, "direct")
            assert np.all(bigger[ok])


@pytest.mark.parametrize("vd,r,tau", [(10.0, 0.1, 0.05), (20.0, 0.06, 0.1), (3.0, 0.3, 0.3)])
def test_very_fast_defender_dash_never_exceeds_the_straight_run_bound(vd: float, r: float, tau: float) -> None:
    from reachavoid.continuous.solve.dominance import mode_holds

    sc = _sc(vd, r, 0.3, tau=tau)
    assert intercept_data(sc, tau, "dash").r_virtual > r  # the dash reaches beyond the capture radius
    P = _pairs(3000, 24)
    ok = mode_holds(sc, tau, *P.T, "dash")
    assert ok.sum() > 1000 and np.all(_straight_run_bound(sc, P[ok]))


@pytest.mark.parametrize("vd", [1.25, 1.5, 4.0])
def test_dash_mode_wins_in_closed_loop_when_r_equals_v_a_tau(vd: float) -> None:
    sc = _sc(vd, 0.1, 0.3, tau=0.1)
    P = _pairs(400, 23)
    ok = np.nonzero(point_intercept(sc, sc.tau, *P.T))[0]
    for start in (P[ok[0]], _border_pair(sc, P[ok[1]])):
        slacks = _play_all(sc, start, horizon=8.0)
        print(f"dash mode, v_d/v_a = {vd}: start {np.round(start, 4).tolist()}, least slack {min(slacks):.3g}")


def test_obstacle_in_the_defenders_region_is_refused() -> None:
    wall = ((4.0, 2.0), (4.3, 2.0), (4.3, 8.0), (4.0, 8.0))
    free = _sc(1.25, 0.3)
    walled = free.with_options(obstacles=(wall,))
    P = _pairs(1500, 15)
    P = P[~((P[:, 0] > 3.9) & (P[:, 0] < 4.4) & (P[:, 1] > 1.9) & (P[:, 1] < 8.1))]
    P = P[~((P[:, 2] > 3.9) & (P[:, 2] < 4.4) & (P[:, 3] > 1.9) & (P[:, 3] < 8.1))]
    a, b = point_intercept(free, 0.05, *P.T), point_intercept(walled, 0.05, *P.T)
    assert np.all(a >= b) and (a & ~b).sum() > 20
    # a pair with the wall between defender and attacker, right on the defender's path, is refused
    assert bool(point_intercept(free, 0.05, 2.0, 5.0, 5.0, 5.0))
    assert not bool(point_intercept(walled, 0.05, 2.0, 5.0, 5.0, 5.0))


def test_closing_rate_and_projection() -> None:
    rng = np.random.default_rng(16)
    for _ in range(200):
        e = rng.normal(size=2)
        e /= np.linalg.norm(e)
        u = rng.normal(size=2)
        u *= rng.uniform(0, 1.0) / np.linalg.norm(u)
        lam = closing_rate(u, e, 1.0)
        assert lam >= 0 and abs(np.linalg.norm(u + lam * e) - 1.0) < 1e-12
    dom = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    for _ in range(20):
        P = rng.uniform(-5, 15, (2, 2))
        T, X = project_path(np.array([0.0, 1.0]), P, dom)
        s = np.linspace(0, 1, 201)
        dense = np.array([project_convex(P[0] + v * (P[1] - P[0]), dom) for v in s])
        interp = np.column_stack([np.interp(s, T, X[:, 0]), np.interp(s, T, X[:, 1])])
        assert np.max(np.abs(dense - interp)) < 1e-9
        assert np.all(np.linalg.norm(np.diff(X, axis=0), axis=1) <= np.diff(T) * np.linalg.norm(P[1] - P[0]) + 1e-12)


def _border_pair(sc: ContinuousScenario, P: np.ndarray) -> np.ndarray:
    """A certified pair on the border of the certified set: bisect the attacker toward the target."""
    a, d = P[:2], P[2:]
    lo, hi = 0.0, 1.0
    tgt = np.asarray(sc.target, float)
    assert bool(point_intercept(sc, sc.tau, *a, *d)) and not bool(point_intercept(sc, sc.tau, *tgt, *d))
    for _ in range(40):
        mid = (lo + hi) / 2
        if bool(point_intercept(sc, sc.tau, *(a + mid * (tgt - a)), *d)):
            lo = mid
        else:
            hi = mid
    return np.concatenate([a + lo * (tgt - a), d])


class _Feint:
    """Feints that exploit the one-period lag: full speed, heading switched every period.

    Headings alternate between +-``angle`` off the direction to the target (a zigzag) for
    ``zig`` periods, then it runs straight at the target; ``angle`` > 90 degrees first
    backs away (a feint), then dashes.
    """

    def __init__(self, angle: float, zig: int) -> None:
        self.angle, self.zig, self.k, self.name = angle, zig, 0, f"feint{angle:g}/{zig}"

    def plan(self, view):  # noqa: ANN001, ANN201 - the simulator's AttackerPolicy protocol
        ar = view.arena
        x = view.attacker
        g = ar.target_centre - x
        base = math.atan2(g[1], g[0])
        turn = math.radians(self.angle) * (1 if self.k % 2 == 0 else -1) if self.k < self.zig else 0.0
        self.k += 1
        h = np.array([math.cos(base + turn), math.sin(base + turn)])
        t0, t1 = float(view.times[0]), float(view.times[-1])
        end = x + ar.attacker_speed * (t1 - t0) * h
        if not ar.in_domain(end):
            end = x
        return np.array([t0, t1]), np.array([x, end])


def _attackers() -> list:
    out = [ATTACKERS[n](seed=3) if n == "random" else ATTACKERS[n]() for n in ATTACKERS]
    return out + [_Feint(60.0, 1000), _Feint(150.0, 3), _Feint(89.0, 1000)]


def _play_all(sc: ContinuousScenario, start: np.ndarray, horizon: float) -> list[float]:
    arena = arena_from_scenario(sc)
    slacks = []
    for pol in _attackers():
        name = pol.name
        dfn = InterceptDefender(sc, sc.tau)
        play = simulate(arena, start[:2], start[2:], dfn, pol, SimSettings(tau=sc.tau, substeps=2, horizon=horizon))
        assert play.winner == "defender", (name, start.tolist(), play.outcome, play.end_time)
        assert play.violations == (), play.violations[:2]
        assert min(dfn.slacks) >= dfn.slacks[0] - 1e-9 >= -1e-9
        slacks.append(min(dfn.slacks))
    return slacks


@pytest.mark.parametrize("vd", [1.0, 1.25, 1.5])
def test_border_starts_win_in_closed_loop_against_every_attacker(vd: float) -> None:
    sc = _sc(vd, 0.3, 0.3, tau=0.1)  # rho = r: the guard lemma's tie case
    P = _pairs(400, 17)
    ok = np.nonzero(point_intercept(sc, sc.tau, *P.T))[0]
    start = _border_pair(sc, P[ok[0]])
    slacks = _play_all(sc, start, horizon=8.0)
    print(f"v_d/v_a = {vd}: border start {np.round(start, 4).tolist()}, least dominance slack kept "
          f"{min(slacks):.3g} (the start's {float(dominance_slack(sc, sc.tau, *start)):.3g})")


def test_result_and_certified_defender_use_interception() -> None:
    from reachavoid.continuous.control.closed_loop import simulate_certified
    from reachavoid.continuous.solve.result import solve_continuous

    res = solve_continuous(_sc(1.25, 0.3, 0.3, tau=0.1))
    P = _pairs(400, 18)
    ic = point_intercept(res.scenario, 0.1, *P.T)
    assert np.all(res.defender_wins(*P.T) >= ic)
    i = int(np.nonzero(ic & ~res.game_wins(*P.T))[0][0])
    assert res.defender_action(*P[i]).mode == "intercept"
    play = simulate_certified(res, "straight", P[i, :2], P[i, 2:], substeps=2, horizon=8.0)
    assert play.winner == "defender" and set(play.modes) == {"intercept"} and play.violations == ()


def test_scenario_constants() -> None:
    d = intercept_data(_sc(1.25, 0.3), 0.05)
    assert d.alpha == 0.8 and d.sigma == 0.05 and d.margin > 0
    assert abs(d.r_virtual - (0.3 - 0.05 - d.margin)) < 1e-15 and d.applicable


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["inner", "border"])
@pytest.mark.parametrize("vd", [1.0, 1.25, 1.5])
def test_sweep_closed_loop_from_certified_and_border_starts(vd: float, kind: str) -> None:
    sc = _sc(vd, 0.3, 0.3, tau=0.05)
    P = _pairs(2000, 19)
    ok = np.nonzero(point_intercept(sc, sc.tau, *P.T))[0]
    starts = [P[i] for i in ok[:2]] if kind == "inner" else [_border_pair(sc, P[i]) for i in ok[2:4]]
    least = min(min(_play_all(sc, s, horizon=8.0)) for s in starts)
    print(f"v_d/v_a = {vd}: {len(starts)} {kind} starts x {len(_attackers())} attackers, least slack {least:.3g}")


def test_closed_loop_around_an_obstacle() -> None:
    block = ((4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0))
    sc = _sc(1.25, 0.6, 0.3, tau=0.1, obstacles=(block,))
    P = _pairs(3000, 20)
    from reachavoid.continuous.model.geometry import in_free_space

    P = P[in_free_space(sc, P[:, 0], P[:, 1]) & in_free_space(sc, P[:, 2], P[:, 3])]
    ok = point_intercept(sc, sc.tau, *P.T)
    free = point_intercept(sc.with_options(obstacles=()), sc.tau, *P.T)
    assert np.all(free >= ok) and ok.sum() >= 20 and (free & ~ok).sum() >= 20
    arena = arena_from_scenario(sc)
    for i in np.nonzero(ok)[0][:3]:
        for pol in (ATTACKERS["straight"](), ATTACKERS["adversarial"](), _Feint(60.0, 1000)):
            dfn = InterceptDefender(sc, sc.tau)
            play = simulate(arena, P[i, :2], P[i, 2:], dfn, pol, SimSettings(tau=sc.tau, substeps=2, horizon=6.0))
            assert play.winner == "defender" and play.violations == (), (pol.name, play.outcome, play.violations[:2])


def test_certified_defender_switches_to_interception_during_the_game() -> None:
    from reachavoid.continuous.control.closed_loop import CertifiedDefender
    from reachavoid.continuous.control.controller import DefenderController
    from reachavoid.continuous.control.simulate import Observation
    from reachavoid.continuous.solve.result import solve_continuous

    res = solve_continuous(_sc(1.25, 0.3, 0.2, tau=0.1))  # rho < r - slack: the game certifies states
    P = _pairs(400, 21)
    i = int(np.nonzero(point_intercept(res.scenario, 0.1, *P.T) & res.game_wins(*P.T))[0][0])
    arena = arena_from_scenario(res.scenario)
    dfn = CertifiedDefender(res, DefenderController(arena.defender_speed, 0.1, arena=arena), arena)
    dfn.cell = int(next(d for d in res.cells_of(P[i, 2], P[i, 3], "defender").ravel() if d >= 0))  # mid-game
    motion = dfn(Observation(7, 0.7, P[i, :2].copy(), P[i, 2:].copy()))
    assert motion.mode == "intercept" and dfn.actions == ["intercept"] and dfn.intercept is not None
    assert motion.times[0] == 0.7 and abs(motion.times[-1] - 0.8) < 1e-12


def test_phantom_leaving_the_domain_is_projected_and_still_wins() -> None:
    # found by a search over certified pairs: attacker in a corner, defender by the wall,
    # an attacker zigzagging at 100 degrees off its heading pushes the phantom out of the square
    sc = _sc(1.0, 0.3, 0.3, tau=0.1)
    start = _pairs(3000, 8)[31]
    assert bool(point_intercept(sc, 0.1, *start))
    dfn = InterceptDefender(sc, 0.1)
    play = simulate(arena_from_scenario(sc), start[:2], start[2:], dfn, _Feint(100.0, 1000),
                    SimSettings(tau=0.1, substeps=2, horizon=10.0))
    assert dfn.projected > 0
    assert play.winner == "defender" and play.violations == ()


@pytest.mark.slow
@pytest.mark.parametrize("vd", [1.25, 1.5])
def test_sweep_dash_mode_at_r_equal_v_a_tau(vd: float) -> None:
    sc = _sc(vd, 0.05, 0.3, tau=0.05)  # the measured configuration: r = v_a tau
    P = _pairs(400, 23)
    ok = np.nonzero(point_intercept(sc, sc.tau, *P.T))[0]
    starts = [P[i] for i in ok[:2]] + [_border_pair(sc, P[i]) for i in ok[2:4]]
    least = min(min(_play_all(sc, s, horizon=8.0)) for s in starts)
    print(f"dash mode, v_d/v_a = {vd}: {len(starts)} starts x {len(_attackers())} attackers, least slack {least:.3g}")
