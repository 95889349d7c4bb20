"""Start-up stays light: the heavy libraries load only in the commands that use them.

Checked on ``sys.modules`` in a fresh interpreter (not by timing).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("cvxpy", "matplotlib", "tulip", "polytope", "jax", "dask")
#: Not heavy, but not needed to parse a command line or to run ``games`` (0.25 s).
SOLVER = ("omega", "networkx", "dd")


def _loaded(code: str) -> set[str]:
    probe = code + "\nimport sys, json\nprint(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize(
    "code",
    [
        "import reachavoid.cli",
        "import reachavoid.cli.parser as c; c._parser()",
        # parsing a command other than simulate does not load the solver's chain
        "import reachavoid.cli.parser as c; c._parser().parse_args(['games', 'specs/example1.py'])",
        "import reachavoid.grid.solve.synthesis, reachavoid.grid.check.verify, reachavoid.grid.report.files",
        # the games command on a grid: partition, abstraction and the table
        "from reachavoid import load_spec\n"
        "from reachavoid.grid.model.abstraction import build_abstraction\n"
        "from reachavoid.grid.model.games import build_games\n"
        "build_games(build_abstraction(load_spec('specs/example1.py')))",
    ],
)
def test_no_heavy_imports(code: str) -> None:
    loaded = _loaded(code)
    heavy = loaded & set(HEAVY)
    assert not heavy, f"{code!r} imports {sorted(heavy)}"
    if "synthesis" not in code:
        assert not loaded & set(SOLVER), f"{code!r} imports {sorted(loaded & set(SOLVER))}"


def test_probe_sees_heavy_imports() -> None:
    """The probe itself detects a heavy import (so the test above can fail)."""
    assert "polytope" in _loaded("import polytope")


def test_synth_without_figures_loads_no_plotting(tmp_path) -> None:
    """``synth --no-figures`` writes no picture and never imports matplotlib or graphviz."""
    out = tmp_path / "ex1"
    code = (
        "from reachavoid.cli import main\n"
        f"assert main(['synth', 'specs/example1.py', '--objective', 'reach-avoid', '--no-stay', "
        f"'--quiet', '--no-figures', '--out', {str(out)!r}]) == 0"
    )
    loaded = _loaded(code)
    assert not loaded & {"matplotlib", "graphviz", "cvxpy", "tulip"}, sorted(loaded & set(HEAVY))
    assert (out / "summary.json").exists() and not list(out.glob("*.png"))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["realizable"] and "not written" in summary["outputs"]["strategy_png"]


def test_explicit_check_on_a_large_arena_is_refused_in_one_line(tmp_path, capsys) -> None:
    from reachavoid.cli import main

    spec = tmp_path / "big.py"
    spec.write_text("from reachavoid import GridArena, Scenario\n"
                    "scenario = Scenario(arena=GridArena(40, 40), target='P2_40', attacker='P1_1', "
                    "defender='P40_1', defender_moves='free')\n")
    assert main(["synth", str(spec), "--check", "explicit", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("reachavoid: error:") and "--check explicit" in err[0]
    assert not (tmp_path / "o").exists()


def test_synth_with_omega_engine_on_an_unrealizable_spec(tmp_path, capsys) -> None:
    """omega's generic engine gives no strategies: the run says what was checked and does not fail."""
    from reachavoid.cli import main

    assert main(["synth", "specs/example1.py", "--engine", "omega", "--no-figures", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "UNREALIZABLE" in out and "counterstrategy" in out  # W alone certifies the attacker's side here


def test_synth_with_figures_loads_no_matplotlib(tmp_path) -> None:
    """Example 1's pictures: the automata by graphviz, winning_region.png by Pillow."""
    out = tmp_path / "ex1"
    code = (
        "from reachavoid.cli import main\n"
        f"assert main(['synth', 'specs/example1.py', '--quiet', '--out', {str(out)!r}]) == 0"
    )
    loaded = _loaded(code)
    assert "matplotlib" not in loaded
    summary = json.loads((out / "summary.json").read_text())
    for key in ("winning_region", "counter_png", "nearest_png"):
        assert (out / summary["outputs"][key]).stat().st_size > 0, key


def test_simulate_no_gif_writes_no_animation(tmp_path) -> None:
    from reachavoid.cli import main

    out = tmp_path / "sim"
    assert main(["simulate", "specs/example1.py", "--objective", "reach-avoid", "--no-stay", "--no-gif",
                 "--attacker-path", "P11,P12", "--out", str(out)]) == 0
    data = json.loads((out / "sim.json").read_text())
    assert data["files"] == ["sim.json", "sim.png"] and not list(out.glob("*.gif"))


def test_continuous_synth_no_figures_draws_no_region(tmp_path) -> None:
    """--no-figures skips the region pictures (their counts stay in summary.json), without matplotlib."""
    out = tmp_path / "c"
    code = (
        "from reachavoid.cli import main\n"
        f"assert main(['synth', 'specs/continuous_open.py', '--quiet', '--no-figures', '--resolution', '8', "
        f"'--out', {str(out)!r}]) == 0"
    )
    assert "matplotlib" not in _loaded(code)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["files"] == ["strategy.json", "strategy.npz", "summary.json", "values.npz"]  # no picture
    for key in ("region_defender", "region_attacker", "values_png"):
        assert summary["outputs"][key] == "not written: figures were not asked for (--no-figures)"
    assert {"defender_slice", "attacker_slice"} <= set(summary["classes"])
