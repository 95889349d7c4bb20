"""``reachavoid simulate SPEC`` on a continuous spec: solve, play every attacker policy, write.

For each attacker policy (default all of
:data:`reachavoid.continuous.control.policies.ATTACKERS`) one closed-loop play from the
spec's start points (a start region's representative point) is simulated in
continuous time and written as ``<policy>.json``, ``<policy>.png`` and, for the
first policy, ``<policy>.gif`` (the JSON's ``files`` names them, relative to the folder); the horizon is twice the domain's diameter over
the attacker's speed. If the start pair is certified, the defender is
the certified one (:class:`~reachavoid.continuous.control.closed_loop.CertifiedDefender`);
otherwise no strategy exists to run and the defender is the
:class:`~reachavoid.continuous.control.policies.ChaserDefender`, which the output says
(``"defender_policy": "chaser (start not certified)"``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError
from reachavoid.continuous.control.closed_loop import arena_from_scenario, simulate_certified
from reachavoid.continuous.control.policies import ATTACKERS, ChaserDefender

__all__ = ["start_points", "simulate_spec", "summary_lines"]


def start_points(sc: Any) -> tuple[np.ndarray, np.ndarray]:
    """The attacker's and the defender's start points (representative points of regions)."""
    from shapely.geometry import Polygon

    def point(v: Any) -> np.ndarray:
        if len(v) == 2 and not hasattr(v[0], "__len__"):
            return np.asarray(v, float)
        p = Polygon(v).representative_point()
        return np.array([p.x, p.y])

    return point(sc.attacker), point(sc.defender)


def _chaser_play(res: Any, name: str, xa: np.ndarray, xd: np.ndarray, seed: int,
                 horizon: float) -> Any:
    from reachavoid.continuous.control.controller import DefenderController
    from reachavoid.continuous.control.simulate import SimSettings, simulate

    arena = arena_from_scenario(res.scenario)
    tau = float(res.abstraction.parameters()["tau"])
    ctrl = DefenderController(arena.defender_speed, tau, norm=arena.norm, arena=arena)
    policy = ATTACKERS[name](seed=seed) if name == "random" else ATTACKERS[name]()
    return simulate(arena, xa, xd, ChaserDefender(ctrl, arena), policy,
                    SimSettings(tau=tau, substeps=5, horizon=horizon))


def simulate_spec(
    res: Any, out_dir: Path, policies: list[str] | None = None, seed: int = 0,
    gif: bool = True,
) -> list[dict[str, Any]]:
    """Play and write every policy (module docstring); returns one JSON-ready dict per play.

    Raises
    ------
    SpecError
        For an unknown policy name (``field="attacker_policy"``).
    """
    from reachavoid.viz.continuous import write_play

    names = list(ATTACKERS) if not policies else list(policies)
    for n in names:
        if n not in ATTACKERS:
            raise SpecError(f"must be one of {', '.join(ATTACKERS)}, got {n!r}",
                            field="attacker_policy")
    sc = res.scenario
    xa, xd = start_points(sc)
    certified = bool(res.defender_wins(xa[0], xa[1], xd[0], xd[1]))
    arena = arena_from_scenario(sc)
    horizon = 2 * float(np.linalg.norm(np.ptp(arena.domain, axis=0))) / arena.attacker_speed
    out: list[dict[str, Any]] = []
    for k, name in enumerate(names):
        if certified:
            play = simulate_certified(res, name, xa, xd, seed=seed, horizon=horizon)
        else:
            play = _chaser_play(res, name, xa, xd, seed, horizon)
        who = "certified" if certified else "chaser (start not certified)"
        files = sorted(f"{name}.{ext}" for ext in ("json", "png", "gif")[:3 if gif and k == 0 else 2])
        head = {"name": name, "scenario": sc.name, "defender_policy": who,
                "certified_start": certified, "files": files}
        paths = write_play(play, arena, out_dir, stem=name, gif=gif and k == 0,
                           title=f"{sc.name}, {who} defender", extra=head)
        assert sorted(p.name for p in paths.values()) == files, (paths, files)
        out.append({**head, **play.to_json()})
    return out


def summary_lines(results: list[dict[str, Any]]) -> list[str]:
    """One human-readable line per play."""
    lines = []
    for r in results:
        ms = sorted(r["solve_ms"])
        med = ms[len(ms) // 2] if ms else 0.0
        ok = "all checks passed" if all(r["checks"].values()) else (
            f"{len(r['violations'])} violations")
        slack = f"slack {r['slack']:.3g}" + (" (closest approach to the target)"
                                              if r["slack_kind"] == "target_gap" else "")
        lines.append(f"{r['name']}: {r['winner']} wins ({r['outcome']} at t = {r['end_time']:.2f}, {slack});"
                     f" {r['defender_policy']} defender; {ok}; median controller step {med:.1f} ms")
    return lines
