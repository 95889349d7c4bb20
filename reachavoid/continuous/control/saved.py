"""The robots' game's saved strategy: the finite game's arrays on disk, the result rebuilt without solving.

:func:`save_continuous` writes two files into a folder:

- ``strategy.json``: ``{"format": FORMAT, "game": "continuous", "scenario": name,
  "spec": ContinuousScenario.to_json(), "data_file": "strategy.npz", ...}`` plus the
  abstraction's scalars (grid origin, cell side, period, the guard's constants);
- ``strategy.npz`` (numpy's compressed archive): every array of the
  :class:`~reachavoid.continuous.solve.abstraction.Abstraction` (cell boxes, the players'
  cell masks and the defender's legal moves as bit arrays, the attacker's stencil,
  the touch vector, the guard certificate's per-cell times) and of the
  :class:`~reachavoid.continuous.solve.game.Solution` (the winning set W and the terminal
  set G, bit-packed (attacker cells, words) as the solver holds them).

:func:`load_continuous` rebuilds the scenario from its fields (validated again) and
the :class:`~reachavoid.continuous.solve.result.ContinuousResult` from the arrays: nothing
is abstracted or solved again, so every query (``winner``, ``defender_action``,
``defender_move``) runs the same code on the same data as in the tool.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError

__all__ = ["FORMAT", "DATA_FILE", "save_continuous", "load_continuous", "result_from_files", "missing_reason"]

#: Format tag of a continuous ``strategy.json``.
FORMAT = "reachavoid-continuous-strategy/1"
DATA_FILE = "strategy.npz"
_BITS = ("attacker", "defender", "touch")  # (cells,) boolean vectors, stored packed


def _arrays(res: Any) -> dict[str, np.ndarray]:
    ab, g = res.abstraction, res.abstraction.grid
    out = {"boxes": g.boxes, "xs": g.xs, "ys": g.ys, "stencil": ab.stencil, "moves": ab.moves,
           "move_mask": np.packbits(ab.move_mask, axis=-1), "win": res.solution.win,
           "terminal": res.solution.terminal, "defender_time": ab.guard.defender_time,
           "attacker_time": ab.guard.attacker_time}
    for name, v in zip(_BITS, (g.attacker, g.defender, ab.touch)):
        out[name] = np.packbits(v)
    return out


def _meta(res: Any) -> dict[str, Any]:
    ab, g, gd = res.abstraction, res.abstraction.grid, res.abstraction.guard
    return {"format": FORMAT, "game": "continuous", "scenario": res.scenario.name,
            "spec": res.scenario.to_json(), "data_file": DATA_FILE,
            "grid": {"x0": g.x0, "y0": g.y0, "h": g.h, "nx": g.nx, "ny": g.ny, "scale": g.scale},
            "tau": ab.tau, "moves_count": len(ab.moves),
            "guard": {"centre": list(gd.centre), "rho": gd.rho, "applicable": bool(gd.applicable),
                      "margin": gd.margin},
            "iterations": res.solution.iterations, "seconds": dict(res.seconds),
            "winning_states": res.winning_count()}


def save_continuous(res: Any, out: Path) -> list[Path]:
    """Write ``strategy.json`` and ``strategy.npz`` of a continuous result into the folder ``out``."""
    from reachavoid.common.staging import atomic_file

    out = Path(out)
    data = out / DATA_FILE
    arrays = _arrays(res)
    atomic_file(data, lambda tmp: _savez(tmp, arrays))
    text = json.dumps(_meta(res), indent=1) + "\n"
    meta = atomic_file(out / "strategy.json", lambda tmp: tmp.write_text(text))
    return [meta, data]


def _savez(tmp: Path, arrays: dict[str, Any]) -> None:
    with open(tmp, "wb") as fd:  # a file object: numpy would append ".npz" to a name
        np.savez_compressed(fd, **arrays)


def missing_reason(path: Path) -> str:
    """Why there is no ``strategy.json`` at ``path``: not synthesized (or an older synth's folder)."""
    return "no saved strategy here (run `reachavoid synth` first; it writes strategy.json)"


def load_continuous(meta: dict[str, Any], path: Path) -> Any:
    """The :class:`reachavoid.continuous.control.strategy.SavedContinuousStrategy` of a loaded ``strategy.json``."""
    from reachavoid.continuous.control.strategy import SavedContinuousStrategy

    return SavedContinuousStrategy(meta=meta, result=result_from_files(meta, path))


def result_from_files(meta: dict[str, Any], path: Path) -> Any:
    """The ContinuousResult of ``strategy.json`` (read as ``meta``, at ``path``) and its data file."""
    return read_saved(meta, path, ("spec", "data_file", "grid", "tau", "guard", "iterations", "seconds"), _result)


def read_saved(meta: dict[str, Any], path: Path, need: tuple[str, ...], build: Any) -> Any:
    """``build(scenario, meta, arrays)`` from a saved continuous strategy (one defender or a team),
    every damage (a missing key, a scenario that does not load, a bad data file) one SpecError."""
    from reachavoid.continuous.model.scenario import ContinuousScenario

    src = str(path)
    missing = [k for k in need if k not in meta]
    if missing:
        raise SpecError(f"a damaged saved strategy: missing {', '.join(missing)}; run `reachavoid synth` "
                        "again", source=src)
    try:
        sc = ContinuousScenario(**meta["spec"])
    except (SpecError, TypeError) as exc:
        raise SpecError(f"a damaged saved strategy: its scenario does not load ({exc})", source=src,
                        field="spec") from None
    data = path.with_name(str(meta["data_file"]))
    try:
        with np.load(data, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise SpecError("the data file is missing (synth writes it beside strategy.json)",
                        source=str(data)) from None
    except Exception as exc:  # numpy's reader raises what it meets; all of it means a bad file
        raise SpecError(f"cannot read the data file: {exc}", source=str(data)) from None
    try:
        return build(sc, meta, arrays)
    except (KeyError, ValueError, TypeError, IndexError) as exc:
        raise SpecError(f"a damaged data file: {exc!r}; run `reachavoid synth` again",
                        source=str(data)) from None

def _result(sc: Any, meta: dict[str, Any], z: dict[str, np.ndarray]) -> Any:
    from reachavoid.continuous.solve.abstraction import Abstraction, Grid
    from reachavoid.continuous.solve.certificates import Guard
    from reachavoid.continuous.solve.game import Solution
    from reachavoid.continuous.solve.result import ContinuousResult

    m = meta["grid"]
    n = int(m["nx"]) * int(m["ny"])
    bits = {k: np.unpackbits(z[k], count=n).astype(bool) for k in _BITS}
    grid = Grid(float(m["x0"]), float(m["y0"]), float(m["h"]), int(m["nx"]), int(m["ny"]),
                z["boxes"].reshape(n, 4), bits["attacker"], bits["defender"], float(m["scale"]),
                z["xs"], z["ys"])
    gm = meta["guard"]
    guard = Guard((float(gm["centre"][0]), float(gm["centre"][1])), float(gm["rho"]), bool(gm["applicable"]),
                  z["defender_time"].reshape(n), z["attacker_time"].reshape(n), float(gm["margin"]))
    k = int(meta["moves_count"])
    mask = np.unpackbits(z["move_mask"], axis=-1, count=n).astype(bool).reshape(k, n)
    ab = Abstraction(sc, grid, float(meta["tau"]), z["stencil"].reshape(-1, 2),
                     z["moves"].reshape(-1, 2), mask, bits["touch"], guard)
    words = -(-n // 64)
    win, term = (z[k].astype(np.uint64).reshape(n, words) for k in ("win", "terminal"))
    sol = Solution(win, term, int(meta["iterations"]), float(meta["seconds"].get("solve", 0.0)))
    return ContinuousResult(sc, ab, sol, {k: float(v) for k, v in meta["seconds"].items()})
