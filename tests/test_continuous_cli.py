"""The continuous game from the command line: synth, query, the shipped specs, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from reachavoid import ContinuousScenario, SpecError, load_spec
from reachavoid.cli import main
from reachavoid.specfile import load_module

SPECS = sorted(Path("specs").glob("continuous_*.py"))


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.stem)
def test_shipped_continuous_spec(path: Path) -> None:
    """At the shipped resolution, the verdict is the one the spec declares."""
    from reachavoid.continuous.solve.result import solve_continuous
    from reachavoid.continuous.solve.verdict import start_verdict as verdict

    sc = load_spec(path)
    assert isinstance(sc, ContinuousScenario)
    if sc.team:  # several defenders (tests/test_continuous_team.py)
        from reachavoid.cli import continuous_team as team_cli
        from reachavoid.continuous.solve.team_result import solve_team_continuous

        got = team_cli.verdict(solve_team_continuous(sc))
    else:
        got = verdict(solve_continuous(sc))
    assert got["defender_wins"] is load_module(path)["expected_defender_wins"]
    if path.stem in ("continuous_obstacles", "continuous_box"):  # the game, not a certificate at the start, decides
        assert got["certified_by"] == "finite game"


@pytest.mark.slow
def test_synth_writes_summary_and_pictures(tmp_path: Path, capsys) -> None:
    argv = ["synth", "specs/continuous_obstacles.py", "--resolution", "24", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data == json.loads((tmp_path / "summary.json").read_text())
    assert isinstance(data["defender_wins"], bool) and data["spec"]["resolution"] == 24
    assert data["parameters"]["tau"] > 0 and data["parameters"]["winning_states"] > 0
    assert "v_a" in data["guarantee"]
    for name in ("region_defender.png", "region_attacker.png"):
        assert (tmp_path / name).stat().st_size > 1000
    assert not list(tmp_path.glob(".*tmp"))


def _spec(tmp_path: Path, body: str) -> Path:
    p = tmp_path / "cspec.py"
    p.write_text("from reachavoid import ContinuousScenario\nscenario = ContinuousScenario(" + body + ")\n")
    return p


SMALL = ("domain=(0, 0, 10, 10), target=(5.0, 5.0), target_radius=0.3, capture_radius=0.6, "
         "attacker=(1.0, 1.0), defender=(9.0, 1.0), resolution=16")


def test_query_csv_and_single_pair(tmp_path: Path, capsys) -> None:
    spec = _spec(tmp_path, SMALL)
    pairs = tmp_path / "in.csv"
    pairs.write_text("xa,ya,xd,yd\n1,1,5,5\n5.2,5.0,9,9\n0,0,10,10\n")
    out = tmp_path / "out.csv"
    assert main(["query", str(spec), "--pairs", str(pairs), "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0] == "xa,ya,xd,yd,defender_wins,winner,margin,time,slack,certificate"
    assert [line.split(",")[4] for line in lines[1:]] == ["1", "0", "0"]
    assert lines[2].split(",")[7:] == ["0.0", lines[2].split(",")[6], "escape"]  # inside T: arrives at once
    assert [line.split(",")[5] for line in lines[1:2]] == ["defender"]
    assert lines[2].split(",")[5] == "attacker"  # the attacker starts inside the target, far from capture
    capsys.readouterr()
    assert main(["query", str(spec), "--attacker-at", "1,1", "--defender-at", "5,5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["defender_wins"] == 1 and data["first_action"]["mode"] == "guard"
    from reachavoid.continuous.solve.result import solve_continuous

    res = solve_continuous(load_spec(spec))
    got = res.defender_wins(np.array([1.0, 5.2, 0.0]), np.array([1.0, 5.0, 0.0]),
                            np.array([5.0, 9.0, 10.0]), np.array([5.0, 9.0, 10.0]))
    assert got.tolist() == [True, False, False]


@pytest.mark.parametrize("args,needle", [
    (["--pairs", "MISSING.csv", "--out", "o.csv"], "no such file"),
    (["--attacker-at", "1,x", "--defender-at", "5,5"], "--attacker-at needs X,Y"),
    (["--attacker-at", "1,1"], "give both"),
    (["--attacker-at", "5,5", "--defender-at", "11,5"], "not in the free space"),
    (["--resolution", "1", "--attacker-at", "1,1", "--defender-at", "5,5"], "field 'resolution'"),
    (["--tau", "-1", "--attacker-at", "1,1", "--defender-at", "5,5"], "field 'tau'"),
])
def test_query_bad_input_is_one_line_exit_2(tmp_path: Path, capsys, args, needle) -> None:
    spec = _spec(tmp_path, SMALL)
    assert main(["query", str(spec), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("reachavoid: error:") and "\n" not in err and needle in err, err


def test_query_bad_csv_rows(tmp_path: Path, capsys) -> None:
    spec = _spec(tmp_path, SMALL)
    bad = tmp_path / "bad.csv"
    for text, needle in [("a,b,c,d\n1,1,1,1\n", "header"), ("xa,ya,xd,yd\n1,1,1\n", "line 2"),
                         ("xa,ya,xd,yd\n1,1,2,2\n1,nan,1,1\n", "line 3")]:
        bad.write_text(text)
        assert main(["query", str(spec), "--pairs", str(bad), "--out", str(tmp_path / "o.csv")]) == 2
        err = capsys.readouterr().err
        assert needle in err and str(bad) in err
        assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("body,field", [
    ("domain=(0, 0, -1, 10), target=(5.0, 5.0), attacker=(1.0, 1.0), defender=(9.0, 1.0)", "domain"),
    ("domain=[(0, 0), (10, 0), (5, 2), (5, 10)], target=(5.0, 5.0), attacker=(1.0, 1.0), defender=(9.0, 1.0)",
     "domain"),
    ("domain=(0, 0, 10, 10), target=(15.0, 5.0), attacker=(1.0, 1.0), defender=(9.0, 1.0)", "target"),
    ("domain=(0, 0, 10, 10), target=(5.0, 5.0), target_radius=-1, attacker=(1.0, 1.0), defender=(9.0, 1.0)",
     "target_radius"),
    ("domain=(0, 0, 10, 10), target=(5.0, 5.0), attacker_speed=0, attacker=(1.0, 1.0), defender=(9.0, 1.0)",
     "attacker_speed"),
    ("domain=(0, 0, 10, 10), target=(5.0, 5.0), capture_radius='a', attacker=(1.0, 1.0), defender=(9.0, 1.0)",
     "capture_radius"),
    ("domain=(0, 0, 10, 10), target=(5.0, 5.0), attacker=(1.0,), defender=(9.0, 1.0)", "attacker"),
    ("domain=(0, 0, 10, 10), target=(8.0, 8.0), attacker=(1.0, 1.0), defender=(4.5, 4.5), "
     "obstacles=[[(4, 4), (6, 4), (6, 6), (4, 6)]]", "defender"),
    ("domain=(0, 0, 10, 10), target=(5.0, 5.0), attacker=(1.0, 1.0), defender=(9.0, 1.0), "
     "obstacles=[[(4, 4), (6, 4), (6, 6), (4, 6)]]", "target"),
    ("domain=(0, 0, 10, 10), target=(5.0, 5.0), attacker=(1.0, 1.0), defender=(9.0, 1.0), "
     "obstacles=[[(4, 4), (6, 6), (6, 4), (4, 6)]]", "obstacles[0]"),
    ("domain=(0, 0, 10, 10), target=(5.0, 5.0), attacker=(1.0, 1.0), defender=(9.0, 1.0), tau=0", "tau"),
    ("domain=(0, 0, 10, 10), target=(5.0, 5.0), attacker=(1.0, 1.0), defender=(9.0, 1.0), resolution=2.5",
     "resolution"),
    ("domain=(0, 0, 10, 10), target=[(1, 1), (2, 1), (2, 2)], target_radius=0.5, attacker=(5.0, 1.0), "
     "defender=(9.0, 1.0)", "target_radius"),
])
def test_bad_continuous_spec_names_the_field(tmp_path: Path, capsys, body: str, field: str) -> None:
    spec = _spec(tmp_path, body)
    with pytest.raises(SpecError) as exc:
        load_spec(spec)
    assert exc.value.field == field and exc.value.source == str(spec)
    assert main(["synth", str(spec)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("reachavoid: error:") and f"field '{field}'" in err and "\n" not in err


def test_grid_commands_refuse_continuous_specs(tmp_path: Path, capsys) -> None:
    spec = _spec(tmp_path, SMALL)
    assert main(["games", str(spec)]) == 2
    assert "ContinuousScenario" in capsys.readouterr().err
    assert main(["query", "specs/example1.py", "--attacker-at", "1,1", "--defender-at", "2,2"]) == 2
    assert "continuous spec" in capsys.readouterr().err
    assert main(["synth", "specs/example1.py", "--resolution", "8"]) == 2
    assert "only for continuous specs" in capsys.readouterr().err
    assert main(["synth", str(spec), "--objective", "paper"]) == 2
    assert "not an option of a continuous spec" in capsys.readouterr().err
    assert main(["synth", str(spec), "--engine", "omega"]) == 2
    assert "--engine is not an option" in capsys.readouterr().err
    assert main(["synth", str(spec), "--resolution", "400"]) == 2
    assert "from 2 to 160" in capsys.readouterr().err


def test_start_regions_verdict_holds_pointwise(tmp_path: Path) -> None:
    """A region verdict: every sampled attacker start has a certified defender start in its region."""
    from reachavoid.continuous.solve.result import solve_continuous
    from reachavoid.continuous.solve.verdict import start_verdict as verdict

    sc = ContinuousScenario(domain=(0, 0, 10, 10), target=(5.0, 5.0), target_radius=0.3, capture_radius=0.6,
                            attacker=[(0.5, 0.5), (2.0, 0.5), (2.0, 1.5), (0.5, 1.5)],
                            defender=[(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)], resolution=24)
    res = solve_continuous(sc)
    assert verdict(res)["defender_wins"] is True
    rng = np.random.default_rng(3)
    xa = rng.uniform((0.5, 0.5), (2.0, 1.5), (200, 2))
    xd = np.stack(np.meshgrid(np.linspace(4, 6, 21), np.linspace(4, 6, 21)), -1).reshape(-1, 2)
    for p in xa:
        assert res.defender_wins(p[0], p[1], xd[:, 0], xd[:, 1]).any()
    far = sc.with_options(defender=[(9.0, 9.0), (9.9, 9.0), (9.9, 9.9), (9.0, 9.9)],
                          attacker=[(4.0, 4.0), (4.5, 4.0), (4.5, 4.5)])
    assert verdict(solve_continuous(far))["defender_wins"] is False


@pytest.mark.slow
def test_simulate_plays_the_certified_defender(tmp_path: Path, capsys) -> None:
    out = tmp_path / "sim"
    args = ["simulate", "specs/continuous_obstacles.py", "--attacker-policy", "adversarial", "--out", str(out)]
    assert main([*args, "--json"]) == 0
    play = json.loads(capsys.readouterr().out)
    assert play["defender_policy"] == "certified" and play["certified_start"]
    assert play["winner"] == "defender" and all(play["checks"].values()) and not play["violations"]
    assert (out / "adversarial.json").exists() and (out / "adversarial.png").exists()
    assert (out / "adversarial.gif").exists()


def test_simulate_refuses_an_uncertified_start_without_allow_fallback(tmp_path: Path, capsys) -> None:
    spec = _spec(tmp_path, SMALL.replace("attacker=(1.0, 1.0), defender=(9.0, 1.0)",
                                         "attacker=(4.4, 5.0), defender=(9.5, 9.5)"))
    out = tmp_path / "sim"
    assert main(["simulate", str(spec), "--attacker-policy", "straight", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a certified defender win" in err[0] and "--allow-fallback" in err[0]
    assert not out.exists()
    assert main(["simulate", str(spec), "--attacker-policy", "straight", "--out", str(out),
                 "--allow-fallback", "--json"]) == 0
    play = json.loads(capsys.readouterr().out)
    assert play["defender_policy"].startswith("chaser") and not play["certified_start"]
    assert play["winner"] == "attacker"  # the straight run is a sure attacker win from this start


def test_simulate_policy_names_are_checked_per_spec_kind(tmp_path: Path, capsys) -> None:
    spec = _spec(tmp_path, SMALL)
    assert main(["simulate", str(spec), "--attacker-policy", "greedy", "--out", str(tmp_path / "a")]) == 2
    assert "attacker_policy" in capsys.readouterr().err
    assert main(["simulate", str(spec), "--attacker-path", "P11,P12", "--out", str(tmp_path / "b")]) == 2
    assert "--attacker-path" in capsys.readouterr().err
    assert main(["simulate", "specs/example1.py", "--attacker-policy", "adversarial"]) == 2
    assert "for continuous specs" in capsys.readouterr().err
