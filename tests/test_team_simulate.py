"""`reachavoid simulate` on team specs, grid and continuous: every shipped team spec runs, the
checks pass, the pictures are written, and a start the team does not win is refused unless
--allow-fallback (which labels the fallback)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from scenarios import some_slow

from reachavoid.cli import main
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.specfile import load_spec

ROOT = Path(__file__).resolve().parents[1]


def _team_specs() -> list[str]:
    """Every shipped spec with several robots (defenders=, attackers=)."""
    out = []
    for p in sorted((ROOT / "specs").glob("*.py")):
        sc = load_spec(str(p))
        many = sc.team if isinstance(sc, ContinuousScenario) else sc.defenders is not None or sc.attackers is not None
        if many:
            out.append(p.name)
    return out


def test_the_shipped_team_specs_are_the_known_ones():
    assert _team_specs() == ["continuous_two_defenders.py", "pincer.py", "teams_2v2.py"]


@pytest.mark.parametrize("spec", [pytest.param(s, marks=pytest.mark.slow) if s == "teams_2v2.py" else s
                                  for s in _team_specs()])  # several attackers: also the fast refusal test below
def test_simulate_runs_every_shipped_team_spec(spec, tmp_path, capsys):
    out = tmp_path / "o"
    cont = spec.startswith("continuous")
    extra = ["--attacker-policy", "straight"] if cont else []
    assert main(["simulate", str(ROOT / "specs" / spec), "--out", str(out), *extra, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    stem = data["name"]
    assert sorted(p.name for p in out.iterdir()) == data["files"] == sorted(f"{stem}.{e}" for e in ("gif", "json", "png"))
    if cont:
        assert data["winner"] == "defender" and data["certified_start"] and all(data["checks"].values())
        assert data["violations"] == [] and len(data["defenders"]) == 2
    else:
        assert data["plan_violations"] == 0 and data["defender_policy"] in ("strategy", "exact optimal reply")
        assert data.get("value", 0) == 0
        assert data["outcome"] in ("captured", "all out")
        assert len(data["defenders_xy"]) == 2 and len({len(x) for x in data["attackers_xy"] + data["defenders_xy"]}) == 1


@pytest.mark.slow
def test_simulate_plays_every_attacker_policy_against_the_continuous_team(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["simulate", str(ROOT / "specs/continuous_two_defenders.py"), "--out", str(out), "--json"]) == 0
    plays = json.loads(capsys.readouterr().out)
    assert len(plays) == 5 and all(p["winner"] == "defender" and all(p["checks"].values()) for p in plays)
    assert sum(p["name"] + ".gif" in p["files"] for p in plays) == 1


@pytest.mark.parametrize("policy", some_slow(["path", "greedy", "random"], 0))
def test_grid_team_policies_and_no_gif(policy, tmp_path, capsys):
    out = tmp_path / "o"
    how = ["--attacker-path", "P33,P34,P35"] if policy == "path" else ["--attacker-policy", policy]
    assert main(["simulate", str(ROOT / "specs/pincer.py"), *how, "--out", str(out), "--no-gif", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert not any(f.endswith(".gif") for f in data["files"]) and data["plan_violations"] == 0
    assert data["defender_policy"] == "strategy"
    if policy == "path":
        assert [c[0] for c in data["attacker_cells"]][:2] == ["P33", "P34"]


LOSING = {
    "one_attacker.py": 'Scenario(arena=GridArena(rows=4, cols=4), target="P44", attacker="P43", '
                       'defenders=("P11", "P12"), objective="reach-avoid", stay=True, defender_moves="free")',
    "two_attackers.py": 'Scenario(arena=GridArena(rows=4, cols=4), target="P44", attackers=("P34", "P43"), '
                        'defenders=("P11",), objective="reach-avoid", stay=True, defender_moves="free")',
    "continuous.py": 'ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), obstacles=[], target=(5.0, 5.0), '
                     'target_radius=0.2, attacker_speed=1.0, defender_speed=1.0, capture_radius=0.5, '
                     'attacker=(4.0, 4.0), defenders=((9.5, 9.5), (0.5, 9.5)), resolution=12)',
}


@pytest.mark.parametrize("name", sorted(LOSING))
def test_simulate_refuses_a_start_the_team_does_not_win(name, tmp_path, capsys):
    """From a start next to the target with the defenders far away the team loses (by inspection:
    the attacker enters the target within one move or period); the refusal is one line."""
    spec = tmp_path / name
    spec.write_text(f"from reachavoid import ContinuousScenario, GridArena, Scenario\nscenario = {LOSING[name]}\n")
    extra = ["--attacker-policy", "straight"] if name == "continuous.py" else []
    assert main(["simulate", str(spec), "--out", str(tmp_path / "a"), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("reachavoid: error:") and "--allow-fallback" in err[0]
    assert not (tmp_path / "a").exists()
    assert main(["simulate", str(spec), "--out", str(tmp_path / "b"), *extra, "--allow-fallback", "--no-gif",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert "chasers" in data["defender_policy"] or "do not win" in data["defender_policy"]
    assert not any(f.endswith(".gif") for f in data["files"]) and (tmp_path / "b" / data["files"][0]).is_file()
    if name == "continuous.py":
        assert not data["certified_start"] and data["winner"] == "attacker"
    elif name == "one_attacker.py":
        assert data["outcome"] == "target-reached"


@pytest.mark.slow
def test_simulate_several_attackers_beyond_the_exact_value_plays_the_assignment(tmp_path, capsys):
    """Three attackers and two defenders on 6x6: 38^3 * 36^2 = 7.1e7 joint states, above the exact
    solver's limit; each defender starts on a cell next to the target, so it beats every attacker
    1v1 from afar (reach-avoid with stay: it steps onto the target), and two of three are covered."""
    spec = tmp_path / "three.py"
    spec.write_text("from reachavoid import GridArena, Scenario\nscenario = Scenario(arena=GridArena(rows=6, "
                    'cols=6), target="P66", attackers=("P11", "P16", "P61"), defenders=("P56", "P65"), '
                    'objective="reach-avoid", stay=True, defender_moves="free")\n')
    assert main(["simulate", str(spec), "--out", str(tmp_path / "a")]) == 2
    assert "up to 1 of 3 attackers score (assignment" in capsys.readouterr().err
    assert main(["simulate", str(spec), "--out", str(tmp_path / "b"), "--allow-fallback", "--no-gif", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["bound"] == 1 and "not computed" in data["exact"] and data["plan_violations"] == 0
    assert data["defender_policy"].startswith("assignment")
