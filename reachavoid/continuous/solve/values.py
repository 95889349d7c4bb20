"""Guaranteed times of the robots' game, and the slack of the certificate that gives them.

For each start pair the three-valued verdict (:mod:`reachavoid.continuous.solve.verdict`)
names a certificate; each gives a time bound (docs/SEMANTICS.md, "Values"):

- ``captured``: |x_a - x_d| <= r - delta now: time 0, slack r - |x_a - x_d|;
- ``intercept`` (the defender plays interception from t = 0, as
  :meth:`ContinuousResult.defender_action` chooses it before the guard): the phantom's
  range falls at rate >= v_d - v_a, so the virtual capture comes by
  (l_0 - r_v) / (v_d - v_a) (direct mode: the capture itself), and the dash ends at
  most 2 tau later (dash mode); ``inf`` at equal speeds (no entry is ever made, no
  capture promised). Slack mu: the capture is certified at distance <= r - mu;
- ``guard`` (Lemma 3) and ``game`` (the finite game's greatest fixpoint): the defender
  holds forever (``inf``): the attacker never enters T uncaptured, and no capture time
  is promised, since the attacker may stay away. Slack: the verdict's margin (the
  guard's capture room, or delta);
- ``escape`` (Theorem E): the attacker running its escape path at full speed enters T by
  l / v_a (l the path's length); slack: the escape margin m (>= delta);
- no claim: time and slack ``nan``.

Several defenders (:func:`team_pair_values`): a capture now by any defender (time 0),
any other team claim holds forever (``team``), and the attacker's one run against every
defender (:func:`reachavoid.continuous.solve.escape.best_team_escape`) enters T by l / v_a.

Only reads a :class:`reachavoid.continuous.solve.result.ContinuousResult`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.solve.verdict import ATTACKER, DEFENDER

__all__ = ["Values", "pair_values", "team_pair_values", "CERTIFICATES", "intercept_time"]

#: The certificate behind each pair's value, by code (0: no claim; "team": a team's certificate).
CERTIFICATES = ("none", "captured", "intercept", "guard", "game", "escape", "team")


@dataclass(frozen=True)
class Values:
    """Per start pair: ``code`` (the verdict), ``time`` (seconds; ``inf`` holds forever, ``nan``
    no claim), ``slack`` (distance) and ``how`` (index into :data:`CERTIFICATES`)."""

    code: np.ndarray
    time: np.ndarray
    slack: np.ndarray
    how: np.ndarray

    def certificates(self) -> np.ndarray:
        """The certificate names, an array of strings of the same shape."""
        return np.asarray(CERTIFICATES)[self.how]


def intercept_time(sc: Any, tau: float, xa: np.ndarray, ya: np.ndarray, xd: np.ndarray, yd: np.ndarray,
                   mode: np.ndarray) -> np.ndarray:
    """The interception's capture bound per pair in ``mode`` ("direct" or "dash"; module docstring)."""
    from reachavoid.continuous.solve.dominance import intercept_data

    va, vd = float(sc.attacker_speed), float(sc.defender_speed)
    l0 = np.hypot(xa - xd, ya - yd)
    out = np.full(np.shape(xa), np.inf)
    if not vd > va:
        return out
    for m, extra in (("direct", 0.0), ("dash", 2.0 * float(tau))):
        rv = intercept_data(sc, tau, m).r_virtual
        sel = mode == m
        out = np.where(sel, np.maximum(l0 - rv, 0.0) / (vd - va) + extra, out)
    return out


