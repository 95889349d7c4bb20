"""Three-valued answers for several defenders (docs/SEMANTICS.md, "Several defenders in the continuous game").

* no start claimed by both sides, on random team scenarios (open, obstacles, polygon
  target, unequal speeds, box bound), and the codes agree with the two claims;
* the team's escape margin is the least over the defenders of the run's margin,
  checked by dense sampling of the same run against each defender (independent of
  the closed form), and every straight escape found by a sampled check is claimed;
* attacker claims played in the continuous-time simulator: the attacker runs its
  certified escape against every defender at once, each defender running straight
  to the escape's entry point or chasing; the attacker's run is open-loop and these
  defenders do not coordinate, so the team's play is the k single plays with the
  same attacker run, and the attacker must arrive in every one;
* ``query``'s columns and ``synth``'s class counts and obstruction lines.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from continuous_cases import sampled_margin

from reachavoid import ContinuousScenario
from reachavoid.cli import main
from reachavoid.continuous.control.closed_loop import arena_from_scenario
from reachavoid.continuous.control.controller import DefenderController
from reachavoid.continuous.control.policies import ChaserDefender, GuardDefender, PathAttacker
from reachavoid.continuous.control.simulate import SimSettings, simulate
from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.solve import escape
from reachavoid.continuous.solve.team import proxy
from reachavoid.continuous.solve.team_result import solve_team_continuous
from reachavoid.continuous.solve.verdict import ATTACKER, DEFENDER, NAMES, UNKNOWN

BLOCK = [(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]
WALL = [(1.0, 7.5), (5.5, 7.5), (5.5, 8.0), (1.0, 8.0)]


def _sc(**kw):
    base = dict(domain=(0.0, 0.0, 10.0, 10.0), target=(7.0, 6.0), target_radius=0.3, attacker=(1.0, 1.0),
                defenders=((9.0, 1.0), (1.0, 9.0)), capture_radius=0.8, defender_speed=1.0,
                resolution=12, cells_per_period=2.0)
    base.update(kw)
    return ContinuousScenario(**base)


CASES = [dict(), dict(obstacles=[BLOCK]), dict(obstacles=[BLOCK, WALL], defender_speeds=(0.8, 1.25)),
         dict(target=[(6.5, 5.5), (7.5, 5.5), (7.5, 6.5)], target_radius=0.0, defender_speed=0.8),
         dict(speed_bound="box"), dict(defenders=((9.0, 1.0), (1.0, 9.0), (9.0, 9.0)), resolution=6)]


def _starts(sc, n: int, seed: int) -> np.ndarray:
    """Random starts (columns xa, ya, xd1, yd1, ...) with every point in the free space."""
    k = len(sc.defenders)
    P = np.random.default_rng(seed).uniform(0.0, 10.0, (n, 2 + 2 * k))
    ok = np.all([geo.in_free_space(sc, P[:, 2 * j], P[:, 2 * j + 1]) for j in range(k + 1)], axis=0)
    return P[ok]


@pytest.mark.parametrize("case", CASES)
def test_no_start_is_claimed_by_both_sides(case) -> None:
    res = solve_team_continuous(_sc(**case))
    sc = res.scenario
    P = _starts(sc, 4000, 3)
    v = res.winner(*P.T)  # raises VerificationError on a double claim
    dwin = res.defender_wins(*P.T)
    defs = [(P[:, 2 + 2 * i], P[:, 3 + 2 * i], sc.speeds[i]) for i in range(len(sc.defenders))]
    m = escape.best_team_escape(sc, P[:, 0], P[:, 1], defs)[1]
    claimed = m >= geo.slack(sc)
    assert not (dwin & claimed).any()
    assert np.array_equal(v.code == DEFENDER, dwin)
    assert np.array_equal(v.code == ATTACKER, claimed)
    assert np.array_equal(v.code == UNKNOWN, ~dwin & ~claimed)
    assert (v.code == ATTACKER).sum() > 30 and (v.code == DEFENDER).sum() > 30
    assert (v.margin[v.code == ATTACKER] >= geo.slack(sc)).all()
    assert (v.margin[v.code == DEFENDER] >= geo.slack(sc) - 1e-15).all()
    assert set(v.names().tolist()) <= set(NAMES)


@pytest.mark.parametrize("case", CASES[:3])
def test_team_margin_is_the_least_over_the_defenders_along_one_run(case) -> None:
    sc = _sc(**case)
    P = _starts(sc, 300, 7)[:60]
    k = len(sc.defenders)
    defs = [(P[:, 2 + 2 * i], P[:, 3 + 2 * i], sc.speeds[i]) for i in range(k)]
    paths, m = escape.best_team_escape(sc, P[:, 0], P[:, 1], defs)
    singles = [escape.best_escape(proxy(sc, i, 1.0), P[:, 0], P[:, 1], *defs[i][:2])[1] for i in range(k)]
    assert (m <= np.min(singles, axis=0) + 1e-12).all()  # one run for all cannot beat each one's best
    for j, path in enumerate(paths):
        ref = min(sampled_margin(path, P[j, 2 + 2 * i: 4 + 2 * i], sc.speeds[i], sc.capture_radius, n=2001)
                  for i in range(k))
        length = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
        assert m[j] <= ref + 1e-12
        assert m[j] >= ref - (1 + max(sc.speeds)) * length / 2000 - 1e-12


@pytest.mark.parametrize("vds", [(0.8, 0.8), (1.0, 1.25)])
def test_every_sampled_straight_escape_is_claimed(vds) -> None:
    """Open square: a straight run at the centre that a sampled check clears against both defenders."""
    res = solve_team_continuous(_sc(defender_speeds=vds))
    P = _starts(res.scenario, 6000, 11)
    v = res.winner(*P.T)
    c, rho, r = np.array([7.0, 6.0]), 0.3, 0.8
    d = c - P[:, :2]
    dist = np.hypot(*d.T)
    T = np.maximum(dist - rho, 0.0)
    ok = dist > rho
    steps = 400
    for s in np.linspace(0.0, 1.0, steps + 1):
        q = P[:, :2] + (s * T / np.maximum(dist, 1e-12))[:, None] * d
        for i, vd in enumerate(vds):
            gap = (1.0 + vd) * T / steps + 1e-4
            ok &= np.hypot(*(q - P[:, 2 + 2 * i: 4 + 2 * i]).T) > vd * s * T + r + gap
    assert ok.sum() > 300
    assert (v.code[ok] == ATTACKER).all()


@pytest.mark.parametrize("case", [dict(), dict(obstacles=[BLOCK]), dict(obstacles=[BLOCK, WALL],
                                                                        defender_speeds=(0.8, 1.25))])
def test_team_attacker_claims_arrive_in_closed_loop(case) -> None:
    res = solve_team_continuous(_sc(**case))
    sc, tau = res.scenario, float(res.team.tau)
    P = _starts(sc, 3000, 21)
    v = res.winner(*P.T)
    idx = np.nonzero(v.code == ATTACKER)[0]
    idx = idx[np.argsort(v.margin[idx])][:3]  # the tightest claims
    assert len(idx) == 3
    defs = [(P[idx, 2 + 2 * i], P[idx, 3 + 2 * i], sc.speeds[i]) for i in range(res.k)]
    paths, _ = escape.best_team_escape(sc, P[idx, 0], P[idx, 1], defs)
    for j, path in zip(idx, paths):
        ends = []
        for i in range(res.k):
            arena = arena_from_scenario(proxy(sc, i, tau))
            ctrl = DefenderController(arena.defender_speed, tau, norm=arena.norm, arena=arena)
            for name, defender in (("entry", GuardDefender(ctrl, arena, aim=np.asarray(path[-1], float))),
                                   ("chaser", ChaserDefender(ctrl, arena))):
                play = simulate(arena, P[j, :2], P[j, 2 + 2 * i: 4 + 2 * i], defender, PathAttacker(path),
                                SimSettings(tau=tau, substeps=2, horizon=30.0))
                assert play.violations == (), play.violations[:3]
                assert play.outcome == "target", (P[j].tolist(), i, name, play.outcome)
                assert play.min_distance > sc.capture_radius
                ends.append(play.end_time)
        assert np.ptp(ends) < 1e-9  # the same open-loop run enters T at the same time against every defender


def test_team_query_columns_and_synth_lines(tmp_path, capsys) -> None:
    spec = tmp_path / "team.py"
    spec.write_text("from reachavoid import ContinuousScenario\nscenario = ContinuousScenario("
                    "domain=(0, 0, 10, 10), target=(7.0, 6.0), target_radius=0.9, capture_radius=0.8, "
                    "attacker=(1.0, 1.0), defenders=((9.0, 1.0), (1.0, 9.0)), resolution=8, "
                    "cells_per_period=2.0)\n")
    pairs = tmp_path / "in.csv"
    pairs.write_text("xa,ya,xd1,yd1,xd2,yd2\n6.5,6,1,1,1,2\n7,5.5,7,5.6,1,1\n3,3,9,9,9,8\n")
    assert main(["query", str(spec), "--pairs", str(pairs), "--out", str(tmp_path / "out.csv")]) == 0
    rows = (tmp_path / "out.csv").read_text().splitlines()
    assert rows[0] == "xa,ya,xd1,yd1,xd2,yd2,defender_wins,winner,margin,time,slack,certificate"
    from reachavoid import load_spec

    res = solve_team_continuous(load_spec(str(spec)))
    P = np.array([[float(c) for c in r.split(",")[:6]] for r in rows[1:]])
    v = res.winner(*P.T)
    assert [r.split(",")[6:8] for r in rows[1:]] == [[str(int(c == DEFENDER)), n] for c, n in
                                                     zip(v.code, v.names())]
    assert np.allclose([float(r.split(",")[8]) for r in rows[1:]], v.margin)
    assert {"attacker", "defender"} <= set(v.names().tolist())
    assert "for the attacker" in capsys.readouterr().out
    assert main(["query", str(spec), "--attacker-at", "6.5,6", "--defender-at", "1,1,1,2", "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert one["winner"] == "attacker" and one["margin"] >= geo.slack(res.scenario)
    assert main(["synth", str(spec), "--out", str(tmp_path / "o")]) == 0
    text = capsys.readouterr().out
    assert "reduce target_radius" in text and "raise resolution" in text
    assert "defender1 slice:" in text and "attacker slice:" in text and "certified attacker" in text
    data = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert data["obstructions"] and set(data["classes"]) == {"defender1_slice", "defender2_slice",
                                                             "attacker_slice"}
    for c in data["classes"].values():
        assert set(c) == {"defender", "attacker", "unknown"}


def test_team_obstruction_lines_are_the_single_defenders() -> None:
    """What rules out a defender certificate concerns the shared cells, period and target: the same lines."""
    from reachavoid.continuous.solve.result import solve_continuous
    from reachavoid.continuous.solve.verdict import obstructions

    for kw, want in ((dict(capture_radius=1.5), []), (dict(target_radius=0.9, resolution=8), ["target_radius"]),
                     (dict(capture_radius=1.5, tau=13.0), ["lower tau"])):
        res = solve_team_continuous(_sc(**kw))
        lines = obstructions(res._single())
        assert lines == obstructions(solve_continuous(proxy(res.scenario, 0, res.team.tau)))
        assert all(any(w in line for line in lines) for w in want) and bool(lines) == bool(want)
