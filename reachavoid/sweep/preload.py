"""Dask worker preload of the local cluster: workers leave Ctrl-C to the client.

A Ctrl-C on a terminal signals the whole process group, the local cluster's
worker processes too. The client cancels the tasks and closes the cluster
itself; the workers ignore SIGINT, so they do not print tracebacks while it does.
Each worker also starts its fork server (:func:`reachavoid.sweep.task.prestart`) at once.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

__all__ = ["dask_setup"]


def dask_setup(worker: Any) -> None:
    """Called by Dask in each worker process when it starts."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    from reachavoid.sweep.task import prestart

    prestart()  # the fork server's imports overlap the cluster's start
