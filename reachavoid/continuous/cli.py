"""``reachavoid synth``, ``query`` and ``simulate`` on a continuous spec (ContinuousScenario).

The command line's parser and error handling live in :mod:`reachavoid.cli`; this
module loads, overrides, solves, and hands the result to the writers.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.continuous.options import add_options
from reachavoid.continuous.result import GUARANTEE, ContinuousResult, solve_continuous
from reachavoid.continuous.scenario import ContinuousScenario
from reachavoid.errors import SpecError

__all__ = ["add_options", "synth", "query", "simulate", "verdict", "summary", "write_summary",
           "print_summary", "out_path", "write_pairs"]

_OPTIONS = ("resolution", "tau", "cells_per_period")


def _scenario(args: argparse.Namespace, sc: ContinuousScenario) -> ContinuousScenario:
    """The spec with the command line's overrides, refused if it will not fit the memory or time limit."""
    from reachavoid.resources import parse_size, require_memory, require_time

    changes = {k: getattr(args, k) for k in _OPTIONS if getattr(args, k, None) is not None}
    try:
        sc = sc.with_options(**changes)
    except SpecError as exc:
        raise exc.located("<command line>") from None
    source = getattr(args, "spec", "<command line>")
    limit = parse_size(args.max_memory) if getattr(args, "max_memory", None) else None
    require_memory(sc, limit, source=source)
    from reachavoid import progress

    progress.expect(require_time(sc, getattr(args, "max_time", None), source=source))
    return sc


def _is_point(v: Any) -> bool:
    return len(v) == 2 and isinstance(v[0], float)


def verdict(res: ContinuousResult) -> dict[str, Any]:
    """The verdict for the scenario's starts (points or regions)."""
    sc = res.scenario
    if _is_point(sc.attacker) and _is_point(sc.defender):
        (xa, ya), (xd, yd) = sc.attacker, sc.defender
        game = bool(res.game_wins(xa, ya, xd, yd))
        start = bool(res.start_certificate(xa, ya, xd, yd))
        how = "certificate at the start (capture, guard or interception)" if start else ("finite game" if game else None)
        return {"defender_wins": game or start, "certified_by": how}
    return {"defender_wins": _region_verdict(res), "certified_by": "finite game (start regions)"}


def _region_verdict(res: ContinuousResult) -> bool:
    """Every attacker cell meeting its region has a winning defender cell meeting the defender's."""
    import shapely
    from shapely.geometry import Point, Polygon

    g = res.abstraction.grid
    boxes = shapely.box(*g.boxes.T)

    def meets(v: Any) -> np.ndarray:
        geom = Point(v) if _is_point(v) else Polygon(v)
        return shapely.intersects(boxes, geom)

    acells = np.nonzero(meets(res.scenario.attacker) & g.attacker)[0]
    dcells = np.nonzero(meets(res.scenario.defender) & g.defender)[0]
    if acells.size == 0 or dcells.size == 0:
        return False
    win = res.in_win(acells[:, None], dcells[None, :])
    return bool(win.any(axis=1).all())


def summary(res: ContinuousResult, classes: dict[str, Any] | None = None) -> dict[str, Any]:
    """The content of summary.json for a continuous spec (``classes``: the slices' verdict counts)."""
    from reachavoid.continuous.verdict import obstructions

    out = {"scenario": res.scenario.name, "game": "continuous", "spec": res.scenario.to_json(),
           **verdict(res), "parameters": res.parameters(), "guarantee": GUARANTEE,
           "obstructions": obstructions(res)}
    if classes is not None:
        out["classes"] = classes
    return out


def _slice_counts(val: np.ndarray) -> dict[str, int]:
    from reachavoid.continuous.verdict import NAMES

    return {n: int(np.sum(val == k)) for k, n in enumerate(NAMES)}


def _anchor(v: Any) -> tuple[float, float]:
    if _is_point(v):
        return (float(v[0]), float(v[1]))
    from shapely.geometry import Polygon

    p = Polygon(v).representative_point()
    return (float(p.x), float(p.y))


