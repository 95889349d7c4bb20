"""reachavoid: symbolic motion planning for the reach-avoid game.

After Shamgah, Karimoddini and Homaifar, "A Symbolic Motion Planning Approach
for the Reach-avoid Problem". Each game is a package with one sub-package per
stage (docs/ARCHITECTURE.md)::

    grid/        model -> solve -> check -> control -> report
    continuous/  model -> solve ->          control -> report
    teams/       model -> solve -> check -> control -> report

``__all__`` is the public API: the scenarios and their loader, the three solvers,
the grid game's independent check, saved strategies and the errors. The solvers
and ``load_strategy`` are imported on first use (they bring CUDD, omega or shapely).
"""

from reachavoid.common import quiet as _quiet  # noqa: F401
from reachavoid.common.errors import (
    ControlError,
    PartitionError,
    ReachAvoidError,
    RenderError,
    SizeLimitError,
    SpecError,
    VerificationError,
)
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.grid.model.scenario import OPTIONS, Arena, GridArena, PolygonArena, Scenario
from reachavoid.specfile import load_spec

__all__ = [
    "Arena",
    "ContinuousScenario",
    "ControlError",
    "GridArena",
    "OPTIONS",
    "PartitionError",
    "PolygonArena",
    "ReachAvoidError",
    "RenderError",
    "Scenario",
    "SizeLimitError",
    "SpecError",
    "VerificationError",
    "check",
    "load_spec",
    "load_strategy",
    "solve_continuous",
    "synthesize",
    "synthesize_team",
]

#: The lazily imported names: where each one lives.
_LAZY = {
    "check": "reachavoid.grid.check.verify",
    "load_strategy": "reachavoid.grid.control.export",
    "solve_continuous": "reachavoid.continuous.solve.result",
    "synthesize": "reachavoid.grid.solve.synthesis",
    "synthesize_team": "reachavoid.teams.solve.engine",
}


def __getattr__(name: str):
    """The names of :data:`_LAZY`, imported from their modules on first use."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'reachavoid' has no attribute {name!r}")

__version__ = "0.1.0"
