"""Margins that survive a real loop: every certificate keeps the slack delta (docs/SEMANTICS.md, "Slack").

The closed loop counts a capture only at distance <= r - delta / 2 (strict check of
``simulate_certified``), so a certified defender that keeps less than delta / 2 of
room loses the play. The scenarios are the near ties that broke the zero-slack
certificates: a target as large as the capture disk (rho = r) and one a hair
smaller (rho = r - 10 delta), starts on the border of the certified set (bisected
along a line from a certified to an uncertified start), and attackers that run
straight, search for an escape every period (``adversarial``) or sit on cell corners.
``pytest -s`` prints each play's slack.
"""

from __future__ import annotations

import numpy as np
import pytest

from reachavoid.continuous.control.closed_loop import simulate_certified
from reachavoid.continuous.control.policies import (
    AdversarialAttacker,
    CornerAttacker,
    StraightAttacker,
)
from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.certificates import guard_obstruction, point_guard
from reachavoid.continuous.solve.result import solve_continuous
from reachavoid.continuous.solve.verdict import obstructions


def _scenario(rho_below_r: float, vd: float = 1.0, resolution: int = 24, obstacles=()) -> ContinuousScenario:
    return ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), obstacles=list(obstacles), target=(7.0, 6.0),
                              target_radius=0.6 - rho_below_r, attacker=(1.0, 1.0), defender=(9.0, 1.0),
                              capture_radius=0.6, defender_speed=vd, resolution=resolution)


def _attackers(res):
    g = res.abstraction.grid
    return [("straight", StraightAttacker()), ("adversarial", AdversarialAttacker(headings=16)),
            ("corner", CornerAttacker(g.x0, g.y0, g.h))]


def _border(res, certified: np.ndarray, uncertified: np.ndarray, steps: int = 40) -> np.ndarray:
    """The last certified start on the segment from a certified to an uncertified pair (bisection)."""
    lo, hi = 0.0, 1.0
    for _ in range(steps):
        mid = (lo + hi) / 2
        p = certified + mid * (uncertified - certified)
        if bool(res.defender_wins(*p)):
            lo = mid
        else:
            hi = mid
    p = certified + lo * (uncertified - certified)
    assert bool(res.defender_wins(*p))
    return p


def _play_all(res, pair: np.ndarray, horizon: float = 14.0) -> list[float]:
    delta = geo.slack(res.scenario)
    out = []
    for name, policy in _attackers(res):
        play = simulate_certified(res, name, pair[:2], pair[2:], substeps=3, horizon=horizon, policy=policy)
        print(f"start {np.round(pair, 9).tolist()} vs {name}: {play.outcome}, slack {play.slack:.3g} "
              f"(delta {delta:.3g})")
        assert play.violations == (), play.violations[:3]
        assert play.winner == "defender", (pair.tolist(), name, play.outcome, play.end_time, play.slack)
        if play.outcome == "capture":
            assert play.slack >= delta / 2 - 1e-12, (name, play.slack)
        out.append(play.slack)
    return out


def test_guard_lemma_needs_room_delta() -> None:
    """rho = r: no guard position covers the target with room delta; synth names the parameter."""
    res = solve_continuous(_scenario(0.0))
    assert guard_obstruction(res.scenario) is not None and "target_radius" in guard_obstruction(res.scenario)
    assert any("target_radius" in line for line in obstructions(res))
    assert not point_guard(res.scenario, 6.0, 6.0, 7.0, 6.0)  # the defender on the centre, the attacker 0.4 off T
    ok = solve_continuous(_scenario(10 * geo.slack(_scenario(0.0))))
    assert guard_obstruction(ok.scenario) is None and bool(point_guard(ok.scenario, 3.0, 3.0, 7.0, 6.0))


def test_slack_is_scenario_field_and_checked() -> None:
    from reachavoid.common.errors import SpecError

    assert geo.slack(_scenario(0.1)) == pytest.approx(1e-5)
    assert geo.slack(_scenario(0.1).with_options(slack=0.05)) == 0.05
    with pytest.raises(SpecError, match="capture_radius / 2"):
        _scenario(0.1).with_options(slack=0.3)
    with pytest.raises(SpecError, match="positive"):
        _scenario(0.1).with_options(slack=0.0)


