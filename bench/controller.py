"""Median cvxpy solve time per controller step (``make bench`` and ``bench-quick`` run it).

For every transition of a shipped spec (stay included), from the source cell's
centre and its corners pulled 2 % inward, with the box and the disk input set:
the first solve of each (source, destination) pair builds and compiles its
program; the following solves reuse it (DPP parameters), which is what a
closed-loop simulation pays per step.
"""

from __future__ import annotations

import statistics
import sys

import numpy as np

from reachavoid.grid.control.controller import ControlSettings, TransitionController
from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.specfile import load_spec


def measure(spec: str, input_set: str) -> tuple[list[float], list[float]]:
    sc = load_spec(spec)
    ab = build_abstraction(sc)
    part = ab.partition
    ctrl = TransitionController(
        {n: part.hrep(k) for k, n in enumerate(part.names)},
        ControlSettings(dt=sc.dt, horizon=sc.horizon, umax=sc.umax, input_set=input_set, margin=sc.margin),
    )
    first, warm = [], []
    for k, src in enumerate(part.names):
        c = part.centres[k]
        starts = [c] + [c + 0.98 * (v - c) for v in part.vertices[k]]
        for dst in {part.names[j] for j in ab.moves[k] if j >= 0} | {src}:
            for i, x0 in enumerate(starts):
                r = ctrl.solve(src, dst, np.asarray(x0))
                (first if i == 0 else warm).append(r.solve_ms)
    return first, warm


def main() -> None:
    specs = sys.argv[1:] or ["specs/example1.py"]
    print(f"{'spec':<32}{'U':<6}{'steps':>7}{'median ms':>11}{'p90 ms':>9}{'first ms':>10}")
    for spec in specs:
        for u in ("box", "disk"):
            first, warm = measure(spec, u)
            p90 = float(np.percentile(warm, 90))
            print(f"{spec:<32}{u:<6}{len(warm):>7}{statistics.median(warm):>11.2f}{p90:>9.2f}"
                  f"{statistics.median(first):>10.2f}")


if __name__ == "__main__":
    main()
