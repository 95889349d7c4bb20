"""A worker's fork server: ``python -m reachavoid.sweep.zygote WORKER_PID``.

It imports the pipeline once, then forks one fresh process per attempt, so an
attempt starts in milliseconds instead of paying the imports again, and still
runs in a process of its own (a timeout kills it, a crash or the
out-of-memory killer takes out that attempt only, its peak memory is its own).

Protocol on its standard streams (the worker's side is :mod:`reachavoid.sweep.task`):

- request: an 8-byte big-endian length and ``pickle((kind name, scenario, options))``;
- answer: ``pid N`` when the attempt's process is forked, then, when it has
  ended, ``exit S`` (its wait status) and the attempt's JSON line
  (:func:`reachavoid.sweep.child.attempt`), or ``exit S`` and an empty line
  if it died without answering.

It preloads the modules of every kind, or of the one kind named by
``REACHAVOID_SWEEP_KIND`` (the local cluster sets it to its sweep's kind).
Whatever the libraries print goes to standard error. The fork server and the
attempt processes ask the kernel (Linux) to kill them when their parent dies,
so nothing outlives the worker. BLAS libraries run single-threaded here (the
worker sets ``OPENBLAS_NUM_THREADS`` and friends to 1 in its environment): a
process that forks must not have other threads.
"""

from __future__ import annotations

import json
import os
import sys

from reachavoid.sweep.child import attempt, die_with_parent, read_request

__all__ = ["main"]


def _fork(payload: bytes, out: int) -> None:
    """Run one attempt in a forked process; report its pid, exit status and answer on ``out``."""
    r, w = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # the attempt's process
        try:
            os.close(r)
            die_with_parent(parent)
            os.write(w, (json.dumps(attempt(payload)) + "\n").encode())
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(0)
    os.close(w)
    os.write(out, f"pid {pid}\n".encode())
    chunks = []
    while chunk := os.read(r, 65536):
        chunks.append(chunk)
    os.close(r)
    _, status = os.waitpid(pid, 0)
    text = b"".join(chunks).decode(errors="replace").strip()
    os.write(out, f"exit {status}\n{text}\n".encode())


def main(argv: list[str]) -> int:
    die_with_parent(int(argv[0]))
    import importlib

    out = os.dup(1)
    os.dup2(2, 1)  # library output goes to stderr; stdout carries only the protocol
    from reachavoid.sweep.kinds import KINDS

    only = os.environ.get("REACHAVOID_SWEEP_KIND")  # set by the local cluster: its sweep's kind
    kinds = [k for k in KINDS if k.name == only] or KINDS
    for name in dict.fromkeys(m for kind in kinds for m in kind.preload):
        try:
            importlib.import_module(name)
        except ImportError:  # a kind whose package is not installed: it cannot be swept anyway
            pass
    os.write(out, b"ready\n")
    while (payload := read_request(sys.stdin.buffer)) is not None:
        _fork(payload, out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
