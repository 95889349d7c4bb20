"""What a team check established (both checks report it)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TeamCheck:
    """What was checked: ``method`` is 'explicit' or 'symbolic'."""

    method: str
    states: int
    transitions: int
    strategy_checked: bool
    counter_checked: bool
