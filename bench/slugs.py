"""``make bench`` (``SLUGS=/path/to/slugs``): the random set against slugs, whole processes, same run.

The random set: ``COUNT`` grids of 16x16 to 48x48 with 10% random obstacles
(fixed seeds), each with its own options drawn from every objective, capture
rule, stay and defender moves (a game-guided defender up to 32x32: its slugs
spec lists the security table, N^2 pairs), start cells at random.

For each instance, in turn and each in its own process:

- ours: ``reachavoid synth SPEC --quiet --json --no-figures --out DIR``;
- slugs: ``reachavoid export SPEC --format slugs`` writes the structured spec
  (not timed: a slugs user writes that file), then slugs' own compiler
  (``tools/StructuredSlugsParser/compiler.py``, beside the binary or at
  ``$SLUGS_COMPILER``) and slugs itself run, and the two are timed together.
  ``--order interleaved`` (default) declares the compiled bits of ``a`` and ``d``
  interleaved, most significant first (reachavoid.grid.solve.exchange.slugs); ``file``
  keeps the compiler's order.

Prints one row per instance: both wall and CPU times, the ratio slugs / ours
(above 1: we are ahead), and whether the verdicts agree; then the instances we
lose, and the median ratio. Without slugs it says that slugs was not measured.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PY = sys.executable
COUNT = 40
SIZES = (16, 24, 32, 40, 48)
GAME_MAX = 32


def _name(i: int, j: int, n: int) -> str:
    return f"P{i}_{j}"


@dataclass(frozen=True)
class RandomInstance:
    """One grid of the random set, drawn from its index."""

    index: int

    def options(self) -> dict:
        rng = random.Random(19_000 + self.index)
        n = SIZES[self.index % len(SIZES)]
        moves = "game" if n <= GAME_MAX and rng.random() < 0.4 else "free"
        stay = rng.random() < 0.7
        return dict(n=n, objective=("reach-avoid", "paper", "capture")[(self.index // len(SIZES)) % 3],
                    capture=rng.choice(("same-cell", "swap")), stay=stay, defender_moves=moves,
                    seed=rng.randrange(10**6))

    @property
    def name(self) -> str:
        o = self.options()
        return (f"r{self.index:02d}_{o['n']}_{o['objective']}_{o['defender_moves']}_{o['capture']}"
                f"_{'stay' if o['stay'] else 'nostay'}")

    def write(self, folder: Path) -> Path:
        o = self.options()
        n, rng = o["n"], random.Random(o["seed"])
        cells = [_name(i, j, n) for i in range(1, n + 1) for j in range(1, n + 1)]
        target, attacker, defender = rng.sample(cells, 3)
        obstacles = tuple(c for c in rng.sample(cells, n * n // 10) if c not in (target, attacker, defender))
        path = folder / f"{self.name}.py"
        path.write_text(
            "from reachavoid import GridArena, Scenario\n\n"
            f"scenario = Scenario(\n    arena=GridArena({n}, {n}, obstacles={obstacles!r}),\n"
            f"    target={target!r}, attacker={attacker!r}, defender={defender!r},\n"
            f"    objective={o['objective']!r}, defender_moves={o['defender_moves']!r}, stay={o['stay']},\n"
            f"    capture={o['capture']!r}, neighbours=4, name={self.name!r},\n)\n"
        )
        return path


def timed(cmd: list[str], timeout: float, stdout=subprocess.PIPE) -> dict:
    """Wall and CPU seconds (the child's rusage) of one process, with its output."""
    t = time.perf_counter()
    before = os.times()
    try:
        proc = subprocess.run(cmd, stdout=stdout, stderr=subprocess.PIPE, text=True, timeout=timeout,
                              cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    except subprocess.TimeoutExpired:
        return {"error": f"> {timeout:.0f} s"}
    after = os.times()
    out = {"wall": time.perf_counter() - t,
           "cpu": after.children_user - before.children_user + after.children_system - before.children_system}
    if proc.returncode != 0:
        return {**out, "error": f"exit {proc.returncode}: {(proc.stderr.strip().splitlines() or ['?'])[-1][:100]}"}
    return {**out, "stdout": proc.stdout or "", "stderr": proc.stderr}


def find_slugs() -> tuple[str, Path] | None:
    """slugs (``$SLUGS`` or on PATH) and its structured compiler, or None."""
    slugs = os.environ.get("SLUGS") or shutil.which("slugs")
    if not slugs:
        return None
    compiler = os.environ.get("SLUGS_COMPILER")
    path = Path(compiler) if compiler else (
        Path(slugs).resolve().parent.parent / "tools" / "StructuredSlugsParser" / "compiler.py")
    if not path.is_file():
        raise SystemExit(f"slugs found at {slugs}, but not its compiler at {path}: set SLUGS_COMPILER")
    return slugs, path


def run_ours(spec: Path, work: Path, timeout: float) -> dict:
    r = timed([PY, "-m", "reachavoid.cli", "synth", str(spec), "--quiet", "--json", "--no-figures",
               "--out", str(work / spec.stem)], timeout)
    if "error" not in r:
        data = json.loads(r.pop("stdout"))
        r.update(realizable=data["realizable"], engine=data["engine"],
                 time_line=" ".join(f"{k} {v:.2f}" for k, v in data["timings"].items()))
    return r


def run_slugs(spec: Path, work: Path, tools: tuple[str, Path], order: str, timeout: float) -> dict:
    """Export (untimed), then slugs' compiler and slugs, timed together."""
    structured = work / f"{spec.stem}.structuredslugs"
    r = timed([PY, "-m", "reachavoid.cli", "export", str(spec), "--format", "slugs", "--out", str(structured)],
              timeout)
    if "error" in r:
        return {"error": f"export: {r['error']}"}
    plain = work / f"{spec.stem}.slugsin"
    with plain.open("w") as fh:
        c = timed([PY, str(tools[1]), str(structured)], timeout, stdout=fh)
    if "error" in c:
        return {"error": f"compiler: {c['error']}"}
    if order == "interleaved":
        sys.path.insert(0, str(ROOT))
        from reachavoid.grid.solve.exchange.slugs import interleave_compiled

        plain.write_text(interleave_compiled(plain.read_text()))
    s = timed([tools[0], str(plain)], max(1.0, timeout - c["wall"]))
    if s.get("error", "").startswith(">"):  # the timeout: a lower bound on slugs' time
        return {"timeout": max(timeout, c["wall"] + 1.0), "compile": c["wall"]}
    if "error" in s:
        return {"error": f"slugs: {s['error']}", "compile": c["wall"]}
    text = s["stderr"] + s["stdout"]
    if "RESULT: Specification is" not in text:
        return {"error": "slugs printed no RESULT line"}
    return {"wall": c["wall"] + s["wall"], "cpu": c["cpu"] + s["cpu"], "compile": c["wall"],
            "realizable": "RESULT: Specification is realizable" in text}


def _row(inst: RandomInstance, ours: dict, theirs: dict) -> tuple[str, float | None]:
    head = f"{inst.name:<44}"
    if "error" in ours:
        return f"{head} reachavoid failed: {ours['error']}", None
    mine = f"ours {ours['wall']:6.2f} s (CPU {ours['cpu']:6.2f}) {ours['engine'][:3]} {'W' if ours['realizable'] else 'L'}"
    if "error" in theirs:
        return f"{head} {mine} | slugs {theirs['error']}", None
    if "timeout" in theirs:
        return (f"{head} {mine} | slugs > {theirs['timeout']:.0f} s (stopped; compiler {theirs['compile']:.2f}) "
                f"| wall > {theirs['timeout'] / ours['wall']:.2f}x"), theirs["timeout"] / ours["wall"]
    ratio = theirs["wall"] / ours["wall"]
    agree = "agrees" if theirs["realizable"] == ours["realizable"] else "DISAGREES"
    return (f"{head} {mine} | slugs {theirs['wall']:7.2f} s (CPU {theirs['cpu']:7.2f}, compiler "
            f"{theirs['compile']:.2f}) | wall {ratio:6.2f}x CPU {theirs['cpu'] / ours['cpu']:6.2f}x {agree}"), ratio


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=COUNT, help="instances of the random set (default %(default)s)")
    ap.add_argument("--only", default="", help="only instances whose name contains this")
    ap.add_argument("--order", choices=("interleaved", "file"), default="interleaved")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per slugs run (default %(default)s)")
    args = ap.parse_args()
    tools = find_slugs()
    if tools is None:
        print("slugs was not measured: slugs not found (make bench SLUGS=/path/to/slugs; slugs' source tree "
              "must hold tools/StructuredSlugsParser/compiler.py beside the binary's folder, or set SLUGS_COMPILER)")
        return 0
    print(f"random set against slugs ({tools[0]}, {args.order} variable order), whole processes, "
          f"load {os.getloadavg()[0]:.1f}; ratio = slugs / ours (> 1: reachavoid ahead)")
    ratios, losses, bad = [], [], 0
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for inst in (RandomInstance(i) for i in range(args.count)):
            if args.only not in inst.name:
                continue
            spec = inst.write(work)
            ours = run_ours(spec, work, args.timeout)
            theirs = run_slugs(spec, work, tools, args.order, args.timeout)
            line, ratio = _row(inst, ours, theirs)
            print(line + (f"\n    time: {ours['time_line']}" if ratio is not None and ratio < 1 else ""), flush=True)
            bad += "DISAGREES" in line
            if ratio is not None:
                ratios.append(ratio)
                if ratio < 1:
                    losses.append(inst.name)
    _summary(ratios, losses, bad)
    return 1 if bad else 0


def _summary(ratios: list[float], losses: list[str], bad: int) -> None:
    if not ratios:
        print("no instance measured against slugs")
        return
    print(f"\nslugs / reachavoid, wall: median {statistics.median(ratios):.2f}x, best {max(ratios):.2f}x, "
          f"worst {min(ratios):.2f}x over {len(ratios)} instances (a stopped slugs run counts at its "
          f"lower bound; load {os.getloadavg()[0]:.1f} at the end)")
    print(f"behind slugs on {len(losses)} of {len(ratios)}" + (": " + ", ".join(losses) if losses else ""))
    if bad:
        print(f"VERDICTS DISAGREE on {bad} instances: this is a bug")


if __name__ == "__main__":
    sys.exit(main())
