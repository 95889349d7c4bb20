"""reachavoid: symbolic motion planning for the reach-avoid game.

After Shamgah, Karimoddini and Homaifar, "A Symbolic Motion Planning Approach
for the Reach-avoid Problem". The data flow, one module per stage::

    scenario -> partition -> abstraction -> games -> spec -> synthesis
             -> controller -> simulate -> viz / cli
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
    "load_spec",
]


def __getattr__(name: str):
    """``reachavoid.load_strategy`` is :func:`reachavoid.grid.control.export.load_strategy`, imported on first use."""
    if name == "load_strategy":
        from reachavoid.grid.control.export import load_strategy

        return load_strategy
    raise AttributeError(f"module 'reachavoid' has no attribute {name!r}")

__version__ = "0.1.0"
