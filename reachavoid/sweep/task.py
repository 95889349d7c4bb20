"""The Dask task: one attempt of one case, in a process of its own forked on the worker.

A Dask worker cannot stop a task thread that hangs, but it can kill a
process. So each worker thread keeps a fork server
(:mod:`reachavoid.sweep.zygote`, started on first use) and every attempt runs
in a fresh process forked from it: it starts without paying the imports
again, ``timeout`` is enforced by killing it, its peak memory is its own, and
a crash of the pipeline (a segmentation fault in a native library, the
kernel's out-of-memory killer) fails this attempt, not the worker. A fork
server that dies is replaced by a new one at the next attempt.

The task never raises for a failed attempt: it returns ``{"ok": False,
"retry": ..., "reason": ...}``, and the client decides whether to retry. A
worker that dies itself is reported by Dask to the client (``KilledWorker``).
The timeout counts from the task's start, so it includes starting the fork
server on a worker's first attempt.
"""

from __future__ import annotations

import atexit
import json
import os
import selectors
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from reachavoid.sweep.child import write_request

__all__ = ["run_attempt", "prestart", "STDERR_TAIL", "GRACE"]

#: Characters of a fork server's standard error kept in a failure's reason.
STDERR_TAIL = 400
#: Seconds the fork server has to report an attempt it was told to kill.
GRACE = 30.0

_LOCAL = threading.local()
#: A fork server started ahead of the first attempt (:func:`prestart`), taken by the first thread that needs one.
_SPARE: list[_Server] = []
_SPARE_LOCK = threading.Lock()


def _env() -> dict[str, str]:
    """The fork server's environment: the worker's, single-threaded BLAS, this reachavoid first on the path."""
    root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = "1"  # no BLAS thread pools in the fork server: a process that forks has one thread
    env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


class _Server:
    """One fork server and the lines it has written but nobody has read yet."""

    def __init__(self) -> None:
        self.err = tempfile.TemporaryFile()
        cmd = [sys.executable, "-m", "reachavoid.sweep.zygote", str(os.getpid())]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self.err, env=_env())
        self.buf = b""
        self.ready = False
        atexit.register(self.close)  # a server left in a process that ran tasks itself dies with it

    def line(self, deadline: float | None) -> bytes | None:
        """The next line (b"" at the end of its output), or None at the deadline."""
        assert self.proc.stdout is not None
        fd = self.proc.stdout.fileno()
        with selectors.DefaultSelector() as sel:
            sel.register(fd, selectors.EVENT_READ)
            while b"\n" not in self.buf:
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and (left <= 0 or not sel.select(left)):
                    return None
                chunk = os.read(fd, 65536)
                if not chunk:
                    return b""
                self.buf += chunk
        line, _, self.buf = self.buf.partition(b"\n")
        return line

    def tail(self) -> str:
        self.err.seek(0, os.SEEK_END)
        self.err.seek(max(0, self.err.tell() - STDERR_TAIL))
        text = self.err.read().decode(errors="replace").strip()
        return text.splitlines()[-1] if text else ""

    def close(self) -> None:
        """Kill the server and close its streams (idempotent)."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout, self.err):
            if stream is not None:
                stream.close()


def prestart() -> None:
    """Start a fork server now, for this process's first attempt to take (called by the local
    cluster's worker preload, so that the server's imports overlap the cluster's start)."""
    with _SPARE_LOCK:
        if not _SPARE:
            _SPARE.append(_Server())


def _server() -> _Server:
    server = getattr(_LOCAL, "server", None)
    if server is None or server.proc.poll() is not None:
        if server is not None:
            server.close()
        with _SPARE_LOCK:
            spare = _SPARE.pop() if _SPARE else None
        if spare is not None and spare.proc.poll() is not None:
            spare.close()
            spare = None
        server = _LOCAL.server = spare or _Server()
    return server


def _discard(server: _Server, reason: str) -> dict[str, Any]:
    why = server.tail()
    server.close()
    _LOCAL.server = None
    return {"ok": False, "retry": True, "reason": reason + (f" ({why})" if why and "timed out" not in reason else "")}


def _status_reason(status: int) -> str:
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        try:
            name = signal.Signals(sig).name
        except ValueError:
            name = str(sig)
        return f"case process killed by signal {name}"
    return f"case process exited with status {os.waitstatus_to_exitcode(status)} without an answer"


def _attempt(server: _Server, kind: str, scenario: Any, options: dict[str, Any],
             timeout: float | None) -> dict[str, Any]:
    deadline = None if timeout is None else time.monotonic() + timeout
    late = f"timed out after {timeout:g} s" if timeout is not None else ""
    if not server.ready:
        line = server.line(deadline)
        if line != b"ready":
            return _discard(server, late if line is None else "the fork server failed to start")
        server.ready = True
    try:
        assert server.proc.stdin is not None
        write_request(server.proc.stdin, kind, scenario, options)
    except OSError:
        return _discard(server, "the fork server died")
    line = server.line(deadline)
    if line is None or not line.startswith(b"pid "):
        return _discard(server, late if line is None else "the fork server died")
    pid = int(line.split()[1])
    line = server.line(deadline)
    timed_out = line is None
    if timed_out:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        line = server.line(time.monotonic() + GRACE)
    answer = server.line(time.monotonic() + GRACE) if line and line.startswith(b"exit ") else None
    if answer is None:
        return _discard(server, late if timed_out else "the fork server died")
    if timed_out:
        return {"ok": False, "retry": True, "reason": late}
    if not answer:
        assert line is not None
        return {"ok": False, "retry": True, "reason": _status_reason(int(line.split()[1]))}
    return json.loads(answer)


def run_attempt(kind: str, scenario: Any, options: dict[str, Any], timeout: float | None) -> dict[str, Any]:
    """Run one case in a process forked for it; the answer plus where and how long it ran."""
    t0 = time.perf_counter()
    answer = _attempt(_server(), kind, scenario, options, timeout)
    answer.update(host=socket.gethostname(), worker_pid=os.getpid())
    answer["time_task"] = time.perf_counter() - t0 if answer.get("ok") else None
    return answer
