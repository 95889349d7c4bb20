"""The unknown share around obstacles, and how much of it an independent search shows to be attacker wins.

Random scenarios: a 10 x 10 square with 0, 1 or 3 random convex-polygon obstacles
(4 to 7 vertices on an ellipse at sorted random angles, disjoint, missing the target),
a disk target (radius 0.3) or a random triangle target, r = 0.6, v_a = 1, v_d/v_a in
{0.8, 1, 1.25}, resolution 48 and the default period. For each kind, SCENARIOS random
scenarios of PAIRS random free start pairs each; ``ContinuousResult.winner`` puts each
pair in one of the three classes.

The independent search (written here, sharing nothing with ``escape.py``): straight runs
from x_a to END points of T (a disk's rim at 64 angles and its centre, a polygon's
vertices, edge points and centroid, each pulled 1e-3 into T) and two-leg runs through a
VIA point (each obstacle vertex pushed 1e-3 outward from the obstacle's centroid, and
random free points); a leg is free when it misses every obstacle grown by 1e-9 (clipping
against the half-planes, not shapely). A run is an attacker win when the sampled minimum
of f(s) = |P(s) - x_d| - r - (v_d / v_a) s, less the Lipschitz bound (1 + v_d / v_a) ds / 2
between samples, is > 0 (Theorem E: the defender's reach is the disk of radius v_d t, with
or without obstacles). Coarse samples (48 a leg) rank the runs; the best 4 of each pair
are checked with 4,000 samples a leg. Also counted: tool defender claims (up to 300 a
scenario) that the search shows to be attacker wins (a soundness failure; must be 0), and the share of the tool's
attacker claims (up to 200 a scenario) that the search confirms, and how many of
the others are not confirmed either when the tool's own run (``escape.best_team_escape``, bent runs included) is
re-checked here (free legs by the clipping test against the obstacles shrunk by 1e-9,
since visibility-graph runs touch obstacle vertices; margin by 20,000 samples a leg).

Usage: ``python bench/continuous_unknown.py [--scenarios N] [--pairs N] [--seed S]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.result import solve_continuous

PULL, GROW = 1e-3, 1e-9


def random_polygon(rng: np.random.Generator, centre: np.ndarray) -> np.ndarray:
    """A convex polygon: 4 to 7 points on an ellipse at sorted random angles (counter-clockwise)."""
    n = int(rng.integers(4, 8))
    ang = np.sort(rng.uniform(0.0, 2 * np.pi, n))
    a, b, rot = rng.uniform(0.6, 1.6), rng.uniform(0.4, 1.2), rng.uniform(0.0, np.pi)
    p = np.column_stack([a * np.cos(ang), b * np.sin(ang)])
    c, s = np.cos(rot), np.sin(rot)
    return centre + p @ np.array([[c, s], [-s, c]])


def random_scenario(rng: np.random.Generator, n_obs: int, polygon_target: bool, vd: float) -> ContinuousScenario:
    """One random scenario of the kind (rejection sampling until the parts are apart)."""
    while True:
        tc = rng.uniform(2.0, 8.0, 2)
        ang = np.sort(rng.uniform(0, 2 * np.pi, 3))
        target = tc + 0.45 * np.column_stack([np.cos(ang), np.sin(ang)]) if polygon_target else tc
        obs: list[np.ndarray] = []
        for _ in range(200):
            if len(obs) == n_obs:
                break
            o = random_polygon(rng, rng.uniform(1.5, 8.5, 2))
            if o.min() < 0.1 or o.max() > 9.9 or np.hypot(*(o.mean(0) - tc)) < 2.2:
                continue
            if all(np.hypot(*(o.mean(0) - q.mean(0))) > 3.4 for q in obs):
                obs.append(o)
        if len(obs) < n_obs:
            continue
        tgt = [tuple(map(float, v)) for v in target] if polygon_target else tuple(map(float, target))
        try:
            return ContinuousScenario(domain=(0.0, 0.0, 10.0, 10.0), obstacles=[o.tolist() for o in obs],
                                      target=tgt, target_radius=0.0 if polygon_target else 0.3,
                                      attacker=(0.3, 0.3), defender=(9.7, 0.3), capture_radius=0.6,
                                      defender_speed=vd, resolution=48)
        except Exception:  # a start inside an obstacle or a touching target: draw again
            continue


# -- the independent search ---------------------------------------------------------------
def _halfplanes(poly: np.ndarray, grow: float = GROW) -> tuple[np.ndarray, np.ndarray]:
    """Outward normals n and offsets c of a convex polygon: inside is n.x <= c (grown by ``grow``)."""
    poly = poly if _area(poly) > 0 else poly[::-1]
    e = np.roll(poly, -1, 0) - poly
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]
    return n, np.sum(n * poly, 1) + grow


def _area(p: np.ndarray) -> float:
    return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


def legs_free(a: np.ndarray, b: np.ndarray, planes: list) -> np.ndarray:
    """Segments a -> b (..., 2) that miss every grown obstacle: the clipped parameter interval is empty."""
    free = np.ones(np.broadcast_shapes(a.shape, b.shape)[:-1], bool)
    d = b - a
    for n, c in planes:
        lo = np.zeros(free.shape)
        hi = np.ones(free.shape)
        for k in range(len(c)):
            num = c[k] - (a @ n[k])
            den = d @ n[k]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = num / den
            lo = np.where(den < 0, np.maximum(lo, t), lo)
            hi = np.where(den > 0, np.minimum(hi, t), hi)
            outside = (den == 0) & (num < 0)
            lo = np.where(outside, 2.0, lo)
        free &= lo >= hi
    return free


def end_points(sc: ContinuousScenario) -> np.ndarray:
    if sc.target_is_polygon:
        V = np.asarray(sc.target, float)
        c = V.mean(0)
        edge = np.concatenate([V + f * (np.roll(V, -1, 0) - V) for f in np.linspace(0, 1, 8, endpoint=False)])
        pts = np.vstack([edge, c])
    else:
        c = np.asarray(sc.target, float)
        a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        pts = np.vstack([c + sc.target_radius * np.column_stack([np.cos(a), np.sin(a)]), c])
    d = c - pts
    n = np.hypot(*d.T)
    return pts + d * np.minimum(1.0, PULL / np.where(n > 0, n, 1))[:, None]


def via_points(sc: ContinuousScenario, rng: np.random.Generator, n_random: int = 40) -> np.ndarray:
    pts = []
    for o in sc.obstacles:
        o = np.asarray(o, float)
        d = o - o.mean(0)
        pts.append(o + PULL * d / np.hypot(*d.T)[:, None])
    R = rng.uniform(0.0, 10.0, (4 * n_random, 2))
    R = R[geo.in_free_space(sc, R[:, 0], R[:, 1])][:n_random]
    V = np.vstack(pts + [R]) if pts else R
    return V[(V.min(1) >= 0) & (V.max(1) <= 10)]


def run_margin(paths: np.ndarray, xd: np.ndarray, k: float, r: float, samples: int) -> np.ndarray:
    """Sampled min of |P(s) - x_d| - r - k s less the Lipschitz bound, for polylines (..., L, 2)."""
    u = np.linspace(0.0, 1.0, samples)
    best = np.full(paths.shape[:-2], np.inf)
    s0 = np.zeros(paths.shape[:-2])
    for j in range(paths.shape[-2] - 1):
        a, b = paths[..., j, :], paths[..., j + 1, :]
        L = np.hypot(*np.moveaxis(b - a, -1, 0))
        Q = a[..., None, :] + u[:, None] * (b - a)[..., None, :]
        f = np.hypot(*np.moveaxis(Q - xd[..., None, :], -1, 0)) - r - k * (s0[..., None] + u * L[..., None])
        best = np.minimum(best, f.min(-1) - (1 + k) * L / (samples - 1) / 2)
        s0 = s0 + L
    return best


def independent_wins(sc: ContinuousScenario, P: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Pairs (n, 4) the search shows to be attacker wins (module docstring)."""
    planes = [_halfplanes(np.asarray(o, float)) for o in sc.obstacles]
    E, V = end_points(sc), via_points(sc, rng)
    k, r = sc.defender_speed / sc.attacker_speed, sc.capture_radius
    leg2 = legs_free(V[:, None], E[None], planes)  # (v, e)
    out = np.zeros(len(P), bool)
    for i, (xa, ya, xd, yd) in enumerate(P):
        s, d = np.array([xa, ya]), np.array([xd, yd])
        one = np.stack([np.broadcast_to(s, E.shape), E], 1)
        two = np.stack([np.broadcast_to(s, (len(V), len(E), 2)), np.broadcast_to(V[:, None], (len(V), len(E), 2)),
                        np.broadcast_to(E[None], (len(V), len(E), 2))], 2).reshape(-1, 3, 2)
        ok1 = legs_free(one[:, 0], one[:, 1], planes)
        ok2 = (legs_free(np.broadcast_to(s, V.shape), V, planes)[:, None] & leg2).ravel()
        allp = np.concatenate([np.concatenate([one, one[:, -1:]], 1)[ok1], two[ok2]])  # (runs, 3, 2)
        if len(allp) == 0:
            continue
        coarse = run_margin(allp, d, k, r, 48)
        top = allp[np.argsort(-coarse)[:4]]
        out[i] = bool((run_margin(top, d, k, r, 4000) > 0).any())
    return out


