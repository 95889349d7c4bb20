"""All-or-nothing outputs and prompt interrupts, through the command line (subprocesses).

Every command that writes stages its files in a hidden folder beside ``--out``
(reachavoid.common.staging) and moves them into place only when all are written;
Ctrl-C, SIGTERM and ``--max-time`` end any command within about a second
(reachavoid.common.abort) and leave ``--out`` exactly as it was. The interrupt tests
wait until the command has staged its output (so it has checked ``--out`` and is
solving), send the signal, and check the exit status, the one line, the bytes
of ``--out`` and that nothing is left beside it.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"
#: Seconds from the signal to the exit that count as prompt (the goal is 1 s; this is generous).
PROMPT = 3.0


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def _cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "reachavoid.cli", *args]


def _run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(_cmd(*args), capture_output=True, text=True, cwd=ROOT, env=_env(), timeout=timeout)


def _grid_spec(tmp_path: Path, n: int = 20) -> Path:
    """An n x n game-guided grid (n = 20: 4-10 s to solve, tell and draw; unrealizable)."""
    p = tmp_path / f"grid{n}.py"
    p.write_text(
        "from reachavoid import GridArena, Scenario\n"
        f"scenario = Scenario(arena=GridArena(rows={n}, cols={n}), target='P{n}_{n}', attacker={{'P1_1'}},\n"
        "    defender={'P2_2'}, neighbours=4, stay=True, capture='same-cell', objective='reach-avoid',\n"
        "    defender_moves='game')\n")
    return p


def _snapshot(p: Path) -> dict[str, bytes] | bytes | None:
    """The bytes of a file, or of every file in a folder (None if absent)."""
    if not p.exists():
        return None
    if p.is_file():
        return p.read_bytes()
    return {str(q.relative_to(p)): q.read_bytes() for q in sorted(p.rglob("*")) if q.is_file()}


def _beside(out: Path) -> list[str]:
    """What the command may have left beside --out: temporary folders and files, lock files."""
    return sorted(q.name for q in out.parent.iterdir() if q.name.startswith(f".{out.name}."))


def _staging(out: Path) -> bool:
    return any(q.is_dir() for q in out.parent.glob(f".{out.name}.*"))


def _old_folder(out: Path) -> None:
    """An earlier output folder (as reachavoid writes it) with a marker file in it."""
    out.mkdir(parents=True)
    (out / "summary.json").write_text(json.dumps({"scenario": "old", "files": ["summary.json"]}))
    (out / "marker.txt").write_text("the previous run's\n")


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def _interrupt(args: list[str], out: Path, sig: int = signal.SIGINT) -> tuple[int, str, float]:
    """Start the command, wait until it stages --out, signal it; (status, stderr, seconds to exit)."""
    p = subprocess.Popen(_cmd(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         cwd=ROOT, env=_env())
    try:
        start = time.monotonic()
        while not _staging(out):
            assert p.poll() is None, f"ended before staging its output: {p.communicate()}"
            assert time.monotonic() - start < 90, "never staged its output"
            time.sleep(0.02)
        time.sleep(0.5)  # now inside the solve
        assert p.poll() is None, f"ended before the signal (pick a larger case): {p.communicate()}"
        sent = time.monotonic()
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
        return p.returncode, err, time.monotonic() - sent
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()


# Every command that writes, on a case that takes several seconds; out is a folder or (a file).
CASES = {
    "grid synth": (lambda t: ["synth", str(_grid_spec(t)), "--quiet"], False),
    "grid simulate": (lambda t: ["simulate", str(SPECS / "example1.py")], False),
    "continuous synth": (lambda t: ["synth", str(SPECS / "continuous_open.py"), "--resolution", "40"], False),
    "continuous simulate": (lambda t: ["simulate", str(SPECS / "continuous_open.py"), "--resolution", "12",
                                       "--attacker-policy", "straight"], False),
    "team synth (grid)": (lambda t: ["synth", str(SPECS / "teams_2v2.py")], False),
    "team synth (continuous)": (lambda t: ["synth", str(SPECS / "continuous_two_defenders.py")], False),
    "games --table": (lambda t: ["games", str(_grid_spec(t)), "--table"], True),
    "query --out": (lambda t: ["query", str(SPECS / "continuous_open.py"), "--resolution", "80",
                               "--pairs", str(_pairs(t)), "--out"], True),
}


def _pairs(tmp_path: Path) -> Path:
    p = tmp_path / "pairs.csv"
    p.write_text("xa,ya,xd,yd\n1,1,2,2\n1.5,8,3,3\n")
    return p


def _args(name: str, tmp_path: Path) -> tuple[list[str], Path]:
    make, single = CASES[name]
    args = make(tmp_path)
    out = tmp_path / ("old.csv" if single else "out")
    if single:
        out.write_text("the previous table\n")
        return [*args, str(out)], out
    _old_folder(out)
    return [*args, "--out", str(out)], out


@pytest.mark.parametrize("name", list(CASES))
def test_an_interrupt_leaves_out_as_it_was(name: str, tmp_path: Path) -> None:
    args, out = _args(name, tmp_path)
    before = _snapshot(out)
    status, err, seconds = _interrupt(args, out)
    assert status == 130, err
    assert _one_line(err) == "reachavoid: interrupted"
    assert seconds < PROMPT, f"{seconds:.2f} s from SIGINT to exit"
    assert _snapshot(out) == before
    assert _beside(out) == []


def test_sigterm_too(tmp_path: Path) -> None:
    args, out = _args("grid synth", tmp_path)
    before = _snapshot(out)
    status, err, seconds = _interrupt(args, out, signal.SIGTERM)
    assert (status, _one_line(err)) == (130, "reachavoid: interrupted")
    assert seconds < PROMPT and _snapshot(out) == before and _beside(out) == []


def test_an_interrupt_creates_no_folder(tmp_path: Path) -> None:
    """--out under folders that do not exist yet: none of them is left."""
    out = tmp_path / "a" / "b" / "out"
    status, err, _ = _interrupt(["synth", str(_grid_spec(tmp_path)), "--quiet", "--out", str(out)], out)
    assert status == 130, err
    assert not (tmp_path / "a").exists()


def test_refused_runs_leave_out_absent_or_unchanged(tmp_path: Path) -> None:
    ex1 = str(SPECS / "example1.py")
    absent = tmp_path / "x1"
    refusals = [
        ["simulate", ex1, "--attacker-path", "P22,P23"],  # not an attacker start (before solving)
        ["simulate", ex1, "--attacker-path", "P11,P12,P22"],  # a losing start (found by solving)
        ["synth", ex1, "--objective", "nope"],  # a bad option
        ["synth", ex1, "--max-time", "-1"],
    ]
    for args in refusals:
        run = _run(*args, "--out", str(absent))
        assert run.returncode == 2, (args, run.stderr)
        _one_line(run.stderr)
        assert not absent.exists() and _beside(absent) == [], args
    old = tmp_path / "old"
    _old_folder(old)
    before = _snapshot(old)
    run = _run("simulate", ex1, "--attacker-path", "P11,P12,P22", "--out", str(old))
    assert run.returncode == 2 and "--allow-fallback" in run.stderr
    assert _snapshot(old) == before and _beside(old) == []


@pytest.mark.slow
def test_a_rerun_leaves_exactly_its_own_files(tmp_path: Path) -> None:
    """Unrealizable first (counterstrategy, nearest reading), then realizable: no old file stays."""
    out = tmp_path / "ex1"
    first = _run("synth", str(SPECS / "example1.py"), "--quiet", "--out", str(out))
    assert first.returncode == 0, first.stderr
    assert (out / "strategy_counter.png").exists() and (out / "strategy_nearest.json").exists()
    second = _run("synth", str(SPECS / "example1.py"), "--objective", "reach-avoid", "--no-stay", "--json",
                  "--out", str(out))
    assert second.returncode == 0, second.stderr
    printed = json.loads(second.stdout)
    summary = json.loads((out / "summary.json").read_text())
    assert printed == summary and summary["realizable"] and "winning" in summary
    assert sorted(p.name for p in out.iterdir()) == summary["files"]
    assert "strategy_counter.png" not in summary["files"] and "strategy.png" in summary["files"]
    assert _beside(out) == []


@pytest.mark.slow
def test_simulate_json_lists_its_files(tmp_path: Path) -> None:
    out = tmp_path / "sim"
    run = _run("simulate", str(SPECS / "example1.py"), "--objective", "reach-avoid", "--no-stay",
               "--attacker-path", "P11,P12,P13", "--out", str(out))
    assert run.returncode == 0, run.stderr
    data = json.loads((out / "sim.json").read_text())
    assert data["files"] == sorted(p.name for p in out.iterdir()) == ["sim.gif", "sim.json", "sim.png"]


# A temporary name: a hidden path component (.out.k3j4_x9z, .summary.abc123.json, .out.lock).
TEMPORARY = re.compile(r"(^|/)\.[^/\s]+\.")


@pytest.mark.parametrize("spec", ["example1.py", "continuous_open.py", "teams_2v2.py"])
def test_an_unwritable_out_is_refused_first(spec: str, tmp_path: Path) -> None:
    regular = tmp_path / "a-file"
    regular.write_text("")
    for out in (Path("/proc/reachavoid-test/out"), Path("/sys/reachavoid-test/out"), regular / "out"):
        run = _run("synth", str(SPECS / spec), "--out", str(out))
        assert run.returncode == 2, run.stderr
        line = _one_line(run.stderr)
        assert "'--out'" in line and str(out) in line and not TEMPORARY.search(line), line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


def test_out_is_checked_before_solving(tmp_path: Path) -> None:
    """A solve that would take minutes: the refusal comes first (and the losing start is not reached)."""
    bad = tmp_path / "a-file"
    bad.write_text("")
    run = _run("synth", str(SPECS / "continuous_open.py"), "--resolution", "160", "--out", str(bad / "o"),
               timeout=60)
    assert run.returncode == 2 and "'--out'" in _one_line(run.stderr)
    run = _run("simulate", str(SPECS / "example1.py"), "--attacker-path", "P11,P12,P22", "--out", str(bad))
    assert run.returncode == 2 and "is not a folder" in _one_line(run.stderr)
    run = _run("query", str(SPECS / "continuous_open.py"), "--resolution", "160", "--pairs",
               str(_pairs(tmp_path)), "--out", str(bad / "o.csv"), timeout=60)
    assert run.returncode == 2 and "'--out'" in _one_line(run.stderr)


def test_a_folder_that_is_not_an_output_is_not_replaced(tmp_path: Path) -> None:
    home = tmp_path / "home"
    (home / "docs").mkdir(parents=True)
    (home / "notes.txt").write_text("mine\n")
    before = _snapshot(home)
    run = _run("synth", str(SPECS / "example1.py"), "--out", str(home))
    assert run.returncode == 2 and "did not write" in _one_line(run.stderr)
    assert _snapshot(home) == before and _beside(home) == []


def test_max_time_refuses_an_estimate_above_it_before_anything(tmp_path: Path) -> None:
    spec = str(_grid_spec(tmp_path, 120))  # estimated at well over 10 s
    out = tmp_path / "out"
    run = _run("synth", spec, "--max-time", "6", "--out", str(out))
    assert run.returncode == 2
    line = _one_line(run.stderr)
    assert "more than --max-time 6 s" in line and "field '--max-time'" in line, line
    assert not out.exists() and _beside(out) == []


#: the CLI with the up-front refusal switched off, so that the running deadline is what stops it
_DEADLINE_ONLY = ("import sys, reachavoid.estimate.resources as r\n"
                  "r.require_time = lambda sc, t, **k: r.estimate_seconds(sc, engine=k.get('engine', 'auto'))\n"
                  "from reachavoid.cli import main\nsys.exit(main(sys.argv[1:]))\n")


@pytest.mark.slow
def test_max_time_stops_a_running_command_with_one_line_and_leaves_nothing(tmp_path: Path) -> None:
    spec = str(_grid_spec(tmp_path, 80))  # about 10 s or more
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", _DEADLINE_ONLY]
    run = subprocess.run([*cmd, "synth", spec, "--max-time", "0.5", "--out", str(out)], capture_output=True,
                         text=True, cwd=ROOT, env=_env(), timeout=120)
    assert run.returncode == 2
    assert _one_line(run.stderr).startswith("reachavoid: error: stopped after 0.5 s (--max-time 0.5); ")
    assert not out.exists() and _beside(out) == []
    # a deadline in the middle of the solve: the old folder stays
    _old_folder(out)
    before = _snapshot(out)
    p = subprocess.Popen([*cmd, "synth", spec, "--quiet", "--max-time", "3", "--out", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, env=_env())
    staged = False
    while p.poll() is None:
        staged = staged or _staging(out)
        time.sleep(0.02)
    _, err = p.communicate()
    assert p.returncode == 2 and "(--max-time 3)" in _one_line(err)
    assert staged and _snapshot(out) == before and _beside(out) == []


def test_a_held_folder_is_refused(tmp_path: Path) -> None:
    spec = str(_grid_spec(tmp_path))
    out = tmp_path / "out"
    p = subprocess.Popen(_cmd("synth", spec, "--quiet", "--out", str(out)), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, cwd=ROOT, env=_env())
    try:
        while not _staging(out):
            assert p.poll() is None, p.communicate()
            time.sleep(0.02)
        run = _run("synth", str(SPECS / "example1.py"), "--out", str(out))
        assert run.returncode == 2
        assert "another reachavoid command is writing it" in _one_line(run.stderr)
        p.send_signal(signal.SIGINT)
        assert p.wait(timeout=30) == 130
    finally:
        if p.poll() is None:
            p.kill()
        p.communicate()
    assert not out.exists() and _beside(out) == []


def test_max_time_and_max_memory_are_options_of_every_solving_command() -> None:
    for cmd in ("synth", "simulate", "matrix", "games", "query"):
        run = _run(cmd, "--help")
        assert "--max-time" in run.stdout and "--max-memory" in run.stdout, cmd
    for bad in ("0", "-3", "inf", "nan", "soon"):
        run = _run("matrix", str(SPECS / "example1.py"), "--max-time", bad)
        assert run.returncode == 2 and "--max-time" in _one_line(run.stderr), bad


def test_a_write_error_names_the_final_path(tmp_path: Path) -> None:
    from reachavoid.common.staging import atomic_file, output_folder

    out = tmp_path / "out"
    with pytest.raises(OSError) as err:
        with output_folder(out) as st:
            (st.dir / "sub" / "x.txt").write_text("")  # no folder sub
    assert err.value.filename == str(out / "sub" / "x.txt")
    with pytest.raises(OSError) as err:
        with output_folder(out) as st:
            atomic_file(st.dir / "y.png", lambda tmp: open(tmp / "z"))  # a writer's own temporary name
    assert err.value.filename == str(out / "y.png")
    assert not out.exists() and _beside(out) == []


@pytest.mark.parametrize("step", [1, 2])
def test_a_commit_that_fails_half_way_is_undone(step: int, tmp_path: Path, monkeypatch) -> None:
    """The rename of the old folder aside (1) or of the new one into place (2) fails."""
    import reachavoid.common.staging as staging

    out = tmp_path / "out"
    _old_folder(out)
    before = _snapshot(out)
    rename = os.rename
    calls = []

    def failing(src, dst):
        calls.append(src)
        if len(calls) == step:
            raise OSError(28, "No space left on device", str(src))
        rename(src, dst)

    monkeypatch.setattr(staging.os, "rename", failing)
    with pytest.raises(OSError) as err:
        with staging.output_folder(out) as st:
            (st.dir / "new.txt").write_text("new\n")
    monkeypatch.undo()
    assert err.value.filename == str(out)  # not the temporary folder's name
    assert _snapshot(out) == before and _beside(out) == []
