"""The aimed guard (Lemma 3') and bent runs: tests that try to break each claim.

Known answers come from analysis written here, not from the modules under test:

* the lemma's condition recomputed on a boundary 40x denser than the tool's, from the
  aim the tool returns (the Lipschitz bound must make the sampled check safe);
* an independent escape search on every aimed-guard claim: straight runs to 120 target
  points and two-leg runs through a 15 x 15 grid of via points, each run's minimum of
  |P(s) - x_d| - r - (v_d / v_a) s sampled and lowered by the Lipschitz bound between
  samples (so a run it reports is a real escape; it must report none);
* closed loops of the certified defender from starts only the aimed guard certifies,
  and from starts bisected to the border of the certified set, against straight,
  escape-searching (every period), corner-sitting and evasive attackers, with the
  strict capture check (slack kept >= delta / 2);
* bent runs: the closed-form margin against a dense sampling, free legs, entry into T,
  and the attacker's run played against the tool's guard and a chaser.
"""

from __future__ import annotations

import numpy as np
import pytest
from continuous_cases import sampled_margin
from scenarios import some_slow

from reachavoid.continuous.control.closed_loop import arena_from_scenario, simulate_certified
from reachavoid.continuous.control.controller import DefenderController
from reachavoid.continuous.control.policies import (
    AdversarialAttacker,
    ChaserDefender,
    CornerAttacker,
    EvasiveAttacker,
    GuardDefender,
    PathAttacker,
    StraightAttacker,
)
from reachavoid.continuous.control.simulate import SimSettings, simulate
from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve import escape
from reachavoid.continuous.solve.aimguard import aimed_guard
from reachavoid.continuous.solve.certificates import point_guard
from reachavoid.continuous.solve.result import solve_continuous
from reachavoid.continuous.solve.verdict import ATTACKER

