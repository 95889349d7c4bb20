"""Whole-process start-up of ``reachavoid view`` on every shipped spec, against the libraries' imports.

For each spec: a fresh ``python -m reachavoid.cli view SPEC --no-browser`` process,
timed from its start to (1) the printed URL (the socket is listening), (2) the
page's first answer (HTTP 200 with the token) and (3) ``/api/status`` saying
``ready`` (the scenario solved in the background). The baselines, measured in the
same run as whole processes: the interpreter alone, its import of starlette and
uvicorn (this viewer's libraries) and of Bokeh's server (the alternative; Panel
adds its own imports on top of Bokeh's). Ratios are against Bokeh's import.

    python bench/view_startup.py [--repeat N] [SPEC ...]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINES = {"python": "pass", "starlette+uvicorn": "import starlette.applications, uvicorn",
             "bokeh server": "import bokeh.server.server, bokeh.plotting, bokeh.models"}


def _process(code: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    return time.perf_counter() - t0


def _get(url: str) -> dict | None:
    try:
        with urllib.request.urlopen(url, timeout=30) as r:
            body = r.read()
            return json.loads(body) if "json" in r.headers.get("content-type", "") else {}
    except OSError:
        return None


def _view(spec: str) -> tuple[float, float, float]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "reachavoid.cli", "view", spec, "--no-browser"], cwd=ROOT,
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        url = p.stdout.readline().split(": ", 1)[1].strip()  # type: ignore[union-attr]
        t_url = time.perf_counter() - t0
        _get(url)
        t_page = time.perf_counter() - t0
        base, token = url.split("/?token=")
        while (_get(f"{base}/api/status?token={token}") or {}).get("status") == "solving":
            time.sleep(0.02)
        return t_url, t_page, time.perf_counter() - t0
    finally:
        p.send_signal(signal.SIGINT)
        p.wait(30)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("specs", nargs="*", help="spec files (default: every specs/*.py)")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    specs = args.specs or sorted(str(p.relative_to(ROOT)) for p in (ROOT / "specs").glob("*.py"))
    base = {k: statistics.median(_process(c) for _ in range(args.repeat)) for k, c in BASELINES.items()}
    bokeh = base["bokeh server"]
    print(f"load average {os.getloadavg()[0]:.2f}; medians of {args.repeat} runs, whole processes")
    for k, v in base.items():
        print(f"  baseline {k:<20} {v:6.2f} s  ({v / bokeh:.2f} x bokeh's import)")
    print(f"  {'spec':<28} {'URL':>7} {'page':>7} {'solved':>7}  page / bokeh's import")
    for spec in specs:
        runs = [_view(spec) for _ in range(args.repeat)]
        url, page, solved = (statistics.median(r[i] for r in runs) for i in range(3))
        print(f"  {Path(spec).stem:<28} {url:6.2f}s {page:6.2f}s {solved:6.2f}s  {page / bokeh:.2f}")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
