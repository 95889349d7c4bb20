"""`reachavoid sweep` on a real LocalCluster of 2 worker processes.

- on a running cluster (--scheduler) and on the default local one, the table
  equals running each case alone (synthesize and check called here);
- a worker process killed in mid-sweep, and a case process killed, cost one
  attempt each: the sweep completes with every case exactly once;
- a sweep interrupted with Ctrl-C (SIGINT to its process group) leaves only
  whole files, and the rerun runs exactly the missing cases;
- a scheduler killed in mid-sweep stops the run (exit 3) and keeps the
  finished cases, without counting the lost tasks as attempts;
- an attempt past --task-timeout is killed, retried, then recorded as failed;
- bad sweep files: one line, exit 2, before any cluster starts.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import psutil
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest

from reachavoid.cli import main
from reachavoid.common.errors import SpecError
from reachavoid.grid.check.verify import check
from reachavoid.grid.solve.synthesis import synthesize
from reachavoid.sweep import Counts, load_sweep
from reachavoid.sweep.progress import ProgressLine, eta

HEAD = """
from reachavoid import GridArena, Scenario
base = Scenario(arena=GridArena(rows=3, cols=3), target="P23", attacker="P11", defender="P31",
                defender_moves="free")
"""
# 6 tiny cases: 3x3 and 4x3 grids under every objective
SIX = HEAD + 'grid = {"objective": ["reach-avoid", "paper", "capture"], "arena.rows": [3, 4]}\n'
FOUR = HEAD + 'grid = {"objective": ["reach-avoid", "paper"], "arena.rows": [3, 4]}\n'
# 4 cases of about a second each: long enough to be caught running, by a kill or a Ctrl-C
SLOW = HEAD.replace("rows=3, cols=3", "rows=12, cols=12") + \
    'grid = {"objective": ["reach-avoid", "capture"], "arena.rows": [11, 12]}\n'
LOCAL = ["--workers", "2", "--dashboard", ":0"]
CLI = [sys.executable, "-m", "reachavoid.cli", "sweep"]


def _file(tmp_path: Path, text: str, name: str = "study.py") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _table(out: Path) -> list[dict]:
    rows = pq.read_table(out / "results.parquet").to_pylist()
    text = {"key": pa.string(), "run": pa.string()}  # hex digits that may all be decimal
    options = pacsv.ConvertOptions(strings_can_be_null=True, column_types=text)
    csv = pacsv.read_csv(out / "results.csv", convert_options=options)
    assert rows == csv.to_pylist()
    return rows


def _entries(out: Path) -> dict[str, dict]:
    files = sorted((out / "cases").glob("*.json"))
    return {json.loads(p.read_text())["key"]: json.loads(p.read_text()) for p in files}


def _no_temporaries(out: Path) -> None:
    assert not [p for p in out.rglob(".*") if p.is_file()]


def _alone(sweep, case) -> dict:
    """The oracle: the same case run here, in this process, without Dask."""
    res = synthesize(sweep.scenario(case))
    rep = check(res)
    n = res.spec.abstraction.partition.size
    return {
        "realizable": res.realizable,
        "winning_count": res.winning_count(),
        "pairs": n * n,
        "iterations": res.iterations,
        "bdd_winning": res.bdd_nodes()["winning"],
        "bdd_env_trans": res.bdd_nodes()["env_trans"],
        "check_method": rep.method,
        "check_states": rep.states,
        "check_transitions": rep.transitions,
        "check_strategy": rep.strategy_checked,
        "check_counter": rep.counter_checked,
    }


def _assert_equals_alone(sweep, rows: list[dict]) -> None:
    assert [r["key"] for r in rows] == [c.key for c in sweep.cases]  # each case once, in order
    for case, row in zip(sweep.cases, rows):
        assert row["status"] == "ok", row["reason"]
        want = _alone(sweep, case)
        assert {k: row[k] for k in want} == want, case.label()
        assert row["winning_share"] == want["winning_count"] / want["pairs"]
        assert row["peak_rss_mb"] > 10 and row["time_pipeline"] > 0
        for field, value in case.values:
            assert row[field] == value


# ---------------------------------------------------------------- the sweep file


def test_expansion_keys_and_cases_times_grid(tmp_path: Path) -> None:
    sweep = load_sweep(_file(tmp_path, SIX))
    assert len(sweep.cases) == 6 and sweep.fields == ("objective", "arena.rows")
    assert [c.as_dict() for c in sweep.cases[:3]] == [
        {"objective": "reach-avoid", "arena.rows": 3},
        {"objective": "reach-avoid", "arena.rows": 4},
        {"objective": "paper", "arena.rows": 3},
    ]
    assert sweep.scenario(sweep.cases[1]).arena.rows == 4
    assert len({c.key for c in sweep.cases}) == 6
    assert [c.key for c in load_sweep(_file(tmp_path, SIX, "renamed.py")).cases] == [c.key for c in sweep.cases]
    other = load_sweep(_file(tmp_path, SIX.replace('"P31"', '"P32"'), "other.py"))
    assert not {c.key for c in other.cases} & {c.key for c in sweep.cases}  # another base, other keys
    both = load_sweep(_file(tmp_path, HEAD + 'cases = [{"stay": True}, {"stay": False, "game_stay": False}]\n'
                            'grid = {"capture": ["same-cell", "swap"]}\n', "both.py"))
    assert [c.as_dict() for c in both.cases] == [
        {"stay": True, "capture": "same-cell"}, {"stay": True, "capture": "swap"},
        {"stay": False, "game_stay": False, "capture": "same-cell"},
        {"stay": False, "game_stay": False, "capture": "swap"},
    ]


def test_shipped_example_expands() -> None:
    sweep = load_sweep("specs/sweeps/speed_ratio.py")
    assert len(sweep.cases) == 48 and {"arena.rows", "stay", "capture", "objective"} <= set(sweep.fields)
    sizes = {sweep.scenario(c).arena.rows for c in sweep.cases}
    assert sizes == {4, 6, 8, 10}
    robots = load_sweep("specs/sweeps/continuous_speed_ratio.py")
    assert robots.kind.name == "continuous" and len(robots.cases) == 20


BAD = {
    "no-base": ('grid = {"stay": [True]}\n', "field 'base'"),
    "no-grid": (HEAD, "field 'grid'"),
    "grid-not-dict": (HEAD + "grid = [1, 2]\n", "field 'grid'"),
    "empty-values": (HEAD + 'grid = {"stay": []}\n', "field 'grid.stay': needs at least one value"),
    "unknown-field": (HEAD + 'grid = {"speed": [1, 2]}\n', "field 'grid.speed'"),
    "bad-value": (HEAD + 'grid = {"capture": ["same-cell", "touch"]}\n', "field 'grid.capture'"),
    "cell-outside": (HEAD + 'grid = {"arena.rows": [3, 1]}\n', "field 'grid': case arena.rows=1: field 'target'"),
    "object-value": (HEAD + 'grid = {"arena": [GridArena(4, 4)]}\n', "field 'grid.arena'"),
    "repeated": (HEAD + 'cases = [{"stay": True}, {"stay": True}]\n', "field 'cases[1]': case 1 repeats case 0"),
    "shared": (HEAD + 'cases = [{"stay": True}]\ngrid = {"stay": [False]}\n', "in both grid and cases"),
    "case-not-dict": (HEAD + 'cases = [{"stay": True}, 3]\n', "field 'cases[1]'"),
    "user-code": (HEAD + "grid = {'stay': [1 / 0]}\n", "ZeroDivisionError at line 5"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_sweep_file_one_line_exit_2(tmp_path: Path, name: str, capsys) -> None:
    text, message = BAD[name]
    path = _file(tmp_path, text)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)] + LOCAL) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"reachavoid: error: {path}: "), err
    assert message in err[0]
    assert not out.exists()  # validated before anything is written


def test_bad_options_and_no_dask_at_cli_start(tmp_path: Path, capsys) -> None:
    path = _file(tmp_path, SIX)
    for extra, field in ((["--retries", "-1"], "--retries"), (["--task-timeout", "0"], "--task-timeout"),
                         (["--plot", "stay,objective"], "--plot"),
                         (["--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], "--workers"),
                         (["--out", str(path)], "--out")):
        assert main(["sweep", str(path), "--out", str(tmp_path / "o"), *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"field '{field}'" in err[0], err
    probe = ("import sys; from reachavoid.cli.parser import _parser; _parser(); "
             "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed', 'pyarrow')))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_a_second_sweep_into_a_busy_folder_is_refused(tmp_path: Path, capsys) -> None:
    import fcntl

    path = _file(tmp_path, FOUR)
    out = tmp_path / "out"
    out.mkdir()
    with open(out / "sweep.lock", "w") as held:  # as a running sweep holds it
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert main(["sweep", str(path), "--out", str(out)] + LOCAL) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"reachavoid: error: <command line>: field '--out': {out} is in use by another running sweep"]
    assert sorted(p.name for p in out.iterdir()) == ["sweep.lock"]


def test_attempts_fork_from_a_single_threaded_server(tmp_path: Path) -> None:
    """A process that forks must have one thread: the fork server runs BLAS single-threaded."""
    from reachavoid.sweep.task import run_attempt

    sweep = load_sweep(_file(tmp_path, FOUR))
    for case in sweep.cases[:2]:
        answer = run_attempt("grid", sweep.scenario(case), {}, None)
        assert answer["ok"] and answer["record"]["winning_count"] == _alone(sweep, case)["winning_count"]
    servers = [p for p in psutil.Process().children() if "reachavoid.sweep.zygote" in p.cmdline()]
    assert len(servers) == 1 and servers[0].num_threads() == 1  # one server, reused by both attempts


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_line() -> None:
    term = _Terminal()
    line = ProgressLine(term, total=10, skipped=2)
    assert line.text(Counts(ok=3, failed=1, running=2, remaining=4, elapsed=60.0)) == (
        "sweep: 6/10 done, 1 failed, 2 running, 4.0 cases/min, ETA 1 min 00 s")
    assert line.text(Counts(0, 0, 2, 8, 5.0)).endswith("0.0 cases/min, ETA -")
    line(Counts(1, 0, 1, 7, 2.0))
    line.close()
    assert term.getvalue().startswith("\rsweep: 3/10 done") and term.getvalue().endswith("\r")
    assert [eta(s) for s in (42, 185, 3720)] == ["42 s", "3 min 05 s", "1 h 02 min"]
    quiet = io.StringIO()  # not a terminal: no progress line
    ProgressLine(quiet, 10, 0)(Counts(1, 0, 1, 9, 1.0))
    assert quiet.getvalue() == ""


# ---------------------------------------------------------------- on the cluster


@pytest.fixture(scope="module")
def running() -> Iterator[str]:
    """A running cluster of 2 worker processes, shared by the tests that pass --scheduler."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        yield cluster.scheduler_address


