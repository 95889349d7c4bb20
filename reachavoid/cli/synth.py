"""``reachavoid synth SPEC``: solve, check and write a grid, team or continuous spec's outputs."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from reachavoid.cli.shared import (
    grid_scenario,
    load,
    out_path,
    progress_printer,
    semantic_options,
)
from reachavoid.common.errors import SpecError
from reachavoid.grid.model.scenario import Scenario


def run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    from reachavoid.common.staging import output_folder
    from reachavoid.continuous.model.scenario import ContinuousScenario
    from reachavoid.estimate.resources import parse_size

    clock = args.clock
    clock.add("imports", time.perf_counter() - t0)
    t0 = time.perf_counter()
    limit = parse_size(args.max_memory) if getattr(args, "max_memory", None) else None
    loaded = load(args, limit)
    if isinstance(loaded, ContinuousScenario):
        clock.add("load", time.perf_counter() - t0)
        from reachavoid.cli.continuous import checked as continuous_module

        return int(continuous_module(args, loaded).synth(args, loaded))
    sc = grid_scenario(args, loaded)
    if sc.defenders is not None or sc.attackers is not None:  # several robots: reachavoid.teams
        from reachavoid.cli.teams import synth_team

        clock.add("load", time.perf_counter() - t0)
        return synth_team(sc, args)
    if args.check == "explicit":  # refuse before solving (and before staging --out), not after
        from reachavoid.grid.check.verify import CHECK_LIMIT
        from reachavoid.grid.model.partition import build_partition

        pairs = build_partition(sc).size ** 2
        if pairs > CHECK_LIMIT:
            raise SpecError(f"--check explicit runs up to {CHECK_LIMIT} cell pairs, this arena has {pairs}; "
                            "use --check auto or symbolic", source="<command line>", field="check")
    with output_folder(out_path(args, sc.name)) as st:
        from reachavoid.overrides import record

        record(args, st)
        clock.add("load", time.perf_counter() - t0)
        lines = _synth_grid(args, sc, limit, st)
    print("\n".join(lines))
    return 0


def _synth_grid(args: argparse.Namespace, sc: Scenario, limit: int | None, st: Any) -> list[str]:
    """Solve, check, tell the story and write every file into the staged folder; the lines to print."""
    from reachavoid.common import progress
    from reachavoid.grid.check.verify import check
    from reachavoid.grid.control.story import tell
    from reachavoid.grid.report.files import write_outputs
    from reachavoid.grid.report.outputs import merge_summary, write_story
    from reachavoid.grid.report.screen import synth_lines
    from reachavoid.grid.solve.synthesis import synthesize

    if sc.assumptions or sc.guarantees:  # the scenario's own GR(1) formulas: the general engine
        from reachavoid.cli.gr1 import synth_gr1

        return synth_gr1(args, sc, limit, st)
    clock = args.clock
    res = synthesize(sc, engine=args.engine, progress=progress_printer(args.quiet or args.json), memory_limit=limit)
    progress.clear()
    for k, v in res.timings.items():
        clock.add(k, v)
    t0 = time.perf_counter()
    report = check(res, args.check)
    clock.add("check", time.perf_counter() - t0)
    story = tell(res, args.nearest, limit)
    for k, v in story.timings.items():
        clock.add(k, v)
    t0 = time.perf_counter()
    with _dot_batch(args.figures) as dots:  # the automata's `dot` runs while the rest is written
        more, files2 = write_story(res, story, st.dir, figures=args.figures, dots=dots)
        extra, files = write_outputs(res, report, st.dir, figures=args.figures, dots=dots)
        if dots is not None:
            dots.finish()
    clock.add("outputs", time.perf_counter() - t0)
    stages, total = clock.stages()
    data = st.write_last("summary.json", merge_summary(res, report, extra, more, {**stages, "total": total}))
    if args.json:
        return [json.dumps(data, indent=2)]
    return synth_lines(res, report, data, stages, total, st.out, [Path(f) for f in data["files"]])


def _dot_batch(figures: bool) -> Any:
    """A :class:`reachavoid.viz.automaton.DotBatch` when figures are drawn (else no graphviz import)."""
    if not figures:
        from contextlib import nullcontext

        return nullcontext()
    from reachavoid.viz.automaton import DotBatch

    return DotBatch()


def add(sub: Any) -> None:
    y = sub.add_parser("synth", help="synthesize the defender's strategy (GR(1), omega on CUDD)")
    y.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    y.add_argument("--out", metavar="DIR", help="output folder (default build/<spec name>)")
    y.add_argument("--json", action="store_true", help="print summary.json")
    y.add_argument("--engine", choices=("auto", "fixpoint", "explicit", "omega"), default="auto",
                   help="auto (default: the faster of the next two, by a measured size predictor), "
                        "fixpoint (dedicated BDD fixpoints), explicit (bit-packed numpy sets), "
                        "or omega's generic GR(1) solver")
    y.add_argument("--check", choices=("auto", "symbolic", "explicit"), default="auto",
                   help="independent check at every size: the symbolic closure (BDD engine) or the "
                        "rank check (explicit engine; --check symbolic forces the closure), plus the "
                        "explicit one on small arenas (auto) or up to 10^6 pairs (explicit)")
    y.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True,
                   help="draw strategy.png (up to 400 states) and winning_region.png (up to 4096 cells); "
                        "about 1-3 s")
    y.add_argument("--quiet", action="store_true", help="no progress line")
    y.add_argument("--nearest", action=argparse.BooleanOptionalAction, default=None,
                   help="when unrealizable, search the nearest reading in which the defender wins "
                        "(default: for arenas of up to 400 cells)")
    semantic_options(y)
    from reachavoid.cli.continuous_options import add_options

    add_options(y)
    y.set_defaults(func=run)