def rechecked(sc: ContinuousScenario, P: np.ndarray) -> np.ndarray:
    """The tool's own escape runs for pairs (n, 4), re-checked here: free legs and a sampled margin > 0."""
    from reachavoid.continuous.solve.escape import best_team_escape

    if len(P) == 0:
        return np.zeros(0, bool)
    planes = [_halfplanes(np.asarray(o, float), -GROW) for o in sc.obstacles]  # runs touch vertices
    xa, ya, xd, yd = P.T  # the claimed pairs are unclaimed by the defender: bent runs too, as in winner
    paths, _ = best_team_escape(sc, xa, ya, [(xd, yd, sc.defender_speed)], np.ones(len(P), bool))
    free = np.all(legs_free(paths[:, :-1], paths[:, 1:], planes), axis=1)
    k = sc.defender_speed / sc.attacker_speed
    return free & (run_margin(paths, P[:, 2:], k, sc.capture_radius, 20000) > 0)


def free_pairs(sc: ContinuousScenario, n: int, rng: np.random.Generator) -> np.ndarray:
    P = rng.uniform(0.0, 10.0, (3 * n, 4))
    ok = geo.in_free_space(sc, P[:, 0], P[:, 1]) & geo.in_free_space(sc, P[:, 2], P[:, 3])
    return P[ok][:n]


