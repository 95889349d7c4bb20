"""Saved strategies of grid teams (reachavoid.teams.control.saved) and `reachavoid next` on them.

The saved strategy must answer what the in-memory one answers (TeamStrategy.next_many
for k defenders, AttackersValue.reply for several attackers) on random states (seeded),
and refuse what it cannot answer with one QueryError.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import reachavoid
from reachavoid import GridArena, Scenario
from reachavoid.grid.control.export import QueryError
from reachavoid.specfile import load_spec
from reachavoid.teams.control.saved import save_attackers, save_defenders
from reachavoid.teams.model.team import team_of
from reachavoid.teams.solve.defenders import Moves
from reachavoid.teams.solve.engine import solve_team

ROOT = Path(__file__).resolve().parents[1]

#: Reach-avoid on a 4x4 room with both defenders far from the target: attacker P43 next to the
#: target P44 with the defenders in P11, P12 is lost for them (the attacker steps on the target).
ROOM = Scenario(arena=GridArena(rows=4, cols=4), target="P44", attacker="P41", defenders=("P14", "P34"),
                neighbours=4, stay=True, capture="same-cell", objective="reach-avoid", defender_moves="free")


def _refused(fn, *args, match: str) -> QueryError:
    """The QueryError of ``fn(*args)`` with its traceback dropped (tests/test_simulate.py, spec_error:
    a traceback cycle may let the garbage collector free a CUDD manager before its nodes)."""
    with pytest.raises(QueryError, match=match) as info:
        fn(*args)
    err = info.value
    del info
    err.__traceback__ = err.__context__ = err.__cause__ = None
    return err


def _saved(res, tmp: Path):
    save_defenders(res, tmp)
    return reachavoid.load_strategy(tmp)


def _random_states(res, rng, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Winning live states (a, D) and one legal attacker move of each, uniformly drawn."""
    n, k = res.team.abstraction.partition.size, res.team.k
    a = rng.integers(n, size=4 * count)
    D = rng.integers(n, size=(4 * count, k))
    mv = Moves(res.team)
    keep = res.contains(a, D) & ~mv.frozen(a, D)
    a, D = a[keep][:count], D[keep][:count]
    moves = mv.attacker(a, D)
    pick = [rng.choice(row[row >= 0]) for row in moves]
    return a, D, np.array(pick, dtype=np.int64)


@pytest.mark.parametrize("spec,engine", [("pincer", None), ("pincer", "bdd"), ("room", None), ("room", "bdd"),
                                         ("room-game", None)])
def test_saved_defenders_answer_as_the_in_memory_strategy(spec, engine, tmp_path):
    """Both engines' saved forms (BDD layers; the explicit engine's level array) answer as in memory."""
    sc = {"pincer": lambda: load_spec(str(ROOT / "specs/pincer.py")), "room": lambda: ROOM,
          "room-game": lambda: ROOM.with_options(defender_moves="game", encoding="integer")}[spec]()
    res = solve_team(team_of(sc), engine=engine)
    saved = _saved(res, tmp_path)
    a, D, an = _random_states(res, np.random.default_rng(7), 300)
    assert len(a) >= 100
    mine, theirs = res.strategy.next_many(a, D, an), saved.next_many(a, D, an)
    assert (mine >= 0).all() and np.array_equal(mine, theirs)
    names = res.team.abstraction.partition.names
    for x, ds, y, want in list(zip(a, D, an, mine))[:20]:  # by name, through query
        got = saved.query(names[x], [names[z] for z in ds], names[y])
        assert got["defenders_to"] == [names[z] for z in want]
    assert np.array_equal(saved.contains(a, D), res.contains(a, D))


