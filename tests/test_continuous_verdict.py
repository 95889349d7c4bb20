"""Three-valued answers: tests that try to break each claim (docs/SEMANTICS.md, "The attacker's certificate").

* the escape margin's closed form against a dense sampling of the same run (an
  independent computation of Theorem E's minimum);
* no pair claimed by both sides, on random pairs in open and obstacle arenas;
* attacker claims played in the continuous-time simulator: the attacker runs its
  certified escape (``PathAttacker``) against the analytic guard, a greedy pursuer
  and a defender that runs at the escape's entry point, and must arrive;
* the API: ``winner`` codes, names and margins, ``query``'s columns, the obstruction lines.
"""

from __future__ import annotations

import numpy as np
import pytest
from continuous_cases import sampled_margin

from reachavoid.continuous.control.closed_loop import arena_from_scenario
from reachavoid.continuous.control.controller import DefenderController
from reachavoid.continuous.control.policies import ChaserDefender, GuardDefender, PathAttacker
from reachavoid.continuous.control.simulate import SimSettings, simulate
from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve import escape
from reachavoid.continuous.solve.result import solve_continuous
from reachavoid.continuous.solve.verdict import ATTACKER, DEFENDER, NAMES, UNKNOWN

BLOCK = [(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]
WALL = [(2.0, 7.0), (6.5, 7.0), (6.5, 7.4), (2.0, 7.4)]


def _scenario(vd: float = 1.0, obstacles=(), target=(7.0, 6.0), rho: float = 0.3, res: int = 24, **kw):
    return ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), obstacles=list(obstacles), target=target,
                              target_radius=rho, attacker=(1.0, 1.0), defender=(9.0, 1.0),
                              capture_radius=0.6, defender_speed=vd, resolution=res, **kw)


def _free_pairs(sc, n: int, seed: int) -> np.ndarray:
    P = np.random.default_rng(seed).uniform(0.0, 10.0, (n, 4))
    ok = geo.in_free_space(sc, P[:, 0], P[:, 1]) & geo.in_free_space(sc, P[:, 2], P[:, 3])
    return P[ok]


@pytest.mark.parametrize("vd", [0.6, 1.0, 1.5])
@pytest.mark.parametrize("obstacles", [(), (BLOCK,), (BLOCK, WALL)])
def test_escape_margin_is_the_minimum_along_the_run(vd, obstacles) -> None:
    """Closed form <= every sample, and within the samples' spacing times the Lipschitz bound of them."""
    sc = _scenario(vd, obstacles)
    P = _free_pairs(sc, 120, 5)
    paths, m = escape.best_escape(sc, *P.T)
    assert np.isfinite(m).all()
    assert np.array_equal(m, escape.escape_margin(sc, *P.T))
    direct, found = escape.escape_paths(sc, P[:, 0], P[:, 1])
    assert found.all()
    assert (m >= escape.polyline_margin(direct, P[:, 2:], 1.0, vd, 0.6) - 1e-12).all()  # the best run
    for k in range(len(P)):
        ref = sampled_margin(paths[k], P[k, 2:], vd, 0.6)
        length = float(np.sum(np.hypot(*np.diff(paths[k], axis=0).T)))
        assert m[k] <= ref + 1e-12
        assert m[k] >= ref - (1 + vd) * length / 3000 - 1e-12


def test_escape_paths_are_free_and_end_in_the_target() -> None:
    sc = _scenario(1.0, (BLOCK, WALL))
    arena = arena_from_scenario(sc)
    P = _free_pairs(sc, 200, 8)
    paths, found = escape.escape_paths(sc, P[:, 0], P[:, 1])
    assert found.all()
    paths = np.concatenate([paths, escape.best_escape(sc, *P.T)[0]])
    for path in paths:
        assert arena.in_target(path[-1])
        assert all(arena.segment_free(a, b) for a, b in zip(path[:-1], path[1:]))