def test_sweep_on_a_running_cluster_equals_each_case_alone(tmp_path: Path, running: str, capsys) -> None:
    from distributed import Client

    path = _file(tmp_path, FOUR)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--scheduler", running]) == 0
    with Client(running) as client:  # the sweep left the cluster running
        assert len(client.nthreads()) == 2
    text = capsys.readouterr().out
    assert "4 cases" in text and f"cluster: {running}, 2 workers" in text
    assert "dashboard http" in text and "4 ok" in text
    sweep = load_sweep(path)
    rows = _table(out)
    _assert_equals_alone(sweep, rows)
    assert {r["attempts"] for r in rows} == {1} and os.getpid() not in {r["worker_pid"] for r in rows}
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["complete"] and manifest["ok"] == 4 and manifest["cases"] == 4
    assert (out / "plots" / "objective__arena.rows.png").read_bytes()[:4] == b"\x89PNG"
    _no_temporaries(out)
    # nothing left to run: no cluster is started, the table is the same
    assert main(["sweep", str(path), "--out", str(out), "--quiet"] + LOCAL) == 0
    assert "0 to run" in capsys.readouterr().out and _table(out) == rows


def _is_server(p: psutil.Process) -> bool:
    return "reachavoid.sweep.zygote" in p.cmdline()


