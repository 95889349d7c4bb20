"""``make bench`` / ``make bench-quick``: whole commands, each in its own process, against baselines.

For every instance of bench/instances.py this runs the command a user runs,
``reachavoid synth SPEC --quiet --json --no-figures --out DIR`` (the verdict,
summary.json, spec.txt, games.csv where small, a queryable strategy and both
checks; the baselines draw no pictures either), and times the whole process
(wall clock, and peak RSS from the child's ``wait4`` resource usage); the stages
inside it come from its summary.json; ``--engine auto`` picks the engine, and
the row names the one it chose (``reachavoid:exp`` or ``reachavoid:fix``).
Every baseline runs on the same instance in its own process in the same run,
timed the same way, where it finishes: our command with each engine forced
(``ours-bdd``, ``ours-explicit``: is the choice right?), and bench/engines.py's
omega generic solver, explicit attractor, TuLiP and gr1py.
Prints one row per run, the ratio of each baseline's wall time to ours, whether
all agree on the verdict and the winning count, and the goal table of issue 12;
writes bench/results.csv.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PY = sys.executable
sys.path.insert(0, str(HERE))

from instances import Instance  # noqa: E402

BASELINES = ("ours-bdd", "ours-explicit", "omega", "explicit", "tulip", "gr1py")
#: Our own command with the engine forced (the default, ``--engine auto``, chooses one of them).
FORCED = {"ours-bdd": "fixpoint", "ours-explicit": "explicit"}
# (engine, kind, defender moves) -> largest n in the full and the quick plan
PLAN_FULL = {
    ("reachavoid", "open", "free"): 256, ("reachavoid", "open", "game"): 256,
    ("reachavoid", "obst", "free"): 128, ("reachavoid", "obst", "game"): 64,
    ("ours-bdd", "obst", "free"): 64, ("ours-bdd", "obst", "game"): 32,
    ("ours-explicit", "open", "free"): 64, ("ours-explicit", "open", "game"): 32,
    ("omega", "open", "free"): 256, ("omega", "open", "game"): 64,
    ("omega", "obst", "free"): 32, ("omega", "obst", "game"): 16,
    ("explicit", "open", "free"): 64, ("explicit", "obst", "free"): 64,
    ("tulip", "open", "free"): 8, ("tulip", "open", "game"): 4,
    ("gr1py", "open", "free"): 4, ("gr1py", "open", "game"): 4,
}
PLAN_QUICK = {
    ("reachavoid", "open", "free"): 64, ("reachavoid", "open", "game"): 16,
    ("reachavoid", "obst", "free"): 32, ("reachavoid", "obst", "game"): 16,
    ("ours-bdd", "obst", "free"): 32, ("ours-explicit", "open", "free"): 32,
    ("omega", "open", "free"): 32, ("omega", "open", "game"): 16,
    ("omega", "obst", "free"): 16, ("omega", "obst", "game"): 16,
    ("explicit", "open", "free"): 32, ("explicit", "obst", "free"): 32,
    ("tulip", "open", "free"): 4, ("gr1py", "open", "free"): 4,
}
OPEN_SIZES = (4, 8, 16, 32, 64, 128, 256)
OBST_SIZES = (16, 32, 64, 128)
OBJECTIVES = ("reach-avoid", "paper", "capture")
TIMEOUT = 300.0
#: Issue 12's goals, whole process, seconds (worst placement).
GOAL = {("open", "free", 64): 0.8, ("open", "free", 128): 1.5, ("open", "free", 256): 4.0,
        ("open", "game", 64): 2.0, ("open", "game", 128): 12.0, ("open", "game", 256): 60.0,
        ("obst", "free", 64): 8.0, ("obst", "free", 128): 120.0}
#: slugs (a C++ GR(1) synthesizer on CUDD), whole process, as quoted in issue 12: slugs is not
#: installed here, so these are not measured in this run and no ratio is computed from them.
SLUGS_QUOTED = {("open", "free", 32): 1.9, ("open", "free", 64): 4.3, ("open", "free", 128): 17.9,
                ("open", "free", 256): 32.5, ("obst", "free", 64): 165.0}


def timed(cmd: list[str], cwd: Path) -> dict:
    """Run ``cmd`` in its own process: wall seconds, peak RSS (MB), exit status and stdout."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, cwd=cwd, env=env)
        deadline = t + TIMEOUT
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() > deadline:
                proc.kill()
                os.wait4(proc.pid, 0)
                return {"error": f"timeout after {TIMEOUT:.0f} s"}
            time.sleep(0.005)
        wall = time.perf_counter() - t
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        text, etext = out.read().decode(), err.read().decode()
    if proc.returncode != 0:
        last = (etext.strip().splitlines() or ["?"])[-1]
        return {"error": f"exit {proc.returncode}: {last[:110]}"}
    cpu = usage.ru_utime + usage.ru_stime
    return {"wall": wall, "cpu": cpu, "peak_rss_mb": usage.ru_maxrss / 1024, "stdout": text}


def run_ours(spec: Path, work: Path, engine: str = "auto") -> dict:
    r = timed([PY, "-m", "reachavoid.cli", "synth", str(spec), "--quiet", "--json", "--no-figures",
               "--engine", engine, "--out", str(work / f"{spec.stem}_{engine}")], ROOT)
    if "error" in r:
        return r
    data = json.loads(r.pop("stdout"))
    stages = data["timings"]
    r.update(realizable=data["realizable"], winning=data["winning_count"], stages=stages,
             check=data["check"]["method"], nodes=data["bdd_nodes"]["winning"], chosen=data["engine"])
    return r


