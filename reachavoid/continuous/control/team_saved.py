"""A continuous team's saved strategy: the joint finite game's arrays on disk, nothing solved again.

:func:`save_continuous_team` writes into a folder

- ``strategy.json``: ``{"format": FORMAT, "game": "continuous-team", "scenario": name,
  "spec": ContinuousScenario.to_json(), "data_file": "strategy.npz", "k": k, ...}``, the
  shared grid's scalars, the period, and per defender its move count and guard constants;
- ``strategy.npz``: the shared cells (boxes, axes, the players' cell masks and the touch
  vector as bit arrays), per defender ``i`` its abstraction's arrays (``stencil_i``,
  ``moves_i``, ``move_mask_i`` packed, the guard certificate's cell times), and the joint
  winning and terminal sets W and G as the solver holds them ((cells,) * k + (words,)).

:func:`load_continuous_team` rebuilds the scenario (validated again), the k
:class:`~reachavoid.continuous.solve.abstraction.Abstraction` objects and the
:class:`~reachavoid.continuous.solve.team_result.TeamResult`, so that every query runs the
in-tool code on the same data.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["FORMAT", "save_continuous_team", "load_continuous_team", "team_result_from_files"]

#: Format tag of a continuous team's ``strategy.json``.
FORMAT = "reachavoid-continuous-team-strategy/1"
_BITS = ("attacker", "defender", "touch")


def _arrays(res: Any) -> dict[str, np.ndarray]:
    g, parts = res.team.grid, res.team.parts
    out = {"boxes": g.boxes, "xs": g.xs, "ys": g.ys, "win": res.solution.win, "terminal": res.solution.terminal}
    for name, v in zip(_BITS, (g.attacker, g.defender, parts[0].touch)):
        out[name] = np.packbits(v)
    for i, ab in enumerate(parts):
        out.update({f"stencil_{i}": ab.stencil, f"moves_{i}": ab.moves,
                    f"move_mask_{i}": np.packbits(ab.move_mask, axis=-1),
                    f"defender_time_{i}": ab.guard.defender_time, f"attacker_time_{i}": ab.guard.attacker_time})
    return out


def _meta(res: Any) -> dict[str, Any]:
    g = res.team.grid
    parts = [{"moves_count": len(ab.moves), "guard": {"centre": list(ab.guard.centre), "rho": ab.guard.rho,
                                                      "applicable": bool(ab.guard.applicable),
                                                      "margin": ab.guard.margin}} for ab in res.team.parts]
    return {"format": FORMAT, "game": "continuous-team", "scenario": res.scenario.name,
            "spec": res.scenario.to_json(), "data_file": "strategy.npz", "k": res.k,
            "grid": {"x0": g.x0, "y0": g.y0, "h": g.h, "nx": g.nx, "ny": g.ny, "scale": g.scale},
            "tau": res.team.tau, "parts": parts, "iterations": res.solution.iterations,
            "seconds": dict(res.seconds), "winning_states": res.winning_count()}


def save_continuous_team(res: Any, out: Path) -> list[Path]:
    """Write ``strategy.json`` and ``strategy.npz`` of a :class:`TeamResult` into the folder ``out``."""
    from reachavoid.common.staging import atomic_file

    out = Path(out)
    arrays = _arrays(res)

    def savez(tmp: Path) -> None:
        with open(tmp, "wb") as fd:  # a file object: numpy would append ".npz" to a name
            np.savez_compressed(fd, **arrays)  # type: ignore[arg-type]

    data = atomic_file(out / "strategy.npz", savez)
    text = json.dumps(_meta(res), indent=1) + "\n"
    return [atomic_file(out / "strategy.json", lambda tmp: tmp.write_text(text)), data]


def load_continuous_team(meta: dict[str, Any], path: Path) -> Any:
    """The :class:`~reachavoid.continuous.control.team_strategy.SavedTeamStrategy` of a loaded ``strategy.json``."""
    from reachavoid.continuous.control.team_strategy import SavedTeamStrategy

    return SavedTeamStrategy(meta=meta, result=team_result_from_files(meta, path))


def team_result_from_files(meta: dict[str, Any], path: Path) -> Any:
    """The TeamResult of ``strategy.json`` (read as ``meta``, at ``path``) and its data file."""
    from reachavoid.continuous.control.saved import read_saved

    need = ("spec", "data_file", "grid", "tau", "parts", "k", "iterations", "seconds")
    return read_saved(meta, path, need, _result)

def _part(sc: Any, grid: Any, tau: float, pm: dict[str, Any], z: dict[str, np.ndarray], i: int,
          touch: np.ndarray) -> Any:
    from reachavoid.continuous.solve.abstraction import Abstraction
    from reachavoid.continuous.solve.certificates import Guard

    n = grid.size
    gm = pm["guard"]
    guard = Guard((float(gm["centre"][0]), float(gm["centre"][1])), float(gm["rho"]), bool(gm["applicable"]),
                  z[f"defender_time_{i}"].reshape(n), z[f"attacker_time_{i}"].reshape(n), float(gm["margin"]))
    k = int(pm["moves_count"])
    mask = np.unpackbits(z[f"move_mask_{i}"], axis=-1, count=n).astype(bool).reshape(k, n)
    return Abstraction(sc, grid, tau, z[f"stencil_{i}"].reshape(-1, 2), z[f"moves_{i}"].reshape(-1, 2), mask,
                       touch, guard)


def _result(sc: Any, meta: dict[str, Any], z: dict[str, np.ndarray]) -> Any:
    from reachavoid.continuous.solve.abstraction import Grid
    from reachavoid.continuous.solve.game import Solution
    from reachavoid.continuous.solve.team import TeamAbstraction, proxy
    from reachavoid.continuous.solve.team_result import TeamResult

    m, k, tau = meta["grid"], int(meta["k"]), float(meta["tau"])
    if sc.defenders is None or len(sc.defenders) != k or len(meta["parts"]) != k:
        raise ValueError(f"the scenario's defenders do not match k = {k}")
    n = int(m["nx"]) * int(m["ny"])
    bits = {b: np.unpackbits(z[b], count=n).astype(bool) for b in _BITS}
    grid = Grid(float(m["x0"]), float(m["y0"]), float(m["h"]), int(m["nx"]), int(m["ny"]), z["boxes"].reshape(n, 4),
                bits["attacker"], bits["defender"], float(m["scale"]), z["xs"], z["ys"])
    parts = tuple(_part(proxy(sc, i, tau), grid, tau, meta["parts"][i], z, i, bits["touch"]) for i in range(k))
    shape = (n,) * k + (-(-n // 64),)
    win, term = (z[key].astype(np.uint64).reshape(shape) for key in ("win", "terminal"))
    sol = Solution(win, term, int(meta["iterations"]), float(meta["seconds"].get("solve", 0.0)))
    return TeamResult(sc, TeamAbstraction(sc, parts, tau), sol, {key: float(v) for key, v in meta["seconds"].items()})
