"""The robots' game's saved strategy (reachavoid.continuous.control.saved / .strategy) and `reachavoid next` on it.

The saved strategy must answer exactly what the in-memory result and the in-tool
CertifiedDefender answer (the same arrays, the same decision code, the state carried
through JSON), and a closed loop driven only by its commands must win from certified
starts in the continuous-time simulator.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scenarios import json_close

import reachavoid
from reachavoid.common.errors import QueryError
from reachavoid.continuous.control.closed_loop import CertifiedDefender, arena_from_scenario
from reachavoid.continuous.control.controller import DefenderController, Motion
from reachavoid.continuous.control.policies import ATTACKERS, StraightAttacker
from reachavoid.continuous.control.saved import save_continuous
from reachavoid.continuous.control.simulate import SimSettings, simulate
from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.solve.result import solve_continuous
from reachavoid.specfile import load_spec

ROOT = Path(__file__).resolve().parents[1]
#: spec, options (small, fast), the modes its certified starts must exercise: equal speeds with a short
#: period certify interceptions in the open square; around the obstacle the finite game's cell moves.
SPECS = {"open": ("specs/continuous_open.py", {"resolution": 24, "cells_per_period": 1}, {"intercept", "guard"}),
         "obstacles": ("specs/continuous_obstacles.py", {"resolution": 24}, {"move", "guard"})}


@pytest.fixture(scope="module", params=sorted(SPECS))
def pair(request, tmp_path_factory):
    """(in-memory result, loaded saved strategy, modes to see) of a spec at a small resolution."""
    path, options, modes = SPECS[request.param]
    res = solve_continuous(load_spec(str(ROOT / path)).with_options(**options))
    out = tmp_path_factory.mktemp(request.param)
    save_continuous(res, out)
    return res, reachavoid.load_strategy(out), modes


def _random_pairs(res, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    P = rng.uniform(0.0, 10.0, (n, 4))
    free = res.in_free_space(P[:, 0], P[:, 1]) & res.in_free_space(P[:, 2], P[:, 3])
    return P[free]


def test_loaded_arrays_and_verdicts_equal_the_in_memory_ones(pair) -> None:
    res, strat, want = pair
    loaded = strat.result
    assert loaded.scenario == res.scenario and loaded.abstraction.tau == res.abstraction.tau
    for name in ("boxes", "attacker", "defender", "xs", "ys"):
        assert np.array_equal(getattr(loaded.abstraction.grid, name), getattr(res.abstraction.grid, name))
    for name in ("stencil", "moves", "move_mask", "touch"):
        assert np.array_equal(getattr(loaded.abstraction, name), getattr(res.abstraction, name))
    assert np.array_equal(loaded.solution.win, res.solution.win)
    assert np.array_equal(loaded.solution.terminal, res.solution.terminal)
    P = _random_pairs(res, 600, 0)
    a, b = res.winner(*P.T), strat.winner(*P.T)
    assert np.array_equal(a.code, b.code) and np.array_equal(a.margin, b.margin)
    assert set(a.names().tolist()) >= {"defender", "attacker"}  # both certified classes are exercised


@pytest.mark.slow
def test_first_actions_and_next_equal_the_in_memory_ones(pair) -> None:
    res, strat, want = pair
    P = _random_pairs(res, 3000, 1)
    args = tuple(P.T)
    start = res.start_certificate(*args)
    won = np.vstack([P[res.game_wins(*args) & ~start][:20], P[start][:20]])
    assert len(won) >= 20
    modes = set()
    for xa, ya, xd, yd in won:
        act = res.defender_action(xa, ya, xd, yd)
        assert strat.defender_action(xa, ya, xd, yd) == act
        cmd = strat.next(xa, ya, xd, yd, t=0.0)
        assert cmd.mode == act.mode and cmd.verdict == "defender"
        if act.mode == "move":
            assert cmd.cell == act.cell
        modes.add(act.mode)
    assert modes >= want


class _Recorder:
    """The in-tool CertifiedDefender, recording what it observed and commanded."""

    def __init__(self, res) -> None:
        arena = arena_from_scenario(res.scenario)
        ctrl = DefenderController(arena.defender_speed, res.abstraction.tau, norm=arena.norm, arena=arena)
        self.inner = CertifiedDefender(res, ctrl, arena)
        self.log: list = []

    def __call__(self, obs):
        m = self.inner(obs)
        self.log.append((obs, m, self.inner.actions[-1]))
        return m


class _SavedDefender:
    """A defender driven only by the saved strategy's commands (each through JSON, as a robot gets them)."""

    def __init__(self, strat) -> None:
        self.strat, self.state, self.modes = strat, None, []

    def __call__(self, obs) -> Motion:
        (xa, ya), (xd, yd) = obs.attacker, obs.defender
        cmd = json.loads(json.dumps(self.strat.next(xa, ya, xd, yd, t=obs.time, state=self.state).to_json()))
        self.state = cmd["state"]
        self.modes.append(cmd["mode"])
        path = np.array(cmd["path"], float)
        T, X = path[:, 0].copy(), path[:, 1:].copy()
        T.setflags(write=False)
        X.setflags(write=False)
        return Motion(T, X, cmd["mode"], "saved", 0.0)


