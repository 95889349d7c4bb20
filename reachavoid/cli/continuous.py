"""``reachavoid synth``, ``query`` and ``simulate`` on a continuous spec (ContinuousScenario).

The command line's parser and error handling live in :mod:`reachavoid.cli`; this
module loads, overrides, solves, and hands the result to the writers.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import numpy as np

from reachavoid.cli.continuous_input import check_out_flag, out_path, point_arg, read_starts
from reachavoid.cli.continuous_options import add_options
from reachavoid.common.errors import SpecError
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.report.summary import (
    class_lines,
    print_summary,
    region_slices,
    summary,
    write_pairs,
    write_summary,
)
from reachavoid.continuous.solve.result import ContinuousResult, solve_continuous
from reachavoid.grid.model.scenario import OPTIONS

__all__ = ["add_options", "synth", "query", "simulate"]

_OPTIONS = ("resolution", "tau", "cells_per_period")


def checked(args: argparse.Namespace, loaded: Any) -> Any:
    """The continuous game's command module, checking that no grid option was given."""
    for k in OPTIONS:
        if getattr(args, k, None) is not None:
            raise SpecError(f"--{k.replace('_', '-')} is not an option of a continuous spec",
                            source="<command line>")
    if getattr(args, "engine", "auto") != "auto":
        raise SpecError("--engine is not an option of a continuous spec (its solver is "
                        "reachavoid.continuous.solve.game)", source="<command line>")
    return sys.modules[__name__]


def _scenario(args: argparse.Namespace, sc: ContinuousScenario) -> ContinuousScenario:
    """The spec with the command line's overrides, refused if it will not fit the memory or time limit."""
    from reachavoid.estimate.resources import parse_size, require_memory, require_time

    changes = {k: getattr(args, k) for k in _OPTIONS if getattr(args, k, None) is not None}
    try:
        sc = sc.with_options(**changes)
    except SpecError as exc:
        raise exc.located("<command line>") from None
    source = getattr(args, "spec", "<command line>")
    limit = parse_size(args.max_memory) if getattr(args, "max_memory", None) else None
    require_memory(sc, limit, source=source)
    from reachavoid.common import progress

    progress.expect(require_time(sc, getattr(args, "max_time", None), source=source))
    return sc


def synth(args: argparse.Namespace, spec: ContinuousScenario) -> int:
    """Solve a continuous spec; write the saved strategy, summary.json and the two region slices."""
    from reachavoid.common.staging import output_folder

    if spec.team:
        from reachavoid.cli import continuous_team as team_cli

        return team_cli.synth(args, _scenario(args, spec))
    sc = _scenario(args, spec)
    with output_folder(out_path(args, sc.name)) as st:
        from reachavoid.overrides import record

        record(args, st)
        t0 = time.perf_counter()
        res = solve_continuous(sc)
        args.clock.add("solve", time.perf_counter() - t0)
        t0 = time.perf_counter()
        from reachavoid.continuous.control.saved import save_continuous

        save_continuous(res, st.dir)  # strategy.json + strategy.npz: `reachavoid next`, load_strategy
        classes, outputs = region_slices(res, st.dir, getattr(args, "figures", True))
        args.clock.add("outputs", time.perf_counter() - t0)
        from reachavoid.continuous.report.values import start_value, value_text

        value = start_value(res)
        data = write_summary(args, {**summary(res, classes), "value": value, "outputs": outputs}, st)
    p = res.parameters()
    lines = [f"{p['nx']}x{p['ny']} cells of side {p['cell_side_h']:.4g}, tau {p['tau']:.4g}, "
             f"{p['states']} states, {p['winning_states']} winning, {p['iterations']} iterations"]
    lines += class_lines(classes, data["obstructions"])
    if value is not None:
        pics = ", values.png" if getattr(args, "figures", True) else ""
        lines.append("value at the start: " + value_text(value) + f" (values.npz{pics})")
    return print_summary(args, data, st.out, "CERTIFIED: the defender wins", "\n  ".join(lines))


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
        from reachavoid.cli import continuous_team as team_cli

        return team_cli.query(args, _scenario(args, spec))
    one = args.attacker_at is not None or args.defender_at is not None
    if one == (args.pairs is not None):
        raise SpecError("give either --pairs IN.csv --out OUT.csv or --attacker-at X,Y --defender-at X,Y",
                        source="<command line>")
    if one and (args.attacker_at is None or args.defender_at is None):
        raise SpecError("give both --attacker-at X,Y and --defender-at X,Y", source="<command line>")
    check_out_flag(args, one)
    if not one:
        from reachavoid.common.staging import output_file

        pts = read_starts(args.pairs, ["xa", "ya", "xd", "yd"])
        with output_file(args.out) as st:
            res = solve_continuous(_scenario(args, spec))
            _check_free(res, pts, args.pairs)
            ver = res.winner(pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3])
            from reachavoid.continuous.solve.values import pair_values

            write_pairs(st.path, ["xa", "ya", "xd", "yd"], pts, ver,
                        pair_values(res, pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3], ver))
        c = ver.counts()
        print(f"{res.scenario.name}: {c['defender']} of {len(pts)} pairs certified for the defender, "
              f"{c['attacker']} for the attacker, {c['unknown']} no claim; wrote {st.out}")
        return 0
    pts = np.array([[*point_arg(args.attacker_at, "--attacker-at"),
                     *point_arg(args.defender_at, "--defender-at")]])
    res = solve_continuous(_scenario(args, spec))
    _check_free(res, pts, "<command line>")
    ver = res.winner(pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3])
    win, names = ver.code == 1, ver.names()
    xa, ya, xd, yd = (float(c) for c in pts[0])
    data: dict[str, Any] = {"xa": xa, "ya": ya, "xd": xd, "yd": yd, "defender_wins": int(win[0]),
                            "winner": str(names[0]), "margin": float(ver.margin[0])}
    from reachavoid.continuous.report.values import value_json, value_text
    from reachavoid.continuous.solve.values import pair_values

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


def simulate(args: argparse.Namespace, spec: ContinuousScenario) -> int:
    """Closed-loop plays in continuous time from the spec's start points, one per attacker policy.

    The defender is the certified one (strategy plus per-step controller). From a
    start pair that is not certified there is no strategy to run: the command
    refuses, unless ``--allow-fallback`` asks for a chasing defender, which the
    output then labels as such.
    """
    from reachavoid.cli.continuous_simulate import simulate_spec, start_points, summary_lines
    from reachavoid.continuous.control.policies import ATTACKERS

    if args.attacker_path:
        raise SpecError("--attacker-path names grid cells; a continuous spec takes --attacker-policy",
                        source="<command line>", field="--attacker-path")
    if args.attacker_policy and args.attacker_policy not in ATTACKERS:
        raise SpecError(f"a continuous spec takes one of {', '.join(ATTACKERS)}, got {args.attacker_policy!r}",
                        source="<command line>", field="attacker_policy")
    from reachavoid.common.staging import output_folder

    sc = _scenario(args, spec)
    policies = [args.attacker_policy] if args.attacker_policy else None
    if sc.team:
        from reachavoid.cli.continuous_team import simulate as simulate_team

        return simulate_team(args, sc, policies)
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