def run_baseline(engine: str, spec: Path) -> dict:
    r = timed([PY, str(HERE / "engines.py"), engine, str(spec)], ROOT)
    if "error" in r:
        return r
    data = json.loads(r.pop("stdout").strip().splitlines()[-1])
    r.update(realizable=data["realizable"], winning=data.get("winning"), stages=data["times"],
             nodes=data.get("bdd_nodes"))
    return r


def plan(quick: bool) -> list[tuple[Instance, list[str]]]:
    table = PLAN_QUICK if quick else PLAN_FULL
    out = []
    for kind, sizes, objectives in (("open", OPEN_SIZES, ("reach-avoid",)), ("obst", OBST_SIZES, OBJECTIVES)):
        for n in sizes:
            for moves in ("free", "game"):
                for objective in objectives:
                    for placement in ("far", "near"):
                        inst = Instance(kind, n, moves, placement, objective)
                        engines = [e for e in ("reachavoid", *BASELINES) if n <= table.get((e, kind, moves), 0)
                                   and (e != "explicit" or objective == "reach-avoid")]  # where it applies
                        if engines and engines[0] == "reachavoid":
                            out.append((inst, engines))
    return out


def _row(inst: Instance, engine: str, r: dict) -> str:
    label = f"{engine}:{r['chosen'][:3]}" if engine == "reachavoid" and "chosen" in r else engine
    head = f"{inst.kind:<4} {inst.n:>4} {inst.moves:<4} {inst.placement:<4} {inst.objective:<11} {label:<13}"
    if "error" in r:
        return f"{head} {r['error']}"
    st = r["stages"]
    inner = sum(v for k, v in st.items() if k in ("abstraction", "games", "spec", "solve", "initial", "check"))
    parts = " ".join(f"{k} {st[k]:.2f}" for k in ("games", "spec", "solve", "check") if k in st)
    return (f"{head} {r['wall']:7.2f} s {r['cpu']:7.2f} s {r['peak_rss_mb']:6.0f} MB  {'W' if r['realizable'] else 'L'} "
            f"{r['winning'] if r['winning'] is not None else '-':>9}  [{parts}; outside stages {r['wall'] - inner:.2f}]")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--only", default="", help="run only instances whose name contains this")
    args = ap.parse_args()
    rows: list[dict] = []
    print(f"{'kind':<4} {'n':>4} {'def':<4} {'at':<4} {'objective':<11} {'engine':<10} "
          f"{'wall':>9} {'CPU':>9} {'RSS':>9}  verdict, winning pairs  [stages inside, s]")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for inst, engines in plan(args.quick):
            if args.only and args.only not in inst.name:
                continue
            spec = inst.write(work)
            for engine in engines:
                if engine == "reachavoid" or engine in FORCED:
                    r = run_ours(spec, work, FORCED.get(engine, "auto"))
                else:
                    r = run_baseline(engine, spec)
                rows.append({"instance": inst, "engine": engine, **r})
                print(_row(inst, engine, r), flush=True)
    ok = _ratios(rows)
    _goals(rows)
    _write(rows)
    return 0 if ok else 1


def _ratios(rows: list[dict]) -> bool:
    ours = {r["instance"]: r for r in rows if r["engine"] == "reachavoid" and "error" not in r}
    print("\nratios, whole process: baseline / reachavoid on the same instance, this run "
          "(CPU = user + system of the process: robust when the machine is shared)")
    ok = True
    for r in rows:
        mine = ours.get(r["instance"])
        if r["engine"] == "reachavoid" or "error" in r or mine is None:
            continue
        agree = mine["realizable"] == r["realizable"] and r["winning"] in (None, mine["winning"])
        ok &= agree
        print(f"  {r['instance'].name:<40} {r['engine']:<9} wall {r['wall'] / mine['wall']:7.1f}x  "
              f"CPU {r['cpu'] / mine['cpu']:7.1f}x  {'agrees' if agree else 'DISAGREES'}")
    if not ok:
        print("\nENGINES DISAGREE: this is a bug")
    return ok


def _goals(rows: list[dict]) -> None:
    print("\ngoals (reachavoid, whole process, worst placement and objective):")
    for (kind, moves, n), goal in GOAL.items():
        got = [r for r in rows if r["engine"] == "reachavoid" and "error" not in r
               and (r["instance"].kind, r["instance"].moves, r["instance"].n) == (kind, moves, n)]
        if not got:
            print(f"  {kind} {n}x{n} {moves}: not run in this plan")
            continue
        worst = max(r["wall"] for r in got)
        cpu = max(r["cpu"] for r in got)
        rss = max(r["peak_rss_mb"] for r in got)
        verdict = "meets" if worst <= goal else f"misses by {worst - goal:.1f} s"
        slugs = SLUGS_QUOTED.get((kind, moves, n))
        quoted = f"; slugs {slugs} s as quoted in issue 12, not measured here" if slugs else ""
        print(f"  {kind} {n}x{n} {moves}: wall {worst:.2f} s, CPU {cpu:.2f} s, {rss:.0f} MB "
              f"(goal {goal} s wall: {verdict}{quoted})")


def _write(rows: list[dict]) -> None:
    fields = ["instance", "engine", "chosen", "wall", "cpu", "peak_rss_mb", "realizable", "winning", "stages",
              "error"]
    tmp = HERE / "results.csv.tmp"
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({**{k: r.get(k) for k in fields}, "instance": r["instance"].name,
                        "stages": json.dumps(r.get("stages"))})
    tmp.replace(HERE / "results.csv")
    print(f"\nwrote {HERE / 'results.csv'}")


if __name__ == "__main__":
    sys.exit(main())