def test_saved_defenders_refuse_losing_states_and_illegal_moves(tmp_path):
    res = solve_team(team_of(ROOM))
    saved = _saved(res, tmp_path)
    assert not bool(res.contains(np.array([res.team.abstraction.partition.cell("P43")]),
                                 np.array([[0, 1]]))[0])  # the analysis above, by the solver
    assert _refused(saved.query, "P43", ["P11", "P12"], "P42", match="do not win").field == "defender"
    _refused(saved.query, "P41", ["P14", "P34"], "P43", match="not a legal attacker move")
    _refused(saved.query, "P41", ["P14", "P99"], "P42", match="unknown cell")
    _refused(saved.query, "P41", ["P14"], "P42", match="needs 2 entries")
    _refused(saved.query, "P14", ["P14", "P34"], "P14", match="game is over")


def test_saved_attackers_answer_as_the_exact_value(tmp_path):
    from reachavoid.teams.solve.attackers import resolve, solve_attackers

    team = team_of(load_spec(str(ROOT / "specs/teams_2v2.py")))
    sol = solve_attackers(team)
    save_attackers(sol, tmp_path)
    saved = reachavoid.load_strategy(tmp_path)
    ab, rng = team.abstraction, np.random.default_rng(3)
    n, names = ab.partition.size, ab.partition.names
    checked = 0
    while checked < 60:
        a = rng.integers(n + 2, size=team.m)
        d = rng.integers(n, size=team.k)
        a = resolve(n, ab.target, a[None], d[None])[0]
        if (a >= n).all():
            continue
        an = np.array([x if x >= n else rng.choice(ab.moves[x][ab.moves[x] >= 0]) for x in a])
        want = sol.reply(a, d, an)
        assert saved.reply(a, d, an) == want
        word = lambda c: names[c] if c < n else ("captured", "scored")[c - n]  # noqa: E731
        got = saved.query([word(x) for x in a], [names[x] for x in d], [word(x) for x in an])
        assert got["defenders_to"] == [names[x] for x in want]
        checked += 1
    _refused(saved.query, ["P46", "P66"], ["P45", "P11"], ["P46", "P56"], match="already captured")


@pytest.mark.parametrize("spec,data", [("pincer", "strategy.npz"),
                                       pytest.param("teams_2v2", "strategy.npz", marks=pytest.mark.slow)])
def test_synth_writes_the_team_strategies(spec, data, tmp_path):
    from reachavoid.cli import main

    out = tmp_path / spec
    assert main(["synth", str(ROOT / f"specs/{spec}.py"), "--out", str(out), "--json", "--no-figures"]) == 0
    files = set(json.loads((out / "summary.json").read_text())["files"])
    assert {"strategy.json", data} <= files and not any(f.endswith((".png", ".gif")) for f in files)
    assert reachavoid.load_strategy(out).meta["scenario"] == spec


