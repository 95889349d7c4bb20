"""``--set FIELD=VALUE`` (reachavoid/overrides.py): parsed as literals, validated like the spec's own fields."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from reachavoid.common.errors import SpecError
from reachavoid.overrides import apply_overrides, overrides_json
from reachavoid.specfile import load_spec

ROOT = Path(__file__).resolve().parents[1]
EX1 = str(ROOT / "specs" / "example1.py")
OPEN = str(ROOT / "specs" / "continuous_open.py")


def test_grid_fields_equal_the_scenarios_own_replace() -> None:
    sc = load_spec(EX1)
    new = apply_overrides(sc, ["objective=capture", "capture='swap'", "attacker=('P11', 'P12')",
                               "arena.obstacles=('P22',)"])
    assert new == sc.with_options(objective="capture", capture="swap", attacker=("P11", "P12"),
                                  arena=type(sc.arena)(rows=3, cols=3, obstacles=("P22",)))
    assert new.name == sc.name
    assert overrides_json(new, ["objective=capture", "arena.obstacles=('P22',)"]) == {
        "objective": "capture", "arena.obstacles": ["P22"]}


def test_continuous_and_team_fields_are_typed_by_the_scenario() -> None:
    sc = apply_overrides(load_spec(OPEN), ["defender_speed=1", "capture_radius=0.4", "target=(6, 6)"])
    assert sc.defender_speed == 1.0 and isinstance(sc.defender_speed, float)
    assert sc.capture_radius == 0.4 and sc.target == (6.0, 6.0)
    two = apply_overrides(load_spec(ROOT / "specs" / "continuous_two_defenders.py"),
                          ["defender_speeds=[1.0, 1.5]"])
    assert two.defender_speeds == (1.0, 1.5)
    grid_team = apply_overrides(load_spec(ROOT / "specs" / "teams_2v2.py"), ["defenders=('P45', 'P12')"])
    assert grid_team.defenders == (("P45",), ("P12",))


@pytest.mark.parametrize("spec, pair, needle", [
    (EX1, "target=P99", "field 'target': unknown cell 'P99'"),
    (EX1, "objective=win", "field 'objective': 'win' is not valid; choose one of 'reach-avoid'"),
    (EX1, "stay=maybe", "field 'stay': 'maybe' is not a Python literal"),
    (EX1, "horizon=40.0", "field 'horizon': must be an integer"),
    (EX1, "arena.rows=0", "field 'arena.rows': must be an integer from 1 to 4096"),
    (EX1, "arena.foo=1", "unknown field 'arena.foo' of GridArena arena; valid: cols, obstacles, rows"),
    (EX1, "name=x", "unknown field 'name'"),
    (EX1, "stay", "needs FIELD=VALUE"),
    (EX1, "stay=True", "stay is set twice"),
    (OPEN, "defender_speed=-1", "field 'defender_speed': must be a positive number, got -1"),
    (OPEN, "speed_bound=cube", "field 'speed_bound': must be 'disk'"),
    (OPEN, "target=somewhere", "field 'target': 'somewhere' is not a Python literal"),
    (OPEN, "slack=0.3", "field 'slack': must be less than capture_radius / 2"),
])
def test_bad_overrides_name_the_field_and_what_is_valid(spec: str, pair: str, needle: str) -> None:
    pairs = [pair, pair] if needle.endswith("set twice") else [pair]
    with pytest.raises(SpecError) as err:
        apply_overrides(load_spec(spec), pairs)
    assert needle in str(err.value) and str(err.value).startswith("--set: ")


def test_unknown_field_lists_the_valid_ones() -> None:
    with pytest.raises(SpecError) as err:
        apply_overrides(load_spec(OPEN), ["speed=2"])
    msg = str(err.value)
    for name in ("attacker_speed", "capture_radius", "defender_speed", "resolution", "target_radius"):
        assert name in msg
    assert "name," not in msg


def _main(argv: list[str], capsys) -> tuple[int, str, str]:
    from reachavoid.cli import main

    capsys.readouterr()
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_synth_with_set_equals_the_edited_spec(tmp_path: Path, capsys) -> None:
    """The override solves the game of the spec file with the field edited (an independent route)."""
    edited = tmp_path / "example1.py"
    edited.write_text(Path(EX1).read_text().replace('objective="paper"', 'objective="capture"'))
    rc, _, _ = _main(["synth", EX1, "--set", "objective=capture", "--out", str(tmp_path / "a"),
                      "--no-figures", "--quiet"], capsys)
    assert rc == 0
    rc, _, _ = _main(["synth", str(edited), "--out", str(tmp_path / "b"), "--no-figures", "--quiet"], capsys)
    assert rc == 0
    a, b = (json.loads((tmp_path / x / "summary.json").read_text()) for x in "ab")
    assert a["overrides"] == {"objective": "capture"} and "overrides" not in b
    assert a["semantics"] == b["semantics"]
    assert (a["realizable"], a["winning_count"]) == (b["realizable"], b["winning_count"])


@pytest.mark.parametrize("argv, needle", [
    (["matrix", EX1, "--set", "neighbours=6"], "field 'neighbours': 6 is not valid; choose one of 4, 8"),
    (["games", EX1, "--set", "capture=swap", "--capture", "swap"], "give --set capture=... or --capture"),
    (["query", OPEN, "--set", "resolution=1", "--attacker-at", "1,1", "--defender-at", "9,1"],
     "field 'resolution': must be an integer from 2 to 160"),
    (["simulate", OPEN, "--set", "tau=0"], "field 'tau': must be a positive number"),
])
def test_every_spec_command_takes_set(argv: list[str], needle: str, tmp_path: Path, capsys) -> None:
    rc, _, err = _main([*argv, "--out", str(tmp_path / "o")] if argv[0] == "simulate" else argv, capsys)
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("reachavoid: error: --set: ") and needle in lines[0]
    assert not (tmp_path / "o").exists()


def test_query_answers_for_the_overridden_game(capsys) -> None:
    """A faster attacker turns the shipped certified start into a claim for the attacker."""
    base = ["query", OPEN, "--attacker-at", "1,1", "--defender-at", "9,1", "--json", "--set", "resolution=16"]
    rc, out, _ = _main(base, capsys)
    slow = json.loads(out)
    rc2, out, _ = _main([*base, "--set", "attacker_speed=3.0"], capsys)
    fast = json.loads(out)
    assert rc == rc2 == 0
    assert slow["winner"] == "defender" and fast["winner"] == "attacker"
    assert fast["certificate"] == "escape" and fast["time"] > 0 and fast["slack"] == fast["margin"]
