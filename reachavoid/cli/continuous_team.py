"""``reachavoid synth`` and ``query`` on a continuous spec with ``defenders=(...)``.

``query --pairs IN.csv`` reads the header ``xa,ya,xd1,yd1,xd2,yd2,...`` (one
column pair per defender, in the spec's order; ``xd,yd`` may name the first) and
writes the same columns plus ``defender_wins``, ``winner`` and ``margin`` (the
three-valued verdict, :meth:`TeamResult.winner`). ``--attacker-at X,Y
--defender-at X1,Y1,X2,Y2,...`` does one start.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError
from reachavoid.continuous.model.scenario import ContinuousScenario
from reachavoid.continuous.solve.team_result import (
    TEAM_GUARANTEE,
    TeamResult,
    solve_team_continuous,
)

__all__ = ["synth", "query", "simulate", "summary", "header", "TeamSlice"]


def header(k: int) -> list[str]:
    """The query file's columns for k defenders."""
    return ["xa", "ya"] + [c for i in range(1, k + 1) for c in (f"xd{i}", f"yd{i}")]


def _is_point(v: Any) -> bool:
    return len(v) == 2 and isinstance(v[0], float)


def verdict(res: TeamResult) -> dict[str, Any]:
    """The verdict for the scenario's start points (regions: not certified by this command)."""
    sc = res.scenario
    starts = (sc.attacker, *sc.defenders)
    if not all(_is_point(v) for v in starts):
        raise SpecError("several defenders need start points (x, y), not regions", field="defenders")
    xy = [c for p in starts for c in p]
    game = bool(res.game_wins(*xy))
    start = bool(res.start_certificate(*xy))
    how = "certificate at the start (capture, guard or aimed guard)" if start else ("finite game" if game else None)
    return {"defender_wins": game or start, "certified_by": how}


def summary(res: TeamResult) -> dict[str, Any]:
    """The content of summary.json for a several-defender continuous spec."""
    return {"scenario": res.scenario.name, "game": "continuous", "defenders": res.k,
            "spec": res.scenario.to_json(), **verdict(res), "parameters": res.parameters(),
            "guarantee": TEAM_GUARANTEE}


@dataclass(frozen=True)
class TeamSlice:
    """A two-player view of a team result for the region pictures.

    ``defender_wins(xa, ya, xd, yd)`` puts defender ``moving`` at (xd, yd) and every
    other defender at its start point.
    """

    res: TeamResult
    moving: int

    @property
    def scenario(self) -> ContinuousScenario:
        """The team scenario."""
        return self.res.scenario

    def in_free_space(self, x: Any, y: Any) -> np.ndarray:
        """Whether points lie in the free space."""
        from reachavoid.continuous.model.geometry import in_free_space

        return in_free_space(self.res.scenario, x, y)

    def _starts(self, xd: Any, yd: Any) -> list[Any]:
        xy: list[Any] = [c for p in self.res.scenario.defenders for c in p]
        xy[2 * self.moving], xy[2 * self.moving + 1] = xd, yd
        return xy

    def defender_wins(self, xa: Any, ya: Any, xd: Any, yd: Any) -> np.ndarray:
        """Certified team wins with defender ``moving`` at (xd, yd), the others at their starts."""
        return self.res.defender_wins(xa, ya, *self._starts(xd, yd))

    def winner(self, xa: Any, ya: Any, xd: Any, yd: Any) -> Any:
        """The three-valued verdict with defender ``moving`` at (xd, yd), the others at their starts."""
        return self.res.winner(xa, ya, *self._starts(xd, yd))

    def others(self) -> tuple[tuple[float, float], ...]:
        """The start points of the defenders held fixed."""
        return tuple(p for i, p in enumerate(self.res.scenario.defenders) if i != self.moving)


#: Sample points per axis of a team's region slice (fewer than one defender's: each point costs k guards).
TEAM_SAMPLES = 160