@pytest.mark.parametrize("case", [dict(), dict(obstacles=(BLOCK,)), dict(obstacles=(BLOCK, WALL), vd=1.25),
                                  dict(target=((6.5, 5.5), (7.5, 5.5), (7.5, 6.5)), rho=0.0, vd=0.8),
                                  dict(speed_bound="box")])
def test_no_pair_is_claimed_by_both_sides(case) -> None:
    res = solve_continuous(_scenario(**case))
    P = _free_pairs(res.scenario, 6000, 13)
    v = res.winner(*P.T)  # raises VerificationError on a double claim
    dwin = res.defender_wins(*P.T)
    claimed, m = escape.attacker_wins(res.scenario, *P.T, bend=np.ones(len(P), bool))  # bent runs everywhere
    assert not (dwin & claimed).any()
    assert np.array_equal(v.code == DEFENDER, dwin)
    assert np.array_equal(v.code == ATTACKER, claimed & ~dwin)
    assert (v.code == ATTACKER).sum() > 50 and (v.code == DEFENDER).sum() > 50
    assert (v.margin[v.code == ATTACKER] >= geo.slack(res.scenario)).all()
    assert (v.margin[v.code == DEFENDER] >= geo.slack(res.scenario) - 1e-15).all()
    assert set(v.names().tolist()) <= set(NAMES)


def _defenders(sc, arena, tau, path):
    ctrl = DefenderController(arena.defender_speed, tau, norm=arena.norm, arena=arena)
    return {"guard": GuardDefender(ctrl, arena), "chaser": ChaserDefender(ctrl, arena),
            "entry": GuardDefender(ctrl, arena, aim=np.asarray(path[-1], float))}


@pytest.mark.parametrize("case", [dict(vd=0.8), dict(vd=1.25), dict(vd=1.0, obstacles=(BLOCK,)),
                                  dict(vd=1.0, obstacles=(BLOCK, WALL), res=16)])
def test_attacker_claims_arrive_in_closed_loop(case) -> None:
    """Claimed pairs: the attacker's certified run beats guard, chaser and entry-point defenders."""
    res = solve_continuous(_scenario(**case))
    sc = res.scenario
    arena = arena_from_scenario(sc)
    tau = float(res.abstraction.tau)
    P = _free_pairs(sc, 3000, 21)
    v = res.winner(*P.T)
    idx = np.nonzero(v.code == ATTACKER)[0]
    idx = idx[np.argsort(v.margin[idx])][:3]  # the tightest claims
    paths, _ = escape.best_escape(sc, *P[idx].T)
    for k, path in zip(idx, paths):
        for name, defender in _defenders(sc, arena, tau, path).items():
            play = simulate(arena, P[k, :2], P[k, 2:], defender, PathAttacker(path),
                            SimSettings(tau=tau, substeps=2, horizon=30.0))
            print(f"pair {np.round(P[k], 4).tolist()} margin {v.margin[k]:.3g} vs {name}: {play.outcome}")
            assert play.violations == (), play.violations[:3]
            assert play.outcome == "target", (P[k].tolist(), name, play.outcome)
            assert play.min_distance > sc.capture_radius


def test_unknown_margin_and_query_columns(tmp_path, capsys) -> None:
    import argparse

    from reachavoid.cli import continuous as cli

    sc = _scenario(1.0)
    pairs = tmp_path / "pairs.csv"
    pairs.write_text("xa,ya,xd,yd\n1,1,9,1\n6.5,6,1,1\n3,3,3.5,3.2\n")
    out = tmp_path / "out.csv"
    args = argparse.Namespace(attacker_at=None, defender_at=None, pairs=str(pairs), out=str(out), json=False,
                              resolution=None, tau=None, cells_per_period=None)
    assert cli.query(args, sc) == 0
    rows = out.read_text().splitlines()
    assert rows[0] == "xa,ya,xd,yd,defender_wins,winner,margin,time,slack,certificate"
    winners = [r.split(",")[5] for r in rows[1:]]
    res = solve_continuous(sc)
    expect = res.winner(np.array([1, 6.5, 3.0]), np.array([1, 6, 3.0]), np.array([9, 1, 3.5]),
                        np.array([1, 1, 3.2])).names().tolist()
    assert winners == expect and "attacker" in winners and "defender" in winners
    assert "for the attacker" in capsys.readouterr().out


