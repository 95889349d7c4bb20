"""Guaranteed times of the robots' game (reachavoid/continuous/solve/values.py), tried in closed loop.

Every printed time must be a true bound: a play from a certified pair, with the certified
player playing its certificate, ends by that time whatever the other robot does. The
plays run in the continuous-time simulator (exact capture and entry instants), against
the shipped policies and against the worst case the bound is built on (the attacker
fleeing along the line of sight, the defender running at the escape's end).
"""

from __future__ import annotations

import numpy as np
import pytest

from reachavoid.continuous.control.closed_loop import arena_from_scenario, simulate_certified
from reachavoid.continuous.control.controller import DefenderController
from reachavoid.continuous.control.policies import ChaserDefender, GuardDefender, PathAttacker
from reachavoid.continuous.control.simulate import SimSettings, simulate
from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve import escape
from reachavoid.continuous.solve.result import solve_continuous
from reachavoid.continuous.solve.values import CERTIFICATES, pair_values

#: Relative round-off allowed between a bound and the simulator's event instant.
ROUND_OFF = 1e-9


def _scenario(tau: float | None, vd: float = 1.5, obstacles=(), resolution: int = 16) -> ContinuousScenario:
    return ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), obstacles=list(obstacles),
                              target=(7.0, 6.0), target_radius=0.3, attacker=(1.0, 1.0), defender=(9.0, 1.0),
                              capture_radius=0.6, defender_speed=vd, resolution=resolution, tau=tau)


def _pairs(sc, n: int, seed: int) -> np.ndarray:
    P = np.random.default_rng(seed).uniform(0.0, 10.0, (n, 4))
    ok = geo.in_free_space(sc, P[:, 0], P[:, 1]) & geo.in_free_space(sc, P[:, 2], P[:, 3])
    return P[ok]


def _flee(sc, p: np.ndarray) -> PathAttacker:
    """Straight away from the defender along the line of sight, to the domain's edge."""
    e = (p[:2] - p[2:]) / np.linalg.norm(p[:2] - p[2:])
    steps = np.linspace(0.0, 15.0, 3001)[:, None] * e + p[:2]
    inside = np.all((steps >= 0.0) & (steps <= 10.0), axis=1)
    return PathAttacker(np.vstack([p[:2], steps[inside][-1]]), name="flee")


@pytest.mark.parametrize("tau, mode", [(0.2, "direct"), (0.7, "dash")])
def test_interception_captures_by_the_printed_time(tau: float, mode: str) -> None:
    res = solve_continuous(_scenario(tau))
    sc = res.scenario
    P = _pairs(sc, 600, 5)
    v = pair_values(res, *P.T)
    from reachavoid.continuous.solve.dominance import intercept_mode

    idx = [k for k in np.nonzero(v.how == CERTIFICATES.index("intercept"))[0]
           if intercept_mode(sc, res.abstraction.tau, *P[k]) == mode]
    idx = sorted(idx, key=lambda k: v.time[k])[:2]  # the tightest bounds
    # and pairs with room to flee along the line of sight (the bound's worst case), where the
    # fleeing attacker is caught at 67-82% (direct) and 43-50% (dash) of the bound
    P = np.vstack([P[idx], [[4, 2, 5, 2], [3, 3, 4.5, 3], [5, 2, 5, 3.5], [2, 8, 3, 8]]])
    v = pair_values(res, *P.T)
    assert (v.how == CERTIFICATES.index("intercept")).all() and np.isfinite(v.time).all()
    for k in range(len(P)):
        for name in ("straight", "evasive", "adversarial", "flee"):
            policy = _flee(sc, P[k]) if name == "flee" else None
            play = simulate_certified(res, name, P[k, :2], P[k, 2:], policy=policy, horizon=v.time[k] + 5.0)
            assert play.violations == (), play.violations[:3]
            assert play.outcome == "capture", (P[k].tolist(), name, play.outcome)
            assert play.end_time <= v.time[k] * (1 + ROUND_OFF), (P[k].tolist(), name, play.end_time, v.time[k])