CONTINUOUS = """
from reachavoid import ContinuousScenario
base = ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), obstacles=[], target=(7.0, 6.0), target_radius=0.3,
                          attacker=(1.0, 1.0), defender=(9.0, 1.0), resolution=12)
grid = {"defender_speed": [0.6, 1.25], "capture_radius": [0.3, 1.0]}
query = [[1.0, 1.0, 9.0, 1.0], [2.0, 8.0, 8.0, 2.0], [5.0, 5.0, 7.0, 6.5], [9.0, 9.0, 1.0, 1.0]]
"""


def test_continuous_sweep_equals_each_case_alone(tmp_path: Path, running: str) -> None:
    from reachavoid.continuous import solve_continuous
    from reachavoid.continuous.solve.verdict import start_verdict as verdict

    path = _file(tmp_path, CONTINUOUS)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--scheduler", running]) == 0
    sweep = load_sweep(path)
    assert sweep.kind.name == "continuous"
    rows = _table(out)
    assert [r["key"] for r in rows] == [c.key for c in sweep.cases]
    for case, row in zip(sweep.cases, rows):
        res = solve_continuous(sweep.scenario(case))  # the oracle: the same case alone, here
        v = verdict(res)
        states = res.parameters()["states"]
        want = {"realizable": v["defender_wins"], "certified_by": v["certified_by"],
                "winning_count": res.winning_count(), "pairs": states,
                "winning_share": res.winning_count() / states, "iterations": res.solution.iterations}
        q = np.array(sweep.query)
        wins = int(res.defender_wins(q[:, 0], q[:, 1], q[:, 2], q[:, 3]).sum())
        want.update(query_pairs=4, query_wins=wins, query_share=wins / 4)
        assert {k: row[k] for k in want} == want, case.label()
        assert (row["defender_speed"], row["capture_radius"]) == (case.as_dict()["defender_speed"],
                                                                  case.as_dict()["capture_radius"])
    assert {r["realizable"] for r in rows} == {True, False}  # the speed ratio decides here
    bad = _file(tmp_path, CONTINUOUS.replace("[0.3, 1.0]", "[0.3, -1.0]"), "bad.py")
    with pytest.raises(SpecError, match="field 'grid.capture_radius'"):
        load_sweep(bad)
    for text, field in ((CONTINUOUS.replace("[9.0, 9.0, 1.0, 1.0]", "[9.0, 9.0, 1.0]"), "query"),
                        (FOUR + "query = [[1, 1, 2, 2]]\n", "query")):
        with pytest.raises(SpecError, match=f"field '{field}'"):
            load_sweep(_file(tmp_path, text, "badq.py"))


