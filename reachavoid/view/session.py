"""The viewer's state: the scenario being viewed, its model (solved in the background), its edits.

A :class:`Session` holds one scenario at a time. :meth:`Session.edit` validates the
changed fields at once (the scenario's own checks, and the cells for a grid) and starts
solving the new scenario in a thread; until it is solved, :meth:`Session.model` raises
:class:`NotReady` (the page shows "solving" and asks again). Queries to a model are
serialized: a CUDD manager is not shared between threads.
"""

from __future__ import annotations

import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from reachavoid.common.errors import ReachAvoidError, SpecError
from reachavoid.view.common import RequestError

__all__ = ["NotReady", "Session", "make_model", "GRID_FIELDS", "CONTINUOUS_FIELDS"]

#: The fields a grid scenario's edit may change (``obstacles`` are the arena's).
GRID_FIELDS = ("target", "attacker", "defender", "attackers", "defenders", "obstacles", "objective",
               "capture", "defender_moves", "neighbours", "stay", "game_stay")
#: The fields a continuous scenario's edit may change.
CONTINUOUS_FIELDS = ("target", "target_radius", "attacker", "defender", "defenders", "obstacles",
                     "attacker_speed", "defender_speed", "defender_speeds", "capture_radius",
                     "resolution", "cells_per_period", "speed_bound")


class NotReady(Exception):
    """The scenario is still being solved (or its solving failed: ``error``)."""

    def __init__(self, error: str | None = None) -> None:
        super().__init__(error or "solving")
        self.error = error


class ArenaModel:
    """A grid scenario the viewer draws but does not solve (several attackers)."""

    kind = "grid-arena"

    def __init__(self, sc: Any) -> None:
        from reachavoid.grid.model.partition import build_partition
        from reachavoid.view.grid_model import _scene

        self.sc, self.scene = sc, _scene(sc, build_partition(sc))

    def describe(self) -> dict[str, Any]:
        return {**self.scene, "kind": self.kind, "attacker": self.sc.attackers[0][0],
                "attackers": [a[0] for a in self.sc.attackers], "defenders": [d[0] for d in self.sc.defenders],
                "playable": False, "automaton": False,
                "not_playable": "several attackers: the viewer draws the arena only; `reachavoid synth` "
                                "computes the exact value and the assignment bound"}

    def region(self, req: dict[str, Any]) -> dict[str, Any]:
        raise RequestError("several attackers: no region slice (see `reachavoid synth`)", field="region")

    step = region


def make_model(sc: Any) -> Any:
    """The model of a scenario, solved: grid, grid team, several attackers, or the robots' game."""
    from reachavoid.continuous.model.scenario import ContinuousScenario

    if isinstance(sc, ContinuousScenario):
        from reachavoid.view.continuous_model import ContinuousModel

        return ContinuousModel(sc)
    if sc.attackers is not None and len(sc.attackers) > 1:
        return ArenaModel(sc)
    from reachavoid.view.grid_model import GridModel, GridTeamModel

    return GridTeamModel(sc) if sc.defenders is not None or sc.attackers is not None else GridModel(sc)


def _tuples(v: Any) -> Any:
    """JSON lists as tuples, recursively (the scenarios' points and polygons)."""
    return tuple(_tuples(x) for x in v) if isinstance(v, list) else v


def edited(sc: Any, changes: Any) -> Any:
    """``sc`` with the changed fields, validated (a :class:`SpecError` names the field)."""
    from reachavoid.continuous.model.scenario import ContinuousScenario

    cont = isinstance(sc, ContinuousScenario)
    allowed = CONTINUOUS_FIELDS if cont else GRID_FIELDS
    if not isinstance(changes, dict) or not changes:
        raise RequestError('must be an object {"field": value, ...}', field="changes")
    bad = sorted(set(changes) - set(allowed))
    if bad:
        raise RequestError(f"cannot edit {', '.join(bad)}; editable: {', '.join(allowed)}", field=bad[0])
    ch = {k: _tuples(v) for k, v in changes.items()}
    if not cont and "obstacles" in ch:
        ch["arena"] = replace(sc.arena, obstacles=ch.pop("obstacles"))
    try:
        new = replace(sc, **ch)
    except TypeError as exc:
        raise RequestError(f"invalid value: {exc}", field="changes") from None
    if not cont:
        from reachavoid.grid.model.partition import build_partition

        build_partition(new)  # the cells, the target and the starts exist
    return new


