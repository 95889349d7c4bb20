"""Bad input: one clear message naming the file, the field and what is valid; exit 2, no traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from reachavoid import Arena, GridArena, Scenario, SpecError, load_spec
from reachavoid.cli import main
from reachavoid.grid.model.partition import build_partition

GOOD = '''
from reachavoid import GridArena, Scenario
scenario = Scenario(arena=GridArena(rows=3, cols=3), target="P23", attacker="P11", defender="P31")
'''

SQUARE = [(0, 0), (1, 0), (1, 1), (0, 1)]


def _spec(tmp_path: Path, text: str, name: str = "bad.py") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


CASES = {
    "syntax": ("scenario = Scenario(", "syntax error"),
    "unknown_cell": (GOOD.replace('"P23"', '"P99"'), "field 'target': unknown cell 'P99'"),
    "bad_option": (GOOD.replace('defender="P31"', 'defender="P31", objective="win"'), "field 'objective'"),
    "no_scenario": ("x = 1\n", "field 'scenario'"),
    "overlap": (
        "from reachavoid import Arena, Scenario\n"
        "scenario = Scenario(arena=Arena.from_polygons({'A': [(0,0),(2,0),(2,1),(0,1)],"
        " 'B': [(1,0),(3,0),(3,1),(1,1)]}), target='A', attacker='B', defender='A')\n",
        "overlap",
    ),
    "nonconvex": (
        "from reachavoid import Arena, Scenario\n"
        "scenario = Scenario(arena=Arena.from_polygons({'A': [(0,0),(2,0),(1,0.5),(2,1),(0,1)],"
        " 'B': [(2,0),(3,0),(3,1),(2,1)]}), target='A', attacker='B', defender='A')\n",
        "not convex",
    ),
    "gap": (
        "from reachavoid import Arena, Scenario\n"
        "scenario = Scenario(arena=Arena.from_polygons({'A': [(0,0),(1,0),(1,1),(0,1)],"
        " 'B': [(2,0),(3,0),(3,1),(2,1)]}), target='A', attacker='B', defender='A')\n",
        "do not tile",
    ),
    "target_obstacle": (GOOD.replace("cols=3)", "cols=3, obstacles=('P23',))"), "P23 is an obstacle"),
    "runtime_error": ("from reachavoid import GridArena\nscenario = GridArena(rows=0, cols=3)\n", "arena.rows"),
    "bad_initial_type": (GOOD.replace('attacker="P11"', "attacker=3"), "field 'attacker'"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_load_spec_errors(tmp_path: Path, case: str) -> None:
    text, needle = CASES[case]
    p = _spec(tmp_path, text)
    with pytest.raises(SpecError) as info:
        load_spec(p)
    msg = str(info.value)
    assert needle in msg
    assert str(p) in msg  # names the file


@pytest.mark.parametrize("case", sorted(CASES))
def test_cli_exit_2_one_line(tmp_path: Path, case: str, capsys) -> None:
    p = _spec(tmp_path, CASES[case][0])
    assert main(["games", str(p)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("reachavoid: error: ")


def test_cli_bad_options(capsys) -> None:
    for argv in (
        ["games", "specs/example1.py", "--bogus"],
        ["synth", "specs/example1.py", "--objective", "win"],
        ["games", "specs/example1.py", "--defender", "P99", "--attacker", "P11"],
        ["games", "specs/example1.py", "--defender", "P11", "--attacker", "P11"],
        ["synth", "specs/missing.py"],
        ["frobnicate"],
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "error" in err[0], (argv, err)


def test_cli_subprocess_has_no_traceback(tmp_path: Path) -> None:
    p = _spec(tmp_path, CASES["overlap"][0])
    run = subprocess.run(
        [sys.executable, "-m", "reachavoid.cli", "synth", str(p), "--out", str(tmp_path / "out")],
        capture_output=True, text=True,
    )
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    assert not (tmp_path / "out").exists()  # nothing half-written


def test_scenario_validation_in_python() -> None:
    with pytest.raises(SpecError, match="game_stay=True needs stay=True"):
        Scenario(arena=GridArena(3, 3), target="P23", attacker="P11", defender="P31",
                 stay=False, game_stay=True)
    with pytest.raises(SpecError, match="choose one of"):
        Scenario(arena=GridArena(3, 3), target="P23", attacker="P11", defender="P31", neighbours=6)
    sc = Scenario(arena=GridArena(3, 3), target="P23", attacker="P11", defender="P31")
    with pytest.raises(SpecError, match="unknown option"):
        sc.with_options(colour="red")
    with pytest.raises(SpecError, match="obstacle"):
        build_partition(Scenario(arena=GridArena(3, 3, obstacles=("P44",)), target="P23",
                                 attacker="P11", defender="P31"))
    with pytest.raises(SpecError, match="at least 3 vertices"):
        Arena.from_polygons({"A": [(0, 0), (1, 0)], "B": SQUARE})


def test_long_grid_names() -> None:
    sc = Scenario(arena=GridArena(12, 3), target="P1_3", attacker="P12_1", defender="P2_2")
    part = build_partition(sc)
    assert part.names[0] == "P1_1" and part.size == 36
    assert part.cell("P2_3") == part.cell("P2_3")
    small = build_partition(Scenario(arena=GridArena(3, 3), target="P2_3", attacker="P11", defender="P31"))
    assert small.cell("P2_3") == small.cell("P23")
