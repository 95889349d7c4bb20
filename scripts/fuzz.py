"""``make fuzz``: every property test with fresh random draws, for a given time.

The test-suite draws from fixed seeds (tests/conftest.py, profile ``ci``); this runs
the property tests (those hypothesis marks) again and again under the ``fuzz``
profile, each round with a new ``--hypothesis-seed``, until the time is up. Each
failing example is saved in tests/fuzz_regressions.json, which
tests/test_fuzz_regressions.py replays in ``make test`` from then on.

    python scripts/fuzz.py --minutes 30
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SAVED = ROOT / "tests" / "fuzz_regressions.json"
FAILED = re.compile(r"^FAILED (\S+?)::(\w+)", re.M)
EXAMPLE = re.compile(r"(?:Falsifying example|Failing test case): (\w+)\((.*?)\n(?:E)?\s*\)\s*$",
                     re.S | re.M)
PASSING = re.compile(r"(\d+) passing(?: examples?)?,")


def _round(seed: int, workers: int) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "pytest", "-q", "-m", "hypothesis", "-rf", "-p", "no:randomly",
           f"--hypothesis-seed={seed}", "--hypothesis-show-statistics"]
    if workers > 1:
        cmd += ["-n", str(workers)]
    env = {**os.environ, "HYPOTHESIS_PROFILE": "fuzz"}
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)


def _save(output: str) -> list[str]:
    """Each falsifying example of one round, as ``file::test`` -> keyword arguments."""
    where = {name: path for path, name in FAILED.findall(output)}
    saved = json.loads(SAVED.read_text()) if SAVED.exists() else {}
    new = []
    for name, args in EXAMPLE.findall(output):
        key = f"{where.get(name, '?')}::{name}"
        lines = (re.sub(r"^E?\s+", "", line).split("  # ")[0] for line in args.strip().splitlines())
        args = " ".join(line.strip() for line in lines if line.strip()).rstrip(",")
        if args not in saved.setdefault(key, []):
            saved[key].append(args)
            new.append(f"{key}({args})")
    SAVED.write_text(json.dumps(saved, indent=2, sort_keys=True) + "\n")
    return new


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, default=30.0, help="how long to fuzz (default 30)")
    p.add_argument("--workers", type=int, default=2, help="pytest-xdist workers (default 2)")
    args = p.parse_args(argv)
    end = time.monotonic() + 60 * args.minutes
    rounds = examples = 0
    found: list[str] = []
    rng = random.SystemRandom()
    while time.monotonic() < end:
        seed = rng.randrange(2**32)
        run = _round(seed, args.workers)
        rounds += 1
        examples += sum(int(n) for n in PASSING.findall(run.stdout))
        if run.returncode not in (0, 5):
            new = _save(run.stdout)
            found += new or [f"round with seed {seed} failed without a falsifying example"]
            print(f"fuzz: seed {seed} failed: {'; '.join(new) or run.stdout[-2000:]}", flush=True)
        print(f"fuzz: round {rounds}, {examples} passing examples so far, {len(found)} failures",
              flush=True)
    print(f"fuzz: {rounds} rounds, {examples} passing examples, {len(found)} failures"
          + (f"; saved in {SAVED.relative_to(ROOT)}" if found else ""))
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
