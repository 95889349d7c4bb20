"""One attempt of one case, in a fresh process: ``python -m reachavoid.sweep.child PARENT_PID``.

Reads ``pickle((kind name, scenario))`` from standard input, runs the kind's
``run`` and writes one JSON line to standard output: ``{"ok": true, "record":
{...}}`` or ``{"ok": false, "retry": bool, "reason": "..."}``. Whatever the
libraries print goes to standard error instead, so the JSON line is the only
output. The record gets ``peak_rss_mb`` (this process's peak resident memory,
from :func:`resource.getrusage`, imports included).

On Linux the process asks the kernel to kill it when its parent (the Dask
worker) dies, so a killed or restarted worker never leaves a case running.
"""

from __future__ import annotations

import json
import os
import pickle
import sys
from typing import Any

__all__ = ["main"]


def _die_with_parent(parent: int) -> None:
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


def _attempt(payload: bytes) -> dict[str, Any]:
    from reachavoid.errors import ReachAvoidError
    from reachavoid.sweep.kinds import kind_named, resolve

    kind_name, scenario = pickle.loads(payload)
    try:
        record = resolve(kind_named(kind_name).run)(scenario)
    except ReachAvoidError as exc:  # a result of the input: running it again gives the same
        return {"ok": False, "retry": False, "reason": f"{type(exc).__name__}: {exc}"}
    except MemoryError:
        return {"ok": False, "retry": True, "reason": "MemoryError: out of memory"}
    record["peak_rss_mb"] = _peak_rss_mb()
    return {"ok": True, "record": record}


def main(argv: list[str]) -> int:
    _die_with_parent(int(argv[0]))
    out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # library output goes to stderr; stdout carries only the answer
    answer = _attempt(sys.stdin.buffer.read())
    out.write(json.dumps(answer) + "\n")
    out.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
