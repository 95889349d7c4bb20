"""The field's numerical baseline: a 4D Hamilton-Jacobi reach-avoid game with hj_reachability (jax).

The game (the same as reachavoid's continuous game in an open square): both
robots single integrators in the square ``[0, L]^2``, ``x_a' = u``, ``|u|_2 <= v_a``
(the attacker, the control, minimising) and ``x_d' = d``, ``|d|_2 <= v_d`` (the
defender, the disturbance, maximising); the attacker wins if it reaches the
disk ``|x_a - c| <= rho`` before ``|x_a - x_d| <= r``. The grid covers
``[0, L]^4`` with hj_reachability's default boundary condition (values
extrapolated outward), so the square is a window on the open plane rather than
a wall; both analytic criteria below hold in the plane and in the square alike
(the straight runs they use stay in the convex square).

Reach-avoid value (Fisac et al., "Reach-avoid problems with time-varying
dynamics, targets and constraints", HSCC 2015): with ``l(x) = |x_a - c| - rho``
(negative in the target) and ``h(x) = r - |x_a - x_d|`` (non-negative when
captured), the value on the 4D grid is propagated backward with the
Hamiltonian ``H = min_u max_d grad V . (u, d)`` and, after every step, the
post-processor ``V <- max(min(V, l), h)``. The attacker wins within the horizon
``T`` iff ``V(x, -T) < 0``.

Agreement is measured on random start pairs against the two analytic criteria
(an independent oracle, no code of reachavoid involved):

* attacker surely wins if the straight run to the disk stays out of every
  defender reach: ``|p(t) - x_d| > v_d t + r`` up to arrival;
* defender surely wins if ``(|c - x_d| - (r - rho))^+ / v_d <= (|c - x_a| - rho) / v_a``;

pairs in neither (the thin interception band) are left out. A *false defender
win* is HJ saying "defender" (``V >= 0``) where the attacker surely wins; a
*false attacker win* the converse.

Usage: ``python bench/hj_baseline.py [--grid 21 31] [--format json|csv] ...``.
Each grid size runs in a fresh process (so the peak memory is its own) and
prints one row: grid, seconds (solve, compile included), peak RSS in MB, the
counts and shares.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np

FIELDS = (
    "engine", "grid", "L", "va", "vd", "r", "rho", "horizon", "seconds", "peak_mb", "pairs",
    "attacker_sure", "defender_sure", "band", "false_defender_wins", "false_attacker_wins",
    "agreement", "defender_share",
)


def analytic(xa: np.ndarray, xd: np.ndarray, c: np.ndarray, va: float, vd: float, r: float,
             rho: float) -> tuple[np.ndarray, np.ndarray]:
    """``(attacker_sure, defender_sure)`` boolean arrays for pairs ``xa, xd`` of shape ``(n, 2)``."""
    da = np.linalg.norm(c - xa, axis=1)
    dd = np.linalg.norm(c - xd, axis=1)
    defender = np.maximum(dd - (r - rho), 0.0) / vd <= np.maximum(da - rho, 0.0) / va
    T = np.maximum(da - rho, 0.0) / va
    u = (c - xa) / np.maximum(da, 1e-300)[:, None]

    def f(t: np.ndarray) -> np.ndarray:  # convex in t
        p = xa + (va * t)[:, None] * u
        return np.linalg.norm(p - xd, axis=1) - vd * t - r

    lo, hi = np.zeros_like(T), T.copy()
    g = (np.sqrt(5) - 1) / 2
    for _ in range(80):  # golden section on the convex f over [0, T]
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        left = f(m1) < f(m2)
        hi = np.where(left, m2, hi)
        lo = np.where(left, lo, m1)
    fmin = np.minimum.reduce([f(lo), f(hi), f(np.zeros_like(T)), f(T)])
    attacker = (fmin > 0) & (da > rho)
    return attacker, defender & ~attacker


def solve_hj(n: int, L: float, c: tuple[float, float], va: float, vd: float, r: float,
             rho: float, horizon: float, accuracy: str):
    """The value at ``-horizon`` and the grid (see the module docstring)."""
    import hj_reachability as hj
    import jax.numpy as jnp

    class Pursuit(hj.ControlAndDisturbanceAffineDynamics):
        def __init__(self) -> None:
            super().__init__(
                "min", "max",
                hj.sets.Ball(jnp.zeros(2), va),
                hj.sets.Ball(jnp.zeros(2), vd),
            )

        def open_loop_dynamics(self, state, time):
            return jnp.zeros(4)

        def control_jacobian(self, state, time):
            return jnp.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]])

        def disturbance_jacobian(self, state, time):
            return jnp.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])

    grid = hj.Grid.from_lattice_parameters_and_boundary_conditions(
        hj.sets.Box(jnp.zeros(4), jnp.full(4, L)), (n, n, n, n))
    X = grid.states
    cc = jnp.array(c)
    target = jnp.linalg.norm(X[..., :2] - cc, axis=-1) - rho
    avoid = r - jnp.linalg.norm(X[..., :2] - X[..., 2:], axis=-1)
    v0 = jnp.maximum(target, avoid)
    settings = hj.SolverSettings.with_accuracy(
        accuracy, value_postprocessor=lambda t, v: jnp.maximum(jnp.minimum(v, target), avoid))
    values = hj.solve(settings, Pursuit(), grid, jnp.array([0.0, -horizon]), v0,
                      progress_bar=False)
    return np.asarray(values[-1]), grid


def run(args: argparse.Namespace) -> dict:
    """One grid size: solve, then compare with the analytic criteria on random pairs."""
    c = np.array(args.target, float)
    start = time.perf_counter()
    V, grid = solve_hj(args.grid[0], args.L, tuple(c), args.va, args.vd, args.r, args.rho,
                       args.horizon, args.accuracy)
    seconds = time.perf_counter() - start
    import jax
    import jax.numpy as jnp

    rng = np.random.default_rng(args.seed)
    P = rng.uniform(0.0, args.L, size=(args.pairs, 4))
    xa, xd = P[:, :2], P[:, 2:]
    keep = (np.linalg.norm(xa - xd, axis=1) > args.r) & (np.linalg.norm(xa - c, axis=1) > args.rho)
    xa, xd, P = xa[keep], xd[keep], P[keep]
    interp = np.asarray(jax.vmap(grid.interpolate, in_axes=(None, 0))(jnp.asarray(V), jnp.asarray(P)))
    hj_attacker = interp < 0
    att, dfd = analytic(xa, xd, c, args.va, args.vd, args.r, args.rho)
    decided = att | dfd
    false_def = int(np.sum(att & ~hj_attacker))
    false_att = int(np.sum(dfd & hj_attacker))
    n_dec = int(decided.sum())
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return {
        "engine": f"hj_reachability ({args.accuracy})", "grid": args.grid[0], "L": args.L,
        "va": args.va, "vd": args.vd, "r": args.r, "rho": args.rho, "horizon": args.horizon,
        "seconds": round(seconds, 3), "peak_mb": round(peak, 1), "pairs": int(len(P)),
        "attacker_sure": int(att.sum()), "defender_sure": int(dfd.sum()),
        "band": int(len(P) - n_dec), "false_defender_wins": false_def,
        "false_attacker_wins": false_att,
        "agreement": round(1 - (false_def + false_att) / max(n_dec, 1), 5),
        "defender_share": round(float(np.sum(dfd & ~hj_attacker)) / max(int(dfd.sum()), 1), 5),
    }


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, nargs="+", default=[21],
                    help="grid points per dimension (default 21; 51 takes ~10 min, 1.8 GB)")
    ap.add_argument("--L", type=float, default=10.0, help="side of the square")
    ap.add_argument("--target", type=float, nargs=2, default=(7.0, 6.0))
    ap.add_argument("--rho", type=float, default=0.3, help="target radius")
    ap.add_argument("--r", type=float, default=0.6, help="capture radius")
    ap.add_argument("--va", type=float, default=1.0)
    ap.add_argument("--vd", type=float, default=1.0)
    ap.add_argument("--horizon", type=float, default=None,
                    help="backward horizon (default: the square's diagonal over v_a, plus 1)")
    ap.add_argument("--accuracy", default="medium", choices=("low", "medium", "high", "very_high"))
    ap.add_argument("--pairs", type=int, default=4000, help="random start pairs compared")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--format", default="json", choices=("json", "csv"))
    ap.add_argument("--header", action="store_true", help="print the CSV header first")
    ap.add_argument("--single", action="store_true", help=argparse.SUPPRESS)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.horizon is None:
        args.horizon = args.L * 2 ** 0.5 / args.va + 1.0
    if args.format == "csv" and args.header:
        print(",".join(FIELDS), flush=True)
    if args.single:
        row = run(args)
        print(json.dumps(row) if args.format == "json" else ",".join(str(row[k]) for k in FIELDS))
        return 0
    base = [a for a in (argv if argv is not None else sys.argv[1:]) if a != "--header"]
    for n in args.grid:  # a fresh process per grid size: its own time and peak memory
        cmd = [sys.executable, __file__, *_without_grid(base), "--grid", str(n), "--single"]
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            sys.stderr.write(out.stderr)
            return out.returncode
        sys.stdout.write(out.stdout)
        sys.stdout.flush()
    return 0


def _without_grid(argv: list[str]) -> list[str]:
    out, skip = [], False
    for a in argv:
        if a == "--grid":
            skip = True
            continue
        if skip and not a.startswith("--"):
            continue
        skip = False
        out.append(a)
    return out


if __name__ == "__main__":
    sys.exit(main())
