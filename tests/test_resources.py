"""The resource rules of docs/RESOURCES.md: the default memory limit, the estimates, the refusals."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from reachavoid.common import memlimit
from reachavoid.common.errors import SpecError
from reachavoid.common.memlimit import Readings, default_limit
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.estimate import resources
from reachavoid.estimate.resources import (
    ResourceLimitError,
    estimate,
    estimate_seconds,
    require_memory,
    require_time,
)
from reachavoid.grid.model.scenario import GridArena, Scenario

GiB = 1 << 30
ROOT = Path(__file__).resolve().parent.parent


def _grid(n: int, moves: str = "free", obstacles: int = 0) -> Scenario:
    from itertools import islice

    names = tuple(islice((f"P{i}_{j}" for i in range(3, n + 1) for j in range(2, n)), obstacles))
    return Scenario(arena=GridArena(n, n, obstacles=names), target=f"P2_{n}", attacker="P1_1",
                    defender=f"P{n}_1", defender_moves=moves)


def _team(n: int) -> Scenario:
    return Scenario(arena=GridArena(n, n), target=f"P2_{n}", attacker="P1_1", defenders=(f"P{n}_1", f"P{n}_{n}"),
                    defender_moves="free")


def _continuous(resolution: int, **kw) -> ContinuousScenario:
    return ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), target=(7.0, 6.0), target_radius=0.3,
                              attacker=(1.0, 1.0), defender=(9.0, 1.0), resolution=resolution, **kw)


# -- the default limit ---------------------------------------------------------------------------

@pytest.mark.parametrize("r, want", [
    (Readings(24 * 10**9, None, 0, None), 24 * 10**9 - int(2.4 * 10**9)),  # 10% margin
    (Readings(4 * GiB, None, 0, None), 3 * GiB),  # 1 GiB margin: larger than 10%
    (Readings(24 * 10**9, 8 * GiB, GiB // 2, None), 8 * GiB - GiB // 2),  # ulimit -v, less reserved
    (Readings(24 * 10**9, None, 0, 6 * GiB), 5 * GiB),  # cgroup room less its margin
    (Readings(24 * 10**9, 64 * GiB, GiB, 40 * GiB), 24 * 10**9 - int(2.4 * 10**9)),
    (Readings(None, None, 0, None), 1 << 62),  # nothing known: no limit
    (Readings(GiB // 2, None, 0, None), 0),  # less than the margin: nothing fits
])
def test_default_limit_rule(r: Readings, want: int) -> None:
    assert default_limit(r) == want


def test_available_memory_uses_the_readings(monkeypatch) -> None:
    monkeypatch.setattr(memlimit, "readings", lambda: Readings(10 * GiB, 4 * GiB, GiB, None))
    assert resources.available_memory() == 3 * GiB


def test_cgroup_room_is_the_least_over_the_hierarchy(monkeypatch, tmp_path: Path) -> None:
    dirs = []
    for name, limit, used in (("leaf", "max", "100"), ("parent", str(8 * GiB), str(3 * GiB)),
                              ("root", str(16 * GiB), str(GiB))):
        d = tmp_path / name
        d.mkdir()
        (d / "memory.max").write_text(limit + "\n")
        (d / "memory.current").write_text(used + "\n")
        dirs.append((d, "memory.max", "memory.current"))
    monkeypatch.setattr(memlimit, "_cgroup_dirs", lambda: dirs)
    assert memlimit.cgroup_room() == 5 * GiB
    monkeypatch.setattr(memlimit, "_cgroup_dirs", lambda: dirs[:1])
    assert memlimit.cgroup_room() is None


def test_readings_of_this_process() -> None:
    r = memlimit.readings()
    assert r.reserved >= 0 and (r.mem_available is None or r.mem_available > 0)


# -- the estimates ---------------------------------------------------------------------------------

@pytest.mark.parametrize("make, sizes", [
    (lambda n: _grid(n), (16, 64, 256, 1024, 4096)),
    (lambda n: _grid(n, "game"), (16, 32, 64, 256, 1024, 4096)),
    (lambda n: _grid(n, obstacles=n * n // 10), (16, 64, 128, 512)),
    (lambda n: _continuous(n), (8, 32, 64, 128, 160)),
    (lambda n: _team(n), (4, 8, 16, 32)),
    (lambda n: ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), target=(7.0, 6.0), attacker=(1.0, 1.0),
                                  defenders=((9.0, 1.0), (9.0, 9.0)), resolution=n), (4, 8, 16, 24)),
])
def test_estimates_grow_with_size(make, sizes) -> None:
    mem = [estimate(make(n)).total for n in sizes]
    secs = [estimate_seconds(make(n)) for n in sizes]
    assert all(a < b for a, b in zip(mem, mem[1:])), mem
    assert all(a < b for a, b in zip(secs, secs[1:])), secs


def test_estimate_counts_the_explicit_engine_when_it_is_predicted() -> None:
    sc = _grid(128, obstacles=1638)
    auto = estimate(sc)
    bdd = estimate(sc, engine="fixpoint")
    assert "explicit engine's sets" in dict(auto.parts)
    assert "explicit engine's sets" not in dict(bdd.parts) and bdd.total < auto.total
    tight = estimate(sc, limit=100e6)  # the explicit sets do not fit: the choice falls back to BDDs
    assert "explicit engine's sets" not in dict(tight.parts)


def test_huge_game_guided_grid_refused_without_allocating(tmp_path: Path) -> None:
    """4096x4096, game-guided, under the default limit of a 24 GB machine: refused at once."""
    spec = tmp_path / "huge.py"
    spec.write_text("from reachavoid import GridArena, Scenario\n"
                    "scenario = Scenario(arena=GridArena(4096, 4096), target='P2_4096', attacker='P1_1',\n"
                    "                    defender='P4096_1', defender_moves='game')\n")
    limit = default_limit(Readings(24 * 10**9, None, 0, None))
    driver = ("import json, resource, subprocess, sys\n"
              f"p = subprocess.run([sys.executable, '-m', 'reachavoid.cli', 'synth', {str(spec)!r}, '--quiet',"
              f" '--out', {str(tmp_path / 'out')!r}, '--max-memory', '{limit}'], capture_output=True, text=True)\n"
              "print(json.dumps([p.returncode, p.stderr, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss]))\n")
    out = subprocess.run([sys.executable, "-c", driver], capture_output=True, text=True, cwd=ROOT, check=True)
    code, err, peak_kib = json.loads(out.stdout)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("reachavoid: error: ") and "GB" in err
    assert peak_kib < 400 * 1024  # nothing of the grid was built
    assert estimate(Scenario(arena=GridArena(4096, 4096), target="P2_4096", attacker="P1_1",
                             defender="P4096_1", defender_moves="game")).total > 24e9


def test_require_memory_refuses_continuous_with_one_line() -> None:
    with pytest.raises(ResourceLimitError) as info:
        require_memory(_continuous(160), max_memory=200_000_000)
    assert "\n" not in str(info.value) and "resolution" in str(info.value)


# -- the time estimate -----------------------------------------------------------------------------

@pytest.mark.parametrize("sc", [_grid(512), _grid(64, "game"), _continuous(128)], ids=["grid", "game", "cont"])
def test_require_time_refuses_with_one_line(sc) -> None:
    est = require_time(sc, None)
    assert est > 0 and require_time(sc, est * 2) == est
    with pytest.raises(ResourceLimitError) as info:
        require_time(sc, est / 2, source="spec.py")
    msg = str(info.value)
    assert "\n" not in msg and "estimated" in msg and "--max-time" in msg and msg.startswith("spec.py")


def test_require_time_on_a_team() -> None:
    sc = _team(8)
    est = estimate_seconds(sc)
    with pytest.raises(ResourceLimitError):
        require_time(sc, est / 2)


# -- ranges ----------------------------------------------------------------------------------------

def test_tau_bounded_by_the_step_in_cells() -> None:
    with pytest.raises(SpecError, match=r"tau <= 2\.5"):
        _continuous(64, tau=100.0)
    assert _continuous(64, tau=2.5).tau == 2.5  # exactly 16 cell sides: accepted
    with pytest.raises(SpecError, match="cells_per_period"):
        _continuous(64, cells_per_period=17.0)
    with pytest.raises(SpecError, match="defenders|tau"):  # the fastest defender counts
        ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), target=(7.0, 6.0), attacker=(1.0, 1.0),
                           defenders=((9.0, 1.0), (9.0, 9.0)), defender_speeds=(1.0, 8.0), resolution=16,
                           tau=2.0)


def _cli(args: list[str], cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "reachavoid.cli", *args], capture_output=True, text=True,
                          cwd=cwd)


def _one_line_exit_2(p: subprocess.CompletedProcess, *words: str) -> None:
    assert p.returncode == 2, p.stderr
    assert p.stderr.count("\n") == 1 and p.stderr.startswith("reachavoid: error: "), p.stderr
    assert p.stdout == ""
    for w in words:
        assert w in p.stderr, p.stderr


@pytest.mark.parametrize("args, words", [
    (["--tau", "100"], ("field 'tau'", "tau <= 2.5")),
    (["--cells-per-period", "40"], ("cells_per_period", "at most 16")),
    (["--resolution", "500"], ("resolution", "2 to 160")),
    (["--resolution", "1"], ("resolution", "2 to 160")),
])
def test_continuous_ranges_through_the_cli(tmp_path: Path, args: list[str], words: tuple[str, ...]) -> None:
    p = _cli(["synth", "specs/continuous_obstacles.py", "--no-figures", "--quiet",
              "--out", str(tmp_path / "out"), *args])
    _one_line_exit_2(p, *words)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("body, words", [
    ("ContinuousScenario(domain=(0, 0, 10, 10), target=(5.0, 5.0), attacker=(1.0, 1.0), "
     "defender=(9.0, 1.0), resolution=64, tau=3.0)", ("tau", "tau <= 2.5")),
    ("ContinuousScenario(domain=(0, 0, 10, 10), target=(5.0, 5.0), attacker=(1.0, 1.0), "
     "defender=(9.0, 1.0), cells_per_period=20)", ("cells_per_period",)),
    ("Scenario(arena=GridArena(5000, 5000), target='P1_1', attacker='P2_2', defender='P3_3')",
     ("arena.rows", "1 to 4096")),
    ("Scenario(arena=GridArena(4, 4), target='P11', attacker='P22', defender='P33', horizon=1000)",
     ("horizon", "2 to 400")),
])
def test_spec_field_ranges_through_the_cli(tmp_path: Path, body: str, words: tuple[str, ...]) -> None:
    spec = tmp_path / "bad.py"
    spec.write_text(f"from reachavoid import ContinuousScenario, GridArena, Scenario\nscenario = {body}\n")
    _one_line_exit_2(_cli(["synth", str(spec), "--quiet", "--out", str(tmp_path / "out")]), *words)


# -- the progress line -----------------------------------------------------------------------------

class _Tty:
    def __init__(self, tty: bool) -> None:
        self.tty, self.text = tty, ""

    def isatty(self) -> bool:
        return self.tty

    def write(self, s: str) -> None:
        self.text += s

    def flush(self) -> None:
        pass


@pytest.mark.parametrize("tty, quiet, shown", [(True, False, True), (False, False, False), (True, True, False)])
def test_progress_line_only_on_a_terminal(monkeypatch, tty: bool, quiet: bool, shown: bool) -> None:
    from reachavoid.common import progress

    err = _Tty(tty)
    clock = iter([0.0, 1.0, 1.1, 2.0, 3.0, 4.0])  # shown() start, then one reading per tick
    monkeypatch.setattr(sys, "stderr", err)
    monkeypatch.setattr(progress, "_now", lambda: next(clock))
    progress.tick("outside")  # off outside shown()
    assert err.text == ""
    with progress.shown(quiet):
        progress.tick("iteration 1")  # at 1.0 s
        progress.tick("iteration 2")  # at 1.1 s: within 1/RATE of the last line, skipped
        progress.tick("iteration 3")  # at 2.0 s
    if not shown:
        assert err.text == ""
        return
    assert "iteration 1, 1 s" in err.text and "iteration 3" in err.text and "iteration 2" not in err.text
    assert err.text.endswith("\r") and "\n" not in err.text  # cleared, never a new line
    progress.tick("after")
    assert "after" not in err.text


@pytest.mark.slow
def test_quiet_synth_writes_nothing_to_stderr(tmp_path: Path) -> None:
    p = _cli(["synth", "specs/continuous_two_defenders.py", "--quiet", "--out", str(tmp_path / "o")])
    assert p.returncode == 0 and p.stderr == ""