def test_next_cli_on_grid_team_folders(tmp_path, capsys):
    from reachavoid.cli import main

    out = tmp_path / "pincer"
    res = solve_team(team_of(load_spec(str(ROOT / "specs/pincer.py"))))
    save_defenders(res, out.mkdir() or out)
    assert main(["next", str(out), "--attacker", "P33", "--defender", "P11,P55", "--attacker-to", "P34"]) == 0
    line = capsys.readouterr().out.strip()
    cell = res.team.abstraction.partition.cell
    want = res.strategy.next(cell("P33"), (cell("P11"), cell("P55")), cell("P34"))
    assert line == (f"defenders P11,P55 -> {','.join(res.team.abstraction.partition.names[x] for x in want)} "
                    "(attacker P33 -> P34)")
    assert main(["next", str(out), "--attacker", "P33", "--defender", "P11,P55", "--attacker-to", "P34",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["rank"] >= 1
    for bad in (["--attacker", "P33", "--defender", "P11", "--attacker-to", "P34"],
                ["--attacker", "P33", "--defender", "P11,P55", "--attacker-to", "P35"],
                ["--attacker-at", "1,1", "--defender-at", "2,2"]):
        assert main(["next", str(out), *bad]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(x.startswith("reachavoid: error:") for x in err)


def test_damaged_team_folders_are_one_line_errors(tmp_path):
    from reachavoid.common.errors import SpecError
    from reachavoid.continuous.control.team_saved import save_continuous_team
    from reachavoid.continuous.solve.team_result import solve_team_continuous

    grid, cont, packed = tmp_path / "grid", tmp_path / "cont", tmp_path / "packed"
    save_defenders(solve_team(team_of(ROOM), engine="bdd"), grid.mkdir() or grid)
    save_defenders(solve_team(team_of(ROOM), engine="explicit"), packed.mkdir() or packed)
    (packed / "strategy.npz").write_bytes(b"not a zip")
    save_continuous_team(solve_team_continuous(load_spec(str(ROOT / "specs/continuous_two_defenders.py"))
                                               .with_options(resolution=8)), cont.mkdir() or cont)
    (grid / "strategy.bdd.json").write_text("{not json")
    (cont / "strategy.npz").unlink()
    for folder, words in ((grid, "cannot load the BDDs"), (cont, "the data file is missing"),
                          (packed, "cannot read the data file")):
        with pytest.raises(SpecError, match=words) as info:
            reachavoid.load_strategy(folder)
        del info
    meta = json.loads((grid / "strategy.json").read_text())
    del meta["slot"]
    (grid / "strategy.json").write_text(json.dumps(meta))
    with pytest.raises(SpecError, match="missing slot") as info:
        reachavoid.load_strategy(grid)
    del info


def test_saved_assignment_answers_as_the_in_memory_assignment(tmp_path):
    """The assignment's saved units (written by synth where the exact value is too large) reply as
    ``Assignment.reply``; where a unit has no move (it loses from that state) both refuse."""
    from reachavoid.teams.control.saved import save_assignment
    from reachavoid.teams.solve.assignment import assign
    from reachavoid.teams.solve.attackers import resolve

    team = team_of(load_spec(str(ROOT / "specs/teams_2v2.py")))
    asg = assign(team)
    assert asg.units and asg.pair is not None
    save_assignment(asg, tmp_path)
    saved = reachavoid.load_strategy(tmp_path)
    ab, rng = team.abstraction, np.random.default_rng(4)
    n = ab.partition.size
    answered = refused = 0
    for _ in range(150):
        a = resolve(n, ab.target, rng.integers(n + 2, size=team.m)[None], (d := rng.integers(n, size=team.k))[None])[0]
        if (a >= n).all():
            continue
        an = np.array([x if x >= n else rng.choice(ab.moves[x][ab.moves[x] >= 0]) for x in a])
        try:
            want = asg.reply(a, d, an)
        except KeyError:
            _refused(saved.reply, a, d, an, match="does not win from this state")
            refused += 1
            continue
        assert saved.reply(a, d, an) == want
        answered += 1
    assert answered >= 40 and refused >= 5
    names = ab.partition.names
    got = saved.query(["P26", "P66"], ["P45", "P11"], ["P36", "P56"])
    assert got["bound"] == asg.bound and got["defenders_to"] == [names[x] for x in asg.reply(
        np.array([names.index("P26"), names.index("P66")]), np.array([names.index("P45"), names.index("P11")]),
        np.array([names.index("P36"), names.index("P56")]))]


def test_synth_beyond_the_exact_value_saves_the_assignment(tmp_path, capsys):
    from reachavoid.cli import main

    spec = tmp_path / "three.py"  # 38^3 * 36^2 = 7.1e7 joint states: above the exact solver's limit
    spec.write_text("from reachavoid import GridArena, Scenario\nscenario = Scenario(arena=GridArena(rows=6, "
                    'cols=6), target="P66", attackers=("P11", "P16", "P61"), defenders=("P56", "P65"), '
                    'objective="reach-avoid", stay=True, defender_moves="free")\n')
    out = tmp_path / "o"
    assert main(["synth", str(spec), "--out", str(out), "--json", "--no-figures"]) == 0
    assert json.loads(capsys.readouterr().out)["outputs"] == {"strategy": "strategy.json"}  # no pictures asked
    assert reachavoid.load_strategy(out).meta["kind"] == "assignment"
    assert main(["next", str(out), "--attacker", "P11,P16,P61", "--defender", "P56,P65",
                 "--attacker-to", "P12,P26,P51"]) == 0
    assert "at most 1 score from the starts" in capsys.readouterr().out