def test_unknown_code_means_no_claim_either_way() -> None:
    res = solve_continuous(_scenario(1.0))
    P = _free_pairs(res.scenario, 4000, 2)
    v = res.winner(*P.T)
    unk = v.code == UNKNOWN
    assert unk.any()
    assert not res.defender_wins(*P[unk].T).any()
    assert (escape.escape_margin(res.scenario, *P[unk].T) < geo.slack(res.scenario)).all()


def test_obstruction_lines_name_the_parameter() -> None:
    from reachavoid.continuous.solve.verdict import obstructions

    assert obstructions(solve_continuous(_scenario(1.0))) == []
    lines = obstructions(solve_continuous(_scenario(1.0, rho=0.7)))
    assert len(lines) == 1 and "target_radius" in lines[0]
    coarse = obstructions(solve_continuous(_scenario(1.0, res=8)))
    assert any("resolution to at least 24" in line for line in coarse)
    long = obstructions(solve_continuous(_scenario(1.0, res=12, tau=13.0)))
    assert any("lower tau" in line for line in long)


@pytest.mark.parametrize("vd", [0.8, 1.0, 1.5])
def test_attacker_claims_agree_with_the_independent_oracle(vd) -> None:
    """Open square: every sure straight escape of the oracle (golden-section search) is claimed.

    The tool also claims runs to other rim points and bent runs, which the oracle does
    not try; those are checked by dense sampling of their own runs.
    """
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from continuous_oracle import attacker_surely_wins

    res = solve_continuous(_scenario(vd))
    P = np.random.default_rng(int(10 * vd)).uniform(0.0, 10.0, (5000, 4))
    v = res.winner(*P.T)
    delta = geo.slack(res.scenario)
    clear = attacker_surely_wins(P[:, :2], P[:, 2:], np.array([7.0, 6.0]), 0.3, 0.6, 1.0, vd,
                                 margin=delta + 1e-6)
    assert (clear <= (v.code == ATTACKER)).all()
    assert clear.sum() > 500
    extra = np.nonzero((v.code == ATTACKER) & ~clear)[0][:40]
    xa, ya, xd, yd = P[extra].T
    paths, m = escape.best_team_escape(res.scenario, xa, ya, [(xd, yd, vd)], np.ones(extra.size, bool))  # bent too
    for k, path, mk in zip(extra, paths, m):
        assert sampled_margin(path, P[k, 2:], vd, 0.6) >= mk - 1e-12 >= delta - 1e-12


@pytest.mark.slow
def test_synth_counts_classes_and_names_what_rules_out_a_claim(tmp_path, capsys) -> None:
    import json

    from reachavoid.cli import main

    spec = tmp_path / "rr.py"
    spec.write_text("from reachavoid import ContinuousScenario\nscenario = ContinuousScenario("
                    "domain=(0, 0, 10, 10), target=(7.0, 6.0), target_radius=0.6, capture_radius=0.6, "
                    "attacker=(1.0, 1.0), defender=(9.0, 1.0), resolution=16)\n")
    assert main(["synth", str(spec), "--out", str(tmp_path / "out")]) == 0
    text = capsys.readouterr().out
    assert "reduce target_radius" in text and "certified attacker" in text
    data = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert len(data["obstructions"]) == 2 and "target_radius" in data["obstructions"][0]
    assert "raise resolution to at least 24" in data["obstructions"][1]
    for part in ("defender_slice", "attacker_slice"):
        c = data["classes"][part]
        assert set(c) == {"defender", "attacker", "unknown"} and c["attacker"] > 0
