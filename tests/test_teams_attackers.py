"""Several attackers: the exact value against tests/teams_oracle.py, the assignment bound never
better than it, team input errors and ``reachavoid synth`` on team specs."""

from __future__ import annotations

import json
import random
from pathlib import Path

import numpy as np
import pytest
from oracle import grid_arena
from teams_oracle import TeamRules, attackers_value

from reachavoid import GridArena, Scenario, load_spec
from reachavoid.cli import main
from reachavoid.common.errors import SpecError
from reachavoid.grid.solve.synthesis import synthesize
from reachavoid.teams.check.attackers import check_attackers
from reachavoid.teams.control.attackers_play import multi_play
from reachavoid.teams.model.team import team_of
from reachavoid.teams.solve.assignment import assign
from reachavoid.teams.solve.attackers import solve_attackers


def _case(rng: random.Random, sizes=((2, 1), (2, 2), (1, 2), (3, 1)), oracle: bool = True):
    while True:
        rows, cols = rng.randint(2, 3), rng.randint(2, 3)
        names = [f"P{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
        obstacles = [x for x in names if rng.random() < 0.15]
        free = [x for x in names if x not in obstacles]
        arena, onames = grid_arena(rows, cols, obstacles)
        stay = rng.random() < 0.6
        if len(free) >= 3 and (stay or all(arena.facet)):
            break
    m, k = rng.choice(sizes)
    opts = dict(neighbours=rng.choice((4, 8)) if m + k < 4 else 4, stay=stay,
                capture=rng.choice(("same-cell", "swap")), objective="reach-avoid", defender_moves="free")
    target = rng.choice(free)
    att = tuple(rng.choice(free) for _ in range(m))
    dfd = tuple(rng.choice(free) for _ in range(k))
    sc = Scenario(arena=GridArena(rows, cols, obstacles=tuple(obstacles)), target=target,
                  attackers=att, defenders=dfd, **opts)
    if not oracle:
        return sc, None
    idx = {x: i for i, x in enumerate(onames)}
    want = attackers_value(arena, TeamRules(target=idx[target], **opts),
                           tuple(idx[x] for x in att), tuple(idx[x] for x in dfd))
    return sc, want


@pytest.mark.slow
def test_exact_value_equals_the_oracle_and_the_bound_is_never_better() -> None:
    rng = random.Random(4)
    tight = loose = 0
    for _ in range(36):
        sc, want = _case(rng)
        team = team_of(sc)
        sol = solve_attackers(team)
        assert sol.start_value == want, sc
        check_attackers(sol, samples=40)
        asg = assign(team)
        assert asg.bound >= want and asg.bound_1v1 >= asg.bound
        tight += asg.bound == want
        loose += asg.bound > want
    assert tight and loose  # both happen: the bound is valid, and not always tight


def test_assignment_strategy_keeps_its_bound_against_random_attackers() -> None:
    rng = random.Random(9)
    for _ in range(8):
        sc, _ = _case(rng, sizes=((3, 3), (2, 3)), oracle=False)
        team = team_of(sc)
        asg = assign(team)
        ab = team.abstraction
        n = ab.partition.size
        for seed in range(5):
            r = random.Random(seed)
            play = multi_play(team, (asg.starts_a, asg.starts_d), asg.reply, "assignment", rounds=25)
            assert play.scored <= asg.bound
            # a random attacker walk, through the same resolution
            a = np.array(asg.starts_a)
            d = np.array(asg.starts_d)
            from reachavoid.teams.solve.attackers import resolve

            swap = sc.capture == "swap"
            a = resolve(n, ab.target, a[None], d[None], a[None] if swap else None, d[None] if swap else None)[0]
            for _ in range(25):
                an = np.array([r.choice(ab.moves[x][ab.moves[x] >= 0].tolist()) if x < n else x for x in a])
                dn = np.array(asg.reply(a, d, an))
                a = resolve(n, ab.target, an[None], dn[None], a[None] if swap else None,
                            d[None] if swap else None)[0]
                d = dn
            assert int((a == n + 1).sum()) <= asg.bound


def test_pincer_units_enter_the_matching() -> None:
    """A reach-avoid pincer without stay (found by search, confirmed by the oracle): the 0-1
    program assigns the pair, the bound drops from 1 to 0, and the exact value agrees."""
    obstacles = ("P13", "P22", "P33")
    opts = dict(neighbours=8, stay=False, capture="same-cell", objective="reach-avoid", defender_moves="free")
    arena, names = grid_arena(3, 4, obstacles)
    idx = {x: i for i, x in enumerate(names)}
    rules = TeamRules(target=idx["P12"], **opts)
    a, d1, d2 = idx["P11"], idx["P12"], idx["P23"]
    from teams_oracle import solve_defenders

    alone, both = solve_defenders(arena, rules, 1), solve_defenders(arena, rules, 2)
    assert not alone[a, d1] and not alone[a, d2] and both[a, d1, d2]
    sc = Scenario(arena=GridArena(3, 4, obstacles=obstacles), target="P12", attackers=("P11",),
                  defenders=("P12", "P23"), **opts)
    asg = assign(team_of(sc))
    assert asg.pincers == ((0, 1, 0),) and asg.units == (((0, 1), 0),)
    assert asg.bound == 0 and asg.bound_1v1 == 1
    assert attackers_value(arena, rules, (a,), (d1, d2)) == 0 == solve_attackers(team_of(sc)).start_value
    play = multi_play(team_of(sc), (asg.starts_a, asg.starts_d), asg.reply, "assignment")
    assert play.scored == 0


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(attacker="P11", defender="P22", defenders=("P12",)), "defenders"),
        (dict(attacker="P11", defenders="P12"), "defenders"),
        (dict(attacker="P11", defenders=()), "defenders"),
        (dict(attackers=("P11",), attacker="P12", defender="P22"), "attackers"),
        (dict(attacker="P11"), "defender"),
    ],
)
def test_team_fields_are_validated(kwargs, field) -> None:
    with pytest.raises(SpecError) as err:
        Scenario(arena=GridArena(3, 3), target="P33", **kwargs)
    assert err.value.field == field


