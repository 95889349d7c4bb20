"""The general GR(1) engine: whole ``reachavoid synth`` processes, against the dedicated engines.

``python bench/gr1.py [--sides 16,32,64]`` times, per side of an open grid:

- ``dedicated``: a built-in objective (``reach-avoid`` and ``paper``, free
  defender), solved by the dedicated engine: the baseline;
- ``general``: the same game with a trivially true initial guarantee
  (``guarantees=("TRUE",)``), which routes it through the general GR(1) engine
  and its checks; the ratio general / dedicated is printed;
- ``patrol``: ``specs/gr1_patrol.py``'s scenario at that side.

Each row gives the wall clock and the processor time (user + system) of the
child process, the load average at the start of the run, and the ratios
against ``dedicated`` measured in the same run (``reach-avoid`` for the patrol). Wall clocks on a shared machine
follow the load; the processor time is what the process itself needed.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SPEC = """from reachavoid import GridArena, Scenario
scenario = Scenario(arena=GridArena(rows={n}, cols={n}), target="P{m}_{m}", attacker={{"P1_1", "P{n}_{n}"}},
                    defender="P{p}_{m}", stay=True, objective="{objective}", defender_moves="free"{extra})
"""


def _spec(folder: Path, name: str, n: int, objective: str, extra: str = "") -> Path:
    path = folder / f"{name}.py"
    path.write_text(SPEC.format(n=n, m=n // 2, p=n // 2 - 1, objective=objective, extra=extra))
    return path


def _time(spec: Path, out: Path) -> tuple[float, float]:
    """(wall, cpu) seconds of one ``reachavoid synth SPEC --no-figures`` process."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "reachavoid.cli", "synth", str(spec), "--out", str(out), "--no-figures",
                    "--quiet"], check=True, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sides", default="16,32,64", help="grid sides, comma-separated")
    args = p.parse_args(argv)
    print(f"load average at start: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    print(f"{'case':<28} {'wall s':>8} {'cpu s':>8} {'cpu / dedicated':>16}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for n in (int(x) for x in args.sides.split(",")):
            bases = {}
            for objective in ("reach-avoid", "paper"):
                base = bases[objective] = _time(_spec(folder, f"d{n}{objective}", n, objective), folder / "o1")
                gen = _time(_spec(folder, f"g{n}{objective}", n, objective, ', guarantees=("TRUE",)'), folder / "o2")
                print(f"{f'{n}x{n} {objective} dedicated':<28} {base[0]:8.2f} {base[1]:8.2f} {1.0:16.2f}")
                print(f"{f'{n}x{n} {objective} general':<28} {gen[0]:8.2f} {gen[1]:8.2f} {gen[1] / base[1]:16.2f}")
            goal = f', guarantees=("[]<> (captured | defender in {{P{n // 2 - 1}_{n // 2}, P{n // 2 + 1}_{n // 2}}})",)'
            pat = _time(_spec(folder, f"p{n}", n, "reach-avoid", goal), folder / "o3")
            print(f"{f'{n}x{n} patrol and defend':<28} {pat[0]:8.2f} {pat[1]:8.2f} {pat[1] / bases['reach-avoid'][1]:16.2f}")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