def synth(args: argparse.Namespace, spec: ContinuousScenario) -> int:
    """Solve a continuous spec; write the saved strategy, summary.json and the two region slices."""
    from reachavoid.staging import output_folder

    if spec.team:
        from reachavoid.continuous import team_cli

        return team_cli.synth(args, _scenario(args, spec))
    sc = _scenario(args, spec)
    with output_folder(out_path(args, sc.name)) as st:
        from reachavoid.overrides import record

        record(args, st)
        t0 = time.perf_counter()
        res = solve_continuous(sc)
        args.clock.add("solve", time.perf_counter() - t0)
        t0 = time.perf_counter()
        from reachavoid.continuous.saved import save_continuous

        save_continuous(res, st.dir)  # strategy.json + strategy.npz: `reachavoid next`, load_strategy
        classes, outputs = _region_slices(res, st.dir, getattr(args, "figures", True))
        args.clock.add("outputs", time.perf_counter() - t0)
        from reachavoid.continuous.values_report import start_value, value_text

        value = start_value(res)
        data = write_summary(args, {**summary(res, classes), "value": value, "outputs": outputs}, st)
    p = res.parameters()
    lines = [f"{p['nx']}x{p['ny']} cells of side {p['cell_side_h']:.4g}, tau {p['tau']:.4g}, "
             f"{p['states']} states, {p['winning_states']} winning, {p['iterations']} iterations"]
    lines += class_lines(classes, data["obstructions"])
    if value is not None:
        lines.append("value at the start: " + value_text(value) + " (values.npz, values.png)")
    return print_summary(args, data, st.out, "CERTIFIED: the defender wins", "\n  ".join(lines))


def class_lines(classes: dict[str, dict[str, int]], obstructions: list[str]) -> list[str]:
    """One line per slice with its three classes' counts, then what rules out a claim."""
    lines = [f"{name.replace('_', ' ')}: {c['defender']} certified defender, {c['attacker']} "
             f"certified attacker, {c['unknown']} no claim" for name, c in classes.items()]
    return lines + list(obstructions)


def _region_slices(res: ContinuousResult, folder: Path, figures: bool) -> tuple[dict, dict[str, str]]:
    """Both slices' verdict counts (summary.json's ``*_slice``), and their pictures unless
    ``--no-figures``; returns (counts, summary.json's ``outputs``: a file name or why not)."""
    from reachavoid.continuous.values_report import slice_values, write_values
    from reachavoid.viz.continuous_region import plot_region_slice

    sc = res.scenario
    classes, outputs, slices = {}, {}, []
    for key, fixed, moving in (("region_defender", sc.attacker, "defender"),
                               ("region_attacker", sc.defender, "attacker")):
        slices.append(slice_values(res, _anchor(fixed), moving))  # the verdicts and their values
        values = (slices[-1]["xs"], slices[-1]["ys"], slices[-1]["code"])
        classes[f"{moving}_slice"] = _slice_counts(values[2])
        if figures:
            plot_region_slice(res, _anchor(fixed), moving, folder / f"{key}.png", values=values)
            outputs[key] = f"{key}.png"
        else:
            outputs[key] = "not written: figures were not asked for (--no-figures)"
    outputs.update(write_values(res, slices, folder, figures))
    return classes, outputs


def out_path(args: argparse.Namespace, name: str) -> Path:
    """``--out``, else ``build/<spec name>``."""
    return Path(args.out) if args.out else Path("build") / name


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
    from reachavoid.screen import time_line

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


def _point_arg(text: str, flag: str) -> tuple[float, float]:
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


def _check_free(res: ContinuousResult, pts: np.ndarray, source: str) -> None:
    for cols, who in (((0, 1), "attacker"), ((2, 3), "defender")):
        free = res.in_free_space(pts[:, cols[0]], pts[:, cols[1]])
        if not free.all():
            k = int(np.argmin(free))
            raise SpecError(f"pair {k + 1}: the {who} point ({pts[k, cols[0]]:g}, {pts[k, cols[1]]:g}) "
                            "is not in the free space (inside the domain, outside every obstacle)",
                            source=source)


