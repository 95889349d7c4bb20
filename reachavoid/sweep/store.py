"""The output folder of a sweep: one file per finished case, the table, the manifest.

Layout of ``DIR``::

    cases/<key>.json    one finished case (status ok or failed), written once
    results.parquet     the table of every finished case of this sweep (pyarrow)
    results.csv         the same table as CSV
    plots/<x>__<y>.png  two swept fields against the verdict and winning share
    sweep.json          the sweep file, counts, and one entry per run
    sweep.lock          held while a sweep runs into DIR (a second one is refused)

Every file is written through a temporary name and a rename
(:func:`atomic_write`), so an interrupted sweep leaves only
whole files: a case file exists exactly when that case finished. The table is
assembled from the case files of the current sweep's keys only, so files of
another sweep (another base) in the same folder are never mixed in.
"""

from __future__ import annotations

import datetime
import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reachavoid.common.errors import SpecError
from reachavoid.sweep.load import Sweep

__all__ = ["CaseStore", "ROW_HEAD", "atomic_write"]

#: The first columns of the table, before the swept fields and the record.
ROW_HEAD = ("case", "key")
#: Columns after the swept fields and before the record's own.
ROW_STATUS = ("status", "attempts", "reason", "failures", "run", "finished", "host", "worker_pid",
              "time_task")


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in its folder and a rename.

    The temporary file is removed if the write fails or is interrupted, and
    :meth:`CaseStore.prepare` removes any a killed process left.
    """
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


@dataclass(frozen=True)
class CaseStore:
    """The output folder ``root`` of one sweep."""

    root: Path

    @property
    def cases_dir(self) -> Path:
        return self.root / "cases"

    def prepare(self) -> int:
        """Create the folders; remove temporaries an earlier killed run left. Returns how many."""
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        stale = [p for d in (self.root, self.cases_dir) for p in d.glob(".*.tmp")]
        for p in stale:
            p.unlink(missing_ok=True)
        return len(stale)

    @contextmanager
    def lock(self) -> Iterator[None]:
        """Hold ``sweep.lock`` (an advisory lock, released when the process ends, even by a kill).

        A second sweep into the same folder while one runs is refused:
        :class:`SpecError` naming ``--out``.
        """
        import fcntl

        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.root / "sweep.lock", "w") as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise SpecError(f"{self.root} is in use by another running sweep",
                                source="<command line>", field="--out") from None
            yield

    def path(self, key: str) -> Path:
        return self.cases_dir / f"{key}.json"

    def write(self, entry: dict[str, Any]) -> None:
        """Write one finished case (an entry with ``key``), atomically."""
        atomic_write(self.path(entry["key"]), json.dumps(entry, indent=1, sort_keys=True) + "\n")

    def finished(self) -> tuple[dict[str, dict[str, Any]], list[Path]]:
        """Every readable case file by key, and the unreadable ones (never half-written by us)."""
        found: dict[str, dict[str, Any]] = {}
        bad: list[Path] = []
        for p in sorted(self.cases_dir.glob("[!.]*.json")):
            try:
                entry = json.loads(p.read_text())
                found[str(entry["key"])] = entry
            except (OSError, ValueError, KeyError, TypeError):
                bad.append(p)
        return found, bad

    def rows(self, sweep: Sweep) -> list[dict[str, Any]]:
        """The table's rows: the finished cases of ``sweep``, in its order."""
        found, _ = self.finished()
        out = []
        for case in sweep.cases:
            entry = found.get(case.key)
            if entry is None:
                continue
            row: dict[str, Any] = {"case": case.index, "key": case.key}
            row.update(case.as_dict())
            row.update({k: entry.get(k) for k in ROW_STATUS})
            row.update(entry.get("record") or {})
            out.append(row)
        return out

    def write_table(self, rows: list[dict[str, Any]]) -> list[Path]:
        """``results.parquet`` and ``results.csv`` from ``rows`` (columns: their union, in order)."""
        import pyarrow as pa
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq

        columns = list(dict.fromkeys(k for r in rows for k in r)) or list(ROW_HEAD)
        table = pa.table({c: _column(pa, [_cell(r.get(c)) for r in rows]) for c in columns})
        if "finished" in columns:  # a UTC timestamp, so Parquet and CSV readers agree
            stamps = pa.array([datetime.datetime.fromisoformat(r["finished"]) for r in rows],
                              type=pa.timestamp("s", tz="UTC"))
            table = table.set_column(columns.index("finished"), "finished", stamps)
        paths = []
        for name, write in (("results.parquet", pq.write_table), ("results.csv", pacsv.write_csv)):
            sink = pa.BufferOutputStream()
            write(table, sink)
            p = self.root / name
            atomic_write(p, sink.getvalue().to_pybytes())
            paths.append(p)
        return paths

    def write_manifest(self, sweep: Sweep, rows: list[dict[str, Any]], run: dict[str, Any]) -> Path:
        """``sweep.json``: what was swept, how far it got, and this run appended to the earlier ones."""
        p = self.root / "sweep.json"
        runs: list[Any] = []
        if p.is_file():
            try:
                runs = list(json.loads(p.read_text()).get("runs", []))
            except (OSError, ValueError, AttributeError):
                runs = []
        ok = sum(r["status"] == "ok" for r in rows)
        data = {
            "sweep": sweep.source,
            "name": sweep.name,
            "kind": sweep.kind.name,
            "fields": list(sweep.fields),
            "cases": len(sweep.cases),
            "ok": ok,
            "failed": len(rows) - ok,
            "missing": len(sweep.cases) - len(rows),
            "complete": len(rows) == len(sweep.cases),
            "runs": runs + [run],
        }
        atomic_write(p, json.dumps(data, indent=2) + "\n")
        return p


def _column(pa: Any, values: list[Any]) -> Any:
    """An arrow array of the values; a column mixing types (e.g. 4 and "P23") becomes text."""
    try:
        return pa.array(values)
    except (pa.ArrowInvalid, pa.ArrowTypeError):
        return pa.array([None if v is None else json.dumps(v) if not isinstance(v, str) else v
                         for v in values])


def _cell(value: Any) -> Any:
    """Lists (initial cell sets, obstacles) as JSON text, so CSV and Parquet agree."""
    return json.dumps(value) if isinstance(value, (list, dict)) else value