def _settings(res, horizon: float = 30.0) -> SimSettings:
    delta = geo.slack(res.scenario)
    return SimSettings(tau=res.abstraction.tau, substeps=3, horizon=horizon,
                       check_radius=res.scenario.capture_radius - delta / 2)


def _starts(res, seed: int, k: int) -> np.ndarray:
    P = _random_pairs(res, 3000, seed)
    P = P[np.hypot(P[:, 0] - P[:, 2], P[:, 1] - P[:, 3]) > 1.0]
    args = tuple(P.T)
    game = P[res.game_wins(*args) & ~res.start_certificate(*args)][:k]
    icpt = P[res.intercept_certificate(*args) & res.start_certificate(*args)][:k]
    guard = P[res.start_certificate(*args) & ~res.intercept_certificate(*args)][:1]
    return np.vstack([game, icpt, guard])


def test_commands_equal_the_certified_defenders_along_its_plays(pair) -> None:
    res, strat, want = pair
    arena = arena_from_scenario(res.scenario)
    seen = set()
    for xa, ya, xd, yd in _starts(res, 2, 2):
        rec = _Recorder(res)
        simulate(arena, np.array([xa, ya]), np.array([xd, yd]), rec, StraightAttacker(), _settings(res))
        state = None
        for obs, motion, mode in rec.log:
            cmd = strat.next(*obs.attacker, *obs.defender, t=obs.time, state=state)
            state = json.loads(json.dumps(cmd.state))
            assert cmd.mode == mode
            assert np.array_equal(np.array(cmd.times), motion.times)
            assert np.array_equal(np.array(cmd.points), motion.points)
            seen.add(mode)
    assert seen >= want


@pytest.mark.slow
def test_a_loop_driven_by_the_saved_strategy_wins_from_certified_starts(pair) -> None:
    res, strat, want = pair
    arena = arena_from_scenario(res.scenario)
    modes: set[str] = set()
    for i, (xa, ya, xd, yd) in enumerate(_starts(res, 3, 2)):
        for name in ("straight", "evasive", "random"):
            policy = ATTACKERS[name](seed=i) if name == "random" else ATTACKERS[name]()
            defender = _SavedDefender(strat)
            play = simulate(arena, np.array([xa, ya]), np.array([xd, yd]), defender, policy, _settings(res))
            assert play.winner == "defender", (i, name, play.outcome)
            assert play.violations == (), play.violations[:3]
            modes |= set(defender.modes)
    assert modes >= want


def test_bad_queries_raise_query_errors(pair) -> None:
    res, strat, want = pair
    P = _random_pairs(res, 2000, 4)
    ver = res.winner(*P.T)
    xa, ya, xd, yd = P[ver.code == 2][0]
    with pytest.raises(QueryError, match="verdict: attacker.*no defender strategy"):
        strat.next(xa, ya, xd, yd)
    with pytest.raises(QueryError, match="not in the free space"):
        strat.next(-1.0, 5.0, 5.0, 5.0)
    with pytest.raises(QueryError, match="finite number"):
        strat.next(float("nan"), 5.0, 5.0, 5.0)
    xa, ya, xd, yd = P[ver.code == 1][0]
    with pytest.raises(QueryError, match="state"):
        strat.next(xa, ya, xd, yd, state={"cell": "x"})
    with pytest.raises(QueryError, match="defender cell"):
        strat.next(xa, ya, xd, yd, state={"cell": -3, "aim": None, "intercept": None})


def test_a_state_refuses_positions_that_do_not_continue_its_play(pair) -> None:
    """The latch's memory is checked: the defender must be where the last command put it."""
    res, strat, want = pair
    starts = _starts(res, 5, 1)
    mode = "intercept" if "intercept" in want else "move"
    xa, ya, xd, yd = next(p for p in starts if res.defender_action(*p).mode == mode)
    cmd = strat.next(xa, ya, xd, yd)
    assert cmd.mode == mode
    x, y = cmd.end
    ok = strat.next(xa, ya, x, y, t=strat.tau, state=cmd.state)  # the attacker stayed: a legal play
    assert ok.t == strat.tau and ok.times[0] == strat.tau
    h = res.abstraction.grid.h  # two cell sides leave the tracked cell; 1e-6 misses the interception's point
    moves = [(2 * h, 0.0), (-2 * h, 0.0), (0.0, 2 * h), (0.0, -2 * h)] + ([(1e-6, 0.0)] if mode == "intercept" else [])
    tried = 0
    for dx, dy in moves:
        if bool(res.in_free_space(x + dx, y + dy)):
            with pytest.raises(QueryError, match="interception put the defender|tracked cell"):
                strat.next(xa, ya, x + dx, y + dy, t=strat.tau, state=cmd.state)
            tried += 1
    assert tried >= 2


