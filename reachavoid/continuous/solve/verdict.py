"""Three-valued answers for start pairs: certified defender, certified attacker, or no claim.

A start pair (x_a, x_d) is

* ``defender`` when :meth:`ContinuousResult.defender_wins` holds (the finite game's
  theorem or a start certificate, docs/SEMANTICS.md, "Theorem"); its margin is the
  capture slack the certificate promises: ``r - |x_a - x_d|`` for a capture now,
  ``r - rho - (|c - x_d| - v_d t_a)^+`` for the guard lemma at the points (disk speed
  bound; t_a = dist(x_a, T) / v_a), delta plus the aimed slack for the aimed guard
  (:mod:`reachavoid.continuous.solve.aimguard`), else the scenario's slack delta;
* ``attacker`` when the sure escape E holds with margin >= delta
  (:mod:`reachavoid.continuous.solve.escape`); its margin is the escape margin m;
* ``unknown`` otherwise; its margin is the escape margin m (< delta): how far the
  pair is from an attacker certificate.

No pair may be claimed by both sides: that would refute one of the two theorems, and
:func:`classify` raises :class:`~reachavoid.common.errors.VerificationError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.common.errors import VerificationError
from reachavoid.continuous.model import geometry as geo
from reachavoid.continuous.solve import escape

__all__ = ["UNKNOWN", "DEFENDER", "ATTACKER", "NAMES", "Verdict", "classify", "classify_team", "obstructions"]

UNKNOWN, DEFENDER, ATTACKER = 0, 1, 2
#: The class names by code.
NAMES = ("unknown", "defender", "attacker")


@dataclass(frozen=True)
class Verdict:
    """Per start pair: ``code`` (int8: UNKNOWN, DEFENDER, ATTACKER) and ``margin`` (module docstring)."""

    code: np.ndarray
    margin: np.ndarray

    def names(self) -> np.ndarray:
        """The class names, an array of strings of the same shape."""
        return np.asarray(NAMES)[self.code]

    def counts(self) -> dict[str, int]:
        """How many pairs of each class."""
        return {n: int(np.sum(self.code == k)) for k, n in enumerate(NAMES)}


def _defender_margin(res: Any, xa: np.ndarray, ya: np.ndarray, xd: np.ndarray, yd: np.ndarray,
                     where: np.ndarray) -> np.ndarray:
    """The margin of the module docstring for defender claims (computed fully only ``where``)."""
    from reachavoid.continuous.solve.certificates import point_guard, point_target_distance

    sc = res.scenario
    tgt = geo.target_shape(sc)
    r, delta = sc.capture_radius, geo.slack(sc)
    dist = np.hypot(xa - xd, ya - yd)
    out = np.full(xa.shape, delta)
    if sc.speed_bound == "disk":
        guard = point_guard(sc, xa, ya, xd, yd)
        t_a = point_target_distance(xa, ya, tgt) / sc.attacker_speed
        lag = np.maximum(np.hypot(xd - tgt.centre[0], yd - tgt.centre[1]) - sc.defender_speed * t_a, 0.0)
        out = np.where(guard, np.maximum(out, r - tgt.rho - lag), out)
        rest = np.nonzero((~guard & where).ravel())[0]
        if rest.size:  # the aimed guard: a capture at <= r - delta - its slack
            from reachavoid.continuous.solve.aimguard import aimed_guard

            ok, slack, _ = aimed_guard(sc, *(v.ravel()[rest] for v in (xa, ya, xd, yd)))
            flat = out.ravel().copy()
            flat[rest[ok]] = np.maximum(flat[rest[ok]], slack[ok] + delta)
            out = flat.reshape(out.shape)
    return np.where(dist <= r - delta, r - dist, out)


def _combine(dwin: np.ndarray, awin: np.ndarray, m: np.ndarray, dmargin: Any, where: Any) -> Verdict:
    """The verdict from both sides' claims; a double claim raises (``where(k)`` names pair k)."""
    both = dwin & awin
    if both.any():
        k = np.unravel_index(int(np.argmax(both)), both.shape)
        raise VerificationError(f"the start {where(k)} is claimed by both sides (escape margin {m[k]:.6g}): "
                                "one of the certificates is refuted")
    code = np.where(dwin, DEFENDER, np.where(awin, ATTACKER, UNKNOWN)).astype(np.int8)
    margin = np.where(dwin, dmargin() if dwin.any() else m, m)
    return Verdict(code, margin)