def _case_processes(pid: int) -> list[psutil.Process]:
    """The attempt processes under ``pid``: children of a fork server, forked with its command line."""
    procs = []
    for p in psutil.Process(pid).children(recursive=True):
        try:
            parent = p.parent()
            if parent is not None and _is_server(p) and _is_server(parent):
                procs.append(p)
        except psutil.NoSuchProcess:
            pass
    return procs


def _kill_one(pid: int, whose: str, deadline: float, spare: int = 0) -> int:
    """SIGKILL a running attempt's process, or the Dask worker process that runs it; returns its pid.

    An attempt under the worker ``spare`` (a worker killed before) is passed over.
    """
    while time.monotonic() < deadline:
        for p in _case_processes(pid):
            try:
                server = p.parent()
                worker = server.parent() if server is not None else None
                if worker is None or worker.pid == spare:
                    continue
                victim = worker if whose == "worker" else p
                victim.kill()
                return victim.pid
            except psutil.NoSuchProcess:
                continue
        time.sleep(0.02)
    raise AssertionError(f"no attempt process to kill ({whose})")


@pytest.mark.slow
def test_worker_killed_mid_sweep_every_case_once(tmp_path: Path) -> None:
    path = _file(tmp_path, SLOW)
    out = tmp_path / "out"
    proc = subprocess.Popen(CLI + [str(path), "--out", str(out)] + LOCAL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        worker = _kill_one(proc.pid, "worker", time.monotonic() + 60)
        _kill_one(proc.pid, "case", time.monotonic() + 60, spare=worker)
        stdout, stderr = proc.communicate(timeout=180)
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr
    entries = _entries(out)
    sweep = load_sweep(path)
    assert set(entries) == {c.key for c in sweep.cases}  # every case, one file each
    rows = _table(out)
    _assert_equals_alone(sweep, rows)
    failures = " | ".join(r["failures"] or "" for r in rows)
    assert "the worker running it died" in failures
    assert "case process killed by signal SIGKILL" in failures
    assert sum(r["attempts"] for r in rows) >= len(rows) + 2
    assert "retrying" in stderr
    orphans = [p for p in psutil.process_iter(["cmdline"])
               if p.info["cmdline"] and "reachavoid.sweep.zygote" in p.info["cmdline"]
               and str(worker) in p.info["cmdline"]]
    assert not orphans  # the killed worker's fork server and attempt died with it


@pytest.mark.slow
def test_interrupt_then_rerun_runs_only_the_missing_cases(tmp_path: Path, running: str, capsys) -> None:
    path = _file(tmp_path, SLOW)
    out = tmp_path / "out"
    proc = subprocess.Popen(CLI + [str(path), "--out", str(out)] + LOCAL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("cases/*.json")) and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C on a terminal does
        _, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and stderr.strip().endswith("reachavoid: interrupted")
    _no_temporaries(out)
    first = _entries(out)
    assert 1 <= len(first) < 4
    assert [r["key"] for r in _table(out)] == [c.key for c in load_sweep(path).cases if c.key in first]
    assert json.loads((out / "sweep.json").read_text())["complete"] is False
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("cases/*.json")}

    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--scheduler", running]) == 0
    assert f"{len(first)} done before, {4 - len(first)} to run" in capsys.readouterr().out
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("cases/*.json") if p.name in stamps} == stamps
    entries = _entries(out)
    runs = json.loads((out / "sweep.json").read_text())["runs"]
    assert [r["interrupted"] for r in runs] == [True, False] and runs[1]["to_run"] == 4 - len(first)
    second = {k for k, e in entries.items() if e["run"] == runs[1]["run"]}
    assert second == set(entries) - set(first) and len(entries) == 4
    _assert_equals_alone(load_sweep(path), _table(out))


