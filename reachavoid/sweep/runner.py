"""The client side of a sweep: submit one Dask task per case, retry, write each case as it ends.

Guarantee (every case is accounted for). Let ``T`` be the cases still to run.
Each case of ``T`` has exactly one attempt in flight until it is *settled*,
and settling writes its case file (status ``ok`` or ``failed``) exactly once:

- an attempt that returns ``ok`` settles the case as ``ok``;
- an attempt that fails (the case process crashed, was killed or timed out,
  the worker died under it: Dask's ``KilledWorker``, or the task was lost)
  is retried while the case has had at most ``retries`` retries and the
  failure is not a deterministic error of the input (a
  :class:`~reachavoid.common.errors.ReachAvoidError`); otherwise it settles the
  case as ``failed`` with every attempt's reason.

A task cancelled because the client lost its scheduler is not an attempt
of the case: the run stops (:class:`~reachavoid.common.errors.ClusterError`) and
the case stays unsettled, for the next run. The loop ends when no attempt is in flight, so every case of ``T`` is then
settled: none vanishes, none is written twice (a retry is submitted only
after its failed attempt has been taken off the queue). On the local
cluster the scheduler's ``allowed-failures`` is 0, so Dask does not retry on
its own and ``attempts`` counts every execution; a remote scheduler may
re-run a task after a worker death before reporting it, which only makes
``attempts`` an undercount there. A case file is written by this process
only, through a rename, so an interrupt (Ctrl-C) leaves whole files of the
settled cases and nothing of the others; a rerun runs exactly those.
"""

from __future__ import annotations

import datetime
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from reachavoid.common.errors import ClusterError
from reachavoid.sweep.load import Case, Sweep
from reachavoid.sweep.store import CaseStore

__all__ = ["RunSettings", "Counts", "pending", "run_cases"]

Progress = Callable[["Counts"], None]


@dataclass(frozen=True)
class RunSettings:
    """``retries`` per case after its first attempt; ``task_timeout`` in seconds (None: no limit)."""

    retries: int = 2
    task_timeout: float | None = None
    retry_failed: bool = False


@dataclass(frozen=True)
class Counts:
    """Where a run stands: cases settled in this run (ok, failed), running, still to settle."""

    ok: int
    failed: int
    running: int
    remaining: int
    elapsed: float


def pending(sweep: Sweep, store: CaseStore, settings: RunSettings) -> list[Case]:
    """The cases without a case file (and, with ``retry_failed``, those recorded as failed)."""
    found, _ = store.finished()

    def todo(c: Case) -> bool:
        entry = found.get(c.key)
        return entry is None or (settings.retry_failed and entry.get("status") != "ok")

    return [c for c in sweep.cases if todo(c)]


def _answer(fut: Any) -> dict[str, Any]:
    """The task's answer, or a retryable failure naming what Dask reported."""
    if fut.status == "finished":
        return fut.result()
    if fut.status != "error":  # cancelled or lost, e.g. the scheduler restarted
        return {"ok": False, "retry": True, "reason": f"the task was {fut.status} by the scheduler"}
    exc = fut.exception()
    name = type(exc).__name__
    if name == "KilledWorker":
        last = re.search(r"last worker that attempt\w* to run the task was (\S+?)\.?\s", str(exc))
        where = f" ({last.group(1)})" if last else ""
        return {"ok": False, "retry": True, "reason": f"the worker running it died{where}"}
    return {"ok": False, "retry": True, "reason": f"{name}: {exc}"}


def _entry(case: Case, answer: dict[str, Any], failures: list[str], run: str) -> dict[str, Any]:
    ok = bool(answer.get("ok"))
    return {
        "key": case.key,
        "case": case.as_dict(),
        "index": case.index,
        "status": "ok" if ok else "failed",
        "attempts": len(failures) + (1 if ok else 0),
        "reason": None if ok else failures[-1],
        "failures": " | ".join(failures) or None,
        "run": run,
        "finished": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "host": answer.get("host"),
        "worker_pid": answer.get("worker_pid"),
        "time_task": answer.get("time_task"),
        "record": answer.get("record") if ok else None,
    }


class _Loop:
    """The state of one run: attempts in flight, failure reasons per case, counts."""

    def __init__(self, client: Any, sweep: Sweep, todo: list[Case], store: CaseStore,
                 settings: RunSettings, run: str):
        from distributed import as_completed

        self.client, self.sweep, self.store, self.settings, self.run = client, sweep, store, settings, run
        self.total = len(todo)
        self.failures: dict[str, list[str]] = {c.key: [] for c in todo}
        self.in_flight: dict[str, tuple[Case, Any]] = {}
        self.queue = as_completed()
        self.ok = self.failed = 0
        self.t0 = time.perf_counter()

    def submit(self, case: Case) -> None:
        from reachavoid.sweep.task import run_attempt

        key = f"reachavoid-sweep-{case.key}-{self.run}-{len(self.failures[case.key]) + 1}"
        fut = self.client.submit(run_attempt, self.sweep.kind.name, self.sweep.scenario(case),
                                 self.sweep.options(), self.settings.task_timeout, key=key)
        self.in_flight[fut.key] = (case, fut)
        self.queue.add(fut)

    def settle(self, fut: Any, notify: Callable[[Case, str, bool], None] | None) -> None:
        """Take one ended attempt off the queue: write its case, or submit the next attempt."""
        case, _ = self.in_flight.pop(fut.key)
        if fut.status in ("cancelled", "lost") and self.client.status != "running":
            raise ClusterError(f"lost the scheduler (client {self.client.status})")
        answer = _answer(fut)
        fut.release()
        reasons = self.failures[case.key]
        if not answer.get("ok"):
            reasons.append(str(answer.get("reason")))
            again = bool(answer.get("retry")) and len(reasons) <= self.settings.retries
            if notify is not None:
                notify(case, reasons[-1], again)
            if again:
                self.submit(case)
                return
        self.store.write(_entry(case, answer, reasons, self.run))
        if answer.get("ok"):
            self.ok += 1
        else:
            self.failed += 1

    def counts(self, running: Callable[[], int] | None) -> Counts:
        busy = running() if running is not None else len(self.in_flight)
        return Counts(self.ok, self.failed, min(busy, len(self.in_flight)),
                      self.total - self.ok - self.failed, time.perf_counter() - self.t0)


def run_cases(client: Any, sweep: Sweep, todo: list[Case], store: CaseStore, settings: RunSettings,
              run: str, progress: Progress | None = None, running: Callable[[], int] | None = None,
              notify: Callable[[Case, str, bool], None] | None = None) -> Counts:
    """Run ``todo`` on the client's cluster; returns the counts when every case is settled.

    ``progress(counts)`` is called about twice a second and after every settled
    case; ``notify(case, reason, retrying)`` after every failed attempt;
    ``running()`` tells how many tasks the workers are running. On any
    exception (Ctrl-C included) the attempts in flight are cancelled.
    """
    loop = _Loop(client, sweep, todo, store, settings, run)
    last = 0.0
    try:
        for case in todo:
            loop.submit(case)
        while loop.in_flight:
            batch = loop.queue.next_batch(block=False)
            for fut in batch:
                loop.settle(fut, notify)
            if progress is not None and (batch or time.perf_counter() - last >= 0.5):
                last = time.perf_counter()
                progress(loop.counts(running))
            if not batch:
                time.sleep(0.05)
    except BaseException:
        client.cancel([f for _, f in loop.in_flight.values()], force=True)
        raise
    return loop.counts(running)