def test_team_options_outside_their_definition_are_errors() -> None:
    sc = Scenario(arena=GridArena(3, 3), target="P33", attackers=("P11", "P12"), defenders=("P22",),
                  defender_moves="game")
    with pytest.raises(SpecError) as err:
        solve_attackers(team_of(sc))
    assert err.value.field == "defender_moves"
    with pytest.raises(SpecError) as err:
        team_of(sc.with_options(encoding="onehot"))
    assert err.value.field == "encoding"
    with pytest.raises(SpecError) as err:
        synthesize(Scenario(arena=GridArena(3, 3), target="P33", attacker="P11", defenders=("P22", "P21")))
    assert err.value.field == "defenders"


def test_cli_bad_team_spec_is_one_line(tmp_path: Path, capsys) -> None:
    spec = tmp_path / "bad.py"
    spec.write_text("from reachavoid import GridArena, Scenario\n"
                    "scenario = Scenario(arena=GridArena(3, 3), target='P33', attacker='P11',\n"
                    "                    defenders=('P22', 'P99'))\n")
    assert main(["synth", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "defenders[1]" in err[0] and "P99" in err[0] and str(spec) in err[0]


@pytest.mark.slow
def test_cli_synth_defenders_summary(tmp_path: Path, capsys) -> None:
    assert main(["synth", "specs/pincer.py", "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["realizable"] is True and data["defenders"] == 2
    assert data["winning_count"] == 25 ** 3  # two cops catch the robber from everywhere on a grid
    assert data["check"]["strategy"] and data["check"]["counterstrategy"]
    for name in ("summary.json", "play.png", "play.gif"):
        assert (tmp_path / name).stat().st_size > 0


@pytest.mark.slow
def test_cli_synth_attackers_summary(tmp_path: Path, capsys) -> None:
    assert main(["synth", "specs/teams_2v2.py", "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["attackers"] == 2 and data["defenders"] == 2
    assert data["exact"]["value"] == 0 and data["assignment"]["bound"] == 1
    for name in ("summary.json", "play.png", "play.gif", "matching.png"):
        assert (tmp_path / name).stat().st_size > 0


def test_shipped_2v2_spec_value_and_bound_follow_the_analysis() -> None:
    """Exact 0 (defender 1 is nearer the target than both attackers and guards it); bound 1
    (by the no-pincer theorem a defender beats an attacker 1v1 iff it is no farther from the
    target, computed here with the oracle's own distances)."""
    from oracle import graph_distances

    from reachavoid.specfile import load_module

    ns = load_module("specs/teams_2v2.py")
    sc = load_spec("specs/teams_2v2.py")
    arena, names = grid_arena(sc.arena.rows, sc.arena.cols, sc.arena.obstacles)
    idx = {x: i for i, x in enumerate(names)}
    dist = graph_distances(arena, sc.neighbours, idx[sc.target])
    beats = [[dist[idx[d[0]]] <= dist[idx[a[0]]] for d in sc.defenders] for a in sc.attackers]
    assert beats == [[True, False], [True, False]]
    team = team_of(sc)
    assert solve_attackers(team).start_value == ns["expected_value"] == 0
    asg = assign(team)
    assert asg.bound == ns["expected_bound"] == 1
    assert (asg.beats == np.array(beats)).all()


def test_matching_picture_draws_every_robot_and_the_chosen_units() -> None:
    from reachavoid.viz.teams import plot_matching

    fig = plot_matching(["d1", "d2", "d3"], ["a1", "a2"], [(0, 0), (1, 0)], [(1, 2, 1)],
                        [((0,), 0), ((1, 2), 1)], title="t")
    ax = fig.axes[0]
    labels = {t.get_text() for t in ax.texts}
    assert labels == {"d1", "d2", "d3", "a1", "a2"}
    bold = [ln for ln in ax.lines if ln.get_linewidth() == 2.5]
    assert len(bold) == 3  # one line for the single unit, two for the pair


def test_cli_team_rejects_the_omega_engine(capsys) -> None:
    assert main(["synth", "specs/pincer.py", "--engine", "omega"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "engine" in err[0]


def test_exact_value_with_initial_sets_is_max_over_attackers_min_over_defenders() -> None:
    opts = dict(neighbours=4, stay=True, capture="same-cell", objective="reach-avoid", defender_moves="free")
    sc = Scenario(arena=GridArena(3, 3), target="P23", attackers=({"P11", "P31"}, "P13"),
                  defenders=({"P22", "P33"},), **opts)
    arena, names = grid_arena(3, 3)
    idx = {x: i for i, x in enumerate(names)}
    rules = TeamRules(target=idx["P23"], **opts)
    want = max(min(attackers_value(arena, rules, (idx[a1], idx["P13"]), (idx[d],)) for d in ("P22", "P33"))
               for a1 in ("P11", "P31"))
    sol = solve_attackers(team_of(sc))
    assert sol.start_value == want
    a0, d0 = sol.starts
    assert min(attackers_value(arena, rules, a0, (d,)) for d in (idx["P22"], idx["P33"])) == want
    assert len(d0) == 1 and d0[0] in (idx["P22"], idx["P33"])
