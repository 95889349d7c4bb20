"""The Dask task: one attempt of one case, in a subprocess of the worker.

Every attempt runs in a fresh process (:mod:`reachavoid.sweep.child`): a
Dask worker cannot stop a task thread that hangs, but it can kill a process,
so ``timeout`` is enforced here with :func:`subprocess.run`; the process's
peak memory is the case's own, not the worker's; and a crash of the
pipeline (a segmentation fault in a native library, the kernel's
out-of-memory killer) fails this attempt instead of the worker. The task
never raises for a failed attempt: it returns ``{"ok": False, "retry": ...,
"reason": ...}``, and the client decides whether to retry. A worker that dies
itself is reported by Dask to the client (``KilledWorker``).
"""

from __future__ import annotations

import json
import os
import pickle
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["run_attempt", "STDERR_TAIL"]

#: Characters of a failed attempt's standard error kept in its reason.
STDERR_TAIL = 400


def _env() -> dict[str, str]:
    """The worker's environment, with this reachavoid first on the child's path."""
    import reachavoid

    root = str(Path(reachavoid.__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


def _failure(proc: subprocess.CompletedProcess[bytes]) -> str:
    tail = proc.stderr.decode(errors="replace").strip()[-STDERR_TAIL:]
    last = tail.splitlines()[-1] if tail else ""
    if proc.returncode < 0:
        try:
            name = signal.Signals(-proc.returncode).name
        except ValueError:
            name = str(-proc.returncode)
        return f"case process killed by signal {name}" + (f" ({last})" if last else "")
    return f"case process exited with status {proc.returncode}" + (f": {last}" if last else "")


def run_attempt(kind: str, scenario: Any, timeout: float | None) -> dict[str, Any]:
    """Run one case in a subprocess; the child's answer plus where and how long it ran."""
    cmd = [sys.executable, "-m", "reachavoid.sweep.child", str(os.getpid())]
    t0 = time.perf_counter()
    where = {"host": socket.gethostname(), "worker_pid": os.getpid()}
    try:
        proc = subprocess.run(cmd, input=pickle.dumps((kind, scenario)), capture_output=True,
                              timeout=timeout, env=_env(), check=False)
    except subprocess.TimeoutExpired:
        return {"ok": False, "retry": True, "reason": f"timed out after {timeout:g} s", **where}
    wall = time.perf_counter() - t0
    answer: dict[str, Any] | None = None
    lines = proc.stdout.decode(errors="replace").strip().splitlines()
    if proc.returncode == 0 and lines:
        try:
            answer = json.loads(lines[-1])
        except json.JSONDecodeError:
            answer = None
    if answer is None:
        answer = {"ok": False, "retry": True, "reason": _failure(proc)}
    answer.update(where)
    answer["time_task"] = wall
    return answer
