"""Bad input as a user meets it, in a subprocess: one line `reachavoid: error: ...`, exit 2, no traceback."""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

GRID = '''
from reachavoid import GridArena, Scenario
scenario = Scenario(arena=GridArena(rows={n}, cols={n}), target="P2_{n}", attacker="P1_1",
                    defender="P{n}_1", objective="reach-avoid", defender_moves="{dm}")
'''


def _run(args: list[str], address_space: int | None = None) -> subprocess.CompletedProcess:
    def limit() -> None:
        if address_space is not None:
            resource.setrlimit(resource.RLIMIT_AS, (address_space, address_space))

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "reachavoid.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, env=env, preexec_fn=limit, timeout=120)


def _one_line_error(run: subprocess.CompletedProcess, needle: str) -> None:
    assert run.returncode == 2, (run.returncode, run.stderr[-2000:])
    assert "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("reachavoid: error: "), lines
    assert needle in lines[0], lines[0]


def test_binary_spec(tmp_path: Path) -> None:
    p = tmp_path / "blob.py"
    p.write_bytes(b"\x7fELF\x00\xff\xfe binary")
    _one_line_error(_run(["synth", str(p), "--out", str(tmp_path / "o")]), str(p))


def _main_error(argv: list[str], needle: str, capsys) -> None:
    """In-process: exit 2 and one line (for inputs that need no process of their own)."""
    from reachavoid.cli import main

    capsys.readouterr()
    assert main(argv) == 2, argv
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("reachavoid: error: ") and needle in err[0], err


def test_non_utf8_spec(tmp_path: Path, capsys) -> None:
    p = tmp_path / "latin.py"
    p.write_bytes(b"x = '\xe9'\n")
    _main_error(["games", str(p)], "not a text file", capsys)


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files without permission")
def test_unreadable_spec(tmp_path: Path) -> None:
    p = tmp_path / "secret.py"
    p.write_text("x = 1\n")
    p.chmod(0)
    _one_line_error(_run(["games", str(p)]), "cannot read")


def test_unwritable_out() -> None:
    _one_line_error(_run(["synth", "specs/example1.py", "--out", "/proc/nope"]), "/proc/nope")


def test_bad_max_memory(capsys) -> None:
    from reachavoid.cli import main

    assert main(["games", "specs/example1.py", "--max-memory", "lots"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--max-memory" in err[0]


def test_out_is_a_file(tmp_path: Path, capsys) -> None:
    f = tmp_path / "file"
    f.write_text("")
    _main_error(["synth", "specs/example1.py", "--out", str(f / "sub")], "--out", capsys)


def test_huge_free_defender_refused_by_address_space_limit(tmp_path: Path) -> None:
    """4096x4096 with a free defender: refused up front when `ulimit -v` is 4 GB."""
    p = tmp_path / "huge.py"
    p.write_text(GRID.format(n=4096, dm="free"))
    run = _run(["synth", str(p), "--out", str(tmp_path / "o")], address_space=4 * 2**30)
    _one_line_error(run, "fit with defender_moves=free")
    # 4 GiB = 4.29 GB, less the address space the process reserves beyond what is resident
    limit = float(re.search(r"the ([0-9.]+) GB limit", run.stderr).group(1))
    assert 3.5 <= limit <= 4.3
    assert not (tmp_path / "o").exists()


def test_max_memory_option(tmp_path: Path, capsys) -> None:
    p = tmp_path / "mid.py"
    p.write_text(GRID.format(n=100, dm="game"))
    _main_error(["synth", str(p), "--max-memory", "200M", "--out", str(tmp_path / "o")],
                "more than the 200 MB limit", capsys)
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_memory_error_is_one_line(tmp_path: Path) -> None:
    """The estimate overridden (--max-memory 1000G) under a 2 GB `ulimit -v`: numpy's MemoryError.

    (A 200x200 game-guided grid no longer runs out: its games and security relations
    are built in blocks, about 0.5 GB in all; the partition of 4096x4096 cells does.)
    """
    p = tmp_path / "big.py"
    p.write_text(GRID.format(n=4096, dm="free"))
    run = _run(["synth", str(p), "--max-memory", "1000G", "--out", str(tmp_path / "o")],
               address_space=2 * 2**30)
    _one_line_error(run, "out of memory")


def test_bad_queries(tmp_path: Path, capsys) -> None:
    from reachavoid.cli import main

    out = tmp_path / "ex1"
    assert main(["synth", "specs/example1.py", "--objective", "reach-avoid", "--no-stay",
                 "--out", str(out), "--quiet"]) == 0
    base = ["next", str(out)]
    for argv, needle in (
        (["--attacker", "P11", "--defender", "P99", "--attacker-to", "P12"], "unknown cell 'P99'"),
        (["--attacker", "P11", "--defender", "P31", "--attacker-to", "P33"], "not a legal attacker move"),
        (["--attacker", "P13", "--defender", "P31", "--attacker-to", "P23"], "does not win"),
        (["--attacker", "P11", "--attacker-to", "P12"], "--defender"),
    ):
        capsys.readouterr()
        assert main(base + argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("reachavoid: error: ") and needle in err[0], err
    run = _run(["next", str(tmp_path / "none"), "--attacker", "P11", "--defender", "P31",
                "--attacker-to", "P12"])
    _one_line_error(run, "no saved strategy")