def test_capture_now_and_holding_claims() -> None:
    """Time 0 for a capture now (slack r - distance); guard and game claims hold forever."""
    res = solve_continuous(_scenario(0.7, vd=1.0, obstacles=[[(4, 4), (6, 4), (6, 5), (4, 5)]]))
    sc = res.scenario
    P = _pairs(sc, 400, 8)
    P[:5, 2:] = P[:5, :2] + [0.3, 0.0]  # the defender within r of the attacker
    P = P[geo.in_free_space(sc, P[:, 2], P[:, 3])]
    v = pair_values(res, *P.T)
    now = v.how == CERTIFICATES.index("captured")
    dist = np.hypot(*(P[:, :2] - P[:, 2:]).T)
    assert now.sum() >= 3
    assert (v.time[now] == 0).all() and np.allclose(v.slack[now], sc.capture_radius - dist[now])
    hold = np.isin(v.how, [CERTIFICATES.index("guard"), CERTIFICATES.index("game")])
    assert hold.any() and np.isinf(v.time[hold]).all() and (v.slack[hold] >= geo.slack(sc)).all()
    none = v.how == 0
    assert np.isnan(v.time[none]).all() and (v.code[none] == 0).all()
    for k in np.nonzero(hold)[0][:1]:  # (the holding claims' plays: tests/test_continuous_sim_certified.py)
        play = simulate_certified(res, "adversarial", P[k, :2], P[k, 2:], horizon=8.0)
        assert play.outcome in ("capture", "timeout") and play.violations == ()


@pytest.mark.parametrize("case", [dict(vd=0.8), dict(vd=1.0, obstacles=[[(4, 4), (6, 4), (6, 6), (4, 6)]])])
def test_escape_arrives_by_the_printed_time(case) -> None:
    res = solve_continuous(_scenario(None, resolution=24, **case))
    sc = res.scenario
    arena = arena_from_scenario(sc)
    tau = float(res.abstraction.tau)
    P = _pairs(sc, 1500, 11)
    v = pair_values(res, *P.T)
    idx = np.nonzero(v.how == CERTIFICATES.index("escape"))[0]
    assert (v.slack[idx] >= geo.slack(sc)).all()
    idx = idx[np.argsort(v.slack[idx])][:3]  # the tightest claims
    paths, _ = escape.best_escape(sc, *P[idx].T)
    ctrl = DefenderController(arena.defender_speed, tau, norm=arena.norm, arena=arena)
    for k, path in zip(idx, paths):
        length = np.hypot(*np.diff(path, axis=0).T).sum()
        assert v.time[k] == pytest.approx(length / sc.attacker_speed, rel=1e-12)
        for defender in (GuardDefender(ctrl, arena), ChaserDefender(ctrl, arena),
                         GuardDefender(ctrl, arena, aim=np.asarray(path[-1], float))):
            play = simulate(arena, P[k, :2], P[k, 2:], defender, PathAttacker(path),
                            SimSettings(tau=tau, substeps=2, horizon=v.time[k] + 5.0))
            assert play.violations == () and play.outcome == "target", (P[k].tolist(), play.outcome)
            assert play.end_time <= v.time[k] * (1 + ROUND_OFF), (P[k].tolist(), play.end_time, v.time[k])


