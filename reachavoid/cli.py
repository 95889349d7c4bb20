"""Command line: ``reachavoid games|synth|query|matrix|simulate|export SPEC [options]``,
``reachavoid next DIR``, ``reachavoid sweep SWEEP``.

Bad input (a malformed spec, an unknown cell or option) prints one line
``reachavoid: error: ...`` and exits with status 2. A command's outputs are
staged (:mod:`reachavoid.staging`): ``--out`` is checked before any solving and
holds this run's files only when all are written. Ctrl-C, SIGTERM and
``--max-time`` stop any command but ``sweep`` within a second (:mod:`reachavoid.abort`:
exit 130, or 2 for the deadline), leaving ``--out`` as it was.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from reachavoid.cli_limits import add_limit_options
from reachavoid.errors import ReachAvoidError, SizeLimitError, SpecError
from reachavoid.scenario import OPTIONS, Scenario, load_spec

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise SpecError(f"{message} (see '{self.prog} --help')", source="<command line>")


class _LazyChoices(Sequence[str]):
    """argparse choices read from a module only when they are used (``simulate`` loads the
    solver's chain: importing it for every command cost 0.25 s of ``reachavoid --help``)."""

    def __init__(self, *where: tuple[str, str]) -> None:
        self._where = where

    def _values(self) -> tuple[str, ...]:
        import importlib

        names = (n for module, name in self._where for n in getattr(importlib.import_module(module), name))
        return tuple(dict.fromkeys(names))

    def __getitem__(self, i):
        return self._values()[i]

    def __len__(self) -> int:
        return len(self._values())

    def __contains__(self, x: object) -> bool:
        return x in self._values()

    def __iter__(self):
        return iter(self._values())


def _semantic_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("semantics (override the spec file; see docs/SEMANTICS.md)")
    for opt in ("objective", "capture", "encoding"):
        g.add_argument(f"--{opt}", choices=OPTIONS[opt])
    g.add_argument("--defender-moves", dest="defender_moves", choices=OPTIONS["defender_moves"])
    g.add_argument("--neighbours", type=int, choices=OPTIONS["neighbours"])
    g.add_argument("--stay", action=argparse.BooleanOptionalAction, default=None)
    g.add_argument("--game-stay", dest="game_stay", action=argparse.BooleanOptionalAction, default=None)
    add_limit_options(p)


def _scenario(args: argparse.Namespace, loaded: Any = None) -> Scenario:
    from reachavoid.resources import parse_size, require_memory, require_time

    limit = parse_size(args.max_memory) if getattr(args, "max_memory", None) else None
    sc = loaded if loaded is not None else load_spec(args.spec, max_memory=limit)
    if not isinstance(sc, Scenario):
        raise SpecError(f"'{args.command}' needs a grid or polygon-cell spec (Scenario); this one is a "
                        "ContinuousScenario (use synth, query)", source=args.spec)
    for k in ("resolution", "tau", "cells_per_period"):
        if getattr(args, k, None) is not None:
            raise SpecError(f"--{k.replace('_', '-')} is only for continuous specs", source="<command line>")
    changes = {k: getattr(args, k) for k in OPTIONS if getattr(args, k, None) is not None}
    if changes.get("stay") is False and "game_stay" not in changes:
        changes["game_stay"] = False
    try:
        sc = sc.with_options(**changes)
    except SpecError as exc:
        raise exc.located("<command line>") from None
    engine = getattr(args, "engine", "auto")
    require_memory(sc, limit, source=args.spec, engine=engine)
    if args.command in ("synth", "simulate"):
        from reachavoid import progress

        progress.expect(require_time(sc, getattr(args, "max_time", None), source=args.spec, engine=engine))
    return sc


def _print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2)
    sys.stdout.write("\n")


