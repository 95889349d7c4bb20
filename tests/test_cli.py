"""The commands as a user runs them: the paper's game as JSON, synth files, simulate, matrix."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from reachavoid.cli import main


def test_games_json_is_the_papers_table(capsys) -> None:
    assert main(["games", "specs/example1.py", "--defender", "P31", "--attacker", "P11", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["rows"] == ["P32", "P21"] and out["cols"] == ["P12", "P21"]
    assert [[round(x, 3) if x != "inf" else x for x in row] for row in out["matrix"]] == [
        [0.707, 1.414],
        [1.0, "inf"],
    ]
    assert out["maximin"] == 1.0 and out["minimax"] == 1.0
    assert out["security_moves"] == ["P21"] and out["saddle_point"] is True


def test_games_table_csv(tmp_path: Path, capsys) -> None:
    csv = tmp_path / "games.csv"
    assert main(["games", "specs/example1.py", "--table", str(csv)]) == 0
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("defender,attacker,security_moves")
    assert len(lines) == 1 + 64
    assert "P31,P11,P21," in csv.read_text()
    assert "64 games solved" in capsys.readouterr().out


def test_synth_writes_the_files_and_summary(tmp_path: Path, capsys) -> None:
    out = tmp_path / "ex1"
    argv = ["synth", "specs/example1.py", "--objective", "reach-avoid", "--no-stay", "--out", str(out)]
    assert main(argv + ["--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    for name in ("summary.json", "spec.txt", "games.csv", "strategy.dot", "strategy.png", "winning_region.png"):
        assert (out / name).stat().st_size > 0, name
    assert summary == json.loads((out / "summary.json").read_text())
    assert summary["realizable"] is True
    assert summary["semantics"]["objective"] == "reach-avoid" and summary["semantics"]["stay"] is False
    assert summary["winning_count"] == len(summary["winning"]) == 32
    assert summary["strategy_states"] > 0 and summary["bdd_nodes"]["winning"] > 0
    assert {"games", "spec", "solve", "check"} <= set(summary["timings"])
    assert not list(out.glob("*.tmp"))


def test_synth_unrealizable_reports_counterstrategy(tmp_path: Path, capsys) -> None:
    assert main(["synth", "specs/example1.py", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "UNREALIZABLE" in text and "attacker's evasion" in text
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["realizable"] is False and summary["counterstrategy_play"][0] == ["P11", "P31"]
    assert summary["check"]["counterstrategy"] is True


@pytest.mark.slow
def test_simulate_json_paper_path(tmp_path: Path, capsys) -> None:
    argv = ["simulate", "specs/example1.py", "--attacker-path", "P11,P12,P22,P32,P33",
            "--objective", "reach-avoid", "--defender-moves", "free", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["outcome"] in ("captured", "path-ended")
    assert out["plan_violations"] == 0
    assert out["attacker_cells"][0] == "P11" and out["defender_cells"][0] == "P31"
    assert all(ms > 0 for ms in out["step_solve_ms"])
    assert (tmp_path / "sim.png").exists() and (tmp_path / "sim.gif").exists()


def test_matrix_lists_every_combination(capsys) -> None:
    assert main(["matrix", "specs/example1.py", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 3 * 2 * 2 * 2
    assert any(r["realizable"] for r in rows) and not all(r["realizable"] for r in rows)
    assert all("evasion" in r for r in rows if not r["realizable"])


def test_example1_tells_the_papers_story(tmp_path: Path, capsys) -> None:
    """`make synth SPEC=example1`: the attacker's automaton, the nearest reading and its Fig. 3."""
    assert main(["synth", "specs/example1.py", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    for name in ("strategy_counter.png", "strategy_nearest.png", "strategy_nearest.dot",
                 "strategy.json", "strategy.bdd.json", "strategy_nearest.json"):
        assert (tmp_path / name).stat().st_size > 0, name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["nearest"]["nearest"]["changes"] == {"objective": "reach-avoid", "stay": False}
    assert "the defender wins if you change: objective=reach-avoid, stay=False | " in text
    assert "nearest reading: objective=reach-avoid, stay=False" in text
    assert "then repeats P11/P22 -> P21/P12" in text and text.count("P21/P12") == 2
    assert "digraph" in (tmp_path / "strategy_nearest.dot").read_text()
    # the time line: stages add up to the total, which includes start-up
    line = next(x for x in text.splitlines() if x.strip().startswith("time:"))
    total = float(line.split("time:")[1].split(" s =")[0])
    parts = [float(p.rsplit(" ", 2)[1]) for p in line.split(" = ")[1].split(" + ")]
    assert abs(sum(parts) - total) <= 0.01 * len(parts) and "startup" in line
    t = summary["timings"]
    assert abs(sum(v for k, v in t.items() if k != "total") - t["total"]) < 1e-3


def test_skipped_outputs_are_listed(tmp_path: Path, capsys) -> None:
    argv = ["synth", "specs/example1.py", "--no-nearest", "--out", str(tmp_path)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "skipped nearest_png: no nearest reading searched: not asked (--no-nearest)" in text
    data = json.loads((tmp_path / "summary.json").read_text())
    skipped = [k for k, v in data["outputs"].items() if v.startswith("not written")]
    assert skipped and all(f"skipped {k}:" in text for k in skipped)
    written = [v for v in data["outputs"].values() if not v.startswith("not written")]
    assert set(written) <= set(data["files"]) == {p.name for p in tmp_path.iterdir()}


def test_simulate_refuses_fallback_and_foreign_starts(tmp_path: Path, capsys) -> None:
    base = ["simulate", "specs/example1.py", "--out", str(tmp_path)]
    assert main(base + ["--attacker-path", "P11,P12,P22"]) == 2
    assert "--allow-fallback" in capsys.readouterr().err
    assert main(base + ["--attacker-path", "P12,P22", "--objective", "reach-avoid", "--no-stay"]) == 2
    assert "not one of the spec's attacker cells" in capsys.readouterr().err
    assert main(base + ["--attacker-path", "P11,P12,P22", "--allow-fallback"]) == 0
    text = capsys.readouterr().out
    assert "CHASING FALLBACK" in text and "fallback_moves 2 of 2" in text


def test_omega_engine_lists_what_it_cannot_write(tmp_path: Path, capsys) -> None:
    argv = ["synth", "specs/example1.py", "--engine", "omega", "--no-nearest", "--out", str(tmp_path)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "UNREALIZABLE" in text
    assert "skipped strategy_saved: engine 'omega' keeps no strategy layers" in text
    assert not (tmp_path / "strategy.json").exists()
