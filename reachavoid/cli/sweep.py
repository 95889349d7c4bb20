"""``reachavoid sweep SWEEP.py --out DIR``: the command, from arguments to files and a summary.

Loads and validates the sweep file (bad input: :class:`SpecError`, exit 2)
before any cluster starts, skips the cases whose files are in ``DIR``, runs
the rest on Dask (:mod:`reachavoid.sweep.runner`), then writes the table,
the plots and ``sweep.json`` from the case files. On Ctrl-C it cancels the
tasks, writes the table and ``sweep.json`` of the cases settled so far and
exits 130; running it again runs only the missing cases. A failing cluster
(lost scheduler or connection) is a :class:`~reachavoid.common.errors.ClusterError`
(exit 3) after the same bookkeeping. Exit status 1 when
some case failed (its reason is in the table), 0 when all succeeded.
"""

from __future__ import annotations

import argparse
import datetime
import itertools
import json
import sys
import time
import uuid
from pathlib import Path
from typing import Any

from reachavoid.common.errors import ClusterError, SpecError
from reachavoid.sweep.load import Sweep, load_sweep
from reachavoid.sweep.runner import RunSettings, pending, run_cases
from reachavoid.sweep.store import CaseStore

__all__ = ["add_parser", "cmd_sweep", "PLOT_LIMIT"]

#: Plots written by default: pairs of swept fields, at most this many.
PLOT_LIMIT = 12


def add_parser(sub: Any) -> None:
    """Add the ``sweep`` subcommand to the CLI's subparsers."""
    w = sub.add_parser(
        "sweep", help="a parameter study: one Dask task per case, resumable",
        description="Run every case of a sweep file (base + grid and/or cases) on Dask; "
                    "a rerun into the same --out runs only the missing cases.",
        epilog="exit status: 0 every case ok, 1 some case failed (reason in results.csv), "
               "2 bad input, 3 the cluster failed, 130 interrupted")
    w.add_argument("sweep", help="a sweep file, e.g. specs/sweeps/speed_ratio.py")
    w.add_argument("--out", metavar="DIR", help="output folder (default build/sweeps/<sweep name>)")
    w.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (default: a local cluster)")
    w.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster (default: CPUs)")
    w.add_argument("--retries", type=int, default=2, metavar="K",
                   help="retries of a case whose attempt crashed, died or timed out (default 2)")
    w.add_argument("--task-timeout", type=float, metavar="SECONDS",
                   help="kill an attempt that runs longer (default: no limit)")
    w.add_argument("--retry-failed", action="store_true", help="run the cases recorded as failed again")
    w.add_argument("--plot", action="append", metavar="X,Y",
                   help="plot swept fields X and Y (repeatable; default: every pair)")
    w.add_argument("--dashboard", default=":8787", metavar="ADDRESS",
                   help="dashboard address of the local cluster (default :8787; :0 for any free port)")
    w.add_argument("--quiet", action="store_true", help="no progress line")
    from reachavoid.cli.limits import add_limit_options

    add_limit_options(w, per_case=True)
    w.set_defaults(func=cmd_sweep)


def _settings(args: argparse.Namespace) -> RunSettings:
    if args.retries < 0:
        raise SpecError(f"must be >= 0, got {args.retries}", source="<command line>", field="--retries")
    if args.task_timeout is not None and not args.task_timeout > 0:
        raise SpecError(f"must be a positive number of seconds, got {args.task_timeout}",
                        source="<command line>", field="--task-timeout")
    if args.workers is not None and (args.workers < 1 or args.scheduler):
        why = "applies to the local cluster only" if args.scheduler else f"must be >= 1, got {args.workers}"
        raise SpecError(why, source="<command line>", field="--workers")
    timeout = args.task_timeout if args.task_timeout is not None else getattr(args, "max_time", None)
    return RunSettings(args.retries, timeout, args.retry_failed)


def _check_limits(args: argparse.Namespace, sweep: Sweep) -> None:
    """Every case's memory and time estimates against ``--max-memory`` / ``--max-time``,
    before any cluster starts (one line naming the first case that does not fit)."""
    from reachavoid.estimate.resources import parse_size, require_memory, require_time

    limit = parse_size(args.max_memory) if getattr(args, "max_memory", None) else None
    for case in sweep.cases:
        sc = sweep.scenario(case)
        where = f"{args.sweep} case {case.index} ({case.label()})"
        require_memory(sc, limit, source=where)
        require_time(sc, getattr(args, "max_time", None), source=where)


def _plot_pairs(args: argparse.Namespace, sweep: Sweep) -> list[tuple[str, str | None]]:
    if args.plot:
        pairs: list[tuple[str, str | None]] = []
        for text in args.plot:
            names = [t.strip() for t in text.split(",")]
            if len(names) != 2 or not all(n in sweep.fields for n in names) or names[0] == names[1]:
                raise SpecError(f"{text!r}: give two different swept fields X,Y; swept: "
                                f"{', '.join(sweep.fields)}", source="<command line>", field="--plot")
            pairs.append((names[0], names[1]))
        return pairs
    out: list[tuple[str, str | None]] = []
    axes = _axes(sweep)
    if len(axes) == 1:
        out.append((axes[0], None))
    out += itertools.combinations(axes, 2)
    return out[:PLOT_LIMIT]


