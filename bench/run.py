"""``make bench`` / ``make bench-quick``: the engines on n x n grids, one process per run.

Prints a table (grid, instance, engine, seconds per stage, peak RSS, BDD nodes,
realizable), the ratios of every baseline's time to this project's engine on
the same instance measured in this run, checks that all engines agree, writes
bench/results.csv and bench/scaling.png (log-log).
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
PY = sys.executable

# (engine, defender moves) -> largest n, full and quick runs
PLAN_FULL = {
    ("reachavoid", "free"): 256, ("reachavoid", "game"): 64,
    ("omega", "free"): 256, ("omega", "game"): 64,
    ("explicit", "free"): 64,
    ("tulip", "free"): 8, ("tulip", "game"): 4,  # TuLiP needs over 60 s at 16x16 free, 8x8 game
    ("gr1py", "free"): 4, ("gr1py", "game"): 4,
}
PLAN_QUICK = {
    ("reachavoid", "free"): 32, ("reachavoid", "game"): 16,
    ("omega", "free"): 16, ("omega", "game"): 16,
    ("explicit", "free"): 16,
    ("tulip", "free"): 4, ("tulip", "game"): 4,
    ("gr1py", "free"): 4, ("gr1py", "game"): 4,
}
SIZES = (4, 8, 16, 32, 64, 128, 256)
TIMEOUT = 120.0  # per run; the plans keep the baselines to sizes they finish in about 60 s
#: Published here for reference only (DESIGN: a C++ GR(1) synthesizer over CUDD, free defender).
REFERENCE_CPP = {64: 3.0, 128: 23.0, 256: 104.0}
GOAL = {("free", 64): 1.5, ("free", 128): 12.0, ("free", 256): 60.0,
        ("game", 64): 3.0, ("game", 128): 25.0, ("game", 256): 120.0}


def run_one(engine: str, n: int, moves: str, placement: str) -> dict:
    cmd = [PY, str(HERE / "engines.py"), engine, str(n), moves, placement]
    t = time.perf_counter()
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {TIMEOUT:.0f} s"}
    if out.returncode != 0:
        last = (out.stderr.strip().splitlines() or ["?"])[-1]
        return {"error": last[:120]}
    data = json.loads(out.stdout.strip().splitlines()[-1])
    data["wall"] = time.perf_counter() - t
    return data


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small sizes only (under a minute)")
    args = ap.parse_args()
    plan = PLAN_QUICK if args.quick else PLAN_FULL
    rows: list[dict] = []
    header = f"{'grid':>7} {'moves':<5} {'place':<5} {'engine':<10} {'games':>7} {'spec':>7} {'solve':>8} {'total':>8} {'RSS MB':>7} {'nodes':>7} realizable"
    print(header)
    print("-" * len(header))
    for n in SIZES:
        for moves in ("free", "game"):
            for placement in ("far", "near"):
                for engine in ("reachavoid", "omega", "explicit", "tulip", "gr1py"):
                    if n > plan.get((engine, moves), 0):
                        continue
                    r = run_one(engine, n, moves, placement)
                    row = {"n": n, "moves": moves, "placement": placement, "engine": engine, **r}
                    rows.append(row)
                    if "error" in r:
                        print(f"{n:>4}x{n:<2} {moves:<5} {placement:<5} {engine:<10} {r['error']}")
                        continue
                    t = r["times"]
                    print(
                        f"{n:>4}x{n:<2} {moves:<5} {placement:<5} {engine:<10} {t.get('games', 0):7.2f} "
                        f"{t.get('spec', t.get('emit', 0)):7.2f} {t['solve']:8.2f} {r['total']:8.2f} "
                        f"{r['peak_rss_mb']:7.0f} {r.get('bdd_nodes') or '-':>7} {r['realizable']}"
                    )
                    sys.stdout.flush()
    ok = _report(rows)
    _write(rows)
    return 0 if ok else 1


def _report(rows: list[dict]) -> bool:
    ours = {(r["n"], r["moves"], r["placement"]): r for r in rows if r["engine"] == "reachavoid" and "error" not in r}
    print("\nratios: baseline seconds / reachavoid seconds on the same instance, this run")
    ok = True
    for r in rows:
        if r["engine"] == "reachavoid" or "error" in r:
            continue
        mine = ours.get((r["n"], r["moves"], r["placement"]))
        if mine is None:
            continue
        agree = mine["realizable"] == r["realizable"] and (
            r.get("winning") is None or mine["winning"] == r["winning"]
        )
        ok &= agree
        print(f"  {r['n']:>4}x{r['n']:<4}{r['moves']:<5} {r['placement']:<5} {r['engine']:<9} "
              f"{r['total'] / mine['total']:8.1f}x   {'agrees' if agree else 'DISAGREES'}")
    print("\ngoal table (reachavoid total seconds, worst placement):")
    for (moves, n), goal in sorted(GOAL.items()):
        got = [ours[(n, moves, p)]["total"] for p in ("far", "near") if (n, moves, p) in ours]
        if got:
            rss = max(ours[(n, moves, p)]["peak_rss_mb"] for p in ("far", "near") if (n, moves, p) in ours)
            verdict = "meets" if max(got) <= goal else f"misses by {max(got) - goal:.1f} s"
            ref = f"; C++ GR(1) reference {REFERENCE_CPP[n]:.0f} s (not run here)" if moves == "free" else ""
            print(f"  {n}x{n} {moves}: {max(got):.2f} s (goal {goal} s, {verdict}), peak {rss:.0f} MB{ref}")
        else:
            print(f"  {n}x{n} {moves}: not run in this plan")
    if not ok:
        print("\nENGINES DISAGREE: this is a bug")
    return ok


def _write(rows: list[dict]) -> None:
    fields = ["n", "moves", "placement", "engine", "realizable", "winning", "games", "spec", "solve",
              "total", "peak_rss_mb", "bdd_nodes", "error"]
    tmp = HERE / "results.csv.tmp"
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            t = r.get("times", {})
            w.writerow({**{k: r.get(k) for k in fields}, "games": t.get("games"), "spec": t.get("spec"),
                        "solve": t.get("solve")})
    tmp.replace(HERE / "results.csv")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    for (engine, moves) in sorted({(r["engine"], r["moves"]) for r in rows}):
        pts = sorted((r["n"] ** 2, r["total"]) for r in rows
                     if r["engine"] == engine and r["moves"] == moves and r["placement"] == "far" and "error" not in r)
        if pts:
            ax.plot(*zip(*pts), marker="o", label=f"{engine} ({moves} defender)")
    ref = sorted((n * n, t) for n, t in REFERENCE_CPP.items())
    ax.plot(*zip(*ref), "k--", label="C++ GR(1) over CUDD (reference, not run here)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("cells (n x n grid)")
    ax.set_ylabel("seconds, full pipeline")
    ax.set_title("reach-avoid on n x n grids: time to a queryable strategy")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "scaling.png.tmp.png", dpi=120)
    (HERE / "scaling.png.tmp.png").replace(HERE / "scaling.png")
    print(f"\nwrote {HERE / 'results.csv'} and {HERE / 'scaling.png'}")


if __name__ == "__main__":
    sys.exit(main())
