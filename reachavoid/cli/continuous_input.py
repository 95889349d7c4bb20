"""The continuous commands' inputs: start points on the command line and query CSV files."""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path

import numpy as np

from reachavoid.cli.shared import out_path
from reachavoid.common.errors import SpecError

__all__ = ["check_out_flag", "out_path", "point_arg", "read_starts"]


def point_arg(text: str, flag: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise SpecError(f"{flag} needs X,Y (two numbers), got {text!r}", source="<command line>") from None
    return x, y


def read_starts(path: str, want: list[str], also: tuple[list[str], ...] = ()) -> np.ndarray:
    """The numeric rows of a query CSV whose header is ``want`` (or one of ``also``)."""
    p = Path(path)
    if not p.is_file():
        raise SpecError("no such file", source=path, field="--pairs")
    rows = list(csv.reader(io.StringIO(p.read_text())))
    if not rows or [c.strip() for c in rows[0]] not in (want, *also):
        raise SpecError(f"the first line must be the header {','.join(want)}", source=path, field="header")
    out = []
    for k, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        try:
            vals = [float(v) for v in row]
        except ValueError:
            vals = []
        if len(vals) != len(want) or not all(np.isfinite(vals)):
            raise SpecError(f"line {k}: needs {len(want)} numbers {','.join(want)}, got {','.join(row)!r}",
                            source=path, field=f"line {k}")
        out.append(vals)
    return np.array(out, float).reshape(-1, len(want))


def check_out_flag(args: argparse.Namespace, one: bool) -> None:
    if not one and not args.out:
        raise SpecError("--pairs needs --out OUT.csv", source="<command line>")
    if one and args.out:
        raise SpecError("--out writes the answers for --pairs IN.csv; one start (--attacker-at, "
                        "--defender-at) is printed", source="<command line>", field="--out")