def _axes(sweep: Sweep) -> list[str]:
    """The swept fields that vary, one per group of fields that vary together (e.g. rows and cols)."""
    seen: set[tuple[int, ...]] = set()
    out = []
    for f in sweep.fields:
        values = [json.dumps(c.as_dict().get(f), sort_keys=True) for c in sweep.cases]
        index = {v: i for i, v in enumerate(dict.fromkeys(values))}
        pattern = tuple(index[v] for v in values)
        if len(index) > 1 and pattern not in seen:
            seen.add(pattern)
            out.append(f)
    return out


def _finish(sweep: Sweep, store: CaseStore, run: dict[str, Any], pairs: list) -> tuple[list, list[Path]]:
    """Table, plots and manifest from the case files (also after an interrupt)."""
    rows = store.rows(sweep)
    files = store.write_table(rows)
    if rows and pairs:
        from reachavoid.viz.sweep_raster import sweep_png

        for x, y in pairs:
            p = store.root / "plots" / f"{x}__{y or 'all'}.png"
            p.parent.mkdir(exist_ok=True)
            sweep_png(rows, x, y, sweep.name, p)
            files.append(p)
    files.append(store.write_manifest(sweep, rows, run))
    return rows, files


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run the sweep of ``args.sweep`` into ``args.out``; see the module docstring."""
    settings = _settings(args)
    sweep = load_sweep(args.sweep)
    _check_limits(args, sweep)
    pairs = _plot_pairs(args, sweep)
    root = Path(args.out) if args.out else Path("build") / "sweeps" / sweep.name
    if root.exists() and not root.is_dir():
        raise SpecError(f"{root} is a file; give a folder", source="<command line>", field="--out")
    store = CaseStore(root)
    with store.lock():
        return _run(args, sweep, store, settings, pairs)


def _run(args: argparse.Namespace, sweep: Sweep, store: CaseStore, settings: RunSettings,
         pairs: list[tuple[str, str | None]]) -> int:
    """Run the missing cases of ``sweep`` into ``store`` (which this process has locked)."""
    from reachavoid.sweep.cluster import open_client, running_tasks
    from reachavoid.sweep.progress import ProgressLine

    store.prepare()
    todo = pending(sweep, store, settings)
    found, unreadable = store.finished()
    other = len(set(found) - {c.key for c in sweep.cases})
    run_id = f"run-{uuid.uuid4().hex[:8]}"
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    notes = [f"{len(unreadable)} unreadable case files ignored"] if unreadable else []
    notes += [f"{other} case files of another sweep ignored"] if other else []
    print(f"{sweep.name}: {len(sweep.cases)} cases of {', '.join(sweep.fields) or 'the base'}; "
          f"{len(sweep.cases) - len(todo)} done before, {len(todo)} to run"
          + (f" ({'; '.join(notes)})" if notes else ""), flush=True)
    run: dict[str, Any] = {"run": run_id, "started": started, "to_run": len(todo)}
    t0 = time.perf_counter()
    line = ProgressLine(sys.stderr, len(sweep.cases), len(sweep.cases) - len(todo))
    try:
        if todo:
            with open_client(args.scheduler, args.workers, args.dashboard, sweep.kind.name) as client:
                print(f"  cluster: {client.scheduler.address}, {len(client.nthreads())} workers; "
                      f"dashboard {client.dashboard_link}", flush=True)
                counts = run_cases(client, sweep, todo, store, settings, run_id,
                                   progress=None if args.quiet else line,
                                   running=lambda: running_tasks(client),
                                   notify=None if args.quiet else line.failed_attempt)
            run.update(ok=counts.ok, failed=counts.failed)
    except (KeyboardInterrupt, ClusterError, OSError, TimeoutError) as exc:  # Ctrl-C, a lost cluster
        line.close()
        run.update(interrupted=True, seconds=round(time.perf_counter() - t0, 3))
        rows, _ = _finish(sweep, store, run, pairs)
        kept = f"{len(rows)} of {len(sweep.cases)} cases are in {store.root}; run the same command again to finish"
        if isinstance(exc, KeyboardInterrupt):
            print(f"{sweep.name}: interrupted; {kept}", file=sys.stderr)
            raise
        why = exc.detail if isinstance(exc, ClusterError) else f"{type(exc).__name__}: {exc}"
        raise ClusterError(f"the Dask cluster failed ({why}); {kept}") from None
    line.close()
    run.update(interrupted=False, seconds=round(time.perf_counter() - t0, 3))
    return _summary(store, *_finish(sweep, store, run, pairs), run["seconds"])


def _summary(store: CaseStore, rows: list[dict[str, Any]], files: list[Path], seconds: float) -> int:
    """Print the outcome; exit status 1 if some case failed."""
    failed = [r for r in rows if r["status"] != "ok"]
    won = sum(bool(r.get("realizable")) for r in rows if r["status"] == "ok")
    print(f"  {len(rows) - len(failed)} ok ({won} won by the defender), {len(failed)} failed, {seconds:.1f} s")
    for r in failed[:5]:
        print(f"  failed: case {r['case']} ({r['key']}): {r['reason']}")
    print(f"  files: {store.root}/ (cases/, " + ", ".join(str(p.relative_to(store.root)) for p in files) + ")")
    return 1 if failed else 0