def _pictures(res: TeamResult, folder: Any) -> dict[str, dict[str, int]]:
    """One region picture per defender moving (the others fixed), one with the attacker moving; class counts."""
    from reachavoid.continuous.report.summary import slice_counts
    from reachavoid.viz.continuous_region import plot_region_slice, region_slice

    sc, classes = res.scenario, {}
    def named(idx: list[int]) -> str:
        return "defender" + ("s " if len(idx) > 1 else " ") + ", ".join(str(j + 1) for j in idx)

    views = [(f"region_defender{i + 1}.png", TeamSlice(res, i), sc.attacker, "defender",
              f"{sc.name}: defender {i + 1} moving, {named([j for j in range(res.k) if j != i])} "
              "fixed (squares)") for i in range(res.k)]
    views.append(("region_attacker.png", TeamSlice(res, 0), sc.defenders[0], "attacker",
                  f"{sc.name}: attacker moving, defender 1 fixed (dot)"
                  + (f", {named(list(range(1, res.k)))} (squares)" if res.k > 1 else "")))
    for name, view, fixed, moving, title in views:
        values = region_slice(view, fixed, moving, samples=TEAM_SAMPLES)
        classes[name[len("region_"):-len(".png")] + "_slice"] = slice_counts(values[2])
        others = view.others() if moving == "defender" else sc.defenders[1:]
        plot_region_slice(view, fixed, moving, folder / name, values=values, title=title, others=others)
    return classes


def synth(args: argparse.Namespace, sc: ContinuousScenario) -> int:
    """Solve; write the saved strategy, summary.json and region slices (each defender moving; the attacker moving)."""
    from reachavoid.cli.continuous_input import out_path
    from reachavoid.common.staging import output_folder
    from reachavoid.continuous.report.summary import class_lines, print_summary, write_summary
    from reachavoid.continuous.solve.verdict import obstructions

    if not all(_is_point(v) for v in (sc.attacker, *sc.defenders)):
        raise SpecError("several defenders need start points (x, y), not regions", source=args.spec,
                        field="defenders")
    from reachavoid.overrides import record

    with output_folder(out_path(args, sc.name)) as st:
        record(args, st)
        t0 = time.perf_counter()
        try:
            res = solve_team_continuous(sc)
        except SpecError as exc:
            raise exc.located(args.spec) from None
        args.clock.add("solve", time.perf_counter() - t0)
        t0 = time.perf_counter()
        from reachavoid.continuous.control.team_saved import save_continuous_team

        save_continuous_team(res, st.dir)  # strategy.json + strategy.npz: `reachavoid next`, load_strategy
        classes = _pictures(res, st.dir)
        args.clock.add("outputs", time.perf_counter() - t0)
        data = write_summary(args, {**summary(res), "classes": classes,
                                    "obstructions": obstructions(res._single())}, st)
    p = res.parameters()
    lines = [f"{res.k} defenders, {p['nx']}x{p['ny']} cells of side {p['cell_side_h']:.4g}, "
             f"tau {p['tau']:.4g}, {p['states']} joint states, {p['winning_states']} winning, "
             f"{p['iterations']} iterations"]
    lines += class_lines(classes, data["obstructions"])
    return print_summary(args, data, st.out, "CERTIFIED: the defenders win", "\n  ".join(lines))


def _solve(args: argparse.Namespace, sc: ContinuousScenario) -> TeamResult:
    try:
        return solve_team_continuous(sc)
    except SpecError as exc:
        raise exc.located(args.spec) from None


def _numbers(text: str, n: int, flag: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) != n or not all(np.isfinite(vals)):
        raise SpecError(f"{flag} needs {n} numbers separated by commas, got {text!r}", source="<command line>")
    return vals


def read_pairs(path: str, k: int) -> np.ndarray:
    """The starts of a query file for k defenders, (rows, 2 + 2k)."""
    from reachavoid.cli.continuous_input import read_starts

    want = header(k)
    return read_starts(path, want, (["xa", "ya", "xd", "yd"] + want[4:],))


