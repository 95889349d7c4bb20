"""``reachavoid synth`` and ``query`` on a continuous spec with ``defenders=(...)``.

``query --pairs IN.csv`` reads the header ``xa,ya,xd1,yd1,xd2,yd2,...`` (one
column pair per defender, in the spec's order; ``xd,yd`` may name the first) and
writes the same columns plus ``defender_wins``. ``--attacker-at X,Y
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

from reachavoid.continuous.scenario import ContinuousScenario
from reachavoid.continuous.team_result import TEAM_GUARANTEE, TeamResult, solve_team_continuous
from reachavoid.errors import SpecError

__all__ = ["synth", "query", "summary", "header", "TeamSlice"]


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
    how = "certificate at the start (capture or guard)" if start else ("finite game" if game else None)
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
        from reachavoid.continuous.geometry import in_free_space

        return in_free_space(self.res.scenario, x, y)

    def defender_wins(self, xa: Any, ya: Any, xd: Any, yd: Any) -> np.ndarray:
        """Certified team wins with defender ``moving`` at (xd, yd), the others at their starts."""
        xy: list[Any] = [c for p in self.res.scenario.defenders for c in p]
        xy[2 * self.moving], xy[2 * self.moving + 1] = xd, yd
        return self.res.defender_wins(xa, ya, *xy)


def synth(args: argparse.Namespace, sc: ContinuousScenario) -> int:
    """Solve; write summary.json and region slices (each defender moving; the attacker moving)."""
    from reachavoid.continuous.cli import out_path, print_summary, write_summary
    from reachavoid.staging import output_folder
    from reachavoid.viz.continuous_region import plot_region_slice

    if not all(_is_point(v) for v in (sc.attacker, *sc.defenders)):
        raise SpecError("several defenders need start points (x, y), not regions", source=args.spec,
                        field="defenders")
    with output_folder(out_path(args, sc.name)) as st:
        t0 = time.perf_counter()
        try:
            res = solve_team_continuous(sc)
        except SpecError as exc:
            raise exc.located(args.spec) from None
        args.clock.add("solve", time.perf_counter() - t0)
        t0 = time.perf_counter()
        for i in range(res.k):
            plot_region_slice(TeamSlice(res, i), sc.attacker, "defender", st.dir / f"region_defender{i + 1}.png")
        plot_region_slice(TeamSlice(res, 0), sc.defenders[0], "attacker", st.dir / "region_attacker.png")
        args.clock.add("outputs", time.perf_counter() - t0)
        data = write_summary(args, summary(res), st)
    p = res.parameters()
    return print_summary(args, data, st.out, "CERTIFIED: the defenders win",
                         f"{res.k} defenders, {p['nx']}x{p['ny']} cells of side {p['cell_side_h']:.4g}, "
                         f"tau {p['tau']:.4g}, {p['states']} joint states, {p['winning_states']} winning, "
                         f"{p['iterations']} iterations")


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
    from reachavoid.continuous.cli import read_starts

    want = header(k)
    return read_starts(path, want, (["xa", "ya", "xd", "yd"] + want[4:],))


def query(args: argparse.Namespace, sc: ContinuousScenario) -> int:
    """Certified team wins for starts from a CSV file or the command line."""
    from reachavoid.continuous.geometry import in_free_space

    k = len(sc.defenders)
    one = args.attacker_at is not None or args.defender_at is not None
    if one == (args.pairs is not None) or (one and (args.attacker_at is None or args.defender_at is None)):
        raise SpecError("give either --pairs IN.csv --out OUT.csv or --attacker-at X,Y --defender-at "
                        + ",".join(f"X{i},Y{i}" for i in range(1, k + 1)), source="<command line>")
    from reachavoid.continuous.cli import _check_out_flag

    _check_out_flag(args, one)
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
        from reachavoid.continuous.cli import write_pairs
        from reachavoid.staging import output_file

        with output_file(args.out) as st:
            win = _solve(args, sc).defender_wins(*pts.T)
            write_pairs(st.path, header(k), pts, win)
        print(f"{sc.name}: {int(win.sum())} of {len(win)} starts certified ({k} defenders); wrote {st.out}")
        return 0
    win = _solve(args, sc).defender_wins(*pts.T)
    data = {**dict(zip(header(k), (float(c) for c in pts[0]))), "defender_wins": int(win[0])}
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(f"defender_wins: {data['defender_wins']}")
    return 0
