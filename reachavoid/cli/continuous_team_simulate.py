"""``reachavoid simulate SPEC`` on a continuous spec with ``defenders=(...)``.

For each attacker policy (default all of :data:`reachavoid.continuous.control.policies.ATTACKERS`)
one closed-loop play of :func:`reachavoid.continuous.control.team_sim.simulate_team` from the
spec's start points, written as ``<policy>.json``, ``<policy>.png`` and, for the first
policy unless ``--no-gif``, ``<policy>.gif``. The horizon is twice the domain's
diameter over the attacker's speed. From a certified start the team is the certified
one (:class:`~reachavoid.continuous.control.team_loop.CertifiedTeam`), with the strict capture
check ``r - delta / 2`` (docs/SEMANTICS.md, "Slack"); otherwise (only with
``--allow-fallback``) every defender chases the attacker
(:class:`~reachavoid.continuous.control.policies.ChaserDefender`), which the output says.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError

__all__ = ["simulate_team_spec", "team_lines", "Chasers"]


class Chasers:
    """The fallback team: each defender at full speed toward the attacker's sampled position."""

    def __init__(self, res: Any) -> None:
        from reachavoid.continuous.control.controller import DefenderController
        from reachavoid.continuous.control.team_loop import team_arenas

        self.arenas = team_arenas(res)
        self.ctrls = [DefenderController(a.defender_speed, res.team.tau, norm=a.norm, arena=a) for a in self.arenas]
        self.modes: list[str] = []

    def __call__(self, t: float, xa: np.ndarray, xds: np.ndarray) -> list[Any]:
        from reachavoid.continuous.control.policies import ChaserDefender
        from reachavoid.continuous.control.simulate import Observation

        self.modes.append("chase")
        return [ChaserDefender(c, a)(Observation(0, float(t), xa.copy(), xd.copy()))
                for c, a, xd in zip(self.ctrls, self.arenas, xds)]


def _play(res: Any, name: str, certified: bool, seed: int) -> Any:
    from reachavoid.continuous.control.policies import ATTACKERS
    from reachavoid.continuous.control.simulate import SimSettings
    from reachavoid.continuous.control.team_loop import CertifiedTeam, team_arenas
    from reachavoid.continuous.control.team_sim import simulate_team
    from reachavoid.continuous.model import geometry as geo

    sc = res.scenario
    arenas = team_arenas(res)
    horizon = 2 * float(np.linalg.norm(np.ptp(arenas[0].domain, axis=0))) / arenas[0].attacker_speed
    strict = arenas[0].capture_radius - geo.slack(sc) / 2 if certified else None
    settings = SimSettings(tau=res.team.tau, substeps=5, horizon=horizon, check_radius=strict)
    policy = ATTACKERS[name](seed=seed) if name == "random" else ATTACKERS[name]()
    team = CertifiedTeam(res) if certified else Chasers(res)
    return simulate_team(arenas, sc.attacker, sc.defenders, team, policy, settings)


def _robots(play: Any, times: np.ndarray | None = None) -> list[Any]:
    """The robots' paths, at the play's breakpoints or (``times``) interpolated on that clock."""
    from reachavoid.viz.team_scene import Robot

    def at(xy: np.ndarray) -> np.ndarray:
        if times is None:
            return xy
        return np.column_stack([np.interp(times, play.times, xy[:, 0]), np.interp(times, play.times, xy[:, 1])])

    out = [Robot("attacker", True, 0, at(play.attacker))]
    return out + [Robot(f"defender {i + 1}", False, i, at(d)) for i, d in enumerate(play.defenders)]


def _outcome(play: Any) -> str:
    what = {"capture": f"captured by defender {(play.captured_by or 0) + 1}", "target": "reached the target",
            "timeout": "time out"}[play.outcome]
    bad = f", {len(play.violations)} violations" if play.violations else ""
    return f"{play.winner} wins: {what} at t = {play.end_time:.2f}{bad}"


def _writer(text: str) -> Any:
    return lambda tmp: tmp.write_text(text)


def simulate_team_spec(res: Any, out_dir: Path, policies: list[str] | None, seed: int, gif: bool,
                       certified: bool) -> list[dict[str, Any]]:
    """Play and write every policy (module docstring); one JSON-ready dict per play."""
    from reachavoid.common.staging import atomic_file
    from reachavoid.continuous.control.policies import ATTACKERS
    from reachavoid.continuous.control.team_loop import team_arenas
    from reachavoid.viz.team_scene import arena_background, team_gif, team_png

    names = list(policies or ATTACKERS)
    for n in names:
        if n not in ATTACKERS:
            raise SpecError(f"must be one of {', '.join(ATTACKERS)}, got {n!r}", field="attacker_policy")
    sc = res.scenario
    who = "certified" if certified else "chasers (start not certified)"
    domain, draw = arena_background(team_arenas(res)[0])
    out = []
    for k, name in enumerate(names):
        play = _play(res, name, certified, seed)
        files = sorted(f"{name}.{ext}" for ext in (("json", "png", "gif") if gif and k == 0 else ("json", "png")))
        head = {"name": name, "scenario": sc.name, "defenders": res.k, "defender_policy": who,
                "certified_start": certified, "files": files}
        data = {**head, **play.to_json()}
        text = json.dumps(data, indent=1)
        atomic_file(out_dir / f"{name}.json", _writer(text))
        title = f"{sc.name}, {who} team, attacker {name}"
        team_png(out_dir / f"{name}.png", domain, draw, _robots(play), f"{title}\n{_outcome(play)}")
        if gif and k == 0:
            clock = np.linspace(float(play.times[0]), float(play.times[-1]), 80)  # frames evenly in time
            team_gif(out_dir / f"{name}.gif", domain, draw, _robots(play, clock), clock, sc.name, _outcome(play),
                     ring=float(sc.capture_radius))
        out.append(data)
    return out


def team_lines(results: list[dict[str, Any]]) -> list[str]:
    """One human-readable line per play."""
    lines = []
    for r in results:
        ok = "all checks passed" if all(r["checks"].values()) else f"{len(r['violations'])} violations"
        by = f" by defender {r['captured_by']}" if r["captured_by"] else ""
        lines.append(f"{r['name']}: {r['winner']} wins ({r['outcome']}{by} at t = {r['end_time']:.2f}, "
                     f"slack {r['slack']:.3g}); {r['defender_policy']} team; {ok}")
    return lines
