"""summary.json, the verdict lines and the query's answer file of a continuous command.

Serializes what :mod:`reachavoid.continuous.solve.game` computed; the region slices'
pictures are drawn by :mod:`reachavoid.viz.continuous_region`.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.continuous.solve.result import GUARANTEE, ContinuousResult
from reachavoid.continuous.solve.verdict import is_point, start_verdict


def summary(res: ContinuousResult, classes: dict[str, Any] | None = None) -> dict[str, Any]:
    """The content of summary.json for a continuous spec (``classes``: the slices' verdict counts)."""
    from reachavoid.continuous.solve.verdict import obstructions

    out = {"scenario": res.scenario.name, "game": "continuous", "spec": res.scenario.to_json(),
           **start_verdict(res), "parameters": res.parameters(), "guarantee": GUARANTEE,
           "obstructions": obstructions(res)}
    if classes is not None:
        out["classes"] = classes
    return out


def slice_counts(val: np.ndarray) -> dict[str, int]:
    from reachavoid.continuous.solve.verdict import NAMES

    return {n: int(np.sum(val == k)) for k, n in enumerate(NAMES)}


def anchor(v: Any) -> tuple[float, float]:
    if is_point(v):
        return (float(v[0]), float(v[1]))
    from shapely.geometry import Polygon

    p = Polygon(v).representative_point()
    return (float(p.x), float(p.y))


def class_lines(classes: dict[str, dict[str, int]], obstructions: list[str]) -> list[str]:
    """One line per slice with its three classes' counts, then what rules out a claim."""
    lines = [f"{name.replace('_', ' ')}: {c['defender']} certified defender, {c['attacker']} "
             f"certified attacker, {c['unknown']} no claim" for name, c in classes.items()]
    return lines + list(obstructions)


def region_slices(res: ContinuousResult, folder: Path, figures: bool) -> tuple[dict, dict[str, str]]:
    """Both slices' verdict counts (summary.json's ``*_slice``), and their pictures unless
    ``--no-figures``; returns (counts, summary.json's ``outputs``: a file name or why not)."""
    from reachavoid.continuous.report.values import slice_values, write_values
    from reachavoid.viz.continuous_region import plot_region_slice

    sc = res.scenario
    classes, outputs, slices = {}, {}, []
    for key, fixed, moving in (("region_defender", sc.attacker, "defender"),
                               ("region_attacker", sc.defender, "attacker")):
        slices.append(slice_values(res, anchor(fixed), moving))  # the verdicts and their values
        values = (slices[-1]["xs"], slices[-1]["ys"], slices[-1]["code"])
        classes[f"{moving}_slice"] = slice_counts(values[2])
        if figures:
            plot_region_slice(res, anchor(fixed), moving, folder / f"{key}.png", values=values)
            outputs[key] = f"{key}.png"
        else:
            outputs[key] = "not written: figures were not asked for (--no-figures)"
    outputs.update(write_values(res, slices, folder, figures))
    return classes, outputs


def write_summary(args: argparse.Namespace, data: dict[str, Any], st: Any) -> dict[str, Any]:
    """Write summary.json (with the whole command's timings) last into the staged folder ``st``.

    The timings are the whole command's wall time (``args.clock``, from process
    start), split into stages that add up to it.
    """
    stages, total = args.clock.stages()
    data["seconds_total"] = round(total, 4)
    data["timings"] = {**{k: round(v, 6) for k, v in stages.items()}, "total": round(total, 6)}
    return st.write_last("summary.json", data)


def print_summary(args: argparse.Namespace, data: dict[str, Any], out: Path, win: str, abstraction: str) -> int:
    """Print summary.json (``--json``) or the verdict lines."""
    from reachavoid.grid.report.screen import time_line

    if args.json:
        json.dump(data, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    stages = {k: v for k, v in data["timings"].items() if k != "total"}
    word = win if data["defender_wins"] else "NOT CERTIFIED (no claim)"
    print(f"{data['scenario']}: {word}" + (f" ({data['certified_by']})" if data["certified_by"] else ""))
    print(f"  abstraction: {abstraction}")
    print("  " + time_line(stages, data["timings"]["total"]))
    print(f"  files: {out}/ (" + ", ".join(data["files"]) + ")")
    return 0


def write_pairs(path: Path, head: list[str], pts: np.ndarray, ver: Any, values: Any = None) -> None:
    """The query's answer file: the start columns, then defender_wins (0/1), winner and margin,
    and with ``values`` (:class:`reachavoid.continuous.solve.values.Values`) time (seconds; ``inf``:
    holds forever, ``nan``: no claim), slack and certificate.

    ``ver`` is a three-valued ``Verdict``, or a boolean array of defender wins (teams).
    """
    from reachavoid.common.staging import atomic_write

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    if isinstance(ver, np.ndarray):
        w.writerow([*head, "defender_wins"])
        for row, v in zip(pts, ver):
            w.writerow([*(repr(float(c)) for c in row), int(v)])
    else:
        more = [] if values is None else ["time", "slack", "certificate"]
        w.writerow([*head, "defender_wins", "winner", "margin", *more])
        for k, (row, v, n, m) in enumerate(zip(pts, ver.code == 1, ver.names(), ver.margin)):
            extra = [] if values is None else [repr(float(values.time[k])), repr(float(values.slack[k])),
                                               str(values.certificates()[k])]
            w.writerow([*(repr(float(c)) for c in row), int(v), n, repr(float(m)), *extra])
    atomic_write(path, buf.getvalue())