def test_a_due_capture_answers_captured(pair) -> None:
    res, strat, want = pair
    if "intercept" not in want:
        pytest.skip("no interception in this scenario (the open square exercises it)")
    xa, ya, xd, yd = next(p for p in _starts(res, 6, 1) if res.defender_action(*p).mode == "intercept")
    state = strat.next(xa, ya, xd, yd).state
    state["intercept"]["phase"] = "capture due"
    cmd = strat.next(xd + 0.1, yd, xd, yd, t=5.0, state=state)
    assert cmd.mode == "captured" and cmd.points == ((xd, yd), (xd, yd)) and cmd.times == (5.0, 5.0 + strat.tau)
    with pytest.raises(QueryError, match="promised a capture"):
        strat.next(*_far_point(res, xd, yd), xd, yd, t=5.0, state=state)


def _far_point(res, x: float, y: float) -> tuple[float, float]:
    for p in ((0.5, 0.5), (9.5, 9.5), (0.5, 9.5), (9.5, 0.5)):
        if np.hypot(p[0] - x, p[1] - y) > 2 * res.scenario.capture_radius:
            return p
    raise AssertionError("no far point")


# ---------------------------------------------------------------- the command line


def _run(*argv: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "reachavoid.cli", *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    from reachavoid.cli import main

    out = tmp_path_factory.mktemp("cli") / "obstacles"
    assert main(["synth", str(ROOT / "specs/continuous_obstacles.py"), "--resolution", "16",
                 "--out", str(out), "--quiet"]) == 0
    return out


@pytest.mark.slow
def test_cli_next_json_equals_the_loaded_strategy_and_continues_with_state(folder: Path) -> None:
    strat = reachavoid.load_strategy(folder)
    p = _run("next", str(folder), "--attacker-at", "1,1", "--defender-at", "3,5", "--json", cwd=folder.parent)
    assert p.returncode == 0, p.stderr
    ans = json.loads(p.stdout)
    assert json_close(ans, json.loads(json.dumps(strat.next(1.0, 1.0, 3.0, 5.0).to_json())))
    assert ans["mode"] == "move" and ans["verdict"] == "defender"
    (folder.parent / "a1.json").write_text(p.stdout)
    x, y = ans["end"]
    p2 = _run("next", str(folder), "--attacker-at", "1.5,1.2", "--defender-at", f"{x!r},{y!r}",
              "--time", repr(ans["until"]), "--state", "a1.json", "--json", cwd=folder.parent)
    assert p2.returncode == 0, p2.stderr
    want = strat.next(1.5, 1.2, x, y, t=ans["until"], state=ans["state"]).to_json()
    assert json_close(json.loads(p2.stdout), json.loads(json.dumps(want)))


@pytest.mark.parametrize("argv, words", [
    (["--attacker-at", "5,5", "--defender-at", "3,5"], "not in the free space"),
    (["--attacker-at", "6.9,6", "--defender-at", "1,1"], "no defender strategy there"),
    (["--attacker-at", "1,1"], "needs --defender-at"),
    (["--attacker-at", "1;1", "--defender-at", "3,5"], "two numbers"),
    (["--attacker-at", "1,1", "--defender-at", "9,9", "--state", '{"cell": 165, "aim": null, "intercept": null}'],
     "tracked cell"),
    (["--attacker-at", "1,1", "--defender-at", "3,5", "--state", "{nope"], "not JSON"),
    (["--attacker", "P1", "--defender", "P2", "--attacker-to", "P3"], "grid cell"),
])
def test_cli_next_bad_input_exits_2_with_one_line(folder: Path, argv: list[str], words: str) -> None:
    p = _run("next", str(folder), *argv, cwd=folder.parent)
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("reachavoid: error:") and words in lines[0], p.stderr


def test_cli_next_on_a_missing_folder_exits_2(tmp_path: Path) -> None:
    p = _run("next", str(tmp_path / "nowhere"), "--attacker-at", "1,1", "--defender-at", "3,5", cwd=tmp_path)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "no saved strategy" in p.stderr


@pytest.mark.slow
def test_cli_next_on_a_team_folder_needs_every_defender(tmp_path: Path) -> None:
    from reachavoid.cli import main

    out = tmp_path / "team"
    assert main(["synth", str(ROOT / "specs/continuous_two_defenders.py"), "--resolution", "12",
                 "--out", str(out)]) == 0
    assert (out / "strategy.json").exists()  # a team's saved strategy: tests/test_continuous_team_saved.py
    p = _run("next", str(out), "--attacker-at", "1,1", "--defender-at", "3,5", cwd=tmp_path)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert "X,Y for each of the 2 defenders" in p.stderr
