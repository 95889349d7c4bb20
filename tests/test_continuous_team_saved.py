"""A continuous team's saved strategy (reachavoid.continuous.control.team_saved / .team_strategy), `next` on it,
and the team's closed loop in the continuous-time simulator (reachavoid.continuous.control.team_sim).

The saved strategy must answer what the in-memory TeamResult and the in-tool CertifiedTeam
answer (the same arrays, the same decision code, the state carried through JSON), and a
closed loop driven only by its commands must win from certified starts in the simulator,
with every speed, obstacle and capture checked in closed form.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scenarios import some_slow

import reachavoid
from reachavoid.continuous.control.controller import Motion
from reachavoid.continuous.control.policies import ATTACKERS
from reachavoid.continuous.control.simulate import SimSettings
from reachavoid.continuous.control.team_loop import CertifiedTeam, team_arenas
from reachavoid.continuous.control.team_saved import save_continuous_team
from reachavoid.continuous.control.team_sim import simulate_team
from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.solve.team_result import solve_team_continuous
from reachavoid.grid.control.export import QueryError
from reachavoid.specfile import load_spec

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs/continuous_two_defenders.py"


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """(in-memory TeamResult, the loaded saved strategy) of the shipped two-defender spec."""
    res = solve_team_continuous(load_spec(str(SPEC)))
    out = tmp_path_factory.mktemp("team")
    save_continuous_team(res, out)
    return res, reachavoid.load_strategy(out)


class Driven:
    """A team policy that only asks the saved strategy, passing its state back through JSON."""

    def __init__(self, strat):
        self.strat, self.state, self.modes = strat, None, []

    def __call__(self, t, xa, xds):
        cmd = self.strat.next(float(xa[0]), float(xa[1]), [tuple(map(float, p)) for p in xds], t=t, state=self.state)
        self.state = json.loads(json.dumps(cmd.state))
        self.modes.append(cmd.mode)
        return [Motion(np.array(d.times), np.array(d.points), d.mode, "saved", 0.0) for d in cmd.defenders]


def _settings(res, strict: bool = True) -> SimSettings:
    ar = team_arenas(res)[0]
    horizon = 2 * float(np.linalg.norm(np.ptp(ar.domain, axis=0))) / ar.attacker_speed
    check = ar.capture_radius - geo.slack(res.scenario) / 2 if strict else None
    return SimSettings(tau=res.team.tau, substeps=5, horizon=horizon, check_radius=check)


def test_the_saved_arrays_give_the_same_verdicts(pair):
    res, saved = pair
    rng = np.random.default_rng(11)
    p = rng.uniform(0, 10, (6, 3000))
    free = np.all([geo.in_free_space(res.scenario, p[2 * j], p[2 * j + 1]) for j in range(3)], axis=0)
    p = p[:, free]
    a, b = res.winner(*p), saved.winner(*p)
    assert np.array_equal(a.code, b.code) and np.array_equal(a.margin, b.margin)
    assert (a.code == 1).sum() > 100 and (a.code != 1).sum() > 100
    assert np.array_equal(saved.result.solution.win, res.solution.win)


def _certified_starts(res, rng, count):
    """``count`` certified starts by a start certificate, then ``count`` by the joint game only."""
    p = rng.uniform(0, 10, (6, 20000))
    start = res.start_certificate(*p)
    game = res.game_wins(*p) & ~start
    return np.concatenate([p[:, start][:, :count].T, p[:, game][:, :count].T])


def test_saved_commands_equal_the_in_memory_team_on_random_starts(pair):
    res, saved = pair
    starts = _certified_starts(res, np.random.default_rng(5), 6)
    assert len(starts) == 12
    modes = set()
    for xa, ya, *xy in starts:
        xds = np.array(xy).reshape(2, 2)
        mine = CertifiedTeam(res)(0.0, np.array([xa, ya]), xds)
        cmd = saved.next(xa, ya, [tuple(x) for x in xds], t=0.0)
        modes.add(cmd.mode)
        for m, d in zip(mine, cmd.defenders):
            assert np.array_equal(m.times, d.times) and np.array_equal(m.points, d.points)
        assert cmd.verdict == "defender"
    assert {"move", "guard"} <= modes


@pytest.mark.parametrize("policy", some_slow(["straight", "diagonal", "random", "evasive", "adversarial"], 2))
def test_a_loop_driven_by_the_saved_strategy_wins_in_continuous_time(pair, policy):
    assert policy in ATTACKERS
    res, saved = pair
    sc = res.scenario
    attacker = (lambda: ATTACKERS[policy](seed=3)) if policy == "random" else ATTACKERS[policy]
    arenas = team_arenas(res)
    ours = simulate_team(arenas, sc.attacker, sc.defenders, Driven(saved), attacker(), _settings(res))
    tool = simulate_team(arenas, sc.attacker, sc.defenders, CertifiedTeam(res), attacker(), _settings(res))
    assert ours.winner == "defender" and not ours.violations and all(ours.checks.values())
    assert ours.outcome == tool.outcome and ours.end_time == tool.end_time
    assert np.array_equal(ours.defenders, tool.defenders) and np.array_equal(ours.attacker, tool.attacker)
    if ours.outcome == "capture":  # under the strict radius r - delta / 2
        assert ours.slack >= geo.slack(sc) / 2 - 1e-12


def test_queries_the_saved_team_strategy_refuses(pair):
    res, saved = pair
    sc = res.scenario
    (xa, ya), d1, d2 = sc.attacker, *sc.defenders
    for args, kw, field in (((9.5, 9.5, [(0.5, 0.5), (0.5, 0.6)]), {}, "defenders"),  # certified attacker
                            ((xa, ya, [d1]), {}, "defenders"),
                            ((xa, ya, [d1, (2.0, 5.2)]), {}, "defender 2"),  # inside the wall
                            ((xa, ya, [d1, d2]), {"state": {"cells": [0]}}, "state")):
        with pytest.raises(QueryError) as info:
            saved.next(*args, **kw)
        assert info.value.field == field, (args, info.value)
        del info
    cmd = saved.next(xa, ya, [d1, d2])
    far = (d1[0] + 3.0, d1[1] - 3.0)
    with pytest.raises(QueryError, match="not in its tracked cell"):
        saved.next(xa, ya, [far, cmd.defenders[1].end], t=saved.tau, state=cmd.state)


def test_next_cli_on_a_continuous_team_folder(pair, tmp_path, capsys):
    from reachavoid.cli import main

    res, saved = pair
    out = tmp_path / "team"
    out.mkdir()
    save_continuous_team(res, out)
    argv = ["next", str(out), "--attacker-at", "0.85,0.45", "--defender-at", "2.85,4.5,7.4,3.1"]
    assert main([*argv, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    cmd = saved.next(0.85, 0.45, [(2.85, 4.5), (7.4, 3.1)])
    assert data == json.loads(json.dumps(cmd.to_json()))
    (tmp_path / "answer.json").write_text(json.dumps(data))
    d1, d2 = (f"{d['end'][0]!r},{d['end'][1]!r}" for d in data["defenders"])
    assert main(["next", str(out), "--attacker-at", "1,0.6", "--defender-at", f"{d1},{d2}", "--time",
                 repr(saved.tau), "--state", str(tmp_path / "answer.json")]) == 0
    assert capsys.readouterr().out.splitlines()[0].startswith(("move", "guard", "captured"))
    for bad in (["--defender-at", "2.85,4.5"], ["--defender-at", "1,1,1,1", "--attacker", "P11"]):
        assert main(["next", str(out), "--attacker-at", "0.85,0.45", *bad]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(x.startswith("reachavoid: error:") for x in err)
