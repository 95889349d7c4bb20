"""The certified defender (finite game's strategy + controller) in closed continuous loop.

Soundness in action: from start pairs that the core certifies (game wins
where no terminal certificate holds at the start, and guard starts), the
certified defender wins against every attacker policy, with every speed,
obstacle and plan check passing. Runs once the core (reachavoid.continuous's
scenario and result modules) is present.
"""

from __future__ import annotations

import numpy as np
import pytest

scenario_mod = pytest.importorskip("reachavoid.continuous.model.scenario")
result_mod = pytest.importorskip("reachavoid.continuous.solve.result")

from reachavoid.continuous.control.closed_loop import (  # noqa: E402
    CertifiedDefender,
    arena_from_scenario,
    simulate_certified,
)
from reachavoid.continuous.control.policies import ATTACKERS  # noqa: E402


def _scenario():
    return scenario_mod.ContinuousScenario(
        domain=(0.0, 0.0, 10.0, 10.0), obstacles=[[(4, 4), (6, 4), (6, 6), (4, 6)]],
        target=(7.0, 6.0), target_radius=0.3, attacker=(1.0, 1.0), defender=(9.0, 1.0),
        capture_radius=0.6, defender_speed=1.25, resolution=32,
    )


@pytest.mark.slow
def test_certified_defender_wins_in_closed_loop_against_every_attacker() -> None:
    res = result_mod.solve_continuous(_scenario())
    rng = np.random.default_rng(0)
    P = rng.uniform(0.0, 10.0, (4000, 4))
    P = P[np.hypot(P[:, 0] - P[:, 2], P[:, 1] - P[:, 3]) > 0.7]
    args = (P[:, 0], P[:, 1], P[:, 2], P[:, 3])
    game_only = np.nonzero(res.game_wins(*args) & ~res.start_certificate(*args))[0]
    guard = np.nonzero(res.start_certificate(*args))[0]
    assert len(game_only) >= 4 and len(guard) >= 2
    played = 0
    for i in list(game_only[:4]) + list(guard[:2]):
        for name in ATTACKERS:
            play = simulate_certified(res, name, P[i, :2], P[i, 2:], seed=int(i), substeps=3,
                                      horizon=15.0)
            assert play.winner == "defender", (int(i), name, play.outcome, play.end_time)
            assert play.violations == (), play.violations[:3]
            played += 1
    assert played == 6 * len(ATTACKERS)


def test_certified_defender_uses_cell_moves_then_guards() -> None:
    from reachavoid.continuous.control.controller import DefenderController
    from reachavoid.continuous.control.policies import StraightAttacker
    from reachavoid.continuous.control.simulate import SimSettings, simulate

    res = result_mod.solve_continuous(_scenario())
    arena = arena_from_scenario(res.scenario)
    tau = float(res.abstraction.parameters()["tau"])
    rng = np.random.default_rng(1)
    P = rng.uniform(0.0, 10.0, (4000, 4))
    args = (P[:, 0], P[:, 1], P[:, 2], P[:, 3])
    i = int(np.nonzero(res.game_wins(*args) & ~res.start_certificate(*args))[0][0])
    defender = CertifiedDefender(res, DefenderController(arena.defender_speed, tau, arena=arena),
                                 arena)
    play = simulate(arena, P[i, :2], P[i, 2:], defender, StraightAttacker(),
                    SimSettings(tau=tau, substeps=3, horizon=15.0))
    assert play.winner == "defender" and play.violations == ()
    assert defender.actions[0] == "move"  # no certificate at the start: the game's move
    assert set(play.modes) <= {"cell", "guard"}


def test_simulate_spec_writes_every_play_and_says_which_defender_ran(tmp_path) -> None:
    import json

    from reachavoid.cli.continuous_simulate import simulate_spec, summary_lines

    res = result_mod.solve_continuous(_scenario().with_options(resolution=16))
    out = simulate_spec(res, tmp_path, policies=["straight", "random"], gif=False)
    assert [r["name"] for r in out] == ["straight", "random"]
    for r in out:
        assert r["certified_start"] and r["defender_policy"] == "certified"
        assert r["winner"] == "defender" and all(r["checks"].values())
        assert json.loads((tmp_path / f"{r['name']}.json").read_text())["winner"] == "defender"
    assert len(summary_lines(out)) == 2
    # A start the tool does not certify (attacker next to the target): the chaser runs, and says so.
    far = _scenario().with_options(attacker=(7.5, 7.0), defender=(1.0, 1.0), resolution=16)
    res = result_mod.solve_continuous(far)
    (r,) = simulate_spec(res, tmp_path / "far", policies=["straight"], gif=False)
    assert not r["certified_start"] and r["defender_policy"].startswith("chaser")
    assert r["winner"] == "attacker"  # it runs straight in: |p(t) - x_d| > v_d t + r throughout