def _cmd_games(args: argparse.Namespace) -> int:
    from reachavoid.abstraction import build_abstraction
    from reachavoid.games import count_note, game_at

    sc = _scenario(args)
    if args.table:
        ab = _write_table(args, sc)
    else:
        ab = build_abstraction(sc)  # one game needs one matrix, not the table
    if args.defender or args.attacker:
        if not (args.defender and args.attacker):
            raise SpecError("give both --defender and --attacker", source="<command line>")
        try:
            game = game_at(ab, args.defender, args.attacker, mixed=args.mixed)
        except SpecError as exc:
            raise exc.located("<command line>") from None
        except ValueError as exc:
            raise SpecError(str(exc), source="<command line>") from None
        if args.json:
            _print_json(game.to_json())
        else:
            print(_format_game(game))
    elif not args.table:
        print(count_note(ab))
    return 0


def _write_table(args: argparse.Namespace, sc: Scenario) -> Any:
    """``--table CSV``: the whole decision table, staged (nothing is written unless all of it is)."""
    from reachavoid.abstraction import build_abstraction
    from reachavoid.games import build_games, require_csv_size
    from reachavoid.staging import output_file

    if args.defender and not args.attacker or args.attacker and not args.defender:
        raise SpecError("give both --defender and --attacker", source="<command line>")
    with output_file(args.table, "--table") as st:
        ab = build_abstraction(sc)
        try:
            require_csv_size(ab)  # before computing a table that will not be written
        except SizeLimitError as exc:
            raise SpecError(f"{exc}; ask for one game with --defender and --attacker",
                            source="<command line>", field="--table") from None
        table = build_games(ab, keep_values=True)
        rows = table.write_csv(st.path)
    print(f"{table.count_note()}\nwrote {rows} rows (defender, attacker, security moves) to {st.out}")
    return ab


def _format_game(game: Any) -> str:
    def cell(x: float) -> str:
        return "+inf" if x == float("inf") else f"{x:.3f}"

    width = max(8, *(len(c) for c in game.cols))
    head = " " * 10 + "".join(f"{c:>{width + 2}}" for c in game.cols)
    lines = [
        f"game: defender {game.defender}, attacker {game.attacker} "
        "(rows: defender moves, columns: attacker moves; defender maximises)",
        head,
    ]
    for name, row in zip(game.rows, game.matrix):
        lines.append(f"{name:>10}" + "".join(f"{cell(x):>{width + 2}}" for x in row))
    lines.append(f"maximin {cell(game.maximin)}, minimax {cell(game.minimax)}, "
                 f"saddle point: {'yes' if game.saddle_point else 'no'}")
    lines.append(f"security moves: {', '.join(game.security_moves) or '(none)'}")
    if game.mixed_value is not None:
        lines.append(f"mixed value: {cell(game.mixed_value)}")
    return "\n".join(lines)


def _progress(quiet: bool):
    """A progress printer for long fixpoints (:mod:`reachavoid.progress`: stderr, terminals only)."""
    if quiet or not sys.stderr.isatty():
        return None
    from reachavoid import progress

    def show(kind: str, iteration: int, nodes: int, elapsed: float) -> None:
        progress.tick(f"{kind} fixpoint: iteration {iteration}, {nodes} BDD nodes")

    return show


def _continuous(args: argparse.Namespace, loaded: Any) -> Any:
    """The continuous game's command module, checking that no grid option was given."""
    from reachavoid.continuous import cli as continuous_cli

    for k in OPTIONS:
        if getattr(args, k, None) is not None:
            raise SpecError(f"--{k.replace('_', '-')} is not an option of a continuous spec",
                            source="<command line>")
    if getattr(args, "engine", "auto") != "auto":
        raise SpecError("--engine is not an option of a continuous spec (its solver is "
                        "reachavoid.continuous.solve)", source="<command line>")
    return continuous_cli