def _defender_values(res: Any, xa, ya, xd, yd, margin: np.ndarray) -> tuple[np.ndarray, ...]:
    """(time, slack, how) of defender pairs, in the order defender_action plays the certificates."""
    from reachavoid.continuous.solve.dominance import intercept_data, mode_holds

    sc, tau = res.scenario, float(res.abstraction.tau)
    dist = np.hypot(xa - xd, ya - yd)
    now = dist <= sc.capture_radius - geo.slack(sc)
    start = res.start_certificate(xa, ya, xd, yd) & ~now
    direct = start & mode_holds(sc, tau, xa, ya, xd, yd, "direct")
    dash = start & ~direct & mode_holds(sc, tau, xa, ya, xd, yd, "dash")
    inter = direct | dash
    mode = np.where(direct, "direct", np.where(dash, "dash", ""))
    t_int = intercept_time(sc, tau, xa, ya, xd, yd, mode)
    mu = intercept_data(sc, tau).margin
    time = np.where(now, 0.0, np.where(inter, t_int, np.inf))
    slack = np.where(now, sc.capture_radius - dist, np.where(inter, mu, margin))
    how = np.where(now, 1, np.where(inter, 2, np.where(start, 3, 4)))
    return time, slack, how


def _escape_times(res: Any, xa, ya, xd, yd) -> np.ndarray:
    """l / v_a of the best escape path (the one whose margin the verdict reports)."""
    from reachavoid.continuous.solve.escape import best_escape

    paths, _ = best_escape(res.scenario, xa, ya, xd, yd)
    length = np.hypot(*np.diff(paths, axis=1).transpose(2, 0, 1)).sum(axis=1)
    return length / float(res.scenario.attacker_speed)


def pair_values(res: Any, xa: Any, ya: Any, xd: Any, yd: Any, verdict: Any = None) -> Values:
    """The guaranteed time and slack of each start pair (vectorized; module docstring).

    ``verdict``: ``res.winner`` at the same pairs, if already computed.
    """
    xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
    ver = res.winner(xa, ya, xd, yd) if verdict is None else verdict
    code = np.asarray(ver.code)
    time, slack = np.full(xa.shape, np.nan), np.full(xa.shape, np.nan)
    how = np.zeros(xa.shape, np.int8)
    d = code == DEFENDER
    if d.any():
        t, s, h = _defender_values(res, xa[d], ya[d], xd[d], yd[d], np.asarray(ver.margin)[d])
        time[d], slack[d], how[d] = t, s, h
    a = code == ATTACKER
    if a.any():
        time[a] = _escape_times(res, xa[a], ya[a], xd[a], yd[a])
        slack[a], how[a] = np.asarray(ver.margin)[a], 5
    return Values(code, time, slack, how)


def team_pair_values(res: Any, xa: Any, ya: Any, *xy: Any, verdict: Any = None) -> Values:
    """The values of a team's starts ``xa, ya, xd1, yd1, ..., xdk, ydk`` (module docstring)."""
    from reachavoid.continuous.solve.escape import best_team_escape

    pts = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, *xy)))
    sc, k = res.scenario, len(xy) // 2
    ver = res.winner(*pts) if verdict is None else verdict
    code, margin = np.asarray(ver.code), np.asarray(ver.margin)
    dist = np.min([np.hypot(pts[0] - pts[2 + 2 * i], pts[1] - pts[3 + 2 * i]) for i in range(k)], axis=0)
    d = code == DEFENDER
    now = d & (dist <= sc.capture_radius - geo.slack(sc))
    time = np.where(now, 0.0, np.where(d, np.inf, np.nan))
    slack = np.where(now, sc.capture_radius - dist, np.where(d, margin, np.nan))
    how = np.where(now, 1, np.where(d, CERTIFICATES.index("team"), 0)).astype(np.int8)
    a = code == ATTACKER
    if a.any():
        defs = [(pts[2 + 2 * i][a], pts[3 + 2 * i][a], sc.speeds[i]) for i in range(k)]
        paths, _ = best_team_escape(sc, pts[0][a], pts[1][a], defs)
        length = np.hypot(*np.diff(paths, axis=1).transpose(2, 0, 1)).sum(axis=1)
        time[a], slack[a], how[a] = length / float(sc.attacker_speed), margin[a], CERTIFICATES.index("escape")
    return Values(code, time, slack, how)