BLOCK = [(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]
TRIANGLE = ((6.6, 5.7), (7.4, 5.7), (7.0, 6.3))


def _sc(vd: float, rho: float = 0.3, r: float = 0.6, res: int = 16, **kw) -> ContinuousScenario:
    opts = dict(domain=(0.0, 0.0, 10.0, 10.0), target=(7.0, 6.0), target_radius=rho, attacker=(1.0, 1.0),
                defender=(9.0, 1.0), capture_radius=r, defender_speed=vd, resolution=res)
    opts.update(kw)
    return ContinuousScenario(**opts)


def _pairs(sc, n: int, seed: int) -> np.ndarray:
    P = np.random.default_rng(seed).uniform(0.0, 10.0, (n, 4))
    return P[geo.in_free_space(sc, P[:, 0], P[:, 1]) & geo.in_free_space(sc, P[:, 2], P[:, 3])]


def _boundary(sc, n: int) -> np.ndarray:
    """n points spread over the target's boundary (written here)."""
    if sc.target_is_polygon:
        v = np.asarray(sc.target, float)
        s = np.linspace(0, 1, n // len(v), endpoint=False)[:, None, None]
        return (v + s * (np.roll(v, -1, 0) - v)).reshape(-1, 2)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.asarray(sc.target) + sc.target_radius * np.column_stack([np.cos(t), np.sin(t)])


def _lemma_slack(sc, P: np.ndarray, aim: np.ndarray, n: int = 28800) -> np.ndarray:
    """r - delta - max over dense boundary points x of |x - x_d(t_x)| (the lemma's condition), per pair."""
    X = _boundary(sc, n)
    theta = geo.time_slack(sc)
    out = []
    for p, q in zip(P, aim):
        tx = np.maximum(np.hypot(*(X - p[:2]).T) / sc.attacker_speed - theta, 0.0)
        L = float(np.hypot(*(q - p[2:])))
        u = (q - p[2:]) / L if L > 0 else np.zeros(2)
        pos = p[2:] + np.minimum(sc.defender_speed * tx, L)[:, None] * u
        out.append(sc.capture_radius - geo.slack(sc) - float(np.max(np.hypot(*(X - pos).T))))
    return np.array(out)


def _escape_search(sc, P: np.ndarray) -> np.ndarray:
    """The best escape margin found by straight and two-leg runs (a lower bound of each run's true margin)."""
    k, r = sc.defender_speed / sc.attacker_speed, sc.capture_radius
    c = np.mean(np.asarray(sc.target, float), 0) if sc.target_is_polygon else np.asarray(sc.target, float)
    X = _boundary(sc, 120)
    X = X + 1e-6 * (c - X)  # just inside T
    g = np.linspace(0.2, 9.8, 15)
    vias = np.array([(a, b) for a in g for b in g])
    s = np.linspace(0, 1, 33)
    out = np.full(len(P), -np.inf)
    for i, p in enumerate(P):
        a, d = p[:2], p[2:]
        for starts, lead in ((a[None], np.zeros(1)), (vias, np.hypot(*(vias - a).T))):
            pts = starts[:, None, None] + (X[None, :, None] - starts[:, None, None]) * s[:, None]
            leg = np.hypot(*(X[None] - starts[:, None]).transpose(2, 0, 1))
            f = np.hypot(*(pts - d).transpose(3, 0, 1, 2)) - r - k * (lead[:, None, None] + leg[..., None] * s)
            m = f.min(-1) - (1 + k) * leg / 64  # half the samples' spacing times the Lipschitz bound
            if len(starts) > 1:  # the first leg a -> via
                pv = a + (vias - a)[:, None] * s[:, None]
                f1 = np.hypot(*(pv - d).transpose(2, 0, 1)) - r - k * lead[:, None] * s
                m = np.minimum(m, (f1.min(-1) - (1 + k) * lead / 64)[:, None])
            out[i] = max(out[i], float(m.max()))
    return out


CASES = [dict(vd=0.8), dict(vd=1.0), dict(vd=1.5), dict(vd=0.8, target=TRIANGLE, target_radius=0.0),
         dict(vd=1.0, obstacles=[BLOCK])]


@pytest.mark.parametrize("case", CASES)
def test_aimed_guard_meets_its_condition_on_a_dense_boundary(case) -> None:
    sc = _sc(**case)
    P = _pairs(sc, 3000, 31)
    ok, slack, aim = aimed_guard(sc, *P.T)
    assert ok.sum() > 100
    sel = np.nonzero(ok)[0][:300]
    assert np.all(_lemma_slack(sc, P[sel], aim[sel]) >= slack[sel] - 1e-12)
    assert np.all(slack[ok] >= 0)
    print(f"{case}: {int(ok.sum())} of {len(P)} pairs, {int((ok & ~point_guard(sc, *P.T)).sum())} beyond the guard")


def _aimed_border(sc, good: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """The last aimed-guard pair on the segment from a claimed to an unclaimed pair (bisection)."""
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = (lo + hi) / 2
        if bool(aimed_guard(sc, *(good + mid * (bad - good)))[0]):
            lo = mid
        else:
            hi = mid
    return good + lo * (bad - good)


@pytest.mark.parametrize("case", some_slow(CASES, 1))
def test_no_escape_from_aimed_guard_claims(case) -> None:
    """Claims beyond the guard lemma, and pairs bisected to the border of the claimed set."""
    sc = _sc(**case)
    P = _pairs(sc, 1500, 32)
    ok = aimed_guard(sc, *P.T)[0]
    inner = P[ok & ~point_guard(sc, *P.T)][:24]
    bad = P[~ok]
    border = np.array([_aimed_border(sc, g, b) for g, b in zip(P[ok][:6], bad[:6])])
    assert len(inner) == 24 and aimed_guard(sc, *border.T)[0].all()
    m = _escape_search(sc, np.vstack([inner, border]))
    print(f"{case}: best escape found {m.max():.3g} (must be <= 0)")
    assert np.all(m <= 0)


def test_claims_nothing_when_the_target_exceeds_the_capture_disk() -> None:
    sc = _sc(1.5, rho=0.6)
    P = _pairs(sc, 500, 33)
    assert not aimed_guard(sc, *P.T)[0].any()
    assert not aimed_guard(_sc(1.5, speed_bound="box"), *P.T)[0].any()


def _only_aimed(res, P: np.ndarray) -> np.ndarray:
    sc = res.scenario
    return (aimed_guard(sc, *P.T)[0] & ~point_guard(sc, *P.T) & ~res.intercept_certificate(*P.T)
            & ~res.game_wins(*P.T))


def _border(res, good: np.ndarray, bad: np.ndarray) -> np.ndarray:
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = (lo + hi) / 2
        if bool(res.defender_wins(*(good + mid * (bad - good)))):
            lo = mid
        else:
            hi = mid
    return good + lo * (bad - good)


@pytest.mark.parametrize("vd", [0.8, 1.0, 1.5])
def test_aimed_guard_starts_win_in_closed_loop(vd) -> None:
    res = solve_continuous(_sc(vd))
    sc, g = res.scenario, res.abstraction.grid
    P = _pairs(sc, 4000, 34)
    idx = np.nonzero(_only_aimed(res, P))[0]
    bad = P[np.nonzero(~res.defender_wins(*P.T))[0][0]]
    starts = [P[idx[0]], _border(res, P[idx[1]], bad)]
    delta = geo.slack(sc)
    assert res.defender_action(*starts[0]).mode == "guard"
    for start in starts:
        for name, pol in [("straight", StraightAttacker()), ("adversarial", AdversarialAttacker(headings=16)),
                          ("corner", CornerAttacker(g.x0, g.y0, g.h)), ("evasive", EvasiveAttacker())]:
            play = simulate_certified(res, name, start[:2], start[2:], substeps=3, horizon=14.0, policy=pol)
            print(f"v_d/v_a {vd} start {np.round(start, 6).tolist()} vs {name}: {play.outcome}, "
                  f"slack {play.slack:.3g}")
            assert play.violations == () and play.winner == "defender", (name, start.tolist(), play.outcome)
            if play.outcome == "capture":
                assert play.slack >= delta / 2 - 1e-12


@pytest.mark.parametrize("case", [dict(vd=0.6), dict(vd=0.8), dict(vd=0.8, obstacles=[BLOCK])])
def test_bent_runs_margin_free_and_entering(case) -> None:
    sc = _sc(**case)
    arena = arena_from_scenario(sc)
    P = _pairs(sc, 1500, 35)
    xa, ya, xd, yd = P.T
    paths, m = escape.best_team_escape(sc, xa, ya, [(xd, yd, sc.defender_speed)], np.ones(len(P), bool))
    straight = escape.best_escape(sc, *P.T)[1]
    bent = np.nonzero(m > straight)[0]
    assert bent.size >= 5
    for k in bent[:40]:
        ref = sampled_margin(paths[k], P[k, 2:], case["vd"], sc.capture_radius)
        length = float(np.sum(np.hypot(*np.diff(paths[k], axis=0).T)))
        assert ref - (1 + case["vd"]) * length / 3000 - 1e-12 <= m[k] <= ref + 1e-12
        assert arena.in_target(paths[k][-1])
        assert all(arena.segment_free(a, b) for a, b in zip(paths[k][:-1], paths[k][1:]))


@pytest.mark.parametrize("case", [dict(vd=0.8), dict(vd=0.8, obstacles=[BLOCK]), dict(vd=0.6, target=TRIANGLE,
                                                                                        target_radius=0.0)])
def test_bent_claims_never_meet_defender_claims_and_arrive(case) -> None:
    res = solve_continuous(_sc(**case))
    sc = res.scenario
    P = _pairs(sc, 4000, 36)
    dwin = res.defender_wins(*P.T)
    claim = escape.attacker_wins(sc, *P.T, bend=np.ones(len(P), bool))[0]  # bent runs everywhere
    assert not (claim & dwin).any()
    v = res.winner(*P.T)
    straight = escape.attacker_wins(sc, *P.T)[0]
    idx = np.nonzero((v.code == ATTACKER) & ~straight)[0]
    assert idx.size >= 3
    arena = arena_from_scenario(sc)
    ctrl = DefenderController(arena.defender_speed, float(res.abstraction.tau), norm=arena.norm, arena=arena)
    idx = idx[np.argsort(v.margin[idx])][:3]  # the tightest bent claims
    paths = escape.best_team_escape(sc, *P[idx, :2].T, [(P[idx, 2], P[idx, 3], sc.defender_speed)],
                                    np.ones(idx.size, bool))[0]
    for k, path in zip(idx, paths):
        for name, dfn in [("guard", GuardDefender(ctrl, arena)), ("chaser", ChaserDefender(ctrl, arena)),
                          ("entry", GuardDefender(ctrl, arena, aim=np.asarray(path[-1], float)))]:
            play = simulate(arena, P[k, :2], P[k, 2:], dfn, PathAttacker(path),
                            SimSettings(tau=float(res.abstraction.tau), substeps=2, horizon=30.0))
            assert play.violations == () and play.outcome == "target", (P[k].tolist(), name, play.outcome)
            assert play.min_distance > sc.capture_radius