def _cmd_synth(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    from reachavoid.continuous.scenario import ContinuousScenario
    from reachavoid.resources import parse_size
    from reachavoid.staging import output_folder

    clock = args.clock
    clock.add("imports", time.perf_counter() - t0)
    t0 = time.perf_counter()
    limit = parse_size(args.max_memory) if getattr(args, "max_memory", None) else None
    loaded = load_spec(args.spec, max_memory=limit)
    if isinstance(loaded, ContinuousScenario):
        clock.add("load", time.perf_counter() - t0)
        return int(_continuous(args, loaded).synth(args, loaded))
    sc = _scenario(args, loaded)
    if sc.defenders is not None or sc.attackers is not None:  # several robots: reachavoid.teams
        from reachavoid.teams.cli import synth_team

        clock.add("load", time.perf_counter() - t0)
        return synth_team(sc, args)
    if args.check == "explicit":  # refuse before solving (and before staging --out), not after
        from reachavoid.partition import build_partition
        from reachavoid.verify import CHECK_LIMIT

        pairs = build_partition(sc).size ** 2
        if pairs > CHECK_LIMIT:
            raise SpecError(f"--check explicit runs up to {CHECK_LIMIT} cell pairs, this arena has {pairs}; "
                            "use --check auto or symbolic", source="<command line>", field="check")
    with output_folder(_out_path(args, sc.name)) as st:
        clock.add("load", time.perf_counter() - t0)
        lines = _synth_grid(args, sc, limit, st)
    print("\n".join(lines))
    return 0


def _synth_grid(args: argparse.Namespace, sc: Scenario, limit: int | None, st: Any) -> list[str]:
    """Solve, check, tell the story and write every file into the staged folder; the lines to print."""
    from reachavoid import progress
    from reachavoid.outputs import merge_summary, write_story
    from reachavoid.report import write_outputs
    from reachavoid.screen import synth_lines
    from reachavoid.story import tell
    from reachavoid.synthesis import synthesize
    from reachavoid.verify import check

    clock = args.clock
    res = synthesize(sc, engine=args.engine, progress=_progress(args.quiet or args.json), memory_limit=limit)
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


def _cmd_query(args: argparse.Namespace) -> int:
    from reachavoid.continuous.scenario import ContinuousScenario
    from reachavoid.resources import parse_size

    loaded = load_spec(args.spec, max_memory=parse_size(args.max_memory) if args.max_memory else None)
    if not isinstance(loaded, ContinuousScenario):
        raise SpecError("query needs a continuous spec (ContinuousScenario)", source=args.spec)
    return int(_continuous(args, loaded).query(args, loaded))


def _out_path(args: argparse.Namespace, name: str) -> Path:
    """``--out``, else ``build/<spec name>``."""
    return Path(args.out) if args.out else Path("build") / name


def _cmd_matrix(args: argparse.Namespace) -> int:
    from reachavoid.resources import parse_size, require_memory
    from reachavoid.screen import format_play
    from reachavoid.semantics_table import semantics_table

    sc = _scenario(args)
    limit = parse_size(args.max_memory) if args.max_memory else None
    require_memory(sc.with_options(defender_moves="game"), limit,
                   source=f"{args.spec} (matrix solves the game-guided defender too)")
    rows = semantics_table(sc)
    if args.json:
        _print_json(rows)
        return 0
    print(f"{sc.name}: who wins from the initial cells ({', '.join(sc.attacker)} vs {', '.join(sc.defender)})")
    print(f"{'objective':<12}{'defender':<9}{'stay':<7}{'capture':<11}{'winner':<10}{'winning pairs':>14}  attacker's evasion")
    for r in rows:
        who = "defender" if r["realizable"] else "attacker"
        line = f"{r['objective']:<12}{r['defender_moves']:<9}{str(r['stay']):<7}{r['capture']:<11}{who:<10}{r['winning_count']:>9} / {r['pairs']:<4}"
        if r.get("evasion"):
            line += "  " + format_play(r["evasion"])
        print(line)
    return 0


def _runs(args: argparse.Namespace, sc: Scenario) -> list[dict[str, Any]]:
    """What to simulate: the command line's path or policy, else the spec's ``figures``."""
    from reachavoid.scenario import load_module

    if args.attacker_path and args.attacker_policy not in (None, "path"):
        raise SpecError("give either --attacker-path or --attacker-policy", source="<command line>")
    if args.attacker_path:
        path = [x.strip() for x in args.attacker_path.split(",") if x.strip()]
        return [{"name": "sim", "policy": "path", "attacker_path": path, "options": {}}]
    if args.attacker_policy:
        return [{"name": f"sim_{args.attacker_policy}", "policy": args.attacker_policy, "options": {}}]
    figures = load_module(args.spec).get("figures")
    if figures is None:
        return [{"name": "sim", "policy": None, "options": {}}]
    if not isinstance(figures, list) or not all(isinstance(f, dict) and "name" in f for f in figures):
        raise SpecError("must be a list of dicts with 'name' and 'attacker_path' or 'policy'",
                        source=args.spec, field="figures")
    return [{"policy": "path" if "attacker_path" in f else f.get("policy"), "options": {}, **f} for f in figures]


def _cmd_simulate(args: argparse.Namespace) -> int:
    from reachavoid.continuous.scenario import ContinuousScenario
    from reachavoid.resources import parse_size

    loaded = load_spec(args.spec, max_memory=parse_size(args.max_memory) if args.max_memory else None)
    if isinstance(loaded, ContinuousScenario):
        return int(_continuous(args, loaded).simulate(args, loaded))
    return _simulate_grid(args, loaded)


def _simulate_grid(args: argparse.Namespace, loaded: Scenario) -> int:
    from reachavoid.simulate import ATTACKER_POLICIES
    from reachavoid.staging import output_folder

    if args.attacker_policy and args.attacker_policy not in ATTACKER_POLICIES:
        raise SpecError(f"--attacker-policy {args.attacker_policy} is for continuous specs; a grid spec takes "
                        f"one of {', '.join(ATTACKER_POLICIES)}", source="<command line>", field="--attacker-policy")
    base = _scenario(args, loaded)
    runs = _runs(args, base)
    with output_folder(_out_path(args, base.name)) as st:
        results = [_simulate_run(args, base, run, st.dir, gif=args.gif and k == 0) for k, run in enumerate(runs)]
    if args.json:
        _print_json(results if len(results) > 1 else results[0])
        return 0
    from reachavoid.screen import simulate_lines

    for r in results:
        print("\n".join(simulate_lines(r, st.out)))
    return 0


def _simulate_run(args: argparse.Namespace, base: Scenario, run: dict[str, Any], folder: Path,
                  gif: bool) -> dict[str, Any]:
    """Solve, check and play one run; write ``<name>.png`` (and ``.gif``) and ``<name>.json``."""
    from reachavoid import viz
    from reachavoid.report import atomic_write
    from reachavoid.simulate import simulate
    from reachavoid.synthesis import synthesize
    from reachavoid.verify import check

    try:
        sc = base.with_options(**run.get("options", {}))
    except SpecError as exc:
        raise exc.located(args.spec) from None
    res = synthesize(sc)
    check(res)
    policy = run["policy"] or ("straight" if res.realizable else "counter")
    _check_start(res, run, policy, args.allow_fallback)
    traj = simulate(res, policy=policy, attacker_path=run.get("attacker_path"), seed=args.seed)
    part = res.spec.abstraction.partition
    name = run["name"]
    viz.trajectory_png(traj, part, folder / f"{name}.png", sc)  # Pillow: Fig. 4 without matplotlib
    files = [f"{name}.png"]
    if gif:
        viz.trajectory_gif(traj, part, folder / f"{name}.gif", scenario=sc)  # Pillow, as the PNG
        files.append(f"{name}.gif")
    data = {"name": name, "realizable": res.realizable, "semantics": sc.semantics(),
            "defender": "strategy" if traj.fallback_moves == 0 else
            "chasing fallback (NOT the synthesized strategy: the defender loses from its start)",
            **traj.to_json(), "files": sorted([*files, f"{name}.json"])}
    atomic_write(folder / f"{name}.json", json.dumps(data, indent=2) + "\n")
    return data


def _check_start(res: Any, run: dict[str, Any], policy: str, allow_fallback: bool) -> None:
    """The path starts in a spec attacker cell; a losing start needs --allow-fallback.

    From a winning start the strategy keeps the state winning, so the simulation
    falls back to the chaser exactly when the start is losing (no defender start
    wins against this attacker start).
    """
    sc = res.scenario
    part = res.spec.abstraction.partition
    path = run.get("attacker_path")
    if path:
        a0 = part.cell(str(path[0]), "attacker_path")
        if part.names[a0] not in sc.attacker:
            raise SpecError(f"the path starts in {path[0]}, which is not one of the spec's attacker "
                            f"cells ({', '.join(sc.attacker)})", source="<command line>",
                            field="--attacker-path")
    else:
        starts = res.spec.abstraction.initial("attacker")
        a0 = starts[0]
        if policy == "counter":
            a0 = next((x for x in starts if res.witness.get(x, -1) < 0), a0)
    if res.witness.get(a0, -1) < 0 and policy != "counter" and not allow_fallback:
        d0 = res.spec.abstraction.initial("defender")[0]
        raise SpecError(
            f"the defender loses from attacker {part.names[a0]}, defender {part.names[d0]} under this "
            "reading, so the strategy has no moves there; pass --allow-fallback to watch a chasing "
            "fallback instead (labelled), or pick a reading in which it wins (reachavoid synth "
            "lists them)", source="<command line>", field="--attacker-path")


def _cmd_next(args: argparse.Namespace) -> int:
    from reachavoid.export import load_strategy

    strat = load_strategy(args.dir)
    from reachavoid.continuous.next_cli import grid_args, is_continuous

    if is_continuous(strat):
        from reachavoid.continuous.next_cli import next_command

        return next_command(args, strat)
    grid_args(args)
    try:
        ans = strat.query(args.attacker, args.defender, args.attacker_to)
    except SpecError as exc:
        folder = Path(args.dir) if Path(args.dir).is_dir() else Path(args.dir).parent
        nearest = folder / "strategy_nearest.json"
        if "does not win" in str(exc) and not strat.meta["realizable"] and nearest.exists():
            raise SpecError(f"{exc.detail}; this reading is unrealizable: the nearest reading in "
                            f"which the defender wins is saved as {nearest}", source=exc.source,
                            field=exc.field) from None
        raise
    if args.json:
        _print_json(ans)
        return 0
    end = " (captured)" if ans["captured"] else (" (game over)" if ans["game_over"] else "")
    print(f"defender {ans['defender']} -> {ans['defender_to']}{end} "
          f"(attacker {ans['attacker']} -> {ans['attacker_to']})")
    return 0


def _add_games(sub: Any) -> None:
    g = sub.add_parser("games", help="the matrix games of eq. (7) and the decision table (17)")
    g.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    g.add_argument("--defender", help="defender cell of the game to print")
    g.add_argument("--attacker", help="attacker cell of the game to print")
    g.add_argument("--json", action="store_true", help="print the game as JSON")
    g.add_argument("--mixed", action="store_true", help="also the mixed-strategy value (LP)")
    g.add_argument("--table", metavar="CSV", help="write the whole decision table to CSV")
    _semantic_options(g)
    g.set_defaults(func=_cmd_games)


def _add_synth(sub: Any) -> None:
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
                   help="draw strategy.png (up to 400 states) and winning_region.png (up to 100 cells); "
                        "about 1-3 s")
    y.add_argument("--quiet", action="store_true", help="no progress line")
    y.add_argument("--nearest", action=argparse.BooleanOptionalAction, default=None,
                   help="when unrealizable, search the nearest reading in which the defender wins "
                        "(default: for arenas of up to 400 cells)")
    _semantic_options(y)
    from reachavoid.continuous.options import add_options

    add_options(y)
    y.set_defaults(func=_cmd_synth)