def query(args: argparse.Namespace, sc: ContinuousScenario) -> int:
    """Certified team wins for starts from a CSV file or the command line."""
    from reachavoid.continuous.model.geometry import in_free_space

    k = len(sc.defenders)
    one = args.attacker_at is not None or args.defender_at is not None
    if one == (args.pairs is not None) or (one and (args.attacker_at is None or args.defender_at is None)):
        raise SpecError("give either --pairs IN.csv --out OUT.csv or --attacker-at X,Y --defender-at "
                        + ",".join(f"X{i},Y{i}" for i in range(1, k + 1)), source="<command line>")
    from reachavoid.cli.continuous_input import check_out_flag

    check_out_flag(args, one)
    pts = np.array([_numbers(args.attacker_at, 2, "--attacker-at")
                    + _numbers(args.defender_at, 2 * k, f"--defender-at (one X,Y per defender, {k})")]) \
        if one else read_pairs(args.pairs, k)
    source = "<command line>" if one else args.pairs
    for j in range(k + 1):
        free = in_free_space(sc, pts[:, 2 * j], pts[:, 2 * j + 1])
        if not free.all():
            r = int(np.argmin(free))
            raise SpecError(f"row {r + 1}: the point ({pts[r, 2 * j]:g}, {pts[r, 2 * j + 1]:g}) of "
                            f"{header(k)[2 * j][1:]} is not in the free space", source=source)
    if not one:
        from reachavoid.common.staging import output_file
        from reachavoid.continuous.report.summary import write_pairs
        from reachavoid.continuous.solve.values import team_pair_values

        with output_file(args.out) as st:
            res = _solve(args, sc)
            ver = res.winner(*pts.T)
            write_pairs(st.path, header(k), pts, ver, team_pair_values(res, *pts.T, verdict=ver))
        c = ver.counts()
        print(f"{sc.name}: {c['defender']} of {len(pts)} starts certified for the defenders ({k}), "
              f"{c['attacker']} for the attacker, {c['unknown']} no claim; wrote {st.out}")
        return 0
    from reachavoid.continuous.report.values import value_json, value_text
    from reachavoid.continuous.solve.values import team_pair_values

    res = _solve(args, sc)
    ver = res.winner(*pts.T)
    val = team_pair_values(res, *pts.T, verdict=ver)
    data = {**dict(zip(header(k), (float(c) for c in pts[0]))), "defender_wins": int(ver.code[0] == 1),
            "winner": str(ver.names()[0]), "margin": float(ver.margin[0]),
            **value_json(float(val.time[0]), float(val.slack[0]), int(val.how[0]))}
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(f"defender_wins: {data['defender_wins']}")
        print(f"winner: {data['winner']} (margin {data['margin']:.6g})")
        print(f"value: {value_text(data)}")
    return 0


def simulate(args: argparse.Namespace, sc: ContinuousScenario, policies: list[str] | None) -> int:
    """Closed-loop team plays from the spec's start points (:mod:`reachavoid.cli.continuous_team_simulate`);
    an uncertified start is refused unless ``--allow-fallback`` (chasing defenders, labelled)."""
    from reachavoid.cli.continuous_team_simulate import simulate_team_spec, team_lines
    from reachavoid.common.staging import output_folder

    if not all(_is_point(v) for v in (sc.attacker, *sc.defenders)):
        raise SpecError("several defenders need start points (x, y), not regions", source=args.spec,
                        field="defenders")
    from reachavoid.cli.continuous_input import out_path

    with output_folder(out_path(args, sc.name)) as st:
        res = _solve(args, sc)
        xy = [c for p in (sc.attacker, *sc.defenders) for c in p]
        certified = bool(res.defender_wins(*xy))
        if not certified and not args.allow_fallback:
            raise SpecError("the start is not a certified win of the defenders, so there is no strategy to "
                            "simulate; --allow-fallback plays chasing defenders instead (labelled)",
                            source=args.spec, field="defenders")
        results = simulate_team_spec(res, st.dir, policies, args.seed, getattr(args, "gif", True), certified)
    if args.json:
        json.dump(results if len(results) > 1 else results[0], sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print("\n".join(team_lines(results)))
    print(f"  files: {st.out}/ (" + ", ".join(sorted({f for r in results for f in r["files"]})) + ")")
    return 0
