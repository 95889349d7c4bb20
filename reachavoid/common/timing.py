"""The wall time of the whole command: from the start of the process, not of ``main``.

On Linux the start is read from ``/proc/self/stat`` (field 22, in clock ticks
since boot) and ``/proc/uptime``; elsewhere it is the first import of this
module, which the command line does before anything heavy.
"""

from __future__ import annotations

import os
import time

__all__ = ["process_age", "Clock"]

_IMPORTED = time.perf_counter()


def process_age() -> float:
    """Seconds since this process started (10 ms resolution on Linux)."""
    try:
        with open("/proc/self/stat") as fh:
            stat = fh.read()
        with open("/proc/uptime") as fh:
            uptime = float(fh.read().split()[0])
        ticks = int(stat.rsplit(")", 1)[1].split()[19])
        age = uptime - ticks / os.sysconf("SC_CLK_TCK")
        if age >= 0:
            return max(age, time.perf_counter() - _IMPORTED)
    except (OSError, ValueError, IndexError):
        pass
    return time.perf_counter() - _IMPORTED


class Clock:
    """Stages of one command; :meth:`stages` adds ``startup`` and ``other`` so they sum to the total."""

    def __init__(self) -> None:
        self.startup = process_age()
        self.t0 = time.perf_counter()
        self.parts: dict[str, float] = {}

    def add(self, name: str, seconds: float) -> None:
        self.parts[name] = self.parts.get(name, 0.0) + seconds

    def total(self) -> float:
        return self.startup + time.perf_counter() - self.t0

    def stages(self) -> tuple[dict[str, float], float]:
        """``({"startup": ..., stage: ..., "other": ...}, total)``."""
        total = self.total()
        out = {"startup": self.startup, **self.parts}
        out["other"] = max(0.0, total - sum(out.values()))
        return out, total
