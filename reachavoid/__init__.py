"""reachavoid: symbolic motion planning for the reach-avoid game.

After Shamgah, Karimoddini and Homaifar, "A Symbolic Motion Planning Approach
for the Reach-avoid Problem". The data flow, one module per stage::

    scenario -> partition -> abstraction -> games -> spec -> synthesis
             -> controller -> simulate -> viz / cli
"""

from reachavoid import _quiet  # noqa: F401
from reachavoid.continuous.scenario import ContinuousScenario
from reachavoid.errors import (
    ControlError,
    PartitionError,
    ReachAvoidError,
    RenderError,
    SizeLimitError,
    SpecError,
    VerificationError,
)
from reachavoid.scenario import OPTIONS, Arena, GridArena, PolygonArena, Scenario, load_spec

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

__version__ = "0.1.0"
