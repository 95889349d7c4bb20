"""The interception controller: parallel approach against the attacker delayed by one period.

docs/SEMANTICS.md, "Interception (dominance regions)". With a_k the attacker observed
at k tau (a_{-1} = a_0), the *virtual attacker* on [k tau, (k+1) tau] is the segment
from a_{k-1} to a_k at constant velocity u_k = (a_k - a_{k-1}) / tau: known when the
period starts, speed <= v_a, and within sigma = v_a tau of the real attacker.

The *phantom* defender p(t) = a~(t) - l(t) e keeps the line of sight e fixed (the
start's unit vector from defender to attacker) and shortens it at the rate
lambda_k >= 0 with |u_k + lambda_k e| = v_d, until l = r_v (then it keeps l = r_v).
The real defender is at the projection of the phantom onto the convex domain (a
1-Lipschitz map, so its speed is <= v_d and its distance to the virtual attacker,
which lies in the domain, is <= l). Every period is an exact polyline: the phantom's
legs cut where they cross the lines on which the projection changes its affine piece.

In the dash mode (:mod:`reachavoid.continuous.solve.dominance`), at the first sampling instant
after the virtual capture the defender runs straight at full speed to the attacker's
observed position and holds there.

:class:`InterceptDefender` is a defender policy of :mod:`reachavoid.continuous.control.simulate`;
it records, per period, the dominance slack of the phantom's state (never below the
start's, by the nesting of the dominance regions) in ``slacks``, and counts in
``projected`` the periods in which the phantom left the domain.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reachavoid.common.errors import ControlError
from reachavoid.continuous.control.controller import Motion
from reachavoid.continuous.solve.dominance import (
    InterceptData,
    dominance_slack,
    intercept_data,
    intercept_mode,
)

__all__ = ["InterceptDefender", "project_convex", "project_path", "closing_rate"]


def _ccw(v: np.ndarray) -> np.ndarray:
    area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    return v if area2 > 0 else v[::-1]


def project_convex(p: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """The nearest point of the convex polygon ``vertices`` to ``p`` (itself if inside)."""
    v = _ccw(np.asarray(vertices, float))
    w = np.roll(v, -1, axis=0)
    edge = w - v
    cross = edge[:, 0] * (p[1] - v[:, 1]) - edge[:, 1] * (p[0] - v[:, 0])
    if np.all(cross >= 0):
        return np.asarray(p, float).copy()
    s = np.clip(np.einsum("ij,ij->i", p - v, edge) / np.einsum("ij,ij->i", edge, edge), 0.0, 1.0)
    q = v + s[:, None] * edge
    return q[int(np.argmin(np.hypot(*(q - p).T)))]


def _inside(p: np.ndarray, vertices: np.ndarray) -> bool:
    return bool(np.array_equal(project_convex(p, vertices), p))


def _cuts(P: np.ndarray, Q: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Parameters s in (0, 1) where P + s (Q - P) crosses an edge line or a vertex's edge normals."""
    v = _ccw(np.asarray(vertices, float))
    w = np.roll(v, -1, axis=0)
    edge = w - v
    normal = np.column_stack([edge[:, 1], -edge[:, 0]])
    lines = [(normal, np.einsum("ij,ij->i", normal, v)),  # the edge lines
             (edge, np.einsum("ij,ij->i", edge, v)),  # normals at each edge's first vertex
             (edge, np.einsum("ij,ij->i", edge, w))]  # and at its second
    out = []
    for n, b in lines:
        fp, fq = n @ P, n @ Q
        den = fq - fp
        ok = den != 0
        s = (b[ok] - fp[ok]) / den[ok]
        out.append(s[(s > 0) & (s < 1)])
    return np.unique(np.concatenate(out))


