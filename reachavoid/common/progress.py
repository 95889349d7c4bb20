"""A progress line for the long stages a user waits on (stderr, terminals only).

The command line turns it on (:func:`shown`) around the work of one command;
the stages that can take long call :func:`tick` (cheap when it is off). The
line is rewritten in place at most ``RATE`` times a second and cleared (:func:`clear`)
when a stage that ticks ends and when the command's work ends. It is never shown when stderr is not a terminal, nor with
``--quiet`` or ``--json``; nothing that is printed or written depends on it.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["shown", "tick", "expect", "clear", "RATE"]

#: Most rewrites of the line per second.
RATE = 4.0

_state: dict = {"on": False, "last": 0.0, "width": 0, "t0": 0.0, "expected": None}


def _now() -> float:
    return time.perf_counter()


@contextmanager
def shown(quiet: bool) -> Iterator[None]:
    """Show progress lines inside the block when stderr is a terminal and not ``quiet``; clear at the end."""
    on = not quiet and sys.stderr.isatty()
    before = dict(_state)
    _state.update(on=on, last=0.0, width=0, t0=_now(), expected=None)
    try:
        yield
    finally:
        clear()
        _state.update(before)


def tick(text: str) -> None:
    """Show ``text`` (one short line) if the line is on and was not rewritten in the last 1/RATE s."""
    if not _state["on"]:
        return
    now = _now()
    if now - _state["last"] < 1.0 / RATE:
        return
    _state["last"] = now
    line = f"  {text}, {now - _state['t0']:.0f} s"
    if _state["expected"] is not None:
        line += f" (about {_state['expected']:.2g} s estimated)"
    pad = max(0, _state["width"] - len(line))
    sys.stderr.write("\r" + line + " " * pad)
    sys.stderr.flush()
    _state["width"] = len(line)


def expect(seconds: float) -> None:
    """The whole command's estimated time (:func:`reachavoid.estimate.resources.estimate_seconds`), shown with each line."""
    _state["expected"] = float(seconds)


def clear() -> None:
    """Erase the line if one was shown."""
    if _state["on"] and _state["width"]:
        sys.stderr.write("\r" + " " * _state["width"] + "\r")
        sys.stderr.flush()
        _state["width"] = 0
