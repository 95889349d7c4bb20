"""Resources: refuse, before anything big is allocated, what will not fit the memory or the time.

The models are :mod:`reachavoid.estimate.memmodel` (peak resident memory of ``reachavoid
synth``) and :mod:`reachavoid.estimate.timecost` (its wall time); the default memory
limit is :mod:`reachavoid.common.memlimit`'s. docs/RESOURCES.md has the rules, the
measured points and how close the models come.
"""

from __future__ import annotations

import re

from reachavoid.common.errors import SpecError
from reachavoid.estimate.memmodel import MemoryEstimate, estimate, is_continuous

__all__ = ["MemoryEstimate", "estimate", "available_memory", "parse_size", "require_memory",
           "ResourceLimitError", "estimate_seconds", "require_time"]


class ResourceLimitError(SpecError):
    """The scenario needs more memory or time than the limit: refused before allocating."""


def available_memory() -> int:
    """The default limit in bytes: :func:`reachavoid.common.memlimit.default_limit` of the current readings
    (the smallest of the address-space room, the cgroup room and MemAvailable, less a margin)."""
    from reachavoid.common.memlimit import default_limit, readings

    return default_limit(readings())


_UNITS = {"": 1, "b": 1, "k": 1e3, "kb": 1e3, "m": 1e6, "mb": 1e6, "g": 1e9, "gb": 1e9,
          "t": 1e12, "tb": 1e12, "kib": 2**10, "mib": 2**20, "gib": 2**30, "tib": 2**40}


def parse_size(text: str) -> int:
    """``"8G"``, ``"500MB"``, ``"2.5GiB"`` or bytes -> bytes (SpecError if malformed)."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([a-zA-Z]*)\s*", str(text))
    if not m or m.group(2).lower() not in _UNITS or float(m.group(1)) <= 0:
        raise SpecError(f"--max-memory {text!r}: give a positive size such as 8G, 500M or 2GiB",
                        source="<command line>", field="--max-memory")
    return int(float(m.group(1)) * _UNITS[m.group(2).lower()])


def _gb(x: float) -> str:
    return f"{x / 1e9:.1f} GB" if x >= 1e9 else f"{x / 1e6:.0f} MB"


def _largest_grid(scenario, limit: float, engine: str = "auto") -> int:
    """Largest n such that an n x n grid with the same options fits in ``limit`` (0 if none)."""
    def fits(side: int) -> bool:
        return estimate(scenario.square(side), engine, limit).total <= limit

    lo, hi = 1, 4096
    if not fits(2):
        return 0
    while lo < hi:
        mid = (lo + hi + 1) // 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid - 1)
    return lo


def require_memory(scenario, max_memory: int | str | None = None, source: str = "<command line>",
                   engine: str = "auto") -> MemoryEstimate:
    """Refuse (:class:`ResourceLimitError`) a scenario whose estimate exceeds the limit.

    Parameters
    ----------
    scenario
        The scenario, with the options it will be solved under.
    max_memory
        The limit (bytes, or a size such as ``"8G"``); default :func:`available_memory`.
    source
        Where the scenario comes from (for the message).
    engine
        The engine asked for (``synth --engine``); ``auto`` predicts the choice.
    """
    limit = available_memory() if max_memory is None else (
        parse_size(max_memory) if isinstance(max_memory, str) else int(max_memory))
    est = estimate(scenario, engine, limit)
    if est.total <= limit:
        return est
    if is_continuous(scenario):
        fits = "lower the resolution or the number of defenders"
    else:
        side = _largest_grid(scenario, limit, engine)
        fits = (f"grids up to {side}x{side} fit with defender_moves={scenario.defender_moves}"
                if side else "nothing fits")
    raise ResourceLimitError(
        f"{est.cells} cells need about {_gb(est.total)} (mostly the {est.largest()}), "
        f"more than the {_gb(limit)} limit; {fits} (raise the limit with --max-memory)",
        source=source,
    )


def estimate_seconds(scenario, engine: str = "auto", limit: float | None = None) -> float:
    """Estimated wall seconds of ``reachavoid synth`` (:mod:`reachavoid.estimate.timecost`), before any build."""
    from reachavoid.estimate.timecost import estimate_seconds as seconds

    return seconds(scenario, engine, limit)


def _what_to_change(scenario) -> str:
    if is_continuous(scenario):
        return "a lower --resolution, fewer defenders or a larger --cells-per-period"
    if scenario.defender_moves == "game":
        return "a smaller arena or --defender-moves free"
    return "a smaller arena"


def require_time(scenario, max_time: float | None, source: str = "<command line>",
                 engine: str = "auto") -> float:
    """Refuse (:class:`ResourceLimitError`, one line) a scenario whose time estimate exceeds ``max_time``.

    ``max_time`` is in seconds; ``None`` means no limit (the estimate is still returned).
    """
    est = estimate_seconds(scenario, engine)
    if max_time is not None and est > max_time:
        raise ResourceLimitError(
            f"estimated {est:.3g} s, more than --max-time {max_time:g} s; use {_what_to_change(scenario)}, "
            "or raise --max-time", source=source, field="--max-time")
    return est
