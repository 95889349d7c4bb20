"""The Dask cluster of a sweep: a LocalCluster on this machine, or a running scheduler.

The local cluster has ``workers`` worker processes, each with one thread and
a nanny that restarts it if it dies; Dask's logs are silenced (the sweep
reports every failed attempt itself). Its scheduler's ``allowed-failures`` is 0, so
a task on a worker that dies is reported at once (``KilledWorker``) and the
sweep's own retry counts it. Its workers ignore Ctrl-C
(:mod:`reachavoid.sweep.preload`); the client shuts them down. Workers of a remote cluster need reachavoid
installed (the same version as the client).
"""

from __future__ import annotations

import logging
import os
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from reachavoid.common.errors import SpecError

__all__ = ["open_client", "running_tasks", "KIND_VARIABLE"]

#: Environment variable naming the one sweep kind a local worker's fork server preloads.
KIND_VARIABLE = "REACHAVOID_SWEEP_KIND"


@contextmanager
def open_client(scheduler: str | None, workers: int | None, dashboard: str,
                kind: str | None = None) -> Iterator[Any]:
    """A connected :class:`distributed.Client`; closes it (and the local cluster) on exit.

    ``kind``: the sweep kind the local cluster's fork servers preload alone
    (:mod:`reachavoid.sweep.zygote`; default every kind's modules)."""
    # a lost scheduler is reported by the sweep itself; the client's own report of it comes
    # from its event loop, even after close(), so the level is left as it is set here
    import distributed  # noqa: F401  (its import configures its loggers: set the level after)

    logging.getLogger("distributed.client").setLevel(logging.CRITICAL)
    client, cluster = _connect(scheduler, workers, dashboard, kind)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _connect(scheduler: str | None, workers: int | None, dashboard: str, kind: str | None) -> tuple[Any, Any]:
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise SpecError(f"cannot connect to the scheduler {scheduler!r} ({exc})",
                            source="<command line>", field="--scheduler") from None
    n = workers or os.cpu_count() or 1
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), warnings.catch_warnings():
        # a busy dashboard port: Dask takes another one, and the command prints the one it took
        warnings.filterwarnings("ignore", message="Port .* is already in use", category=UserWarning)
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=dashboard, silence_logs=logging.CRITICAL,
                               preload=["reachavoid.sweep.preload"],
                               env={KIND_VARIABLE: kind} if kind else None)
    return Client(cluster), cluster


def running_tasks(client: Any) -> int:
    """Tasks the workers are processing now, at most one per worker thread."""
    threads = client.nthreads()
    busy = client.processing()
    return sum(min(len(busy.get(w, ())), n) for w, n in threads.items())
