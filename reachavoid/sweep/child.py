"""One attempt of one case, in a process of its own (forked by :mod:`reachavoid.sweep.zygote`).

:func:`attempt` runs the kind's ``run(scenario, **options)`` on
``pickle((kind name, scenario, options))``
and returns ``{"ok": true, "record": {...}}`` or ``{"ok": false, "retry":
bool, "reason": "..."}``. The record gets ``peak_rss_mb``, the peak resident
memory of the attempt's process (:func:`resource.getrusage`; a forked
process starts from its fork server's, the imports).
"""

from __future__ import annotations

import os
import pickle
import sys
from typing import IO, Any

__all__ = ["attempt", "die_with_parent", "read_request", "write_request"]


def die_with_parent(parent: int) -> None:
    """Ask the kernel (Linux) to kill this process when its parent dies; exit if it already has."""
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        pr_set_pdeathsig = 1
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def _peak_rss_mb() -> float:
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1024 if sys.platform != "darwin" else peak / 2**20  # KiB on Linux, bytes on macOS


def attempt(payload: bytes) -> dict[str, Any]:
    """Run one request; never raises (a failure is an answer)."""
    import traceback

    from reachavoid.common.errors import ReachAvoidError
    from reachavoid.sweep.kinds import kind_named, resolve

    try:
        kind_name, scenario, options = pickle.loads(payload)
        record = resolve(kind_named(kind_name).run)(scenario, **options)
    except ReachAvoidError as exc:  # a result of the input: running it again gives the same
        return {"ok": False, "retry": False, "reason": f"{type(exc).__name__}: {exc}"}
    except MemoryError:
        return {"ok": False, "retry": True, "reason": "MemoryError: out of memory"}
    except Exception as exc:  # a bug, or a library failing: report it, with the traceback on stderr
        traceback.print_exc()
        return {"ok": False, "retry": True, "reason": f"{type(exc).__name__}: {exc}"}
    record["peak_rss_mb"] = _peak_rss_mb()
    return {"ok": True, "record": record}


def write_request(stream: IO[bytes], kind: str, scenario: Any, options: dict[str, Any]) -> None:
    """Send one request: an 8-byte big-endian length and the pickle."""
    payload = pickle.dumps((kind, scenario, options))
    stream.write(len(payload).to_bytes(8, "big") + payload)
    stream.flush()


def read_request(stream: IO[bytes]) -> bytes | None:
    """One request's payload, or None at the end of the input."""
    head = stream.read(8)
    if len(head) < 8:
        return None
    return stream.read(int.from_bytes(head, "big"))