def _add_query(sub: Any) -> None:
    from reachavoid.continuous.options import add_options

    q = sub.add_parser("query", help="certified defender wins for start pairs (continuous specs)")
    q.add_argument("spec", help="a continuous spec file, e.g. specs/continuous_open.py")
    q.add_argument("--pairs", metavar="IN.csv", help="start pairs, header xa,ya,xd,yd")
    q.add_argument("--out", metavar="OUT.csv", help="the pairs with a column defender_wins (0/1)")
    q.add_argument("--attacker-at", dest="attacker_at", metavar="X,Y", help="one attacker start")
    q.add_argument("--defender-at", dest="defender_at", metavar="X,Y", help="one defender start")
    q.add_argument("--json", action="store_true", help="print the answer as JSON")
    add_options(q)
    add_limit_options(q)
    q.set_defaults(func=_cmd_query)


def _add_matrix(sub: Any) -> None:
    m = sub.add_parser("matrix", help="who wins under every objective, defender moves, stay, capture")
    m.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    m.add_argument("--json", action="store_true")
    _semantic_options(m)
    m.set_defaults(func=_cmd_matrix)


def _add_simulate(sub: Any) -> None:
    from reachavoid.continuous.options import add_options

    s = sub.add_parser("simulate", help="closed-loop continuous simulation (cvxpy controllers)")
    s.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    s.add_argument("--attacker-path", metavar="P11,P12,...", help="a scripted attacker path")
    s.add_argument("--attacker-policy", choices=_LazyChoices(("reachavoid.simulate", "ATTACKER_POLICIES"),
                                                                 ("reachavoid.continuous.policies", "ATTACKERS")),
                   metavar="POLICY", help="an attacker policy: %(choices)s")
    s.add_argument("--seed", type=int, default=0, help="seed of the random policy")
    s.add_argument("--out", metavar="DIR", help="output folder (default build/<spec name>)")
    s.add_argument("--json", action="store_true", help="print the trajectory summary as JSON")
    s.add_argument("--gif", action=argparse.BooleanOptionalAction, default=True,
                   help="also write the first run's animation <name>.gif (default; --no-gif: only the "
                        "still <name>.png and <name>.json)")
    s.add_argument("--allow-fallback", action="store_true",
                   help="simulate from a state the defender loses: its moves then come from a "
                        "chasing fallback, not from the strategy (labelled as such)")
    _semantic_options(s)
    add_options(s)
    s.set_defaults(func=_cmd_simulate)


