"""The progress line of a sweep on a terminal: done, failed, running, rate, time left."""

from __future__ import annotations

from typing import TextIO

from reachavoid.sweep.load import Case
from reachavoid.sweep.runner import Counts

__all__ = ["ProgressLine", "eta"]


def eta(seconds: float) -> str:
    """``1 h 02 min``, ``3 min 05 s`` or ``42 s``."""
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600} h {s % 3600 // 60:02d} min"
    if s >= 60:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s} s"


class ProgressLine:
    """Rewrites one line of ``stream`` (only if it is a terminal); ``skipped`` cases were done before."""

    def __init__(self, stream: TextIO, total: int, skipped: int):
        self.stream = stream
        self.total = total
        self.skipped = skipped
        self.active = stream.isatty()

    def text(self, c: Counts) -> str:
        settled = c.ok + c.failed
        rate = settled / c.elapsed if c.elapsed > 0 else 0.0
        left = f"ETA {eta(c.remaining / rate)}" if rate > 0 else "ETA -"
        done = self.skipped + settled
        return (f"sweep: {done}/{self.total} done, {c.failed} failed, {c.running} running, "
                f"{rate * 60:.1f} cases/min, {left}")

    def __call__(self, c: Counts) -> None:
        if self.active:
            self.stream.write("\r" + self.text(c).ljust(78))
            self.stream.flush()

    def failed_attempt(self, case: Case, reason: str, retrying: bool) -> None:
        """One line per failed attempt (above the progress line on a terminal)."""
        then = "retrying" if retrying else "recorded as failed"
        self.close()
        self.stream.write(f"  case {case.index} ({case.key}): {reason}; {then}\n")
        self.stream.flush()

    def close(self) -> None:
        if self.active:
            self.stream.write("\r" + " " * 78 + "\r")
            self.stream.flush()
