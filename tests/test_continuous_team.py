"""Several defenders in the continuous game: solver vs an explicit oracle, soundness, k = 1, pincers, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from continuous_team_oracle import solve_explicit

from reachavoid import ContinuousScenario, SpecError
from reachavoid.cli import main
from reachavoid.continuous.solve.game import solve, unpack
from reachavoid.continuous.solve.result import Action, solve_continuous
from reachavoid.continuous.solve.team import build_team, solve_team
from reachavoid.continuous.solve.team_result import solve_team_continuous


def _sc(**kw):
    base = dict(domain=(0.0, 0.0, 10.0, 10.0), target=(5.0, 5.0), target_radius=0.2, attacker=(1.0, 1.0),
                defenders=((9.0, 1.0), (1.0, 9.0)), capture_radius=2.0, defender_speed=0.8,
                resolution=16, cells_per_period=2.0)
    base.update(kw)
    return ContinuousScenario(**base)


def _explicit(tab):
    g = tab.grid
    n = g.size
    ii, jj = np.divmod(np.arange(n), g.nx)
    post_a = []
    for a in range(n):
        i, j = ii[a] + tab.parts[0].stencil[:, 0], jj[a] + tab.parts[0].stencil[:, 1]
        ok = (i >= 0) & (i < g.ny) & (j >= 0) & (j < g.nx)
        post_a.append([int(c) for c in i[ok] * g.nx + j[ok]])
    post_d, terminal = [], []
    for ab in tab.parts:
        flat = ab.moves[:, 0] * g.nx + ab.moves[:, 1]
        post_d.append([[int(d + s) for s, m in zip(flat, ab.move_mask[:, d]) if m] for d in range(n)])
        t = ab.terminal_rows(np.arange(n))
        terminal.append({(int(a), int(d)) for a, d in zip(*np.nonzero(t))})
    return solve_explicit(n, g.attacker, g.defender, post_a, post_d, terminal, tab.parts[0].touch)


CASES = [
    dict(resolution=4, cells_per_period=1.5),
    dict(resolution=5, cells_per_period=1.0, capture_radius=1.5, defender_speed=1.0),
    dict(resolution=5, cells_per_period=1.2, defender_speeds=(0.6, 1.3), capture_radius=1.8),
    dict(resolution=5, cells_per_period=1.0, obstacles=[[(3, 3), (6, 3), (6, 4), (3, 4)]], target=(5.0, 7.0),
         capture_radius=1.6, defender_speed=1.0),
    dict(resolution=3, cells_per_period=1.0, defenders=((9.0, 1.0), (1.0, 9.0), (9.0, 9.0)), capture_radius=1.5),
    dict(resolution=5, cells_per_period=1.0, domain=[(0, 0), (10, 0), (10, 6), (5, 10), (0, 6)],
         target=[(4.0, 4.0), (6.0, 4.0), (5.0, 5.5)], target_radius=0.0, capture_radius=1.7,
         defenders=((9.0, 1.0), (1.0, 5.0)), tau=1.1),
    dict(resolution=5, cells_per_period=1.0, speed_bound="box", capture_radius=1.6, defender_speeds=(0.8, 1.0)),
]


@pytest.mark.parametrize("kw", CASES)
def test_joint_solver_equals_explicit_oracle(kw):
    tab = build_team(_sc(**kw))
    sol = solve_team(tab)
    n = tab.grid.size
    got = unpack(sol.win.reshape(-1, sol.win.shape[-1]), n).reshape((n,) * (tab.k + 1))
    want = _explicit(tab)
    assert np.array_equal(got, want)
    assert want.any() and not want.all()


@pytest.mark.parametrize("seed", range(3))
def test_one_defender_team_equals_single(seed):
    rng = np.random.default_rng(seed)
    kw = dict(capture_radius=float(rng.uniform(0.6, 2.0)), defender_speed=float(rng.choice([0.8, 1.0, 1.25])),
              resolution=int(rng.integers(8, 14)), cells_per_period=float(rng.uniform(1.5, 4.0)))
    team = solve_team_continuous(_sc(defenders=((9.0, 1.0),), **kw))
    single = solve_continuous(_sc(defenders=None, defender=(9.0, 1.0), **kw))
    assert np.array_equal(team.solution.win, single.solution.win)
    p = rng.uniform(0, 10, (4, 500))
    assert np.array_equal(team.defender_wins(*p), single.defender_wins(*p))


def _straight_escape(p, va, vds, r, centre, rho, steps=400):
    """True where the attacker's straight run to the target disk stays out of every defender's reach."""
    xa, ya = p[0], p[1]
    dist = np.hypot(centre[0] - xa, centre[1] - ya)
    T = np.maximum(dist - rho, 0) / va
    ux, uy = (centre[0] - xa) / np.maximum(dist, 1e-12), (centre[1] - ya) / np.maximum(dist, 1e-12)
    ok = np.ones(xa.shape, bool)
    for s in np.linspace(0, 1, steps + 1):
        t = s * T
        px, py = xa + va * t * ux, ya + va * t * uy
        for i, vd in enumerate(vds):
            slack = (va + vd) * T / steps  # the gap between samples
            ok &= np.hypot(px - p[2 + 2 * i], py - p[3 + 2 * i]) > vd * t + r + slack
    return ok


@pytest.mark.parametrize("vds", [(0.8, 0.8), (1.0, 1.0), (1.25, 1.25), (0.8, 1.25)])
def test_no_certified_win_against_a_straight_escape(vds):
    sc = _sc(defender_speeds=vds, capture_radius=1.0, resolution=12, cells_per_period=2.0)
    res = solve_team_continuous(sc)
    rng = np.random.default_rng(int(sum(vds) * 100))
    p = rng.uniform(0, 10, (6, 4000))
    escape = _straight_escape(p, 1.0, vds, 1.0, (5.0, 5.0), 0.2)
    win = res.defender_wins(*p)
    assert escape.sum() > 200 and win.sum() > 200
    assert not (win & escape).any()


def test_team_contains_each_defender_alone_and_pincer_states():
    """The joint game wins wherever one defender's own game does; and it wins joint states neither wins alone."""
    tab = build_team(_sc())
    n = tab.grid.size
    w = unpack(solve_team(tab).win.reshape(-1, -(-n // 64)), n).reshape(n, n, n)
    w1, w2 = (unpack(solve(ab).win, n) for ab in tab.parts)
    lift = w1[:, :, None] | w2[:, None, :]
    assert not (lift & ~w).any()
    pincer = w & ~lift
    assert pincer.any()  # the attacker cornered at (0.94, 0.94) between cells (2.19, 0.31) and (0.31, 2.19)


def test_team_strategy_moves_stay_winning():
    res = solve_team_continuous(_sc())
    tab = res.team
    g = tab.grid
    n = g.size
    nw = res.solution.win.shape[-1]
    win = unpack(res.solution.win.reshape(-1, nw), n).reshape(n, n, n)
    rng = np.random.default_rng(1)
    states = np.argwhere(win & ~unpack(res.solution.terminal.reshape(-1, nw), n).reshape(n, n, n))
    assert len(states) > 0
    for a, d1, d2 in states[rng.choice(len(states), min(40, len(states)), replace=False)]:
        acts = res.defender_moves(int(a), (int(d1), int(d2)))
        assert all(x.mode == "move" for x in acts)
        succ = res._single()._attacker_successors(int(a))
        assert res.in_win(succ, acts[0].cell, acts[1].cell).all()


def test_bad_input_and_refusal():
    with pytest.raises(SpecError, match="exactly one"):
        _sc(defender=(2.0, 2.0))
    with pytest.raises(SpecError, match="one per defender"):
        _sc(defender_speeds=(1.0,))
    with pytest.raises(SpecError) as e:
        _sc(defenders=((9.0, 1.0), (50.0, 1.0)))
    assert e.value.field == "defenders[1]"
    with pytest.raises(SpecError, match="limit") as e:
        build_team(_sc(resolution=64))
    assert e.value.field == "resolution"


@pytest.mark.slow
def test_cli_synth_and_query(tmp_path, capsys):
    spec = "specs/continuous_two_defenders.py"
    assert main(["synth", spec, "--out", str(tmp_path / "o"), "--json"]) == 0
    data = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert data["defenders"] == 2 and data["defender_wins"] is True
    assert all((tmp_path / "o" / f).is_file() for f in ("region_defender1.png", "region_defender2.png",
                                                         "region_attacker.png"))
    pairs = tmp_path / "in.csv"
    pairs.write_text("xa,ya,xd1,yd1,xd2,yd2\n1,1,8,4,4,8\n9.5,9.5,0.5,0.5,0.5,0.6\n")
    assert main(["query", spec, "--pairs", str(pairs), "--out", str(tmp_path / "out.csv")]) == 0
    rows = (tmp_path / "out.csv").read_text().splitlines()
    assert rows[0] == "xa,ya,xd1,yd1,xd2,yd2,defender_wins,winner,margin,time,slack,certificate" and ",1,defender," in rows[1]
    pairs.write_text("xa,ya,xd,yd\n1,1,8,4\n")
    assert main(["query", spec, "--pairs", str(pairs), "--out", str(tmp_path / "o2.csv")]) == 2
    capsys.readouterr()
    assert main(["query", spec, "--attacker-at", "0.85,0.45", "--defender-at", "2.85,4.5,7.4,3.1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["defender_wins"] == 1
    assert main(["query", spec, "--attacker-at", "1,1", "--defender-at", "8,4"]) == 2
    assert main(["synth", spec, "--resolution", "64"]) == 2
    assert main(["simulate", spec, "--attacker-path", "P11,P12"]) == 2
    err = capsys.readouterr().err
    assert all(line.startswith("reachavoid: error:") for line in err.strip().splitlines())


def test_shipped_pincer_certified_together_not_alone():
    from reachavoid import load_spec
    from reachavoid.continuous.solve.team import proxy

    sc = load_spec("specs/continuous_two_defenders.py")
    res = solve_team_continuous(sc)
    (xa, ya), d1, d2 = sc.attacker, *sc.defenders
    assert bool(res.defender_wins(xa, ya, *d1, *d2))
    assert not bool(res.start_certificate(xa, ya, *d1, *d2))
    for i, (xd, yd) in enumerate(sc.defenders):
        alone = solve_continuous(proxy(sc, i, res.team.tau))
        assert not bool(alone.defender_wins(xa, ya, xd, yd))
    default = solve_continuous(proxy(sc, 0, res.team.tau).with_options(tau=None))  # the single default period
    assert default.abstraction.tau == res.team.tau


def _nearest_in_box(p, box):
    return np.minimum(np.maximum(p, box[:2]), box[2:])


def _play(res, rng, greedy):
    """One closed-loop play from the shipped start: the periods it lasted (asserts the invariant)."""
    from reachavoid.continuous.model.geometry import in_free_space

    sc, tab = res.scenario, res.team
    tau, sub = tab.tau, 20
    one = res._single()
    xa = np.array(sc.attacker, float)
    xd = [np.array(d, float) for d in sc.defenders]
    cells = None
    guard = [False] * res.k
    tgt = np.array(sc.target)
    for period in range(40):
        a_cells = [int(c) for c in one.cells_of(xa[0], xa[1], "attacker").ravel() if c >= 0]
        if cells is None:
            starts = [[int(c) for c in one.cells_of(x[0], x[1], "defender").ravel() if c >= 0] for x in xd]
            combos = [(a, d1, d2) for a in a_cells for d1 in starts[0] for d2 in starts[1]
                      if res.in_win(a, d1, d2)]
            assert combos
            cells = combos[0][1:]
        if any(guard):  # Lemma 3 decides from here on: the guard runs to the aim, the others stay
            acts = tuple(Action("move", -1, (*x, *x), None) for x in xd)
        else:
            assert all(res.in_win(a, *cells) for a in a_cells)  # every containing attacker cell is winning
            acts = res.defender_moves(a_cells[0], tuple(cells))
        if acts[0].mode == "captured":
            return period + 1
        goals = []
        for i, act in enumerate(acts):
            guard[i] = guard[i] or act.mode == "guard"
            goals.append(None if guard[i] else _nearest_in_box(xd[i], np.array(act.box)))
            if goals[i] is not None:  # Lemma 2: the chosen box is within reach of the robot's exact position
                assert np.linalg.norm(goals[i] - xd[i]) <= sc.speeds[i] * tau + 1e-9
        start = [x.copy() for x in xd]
        for s in range(1, sub + 1):
            heading = tgt - xa if greedy else rng.normal(size=2)
            step = sc.attacker_speed * tau / sub * heading / max(np.linalg.norm(heading), 1e-12)
            if bool(in_free_space(sc, *(xa + step))):
                xa = xa + step
            for i in range(res.k):
                if guard[i]:
                    d = tgt - xd[i]
                    n = np.linalg.norm(d)
                    xd[i] = xd[i] + d * min(1.0, sc.speeds[i] * tau / sub / max(n, 1e-12))
                else:
                    xd[i] = start[i] + (goals[i] - start[i]) * s / sub
            if any(np.linalg.norm(xa - x) <= sc.capture_radius for x in xd):
                return period + 1
            assert np.linalg.norm(xa - tgt) > sc.target_radius  # never enters uncaptured
        cells = tuple(a.cell for a in acts)
    return 40


@pytest.mark.slow
def test_closed_loop_team_strategy_keeps_the_attacker_out():
    from reachavoid import load_spec

    res = solve_team_continuous(load_spec("specs/continuous_two_defenders.py"))
    rng = np.random.default_rng(5)
    periods = [_play(res, rng, greedy=k % 3 == 0) for k in range(12)]
    assert max(periods) >= 3