def classify(res: Any, xa: Any, ya: Any, xd: Any, yd: Any) -> Verdict:
    """The three-valued verdict for start pairs (vectorized; module docstring)."""
    xa, ya, xd, yd = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, xd, yd)))
    dwin = np.asarray(res.defender_wins(xa, ya, xd, yd), bool)
    awin, m = escape.attacker_wins(res.scenario, xa, ya, xd, yd, bend=~dwin)  # bent runs where unclaimed
    return _combine(dwin, awin, m, lambda: _defender_margin(res, xa, ya, xd, yd, dwin),
                    lambda k: f"({xa[k]:g}, {ya[k]:g}) / ({xd[k]:g}, {yd[k]:g})")


def classify_team(res: Any, xa: Any, ya: Any, *xy: Any) -> Verdict:
    """The three-valued verdict for a team's starts ``xa, ya, xd1, yd1, ..., xdk, ydk`` (broadcast).

    ``defender`` when ``res.defender_wins`` holds (margin: the largest of the single-defender
    margins of the defenders, each against the attacker alone); ``attacker`` when one run beats
    every defender's reach with margin >= delta (:func:`escape.best_team_escape`; margin: the
    least over the defenders); else ``unknown``.
    """
    from types import SimpleNamespace

    from reachavoid.continuous.solve.team import proxy

    pts = np.broadcast_arrays(*(np.asarray(v, float) for v in (xa, ya, *xy)))
    sc, k = res.scenario, len(xy) // 2
    shape = pts[0].shape
    dwin = np.asarray(res.defender_wins(*pts), bool)
    defs = [(pts[2 + 2 * i], pts[3 + 2 * i], sc.speeds[i]) for i in range(k)]
    m = escape.best_team_escape(sc, pts[0], pts[1], defs)[1].reshape(shape)
    free = np.all([geo.in_free_space(sc, pts[2 * j], pts[2 * j + 1]) for j in range(k + 1)], axis=0)
    awin = (m >= geo.slack(sc)) & free

    def dmargin() -> np.ndarray:
        one = [SimpleNamespace(scenario=proxy(sc, i, res.team.tau)) for i in range(k)]
        return np.max([_defender_margin(one[i], pts[0], pts[1], *defs[i][:2], dwin) for i in range(k)], axis=0)

    return _combine(dwin, awin, m, dmargin,
                    lambda j: "(" + ", ".join(f"{p[j]:g}" for p in pts) + ")")


def obstructions(res: Any) -> list[str]:
    """One line per parameter that rules out a defender certificate, naming what to change."""
    from reachavoid.continuous.solve.certificates import guard_obstruction

    sc, ab = res.scenario, res.abstraction
    out = []
    why = guard_obstruction(sc)
    if why is not None:
        out.append(why)
    h, delta = ab.grid.h, geo.slack(sc)
    if np.sqrt(2.0) * h > sc.capture_radius - delta:
        need = int(np.ceil(np.sqrt(2.0) * ab.grid.scale / (sc.capture_radius - delta)))
        out.append(f"no certain capture in the finite game: a cell's diagonal {np.sqrt(2.0) * h:.4g} exceeds "
                   f"capture_radius - slack = {sc.capture_radius - delta:.6g}; raise resolution to at least {need}")
    if bool(np.all(ab.touch[ab.grid.attacker])):
        out.append(f"the finite game wins only terminal states: with tau = {ab.tau:.4g} the attacker may touch "
                   "the target within one period from every cell; lower tau (or cells_per_period)")
    return out


def is_point(v: Any) -> bool:
    return len(v) == 2 and isinstance(v[0], float)


def start_verdict(res: Any) -> dict[str, Any]:
    """The verdict for the scenario's starts (points or regions)."""
    sc = res.scenario
    if is_point(sc.attacker) and is_point(sc.defender):
        (xa, ya), (xd, yd) = sc.attacker, sc.defender
        game = bool(res.game_wins(xa, ya, xd, yd))
        start = bool(res.start_certificate(xa, ya, xd, yd))
        how = "certificate at the start (capture, guard or interception)" if start else ("finite game" if game else None)
        return {"defender_wins": game or start, "certified_by": how}
    return {"defender_wins": _region_verdict(res), "certified_by": "finite game (start regions)"}


def _region_verdict(res: Any) -> bool:
    """Every attacker cell meeting its region has a winning defender cell meeting the defender's."""
    import shapely
    from shapely.geometry import Point, Polygon

    g = res.abstraction.grid
    boxes = shapely.box(*g.boxes.T)

    def meets(v: Any) -> np.ndarray:
        geom = Point(v) if is_point(v) else Polygon(v)
        return shapely.intersects(boxes, geom)

    acells = np.nonzero(meets(res.scenario.attacker) & g.attacker)[0]
    dcells = np.nonzero(meets(res.scenario.defender) & g.defender)[0]
    if acells.size == 0 or dcells.size == 0:
        return False
    win = res.in_win(acells[:, None], dcells[None, :])
    return bool(win.any(axis=1).all())