def test_synth_writes_values_and_query_columns(tmp_path, capsys) -> None:
    """synth's values.npz holds the region slices' values (the start's in summary.json); --no-figures
    leaves out values.png; query's CSV has the time and slack of pair_values."""
    import json
    from pathlib import Path

    from reachavoid.cli import main
    from reachavoid.specfile import load_spec

    spec = str(Path(__file__).resolve().parents[1] / "specs" / "continuous_open.py")
    argv = ["--set", "resolution=16", "--set", "defender_speed=1.5", "--set", "tau=0.2"]
    assert main(["synth", spec, "--out", str(tmp_path / "o"), "--no-figures", *argv]) == 0
    data = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert "values.npz" in data["files"] and "values.png" not in data["files"]
    z = np.load(tmp_path / "o" / "values.npz")
    res = solve_continuous(load_spec(spec).with_options(resolution=16, defender_speed=1.5, tau=0.2))
    gx, gy = np.meshgrid(z["xs"], z["ys"])
    fixed = z["defender_slice_fixed"]
    v = pair_values(res, fixed[0], fixed[1], gx, gy)
    free = ~np.isnan(z["defender_slice_code"])
    np.testing.assert_array_equal(z["defender_slice_time"][free], v.time[free])
    np.testing.assert_array_equal(z["defender_slice_certificate"][free], v.how[free])
    start = pair_values(res, *res.scenario.attacker, *res.scenario.defender)
    assert data["value"]["certificate"] == start.certificates().item()
    pairs = tmp_path / "in.csv"
    pairs.write_text("xa,ya,xd,yd\n4,2,5,2\n1,1,9,1\n6.9,6,1,1\n")
    assert main(["query", spec, "--pairs", str(pairs), "--out", str(tmp_path / "q.csv"), *argv]) == 0
    rows = [r.split(",") for r in (tmp_path / "q.csv").read_text().splitlines()[1:]]
    want = pair_values(res, [4, 1, 6.9], [2, 1, 6], [5, 9, 1], [2, 1, 1])
    assert [float(r[7]) for r in rows] == want.time.tolist()
    assert [r[9] for r in rows] == want.certificates().tolist()


def test_team_values_capture_now_hold_and_escape_arrival() -> None:
    """Two defenders: a capture now is time 0, other team claims hold forever, and the attacker's one
    run arrives by l / v_a against either defender played in the simulator."""
    from reachavoid.continuous.solve.team import proxy
    from reachavoid.continuous.solve.team_result import solve_team_continuous
    from reachavoid.continuous.solve.values import team_pair_values

    sc = ContinuousScenario(domain=(0, 0, 10, 10), target=(7.0, 6.0), target_radius=0.3, capture_radius=0.8,
                            attacker=(1.0, 1.0), defenders=((9.0, 1.0), (1.0, 9.0)), resolution=8,
                            cells_per_period=2.0)
    res = solve_team_continuous(sc)
    P = np.random.default_rng(4).uniform(0.0, 10.0, (300, 6))
    P[:3, 4:] = P[:3, :2] + [0.5, 0.0]  # defender 2 within r of the attacker
    P = P[np.all([geo.in_free_space(sc, P[:, j], P[:, j + 1]) for j in (0, 2, 4)], axis=0)]
    v = team_pair_values(res, *P.T)
    now = v.how == CERTIFICATES.index("captured")
    assert now.sum() >= 3 and (v.time[now] == 0).all()
    team = v.how == CERTIFICATES.index("team")
    assert np.isinf(v.time[team]).all() and (v.code[team] == 1).all()
    esc = np.nonzero(v.how == CERTIFICATES.index("escape"))[0]
    esc = esc[np.argsort(v.slack[esc])][:2]
    assert len(esc) == 2
    tau = float(res.team.tau)
    defs = [(P[esc, 2 + 2 * i], P[esc, 3 + 2 * i], sc.speeds[i]) for i in range(2)]
    paths, _ = escape.best_team_escape(sc, P[esc, 0], P[esc, 1], defs)
    for j, path in zip(esc, paths):
        for i in range(2):
            arena = arena_from_scenario(proxy(sc, i, tau))
            ctrl = DefenderController(arena.defender_speed, tau, norm=arena.norm, arena=arena)
            play = simulate(arena, P[j, :2], P[j, 2 + 2 * i: 4 + 2 * i], ChaserDefender(ctrl, arena),
                            PathAttacker(path), SimSettings(tau=tau, substeps=2, horizon=v.time[j] + 5.0))
            assert play.outcome == "target" and play.end_time <= v.time[j] * (1 + ROUND_OFF)
