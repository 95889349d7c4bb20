"""Re-measure the memory and time table of docs/RESOURCES.md: estimate against peak RSS.

Each point is one whole ``reachavoid synth SPEC --no-figures --quiet`` process run
under ``/usr/bin/time -v`` (peak RSS: "Maximum resident set size"; wall time:
"Elapsed"). The specs are written to a temporary folder: open grids with a free
or a game-guided defender (:mod:`instances`), grids with 10% obstacles, grid
teams of two defenders, and the continuous specs at several resolutions.

    python bench/memory.py                # the whole table (about 20 minutes, 2 cores; 256x256
                                          # game-guided alone takes 10)
    python bench/memory.py --quick        # the small points only
    python bench/memory.py --only grid-game --skip grid-game:256

Run by hand or by ``make bench``; the tests do not run it.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from instances import Instance, grid_name  # noqa: E402

#: (kind, size) points of the table; the large ones are skipped by --quick.
POINTS = [("grid-free", n) for n in (64, 256, 512, 1024)] + \
         [("grid-game", n) for n in (32, 64, 128, 256)] + \
         [("grid-obst", n) for n in (64, 128)] + \
         [("grid-team", n) for n in (8, 16)] + \
         [("continuous", r) for r in (32, 64, 128)] + \
         [("continuous-team", r) for r in (16, 24)]
QUICK = {("grid-free", 64), ("grid-game", 32), ("grid-obst", 64), ("grid-team", 8),
         ("continuous", 32), ("continuous-team", 16)}


def write_spec(kind: str, n: int, folder: Path) -> Path:
    """The spec file of one point."""
    if kind in ("grid-free", "grid-game", "grid-obst"):
        inst = Instance("obst" if kind == "grid-obst" else "open", n,
                        "game" if kind == "grid-game" else "free", "far")
        return inst.write(folder)
    path = folder / f"{kind.replace('-', '_')}{n}.py"
    if kind == "grid-team":
        path.write_text(
            "from reachavoid import GridArena, Scenario\n\n"
            f"scenario = Scenario(arena=GridArena({n}, {n}), target={grid_name(2, n, n)!r},\n"
            f"    attacker={grid_name(1, 1, n)!r}, defenders=({grid_name(n, 1, n)!r}, {grid_name(n, n, n)!r}),\n"
            "    neighbours=4, stay=True, capture='same-cell', objective='reach-avoid', defender_moves='free')\n")
        return path
    src = "continuous_two_defenders.py" if kind == "continuous-team" else "continuous_obstacles.py"
    text = (ROOT / "specs" / src).read_text()
    text = re.sub(r"resolution=\d+", f"resolution={n}", text)
    path.write_text(text)
    return path


def measure(spec: Path, out: Path) -> tuple[float, float, float]:
    """(peak RSS in bytes, wall seconds, CPU seconds: user + system) of one synth process."""
    cmd = ["/usr/bin/time", "-v", sys.executable, "-m", "reachavoid.cli", "synth", str(spec),
           "--no-figures", "--quiet", "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    if proc.returncode != 0:
        raise RuntimeError(f"{spec.name}: exit {proc.returncode}: {proc.stderr[-800:]}")
    rss = float(re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr).group(1)) * 1024
    clock = re.search(r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+):([\d.]+)", proc.stderr)
    h, m, s = clock.groups()
    cpu = sum(float(re.search(rf"{k} time \(seconds\): ([\d.]+)", proc.stderr).group(1)) for k in ("User", "System"))
    return rss, int(h or 0) * 3600 + int(m) * 60 + float(s), cpu


def estimates(spec: Path) -> tuple[float, float]:
    """(memory estimate in bytes, time estimate in seconds) of a spec, from reachavoid.estimate.resources."""
    from reachavoid.estimate import resources
    from reachavoid.specfile import load_spec

    sc = load_spec(spec, max_memory=1 << 62)
    return resources.estimate(sc).total, resources.estimate_seconds(sc)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only the small points")
    ap.add_argument("--only", help="only the points of this kind (e.g. grid-game)")
    ap.add_argument("--skip", action="append", default=[], metavar="KIND:SIZE", help="leave a point out")
    args = ap.parse_args()
    points = [p for p in POINTS if (not args.quick or p in QUICK) and (not args.only or p[0] == args.only)
              and f"{p[0]}:{p[1]}" not in args.skip]
    print("| kind | size | estimate | peak RSS | estimate / peak | est. time | wall time | CPU time "
          "| est. / wall | est. / CPU |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    worst_mem, worst_time = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for kind, n in points:
            spec = write_spec(kind, n, Path(tmp))
            est, est_s = estimates(spec)
            rss, wall, cpu = measure(spec, Path(tmp) / "out")
            worst_mem.append(est / rss)
            worst_time.append(est_s / wall)
            print(f"| {kind} | {n} | {est / 1e6:.0f} MB | {rss / 1e6:.0f} MB | {est / rss:.2f} | "
                  f"{est_s:.1f} s | {wall:.1f} s | {cpu:.1f} s | {est_s / wall:.2f} | {est_s / cpu:.2f} |",
                  flush=True)
    load = Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"
    print(f"\nestimate / peak from {min(worst_mem):.2f} to {max(worst_mem):.2f} (the model's rule: "
          "at least 1, at most 1.5); "
          f"time estimate / wall from {min(worst_time):.2f} to {max(worst_time):.2f} (load average {load})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