def project_path(times: np.ndarray, points: np.ndarray, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The projection onto a convex polygon of a polyline, exactly (breakpoints where its piece changes)."""
    T, X = [float(times[0])], [project_convex(points[0], vertices)]
    for i in range(len(times) - 1):
        P, Q = points[i], points[i + 1]
        for s in np.append(_cuts(P, Q, vertices), 1.0):
            T.append(float(times[i] + s * (times[i + 1] - times[i])))
            X.append(project_convex(P + s * (Q - P), vertices))
    T[-1] = float(times[-1])
    return np.array(T), np.array(X)


def closing_rate(u: np.ndarray, e: np.ndarray, vd: float) -> float:
    """lambda >= 0 with |u + lambda e| = v_d (|u| <= v_d, |e| = 1): the parallel approach's closing speed."""
    ue = float(u @ e)
    return -ue + math.sqrt(max(ue * ue + vd * vd - float(u @ u), 0.0))


@dataclass
class InterceptDefender:
    """The interception strategy as a defender policy (module docstring).

    Parameters
    ----------
    scenario
        The continuous scenario (domain, target, speeds, capture radius).
    tau
        The sampling period (the certificate's).

    The mode (``"direct"`` or ``"dash"``, :func:`dominance.intercept_mode`) is chosen
    from the first observation, which must be a certified pair (else ControlError).
    Called again after the capture the certificate promises (the simulator stops at a
    capture), it raises ControlError: the certificate would be refuted.
    """

    scenario: Any
    tau: float
    data: InterceptData | None = None
    e: np.ndarray | None = None
    ell: float = math.nan
    prev: np.ndarray | None = None
    slacks: list[float] = field(default_factory=list)
    projected: int = 0
    phase: str = "approach"

    def __post_init__(self) -> None:
        self._domain = np.asarray(self.scenario.domain, float)

    def __call__(self, obs: Any) -> Motion:
        start = time.perf_counter()
        a, d = np.asarray(obs.attacker, float), np.asarray(obs.defender, float)
        if self.data is None:
            self._begin(a, d)
        assert self.prev is not None and self.e is not None and self.data is not None
        if self.phase != "approach":
            return self._dash(obs.time, a, d, start)
        va = self.prev  # the virtual attacker at the period's start
        here = project_convex(va - self.ell * self.e, self._domain)
        if float(np.hypot(*(here - d))) > 1e-9 * (1.0 + float(np.max(np.abs(self._domain)))):
            raise ControlError(f"interception: the defender is at {d.tolist()}, not at {here.tolist()}")
        ph = va - self.ell * self.e
        self.slacks.append(float(dominance_slack(self.scenario, self.tau, va[0], va[1], ph[0], ph[1], self.data.mode)))
        T, P = self._phantom(obs.time, va, a)
        self.projected += int(any(not _inside(p, self._domain) for p in P))
        T, X = project_path(T, P, self._domain)
        X[0] = d
        T.setflags(write=False)
        X.setflags(write=False)
        self.prev = a.copy()
        if self.ell <= self.data.r_virtual:  # the virtual capture happened in this period
            self.phase = "capture due" if self.data.mode == "direct" else "dash"
        return Motion(T, X, "intercept", "exact", (time.perf_counter() - start) * 1e3)

    def _begin(self, a: np.ndarray, d: np.ndarray) -> None:
        mode = intercept_mode(self.scenario, self.tau, a[0], a[1], d[0], d[1])
        if mode is None:
            raise ControlError(f"interception: the pair {a.tolist()}, {d.tolist()} is not certified")
        self.data = intercept_data(self.scenario, self.tau, mode)
        self.ell = float(np.hypot(*(a - d)))
        self.e, self.prev = (a - d) / self.ell, a.copy()

    def _dash(self, t0: float, a: np.ndarray, d: np.ndarray, start: float) -> Motion:
        """Straight at full speed to the attacker's observed position, then hold (the dash mode's end)."""
        if self.phase != "dash":
            raise ControlError(f"interception refuted: no capture by t = {t0} ({self.phase}, mode "
                               f"{self.data.mode if self.data else None})")
        self.phase = "capture due"
        vd = float(self.scenario.defender_speed)
        length = float(np.hypot(*(a - d)))
        if length > vd * self.tau:
            raise ControlError(f"interception refuted: the dash needs {length} > v_d tau = {vd * self.tau}")
        T = np.array([t0, t0 + length / vd, t0 + self.tau])
        X = np.array([d, a, a])
        T.setflags(write=False)
        X.setflags(write=False)
        return Motion(T, X, "intercept", "exact", (time.perf_counter() - start) * 1e3)

    def _phantom(self, t0: float, va: np.ndarray, vb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The phantom's breakpoints on the period; updates the line-of-sight length ``ell``."""
        assert self.e is not None and self.data is not None
        tau, rv, e = self.tau, self.data.r_virtual, self.e
        u = (vb - va) / tau
        lam = closing_rate(u, e, float(self.scenario.defender_speed))
        times, pts = [t0], [va - self.ell * e]
        if lam > 0 and self.ell - lam * tau < rv:  # the virtual capture in this period
            s = max(0.0, (self.ell - rv) / lam)
            times.append(t0 + s)
            pts.append(va + s * u - rv * e)
            self.ell = rv
        else:
            self.ell = max(rv, self.ell - lam * tau)
        times.append(t0 + tau)
        pts.append(vb - self.ell * e)
        return np.array(times), np.array(pts)
