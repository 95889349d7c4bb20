"""Spec files: execute a ``specs/*.py`` file and return the scenario it binds.

A spec file is plain Python that binds a module-level ``scenario``: a grid
:class:`~reachavoid.grid.model.scenario.Scenario` (one defender or a team) or a
:class:`~reachavoid.continuous.model.scenario.ContinuousScenario`. Errors in the
file become one :class:`~reachavoid.common.errors.SpecError` naming the file and line.
"""

from __future__ import annotations

import traceback
from dataclasses import replace
from pathlib import Path
from typing import Any

from reachavoid.common.errors import SpecError
from reachavoid.grid.model.scenario import Scenario

__all__ = ["load_module", "load_spec"]


def load_module(path: str | Path) -> dict[str, Any]:
    """Execute a spec file and return its namespace; errors become :class:`SpecError`."""
    p = Path(path)
    src = str(p)
    if not p.is_file():
        raise SpecError("no such spec file (give a path like specs/example1.py)", source=src)
    try:
        code = compile(p.read_text(), src, "exec")
    except SyntaxError as exc:
        raise SpecError(f"syntax error at line {exc.lineno}: {exc.msg}", source=src) from None
    except UnicodeDecodeError:
        raise SpecError("not a text file (a spec is Python source in UTF-8)", source=src) from None
    except ValueError as exc:  # e.g. null bytes in a binary file
        raise SpecError(f"not Python source: {exc}", source=src) from None
    except OSError as exc:
        raise SpecError(f"cannot read the spec file: {exc.strerror or exc}", source=src) from None
    namespace: dict[str, Any] = {"__file__": src, "__name__": f"reachavoid_spec_{p.stem}"}
    try:
        exec(code, namespace)
    except SpecError as exc:
        raise exc.located(src) from None
    except Exception as exc:  # user code failed: report where, without a traceback
        tb = traceback.extract_tb(exc.__traceback__)
        line = next((f.lineno for f in reversed(tb) if f.filename == src), None)
        at = f" at line {line}" if line else ""
        raise SpecError(f"{type(exc).__name__}{at}: {exc}", source=src) from None
    return namespace


def load_spec(path: str | Path, max_memory: int | str | None = None) -> Any:
    """Load the ``scenario`` of a spec file, named after the file, and validate its cells.

    The result is a :class:`Scenario` (grid or polygon cells) or a
    :class:`reachavoid.continuous.ContinuousScenario` (the robots' game, whose size
    is bounded by its ``resolution``). For a :class:`Scenario`, before the cells are
    built, the memory it needs is estimated
    (:func:`reachavoid.estimate.resources.require_memory`); a scenario that does not fit
    in ``max_memory`` (default: the available memory) is refused with a
    :class:`~reachavoid.estimate.resources.ResourceLimitError`.
    """
    ns = load_module(path)
    src = str(path)
    sc = ns.get("scenario")
    from reachavoid.continuous.model.scenario import ContinuousScenario

    if isinstance(sc, ContinuousScenario):
        return replace(sc, name=Path(path).stem)
    if not isinstance(sc, Scenario):
        raise SpecError(
            "the file must bind a module-level `scenario = Scenario(...)` or `ContinuousScenario(...)`",
            source=src, field="scenario",
        )
    sc = replace(sc, name=Path(path).stem)
    from reachavoid.estimate.resources import require_memory
    from reachavoid.grid.model.partition import (
        build_partition,  # validates cells, target, initial sets
    )

    require_memory(sc, max_memory, source=src)

    try:
        part = build_partition(sc)
        if sc.assumptions or sc.guarantees:
            from reachavoid.grid.model.formulas import check_cells, scenario_formulas

            check_cells(scenario_formulas(sc), part)
    except SpecError as exc:
        raise exc.located(src) from None
    return sc

