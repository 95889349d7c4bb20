"""The continuous game: reachavoid against hj_reachability, whole process against whole process.

Both answer the same game (open 10 x 10 square, disk target (7, 6) of radius 0.3,
capture radius 0.6, equal speeds) on the same random start pairs, and both are
scored against the analytic criteria of ``bench/hj_baseline.py`` (pairs in the
thin interception band left out):

* reachavoid: ``reachavoid query specs/continuous_open.py --pairs IN --out OUT
  --resolution N``, timed as a child process (wall time and peak RSS from wait4);
* hj_reachability: ``bench/hj_baseline.py --grid n`` (a 4D Hamilton-Jacobi
  solve), in its own process.

Columns: seconds, peak MB, false defender wins (a defender win claimed where the
attacker surely wins: a robot that trusts the answer loses), false attacker wins,
and the share of the analytic defender wins the engine reports. The last lines
print the time and memory ratios of each HJ row to the reachavoid row.

Usage: ``python bench/continuous_vs_hj.py [--quick]`` (quick: HJ on 21^4 only).
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
from hj_baseline import analytic  # noqa: E402

SPEC = ROOT / "specs" / "continuous_open.py"
C, RHO, R, V = np.array([7.0, 6.0]), 0.3, 0.6, 1.0


def timed(cmd: list[str]) -> tuple[float, float, str]:
    """Wall seconds, peak RSS (MB, from wait4) and stdout of one child process."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(proc.pid, 0)
        seconds = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        if proc.returncode != 0:
            sys.stderr.write(err.read())
            raise SystemExit(f"failed: {' '.join(cmd)}")
        return seconds, usage.ru_maxrss / 1024.0, out.read()


def pairs(n: int, seed: int = 0) -> np.ndarray:
    """Random start pairs, not captured and not on the target (as hj_baseline draws them)."""
    P = np.random.default_rng(seed).uniform(0.0, 10.0, size=(n, 4))
    keep = (np.linalg.norm(P[:, :2] - P[:, 2:], axis=1) > R) & (np.linalg.norm(P[:, :2] - C, axis=1) > RHO)
    return P[keep]


def ours(P: np.ndarray, resolution: int) -> dict:
    """reachavoid's row: query every pair in one whole process."""
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = Path(tmp) / "in.csv", Path(tmp) / "out.csv"
        with src.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["xa", "ya", "xd", "yd"])
            w.writerows(P.tolist())
        seconds, peak, _ = timed([sys.executable, "-m", "reachavoid.cli", "query", str(SPEC),
                                  "--pairs", str(src), "--out", str(dst), "--resolution", str(resolution)])
        with dst.open() as f:
            claimed = np.array([int(row["defender_wins"]) for row in csv.DictReader(f)], bool)
    att, dfd = analytic(P[:, :2], P[:, 2:], C, V, V, R, RHO)
    return {"engine": f"reachavoid, resolution {resolution}", "seconds": seconds, "peak_mb": peak,
            "false_defender_wins": int((claimed & att).sum()), "false_attacker_wins": int((~claimed & dfd).sum()),
            "defender_share": float(claimed[dfd].mean())}


def hj(grid: int, n_pairs: int) -> dict:
    """hj_reachability's row, from bench/hj_baseline.py in its own process."""
    seconds, peak, out = timed([sys.executable, str(ROOT / "bench" / "hj_baseline.py"), "--grid", str(grid),
                                "--pairs", str(n_pairs), "--single"])
    row = json.loads(out.strip().splitlines()[-1])
    return {"engine": f"hj_reachability {grid}^4", "seconds": seconds, "peak_mb": peak,
            "false_defender_wins": row["false_defender_wins"], "false_attacker_wins": row["false_attacker_wins"],
            "defender_share": row["defender_share"]}


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    n_pairs = 4000
    P = pairs(n_pairs)
    rows = [ours(P, 64)] + [hj(g, n_pairs) for g in ((21,) if quick else (21, 31))]
    print(f"continuous game, open square, equal speeds: {len(P)} random start pairs, whole processes")
    print(f"{'engine':<28}{'seconds':>9}{'peak MB':>9}{'false def. wins':>16}{'false att. wins':>16}"
          f"{'def. share':>11}")
    for r in rows:
        print(f"{r['engine']:<28}{r['seconds']:>9.1f}{r['peak_mb']:>9.0f}{r['false_defender_wins']:>16}"
              f"{r['false_attacker_wins']:>16}{r['defender_share']:>11.3f}")
    base = rows[0]
    for r in rows[1:]:
        print(f"{r['engine']} / reachavoid: time x{r['seconds'] / base['seconds']:.1f}, "
              f"memory x{r['peak_mb'] / base['peak_mb']:.1f}")
    return 1 if base["false_defender_wins"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
