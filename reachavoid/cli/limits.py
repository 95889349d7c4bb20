"""``--max-memory`` and ``--max-time``: the resource options of every command that solves.

The estimates and refusals are :mod:`reachavoid.estimate.resources`; the running deadline is
:mod:`reachavoid.common.abort`. ``sweep`` takes the same two options per case.
"""

from __future__ import annotations

import argparse
import math

__all__ = ["seconds", "add_limit_options"]


def seconds(text: str) -> float:
    """argparse type of ``--max-time``: a positive, finite number of seconds."""
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}")
    return v


def add_limit_options(p: argparse.ArgumentParser, per_case: bool = False) -> None:
    """Add ``--max-memory`` and ``--max-time`` (for a sweep: limits of each case)."""
    if per_case:
        memory = "refuse the sweep before any case runs if a case is estimated to need more (e.g. 8G)"
        time = ("refuse the sweep before any case runs if a case is estimated to take longer, and kill "
                "an attempt that runs longer (the default of --task-timeout)")
    else:
        memory = ("refuse scenarios estimated to need more (e.g. 8G; default: the smallest of "
                  "the available memory, `ulimit -v` and a cgroup memory limit)")
        time = ("refuse a scenario estimated to take longer, and stop (exit 2, nothing written) when "
                "the command has run this long, start-up included (default: no limit)")
    p.add_argument("--max-memory", metavar="SIZE", help=memory)
    p.add_argument("--max-time", dest="max_time", metavar="SECONDS", type=seconds, help=time)
