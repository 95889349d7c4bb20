"""The general GR(1) engines, chosen: BDD fixpoints (:mod:`reachavoid.grid.solve.gr1`), the explicit
twin (:mod:`reachavoid.grid.solve.explicit.gr1`) or omega's generic solver.
"""

from __future__ import annotations

import time

from reachavoid.grid.solve.gr1 import GR1Result, GR1Strategy, Progress, fixpoint, initial_verdict
from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["solve_gr1"]


def solve_gr1(spec: GR1Spec, engine: str = "fixpoint", progress: Progress | None = None,
              memory_limit: int | None = None) -> GR1Result:
    """Solve a spec with the general engine: ``fixpoint`` (BDDs), ``explicit``, ``omega`` or ``auto``."""
    choice = None
    if engine == "auto":
        from reachavoid.grid.solve.explicit.gr1 import choose_gr1

        choice = choose_gr1(spec, memory_limit)
        engine = choice.engine
    t0 = time.perf_counter()
    if engine == "explicit":
        from reachavoid.grid.solve.explicit.gr1 import solve_explicit_gr1

        win, strategy, iters = solve_explicit_gr1(spec, progress, memory_limit)
    elif engine == "omega":
        from omega.games import gr1 as omega_gr1

        z, yij, _ = omega_gr1.solve_streett_game(spec.aut)
        win, strategy, iters = z & spec.typed, None, sum(len(y) for y in yij)
    elif engine == "fixpoint":
        it = fixpoint(spec, progress=progress)
        win, iters = it.z, it.iterations
        strategy = GR1Strategy(spec, spec.sys_trans & spec.prime(spec.safe), it)
    else:
        raise ValueError(f"unknown engine {engine!r}; valid: auto, fixpoint, explicit, omega")
    t1 = time.perf_counter()
    starts, witness = initial_verdict(spec, win)
    return GR1Result(spec, engine, all(v >= 0 for v in witness.values()), win, strategy, witness, starts,
                     iters, {"solve": t1 - t0, "initial": time.perf_counter() - t1}, choice)