def query(args: argparse.Namespace, spec: ContinuousScenario) -> int:
    """Certified defender wins for start pairs from a CSV file or the command line."""
    if spec.team:
        from reachavoid.continuous import team_cli

        return team_cli.query(args, _scenario(args, spec))
    one = args.attacker_at is not None or args.defender_at is not None
    if one == (args.pairs is not None):
        raise SpecError("give either --pairs IN.csv --out OUT.csv or --attacker-at X,Y --defender-at X,Y",
                        source="<command line>")
    if one and (args.attacker_at is None or args.defender_at is None):
        raise SpecError("give both --attacker-at X,Y and --defender-at X,Y", source="<command line>")
    _check_out_flag(args, one)
    if not one:
        from reachavoid.staging import output_file

        pts = read_starts(args.pairs, ["xa", "ya", "xd", "yd"])
        with output_file(args.out) as st:
            res = solve_continuous(_scenario(args, spec))
            _check_free(res, pts, args.pairs)
            ver = res.winner(pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3])
            from reachavoid.continuous.values import pair_values

            write_pairs(st.path, ["xa", "ya", "xd", "yd"], pts, ver, pair_values(res, pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3], ver))
        c = ver.counts()
        print(f"{res.scenario.name}: {c['defender']} of {len(pts)} pairs certified for the defender, "
              f"{c['attacker']} for the attacker, {c['unknown']} no claim; wrote {st.out}")
        return 0
    pts = np.array([[*_point_arg(args.attacker_at, "--attacker-at"),
                     *_point_arg(args.defender_at, "--defender-at")]])
    res = solve_continuous(_scenario(args, spec))
    _check_free(res, pts, "<command line>")
    ver = res.winner(pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3])
    win, names = ver.code == 1, ver.names()
    xa, ya, xd, yd = (float(c) for c in pts[0])
    data: dict[str, Any] = {"xa": xa, "ya": ya, "xd": xd, "yd": yd, "defender_wins": int(win[0]),
                            "winner": str(names[0]), "margin": float(ver.margin[0])}
    from reachavoid.continuous.values import pair_values
    from reachavoid.continuous.values_report import value_json, value_text

    val = pair_values(res, pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3], verdict=ver)
    data.update(value_json(float(val.time[0]), float(val.slack[0]), int(val.how[0])))
    if win[0]:
        data["first_action"] = res.defender_action(xa, ya, xd, yd).to_json()
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(f"defender_wins: {data['defender_wins']}"
              + (f" (first action: {data['first_action']['mode']})" if win[0] else ""))
        print(f"winner: {data['winner']} (margin {data['margin']:.6g})")
        print(f"value: {value_text(data)}")
    return 0


def _check_out_flag(args: argparse.Namespace, one: bool) -> None:
    if not one and not args.out:
        raise SpecError("--pairs needs --out OUT.csv", source="<command line>")
    if one and args.out:
        raise SpecError("--out writes the answers for --pairs IN.csv; one start (--attacker-at, "
                        "--defender-at) is printed", source="<command line>", field="--out")


def write_pairs(path: Path, head: list[str], pts: np.ndarray, ver: Any, values: Any = None) -> None:
    """The query's answer file: the start columns, then defender_wins (0/1), winner and margin,
    and with ``values`` (:class:`reachavoid.continuous.values.Values`) time (seconds; ``inf``:
    holds forever, ``nan``: no claim), slack and certificate.

    ``ver`` is a three-valued ``Verdict``, or a boolean array of defender wins (teams).
    """
    from reachavoid.report import atomic_write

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


def simulate(args: argparse.Namespace, spec: ContinuousScenario) -> int:
    """Closed-loop plays in continuous time from the spec's start points, one per attacker policy.

    The defender is the certified one (strategy plus per-step controller). From a
    start pair that is not certified there is no strategy to run: the command
    refuses, unless ``--allow-fallback`` asks for a chasing defender, which the
    output then labels as such.
    """
    from reachavoid.continuous.policies import ATTACKERS
    from reachavoid.continuous.sim_command import simulate_spec, start_points, summary_lines

    if spec.team:
        raise SpecError("simulate plays one defender; a spec with defenders=(...) takes synth and query",
                        source=args.spec, field="defenders")
    if args.attacker_path:
        raise SpecError("--attacker-path names grid cells; a continuous spec takes --attacker-policy",
                        source="<command line>", field="--attacker-path")
    if args.attacker_policy and args.attacker_policy not in ATTACKERS:
        raise SpecError(f"a continuous spec takes one of {', '.join(ATTACKERS)}, got {args.attacker_policy!r}",
                        source="<command line>", field="attacker_policy")
    from reachavoid.staging import output_folder

    sc = _scenario(args, spec)
    policies = [args.attacker_policy] if args.attacker_policy else None
    with output_folder(out_path(args, sc.name)) as st:
        res = solve_continuous(sc)
        xa, xd = start_points(res.scenario)
        if not bool(res.defender_wins(xa[0], xa[1], xd[0], xd[1])) and not args.allow_fallback:
            raise SpecError(f"the start pair ({xa[0]:g}, {xa[1]:g}) / ({xd[0]:g}, {xd[1]:g}) is not a "
                            "certified defender win, so there is no strategy to simulate; --allow-fallback "
                            "plays a chasing defender instead (labelled)", source=args.spec, field="defender")
        results = simulate_spec(res, st.dir, policies, seed=args.seed, gif=getattr(args, "gif", True))
    if args.json:
        json.dump(results if len(results) > 1 else results[0], sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print("\n".join(summary_lines(results)))
    print(f"  files: {st.out}/ (" + ", ".join(sorted({f for r in results for f in r["files"]})) + ")")
    return 0
