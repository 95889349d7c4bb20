"""Which scenario types a sweep can run, and how: one small dispatch table.

A *kind* names three things by ``"module:attribute"`` path, so that nothing
heavy is imported until it is used:

- ``scenario``: the class of the sweep file's ``base``;
- ``apply``: ``apply(base, case) -> scenario``, run in the client when the
  sweep file is loaded; it validates the case and raises
  :class:`~reachavoid.common.errors.SpecError` naming the bad field;
- ``run``: ``run(scenario, **options) -> dict`` (options: ``query``, for kinds that take it), run in a process forked for the attempt; it
  runs the whole pipeline of one case and returns a flat record of JSON
  scalars (verdict, counts, sizes, times, the check's outcome).

To sweep another scenario type, write a module with ``apply`` and ``run``
(see :mod:`reachavoid.sweep.grid`) and add one :class:`Kind` to
:data:`KINDS`, e.g. ``Kind("continuous", "reachavoid.continuous:ContinuousScenario",
"reachavoid.sweep.continuous:apply_case", "reachavoid.sweep.continuous:run_case",
preload=(...))``, where ``preload`` lists the modules its ``run`` imports.
The plots read two keys of the record: ``realizable`` (the verdict, bool) and
``winning_share`` (in [0, 1]); every other key becomes a column of the table.
A kind whose scenario module is not installed is skipped.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

__all__ = ["Kind", "KINDS", "kind_of", "kind_named", "resolve"]


@dataclass(frozen=True)
class Kind:
    """A scenario type a sweep can run (see the module docstring)."""

    name: str
    scenario: str
    apply: str
    run: str
    #: Modules a worker's fork server imports once, so that attempts do not (the pipeline).
    preload: tuple[str, ...] = ()
    #: Whether ``run`` takes ``query``: start pairs (xa, ya, xd, yd) to certify in every case.
    query: bool = False


#: The kinds, tried in order; the first whose scenario class matches the base wins.
KINDS: tuple[Kind, ...] = (
    Kind("grid", "reachavoid.grid.model.scenario:Scenario",
         "reachavoid.sweep.grid:apply_case", "reachavoid.sweep.grid:run_case",
         preload=("reachavoid.sweep.grid", "reachavoid.grid.solve.synthesis", "reachavoid.grid.check.verify")),
    Kind("continuous", "reachavoid.continuous.model.scenario:ContinuousScenario",
         "reachavoid.sweep.continuous:apply_case", "reachavoid.sweep.continuous:run_case",
         preload=("reachavoid.sweep.continuous", "reachavoid.continuous", "reachavoid.cli.continuous"),
         query=True),
)


def resolve(path: str) -> Any:
    """The attribute named by ``"module:attribute"`` (imports the module)."""
    module, _, attr = path.partition(":")
    return getattr(importlib.import_module(module), attr)


def kind_of(base: Any) -> Kind | None:
    """The kind of a sweep's base scenario, or ``None`` if no kind takes it."""
    for kind in KINDS:
        try:
            cls = resolve(kind.scenario)
        except (ImportError, AttributeError):
            continue
        if isinstance(base, cls):
            return kind
    return None


def kind_named(name: str) -> Kind:
    """The kind called ``name`` (``KeyError`` if there is none)."""
    for kind in KINDS:
        if kind.name == name:
            return kind
    raise KeyError(name)


def type_names() -> str:
    """The scenario classes of every kind, for error messages."""
    return ", ".join(k.scenario.rpartition(":")[2] for k in KINDS)