CLUSTER = """
import sys
from distributed import LocalCluster
if __name__ == "__main__":
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as c:
        print(c.scheduler_address, flush=True)
        sys.stdin.read()
"""


def test_lost_scheduler_stops_the_run_and_keeps_the_finished_cases(tmp_path: Path, capsys) -> None:
    path = _file(tmp_path, SLOW)
    out = tmp_path / "out"
    cluster = subprocess.Popen([sys.executable, str(_file(tmp_path, CLUSTER, "cluster.py"))],
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, start_new_session=True)

    def kill_after_first_case() -> None:
        deadline = time.monotonic() + 120
        while not list(out.glob("cases/*.json")) and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(cluster.pid, signal.SIGKILL)  # the scheduler, its worker and everything under it

    try:
        assert cluster.stdout is not None
        address = cluster.stdout.readline().strip()
        killer = threading.Thread(target=kill_after_first_case)
        killer.start()
        assert main(["sweep", str(path), "--out", str(out), "--quiet", "--scheduler", address]) == 3
        killer.join()
    finally:
        if cluster.poll() is None:
            os.killpg(cluster.pid, signal.SIGKILL)
        cluster.communicate()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("reachavoid: internal error (ClusterError): the Dask cluster failed")
    entries = _entries(out)
    assert 1 <= len(entries) < 4 and f"{len(entries)} of 4 cases are in {out}" in err[0]
    assert {e["status"] for e in entries.values()} == {"ok"}  # the lost tasks were not attempts
    assert [r["key"] for r in _table(out)] == [c.key for c in load_sweep(path).cases if c.key in entries]
    _no_temporaries(out)


def test_timeout_kills_retries_then_records_failed(tmp_path: Path, running: str, capsys) -> None:
    # a 40x40 game: its synthesis alone takes longer than 0.2 s
    big = HEAD.replace("rows=3, cols=3", "rows=40, cols=40").replace('"P31"', '"P40_40"')
    path = _file(tmp_path, big + 'grid = {"capture": ["same-cell", "swap"]}\n')
    out = tmp_path / "out"
    argv = ["sweep", str(path), "--out", str(out), "--task-timeout", "0.2", "--retries", "1", "--scheduler", running]
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert "0 ok" in captured.out and "2 failed" in captured.out
    rows = _table(out)
    assert [(r["status"], r["attempts"], r["reason"]) for r in rows] == [("failed", 2, "timed out after 0.2 s")] * 2
    assert captured.err.count("timed out after 0.2 s; retrying") == 2
    assert captured.err.count("timed out after 0.2 s; recorded as failed") == 2
    assert not _case_processes(os.getpid())  # the killed attempts left no process behind


@pytest.mark.parametrize("text", [SIX, CONTINUOUS], ids=["grid", "continuous"])
@pytest.mark.parametrize(("flag", "value", "needle"), [("--max-memory", "1M", "--max-memory"),
                                                       ("--max-time", "0.001", "--max-time")])
def test_case_limits_refuse_the_sweep_before_it_starts(tmp_path: Path, text: str, flag: str, value: str,
                                                       needle: str, capsys) -> None:
    """--max-memory and --max-time bound each case: one line naming the case, no cluster, no folder."""
    path = _file(tmp_path, text)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), flag, value] + LOCAL) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path} case 0 (" in err[0] and needle in err[0], err
    assert not out.exists()


def test_max_time_is_the_default_task_timeout() -> None:
    from reachavoid.cli.sweep import _settings

    args = argparse.Namespace(retries=2, task_timeout=None, workers=None, scheduler=None,
                              retry_failed=False, max_time=7.5)
    assert _settings(args).task_timeout == 7.5
    args.task_timeout = 3.0
    assert _settings(args).task_timeout == 3.0