def _add_next(sub: Any) -> None:
    x = sub.add_parser("next", help="the defender's next move from a saved strategy (synth writes it)")
    x.add_argument("dir", metavar="DIR", help="a synth output folder, or a strategy*.json file")
    x.add_argument("--attacker", help="the attacker's cell (grid game)")
    x.add_argument("--defender", help="the defender's cell (grid game)")
    x.add_argument("--attacker-to", dest="attacker_to", help="the attacker's new cell (grid game)")
    x.add_argument("--json", action="store_true", help='print {"defender_to": ..., ...}')
    from reachavoid.continuous.next_cli import add_options as add_next_options

    add_next_options(x)
    x.set_defaults(func=_cmd_next)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="reachavoid", description="Symbolic motion planning for the reach-avoid game.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_games(sub)
    _add_synth(sub)
    _add_query(sub)
    _add_matrix(sub)
    _add_simulate(sub)
    _add_next(sub)
    from reachavoid.exchange.command import add_parser as add_export

    add_export(sub, _semantic_options)

    from reachavoid.sweep.command import add_parser as add_sweep  # dask only inside the command

    add_sweep(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input)."""
    from reachavoid.timing import Clock

    clock = Clock()
    t_main = time.perf_counter()
    try:
        t0 = time.perf_counter()
        parser = _parser()
        clock.add("imports", time.perf_counter() - t0)  # the parser imports what its choices need
        args = parser.parse_args(argv)
        args.clock = clock
        from reachavoid import progress

        if args.command == "sweep":  # its own Ctrl-C handling (settled cases are kept) and progress line
            with progress.shown(True):
                return int(args.func(args))
        from reachavoid.abort import guarded
        from reachavoid.timing import process_age

        # --max-time counts from the process's start (in-process callers: from main's)
        elapsed = process_age() if argv is None else time.perf_counter() - t_main
        quiet = getattr(args, "quiet", False) or getattr(args, "json", False)
        with guarded(getattr(args, "max_time", None), elapsed), progress.shown(quiet):
            return int(args.func(args))
    except SpecError as exc:
        print(f"reachavoid: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print("reachavoid: error: out of memory (MemoryError) although the estimate fit the limit; "
              "use a smaller arena, or a lower --max-memory to be refused up front", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return 0
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"reachavoid: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except ReachAvoidError as exc:
        print(f"reachavoid: internal error ({type(exc).__name__}): {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("reachavoid: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