class Session:
    """The scenario on view and its model (module docstring)."""

    def __init__(self, sc: Any, origin: str, save_dir: Path) -> None:
        self.origin, self.save_dir = origin, save_dir
        self.written: set[Path] = set()
        self.lock = threading.Lock()  # the model's queries, one at a time
        self._state = threading.Lock()
        self.generation, self.scenario = 0, sc
        self._model: Any = None
        self._error: str | None = None
        self.seconds: float | None = None
        self._solve_async(sc)

    def _solve_async(self, sc: Any) -> None:
        with self._state:
            self.generation += 1
            gen, self.scenario, self._model, self._error = self.generation, sc, None, None
        threading.Thread(target=self._solve, args=(sc, gen), name="reachavoid-view-solve", daemon=True).start()

    def _solve(self, sc: Any, gen: int) -> None:
        t0 = time.perf_counter()
        model: Any = None
        error: str | None = None
        try:
            model = make_model(sc)
        except (SpecError, ReachAvoidError, ValueError, MemoryError) as exc:
            error = f"{type(exc).__name__}: {exc}"
        with self._state:
            if gen == self.generation:
                self._model, self._error, self.seconds = model, error, time.perf_counter() - t0
        if model is not None and hasattr(model, "warm"):  # after the model is served
            model.warm()

    def model(self) -> Any:
        """The solved model, or :class:`NotReady`."""
        with self._state:
            if self._model is None:
                raise NotReady(self._error)
            return self._model

    def status(self) -> dict[str, Any]:
        """``{"status": "solving" | "ready" | "failed", "generation", ...}`` with the scene when ready."""
        with self._state:
            out: dict[str, Any] = {"generation": self.generation, "name": self.scenario.name}
            model, error = self._model, self._error
        if error is not None:
            return {**out, "status": "failed", "error": error}
        if model is None:
            return {**out, "status": "solving"}
        with self.lock:
            scene = model.describe()
        from reachavoid.view.common import LEGEND

        return {**out, "status": "ready", "seconds": self.seconds, "scene": scene,
                "editable": self.editable(), "choices": self.choices(), "legend": LEGEND}

    def choices(self) -> dict[str, list[Any]]:
        """The valid values of the editable fields that have a fixed set of them."""
        from reachavoid.continuous.model.scenario import ContinuousScenario
        from reachavoid.grid.model.scenario import OPTIONS

        if isinstance(self.scenario, ContinuousScenario):
            return {"speed_bound": ["disk", "box"]}
        return {k: list(v) for k, v in OPTIONS.items() if k in GRID_FIELDS}

    def editable(self) -> dict[str, Any]:
        """The editable fields and their values (JSON)."""
        from reachavoid.continuous.model.scenario import ContinuousScenario

        sc = self.scenario
        names = CONTINUOUS_FIELDS if isinstance(sc, ContinuousScenario) else GRID_FIELDS
        vals = {k: (sc.arena.obstacles if k == "obstacles" and not isinstance(sc, ContinuousScenario)
                    else getattr(sc, k)) for k in names}
        return {k: v for k, v in vals.items() if v is not None or k in ("defender", "defenders")}

    def edit(self, changes: Any) -> dict[str, Any]:
        """Validate the changes now, solve the new scenario in the background."""
        new = edited(self.scenario, changes)
        self._solve_async(new)
        return {"status": "solving", "generation": self.generation}

    def save(self, name: Any) -> dict[str, Any]:
        """Write the current scenario as ``<save_dir>/<name>.py``."""
        from reachavoid.view.specfile import write_spec

        path = write_spec(self.scenario, self.save_dir, name, self.origin, self.written)
        return {"saved": str(path)}