def measure(n_obs: int, polygon_target: bool, vd: float, args: argparse.Namespace) -> str:
    rng = np.random.default_rng([args.seed, n_obs, int(polygon_target), int(100 * vd)])
    tot = np.zeros(3, int)
    found_unknown = found_defender = confirmed = rerun = checked = 0
    t0 = time.perf_counter()
    for _ in range(args.scenarios):
        sc = random_scenario(rng, n_obs, polygon_target, vd)
        res = solve_continuous(sc)
        P = free_pairs(sc, args.pairs, rng)
        v = res.winner(*P.T)
        tot += np.bincount(v.code, minlength=3)
        look = np.concatenate([np.nonzero(v.code == 0)[0], np.nonzero(v.code == 1)[0][:300]])
        wins = independent_wins(sc, P[look], rng)
        found_unknown += int(np.sum(wins & (v.code[look] == 0)))
        found_defender += int(np.sum(wins & (v.code[look] == 1)))
        att = np.nonzero(v.code == 2)[0][:200]
        own = independent_wins(sc, P[att], rng)
        confirmed += int(own.sum())
        rerun += int(rechecked(sc, P[att[~own]]).sum())
        checked += len(att)
    n = tot.sum()
    kind = f"{n_obs} obstacle{'s' if n_obs != 1 else ''}, {'triangle' if polygon_target else 'disk'}"
    return (f"| {kind} | {vd:g} | {100 * tot[1] / n:.1f}% | {100 * tot[2] / n:.1f}% | {100 * tot[0] / n:.1f}% | "
            f"{100 * found_unknown / max(tot[0], 1):.1f}% | {found_defender} | "
            f"{100 * confirmed / max(checked, 1):.1f}% / {checked - confirmed - rerun} | {time.perf_counter() - t0:.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=3, help="random scenarios per kind")
    ap.add_argument("--pairs", type=int, default=1000, help="random start pairs per scenario")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--ratios", type=float, nargs="+", default=[0.8, 1.0, 1.25])
    args = ap.parse_args()
    print(f"{args.scenarios} scenarios x {args.pairs} pairs per row, resolution 48, default period")
    print("| kind | v_d/v_a | defender | attacker | unknown | unknown shown attacker wins | "
          "defender claims refuted | attacker claims confirmed / not confirmed by either check | s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n_obs in (0, 1, 3):
        for poly in (False, True):
            for vd in args.ratios:
                print(measure(n_obs, poly, vd, args), flush=True)


if __name__ == "__main__":
    main()