def test_rho_equal_r_claims_only_captures_with_room() -> None:
    """rho = r: the zero-slack guard's pairs (which measured plays lost by 1e-13 to 1e-9) are not claimed.

    The zero-slack guard condition |c - x_d| / v_d <= dist(x_a, T) / v_a is written
    here from the lemma; with rho = r no pair may be claimed by it, and every pair the
    tool still claims is a capture with room delta at t = 0 or a finite-game win.
    """
    res = solve_continuous(_scenario(0.0, 1.25, 32))
    sc = res.scenario
    rng = np.random.default_rng(3)
    xa, ya, xd, yd = rng.uniform(0.0, 10.0, (4, 20000))
    old = np.hypot(xd - 7.0, yd - 6.0) / 1.25 <= np.maximum(np.hypot(xa - 7.0, ya - 6.0) - 0.6, 0.0)
    assert old.sum() > 1000
    claimed = res.defender_wins(xa, ya, xd, yd)
    now = np.hypot(xa - xd, ya - yd) <= sc.capture_radius - geo.slack(sc)
    assert not (claimed & old & ~now & ~res.game_wins(xa, ya, xd, yd)).any()
    assert not point_guard(sc, xa, ya, xd, yd).any()
    pair = np.array([7.0, 6.0 + 0.6 + 0.2, 7.0, 6.0 + 1e-9])  # the defender at the centre, attacker 0.2 off T
    assert not bool(res.defender_wins(*pair))


def test_border_of_guard_set_keeps_slack() -> None:
    """rho = r - 10 delta: a start bisected onto the border of the certified set wins with room delta / 2."""
    sc = _scenario(10 * geo.slack(_scenario(0.0)))
    res = solve_continuous(sc)
    inside = np.array([4.0, 2.0, 7.5, 5.0])
    outside = np.array([4.0, 2.0, 9.5, 0.5])
    assert bool(res.defender_wins(*inside)) and not bool(res.defender_wins(*outside))
    _play_all(res, _border(res, inside, outside))


@pytest.mark.slow
@pytest.mark.parametrize("obstacles", [(), ([(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)],)])
@pytest.mark.parametrize("vd", [1.0, 1.25])
@pytest.mark.parametrize("rho_below", [0.0, 1e-4])
def test_adversarial_sweep_of_border_starts(rho_below, vd, obstacles) -> None:
    """Border starts (bisected), rho = r and rho = r - 10 delta, open and with an obstacle, two speed ratios.

    With rho = r the border runs along the capture-now certificate; with rho = r - 10
    delta along the guard lemma's and the finite game's.
    """
    rng = np.random.default_rng(11)
    res = solve_continuous(_scenario(rho_below, vd, 24, obstacles))
    P = rng.uniform(0.0, 10.0, (4000, 4))
    P = P[res.in_free_space(P[:, 0], P[:, 1]) & res.in_free_space(P[:, 2], P[:, 3])]
    win = res.defender_wins(*P.T)
    far = np.hypot(P[:, 0] - P[:, 2], P[:, 1] - P[:, 3]) > (0.0 if rho_below == 0.0 else 1.0)
    good, bad = np.nonzero(win & far)[0], np.nonzero(~win)[0]
    assert good.size >= 10
    for k in range(10):
        _play_all(res, _border(res, P[good[k]], P[bad[k]]))


def test_closed_loop_refuses_a_slack_below_the_controller_tolerance() -> None:
    from reachavoid.common.errors import VerificationError

    sc = _scenario(2e-13).with_options(slack=1e-13)
    res = solve_continuous(sc)
    assert bool(res.defender_wins(3.0, 3.0, 7.0, 6.0))  # the guard lemma, with 1e-13 of room
    with pytest.raises(VerificationError, match="raise slack"):
        simulate_certified(res, "straight", np.array([3.0, 3.0]), np.array([7.0, 6.0]), horizon=2.0)


def test_strict_check_exposes_a_zero_slack_guard() -> None:
    """rho = r, the defender parked on the centre: the zero-slack guard 'wins' only at an exact tie.

    The strict closed-loop check (capture at <= r - delta / 2) gives that play to the
    attacker: this is the failure the slack removes, and why the tool claims no such pair.
    """
    from reachavoid.continuous.control.closed_loop import arena_from_scenario
    from reachavoid.continuous.control.controller import DefenderController
    from reachavoid.continuous.control.policies import GuardDefender
    from reachavoid.continuous.control.simulate import SimSettings, simulate

    res = solve_continuous(_scenario(0.0))
    sc = res.scenario
    arena = arena_from_scenario(sc)
    tau = float(res.abstraction.tau)
    xa, xd = np.array([7.0, 3.0]), np.array([7.0, 6.0])
    assert not bool(res.defender_wins(*xa, *xd))
    ctrl = DefenderController(arena.defender_speed, tau, norm=arena.norm, arena=arena)
    strict = SimSettings(tau=tau, substeps=3, horizon=6.0, check_radius=sc.capture_radius - geo.slack(sc) / 2)
    play = simulate(arena, xa, xd, GuardDefender(ctrl, arena), StraightAttacker(), strict)
    print(f"zero-slack guard, strict check: {play.outcome}, slack {play.slack:.3g}")
    assert play.outcome == "target" and abs(play.slack) < 1e-9
