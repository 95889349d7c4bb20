"""Ctrl-C, SIGTERM and ``--max-time``: stop within a second and leave nothing behind.

:func:`guarded` (installed by :func:`reachavoid.cli.main` for every command but
``sweep``) makes an interrupt or a passed deadline the one way out of a command:
the registered cleanups run (:func:`register`; :mod:`reachavoid.common.staging`
removes its temporary folders and restores an output being committed), one line
goes to stderr, and the process ends with :func:`os._exit` (status 130 for a
signal, 2 for the deadline), so no worker thread, executor shutdown or ``atexit``
join can delay it.

Python runs signal handlers only in the main thread, between bytecodes: a main
thread inside a long numpy call, or waiting on worker threads, would not see
Ctrl-C until that ends. So the signal also wakes a daemon *watchdog* thread:
:func:`signal.set_wakeup_fd` makes the C-level handler write the signal number
to a pipe on which the watchdog waits in ``select`` (no GIL held; it needs the
GIL back only to act, and numpy releases it in its big loops). The watchdog's
``select`` timeout is the deadline. A normal Python handler is installed too;
whichever of the two runs first does the cleanup (once), the other one waits.

A commit (:func:`critical`: the renames that put an output in place) is never
cut in half: a stop that arrives during one waits for it to end. Signals are
never blocked (a mask would be inherited by child processes).
"""

from __future__ import annotations

import itertools
import os
import select
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import NoReturn

__all__ = ["guarded", "register", "unregister", "critical", "INTERRUPTED"]

#: The line printed on SIGINT or SIGTERM (exit status 130).
INTERRUPTED = "reachavoid: interrupted"
_QUIT = b"\0"  # written to the pipe to end the watchdog (no signal has number 0)

_rlock = threading.RLock()  # held by a commit and by the cleanup
_once = threading.Lock()  # taken by whoever stops the process first
_cleanups: dict[int, Callable[[], None]] = {}
_tokens = itertools.count()
_depth = 0  # how deep the main thread is in critical()
_pending: tuple[int, str] | None = None  # a signal that came during a commit
_stopper: int | None = None  # the thread that is stopping the process


def register(cleanup: Callable[[], None]) -> int:
    """Run ``cleanup()`` if the command is stopped; returns a token for :func:`unregister`."""
    token = next(_tokens)
    _cleanups[token] = cleanup
    return token


def unregister(token: int) -> None:
    """Forget a cleanup (its output is committed or removed)."""
    _cleanups.pop(token, None)


@contextmanager
def critical() -> Iterator[None]:
    """A section a stop waits for: the renames of a commit, a cleanup.

    A signal that arrives while the main thread is inside one is acted on when it leaves it.
    """
    global _depth, _pending
    if threading.current_thread() is not threading.main_thread():
        with _rlock:
            yield
        return
    with _rlock:
        _depth += 1
        try:
            yield
        finally:
            _depth -= 1
    if _depth == 0 and _pending is not None:
        status, line = _pending
        _pending = None
        _stop(status, line)


def _stop(status: int, line: str, from_handler: bool = False) -> None:
    """Clean up once, print ``line``, end the process; a second caller waits for the first."""
    global _pending, _stopper
    main = threading.current_thread() is threading.main_thread()
    if from_handler and _depth > 0:  # the main thread is committing: stop when it is done
        _pending = (status, line)
        return
    if not _once.acquire(blocking=False):
        if main and _depth == 0 and _stopper != threading.get_ident():
            _park()
        return  # (the stopper itself, or a thread that need not wait)
    _stopper = threading.get_ident()
    try:
        if not main:
            _pause_main()
        with _rlock:
            for cleanup in list(_cleanups.values()):
                try:
                    cleanup()
                except BaseException:  # noqa: BLE001 - the others still run, and the process ends
                    pass
    finally:
        _exit(status, line)


def _park() -> NoReturn:
    """Wait for the thread that is stopping the process (it ends it)."""
    while True:
        time.sleep(3600)


def _pause_main() -> None:
    """Make the main thread wait in its handler while the watchdog cleans up (deadlines)."""
    try:
        signal.pthread_kill(threading.main_thread().ident or 0, signal.SIGINT)
    except (OSError, ValueError):
        pass


def _exit(status: int, line: str) -> NoReturn:
    try:
        clear = "\r\033[K" if os.isatty(2) else ""
        os.write(2, f"{clear}{line}\n".encode())
    finally:
        os._exit(status)


def _handler(signum: int, frame: object) -> None:
    _stop(130, INTERRUPTED, from_handler=True)


def _watch(r: int, deadline: float | None, late: str, closing: threading.Event) -> None:
    while True:
        timeout = None if deadline is None else max(0.0, deadline - time.monotonic())
        ready, _, _ = select.select([r], [], [], timeout)
        if not ready:
            if not closing.is_set():  # (the command has not just finished)
                _stop(2, late)
            return
        data = os.read(r, 512)
        if not data or _QUIT[0] in data:
            return
        if signal.SIGINT in data or signal.SIGTERM in data:
            _stop(130, INTERRUPTED)
            return


def deadline_line(max_time: float) -> str:
    """The one line of a run stopped by ``--max-time``."""
    return (f"reachavoid: error: stopped after {max_time:g} s (--max-time {max_time:g}); "
            "raise --max-time, or ask for a smaller game (fewer cells, pairs or policies)")


@contextmanager
def guarded(max_time: float | None = None, elapsed: float = 0.0) -> Iterator[None]:
    """Install the handlers and the watchdog for the ``with`` block, then restore the old ones.

    ``max_time`` is the wall-time limit in seconds, of which ``elapsed`` have
    passed already (the process's start-up). Outside the main thread this does
    nothing (signal handlers can be set only there).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    r, w = os.pipe()
    os.set_blocking(w, False)
    deadline = None if max_time is None else time.monotonic() + max_time - elapsed
    old_fd = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
    old = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    closing = threading.Event()
    dog = threading.Thread(target=_watch, args=(r, deadline, deadline_line(max_time or 0.0), closing),
                           name="reachavoid-abort", daemon=True)
    dog.start()
    try:
        yield
    finally:
        closing.set()
        for s, h in old.items():
            signal.signal(s, h)
        signal.set_wakeup_fd(old_fd)
        os.write(w, _QUIT)
        dog.join()
        os.close(r)
        os.close(w)

