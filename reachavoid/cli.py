"""Command line: ``reachavoid games|synth|matrix|simulate SPEC [options]``, ``reachavoid sweep SWEEP``.

Bad input (a malformed spec, an unknown cell or option) prints one line
``reachavoid: error: ...`` and exits with status 2; results are written to a
temporary file and renamed, so an interrupted run leaves no half-written file.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from reachavoid.errors import ReachAvoidError, SpecError
from reachavoid.scenario import OPTIONS, Scenario, load_spec

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise SpecError(f"{message} (see '{self.prog} --help')", source="<command line>")


def _semantic_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("semantics (override the spec file; see docs/SEMANTICS.md)")
    for opt in ("objective", "capture", "encoding"):
        g.add_argument(f"--{opt}", choices=OPTIONS[opt])
    g.add_argument("--defender-moves", dest="defender_moves", choices=OPTIONS["defender_moves"])
    g.add_argument("--neighbours", type=int, choices=OPTIONS["neighbours"])
    g.add_argument("--stay", action=argparse.BooleanOptionalAction, default=None)
    g.add_argument("--game-stay", dest="game_stay", action=argparse.BooleanOptionalAction, default=None)


def _scenario(args: argparse.Namespace) -> Scenario:
    sc = load_spec(args.spec)
    changes = {k: getattr(args, k) for k in OPTIONS if getattr(args, k, None) is not None}
    if changes.get("stay") is False and "game_stay" not in changes:
        changes["game_stay"] = False
    try:
        return sc.with_options(**changes)
    except SpecError as exc:
        raise exc.located("<command line>") from None


def _print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2)
    sys.stdout.write("\n")


def _cmd_games(args: argparse.Namespace) -> int:
    from reachavoid.abstraction import build_abstraction
    from reachavoid.games import build_games

    sc = _scenario(args)
    table = build_games(build_abstraction(sc))
    if args.table:
        out = Path(args.table)
        out.parent.mkdir(parents=True, exist_ok=True)
        rows = table.write_csv(out)
        print(f"{table.count_note()}\nwrote {rows} rows (defender, attacker, security moves) to {out}")
    if args.defender or args.attacker:
        if not (args.defender and args.attacker):
            raise SpecError("give both --defender and --attacker", source="<command line>")
        try:
            game = table.game(args.defender, args.attacker, mixed=args.mixed)
        except SpecError as exc:
            raise exc.located("<command line>") from None
        except ValueError as exc:
            raise SpecError(str(exc), source="<command line>") from None
        if args.json:
            _print_json(game.to_json())
        else:
            print(_format_game(game))
    elif not args.table:
        print(table.count_note())
    return 0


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
    """A progress printer for long fixpoints (stderr, terminals only, at most 4 lines a second)."""
    if quiet or not sys.stderr.isatty():
        return None
    last = [0.0]

    def show(kind: str, iteration: int, nodes: int, elapsed: float) -> None:
        if elapsed - last[0] >= 0.25:
            last[0] = elapsed
            sys.stderr.write(f"\r  {kind} fixpoint: iteration {iteration}, {nodes} BDD nodes, {elapsed:.1f} s ")
            sys.stderr.flush()

    return show


def _cmd_synth(args: argparse.Namespace) -> int:
    from reachavoid.report import write_outputs
    from reachavoid.synthesis import synthesize
    from reachavoid.verify import check

    sc = _scenario(args)
    res = synthesize(sc, engine=args.engine, progress=_progress(args.quiet or args.json))
    if sys.stderr.isatty() and not (args.quiet or args.json):
        sys.stderr.write("\r" + " " * 70 + "\r")
    t0 = time.perf_counter()
    report = check(res)
    res.timings["check"] = time.perf_counter() - t0
    out = Path(args.out) if args.out else Path("build") / sc.name
    data, files = write_outputs(res, report, out)
    if args.json:
        _print_json(data)
        return 0
    verdict = "REALIZABLE: the defender wins" if res.realizable else "UNREALIZABLE: the attacker wins"
    names = res.spec.abstraction.partition.names
    print(f"{sc.name}: {verdict} ({data['solved']})")
    print("  semantics: " + ", ".join(f"{k}={v}" for k, v in sc.semantics().items()))
    print(f"  winning set: {data['winning_count']} of {data['pairs']} pairs (attacker, defender)")
    for a, d in res.witness.items():
        how = f"defender starts in {names[d]} and wins" if d >= 0 else "no defender start wins"
        print(f"  attacker from {names[a]}: {how}")
    if not res.realizable and "counterstrategy_play" in data:
        play = " -> ".join(f"{a}/{d}" for a, d in data["counterstrategy_play"])
        print(f"  attacker's evasion (attacker/defender cells) against a chasing defender: {play}")
    print(f"  checked independently ({report.method}): strategy"
          + (" and counterstrategy" if report.counter_checked else ""))
    t = data["timings"]
    print("  time: " + ", ".join(f"{k} {v:.3f} s" for k, v in t.items()))
    print(f"  files: {out}/ (" + ", ".join(p.name for p in files) + ")")
    return 0


def _cmd_matrix(args: argparse.Namespace) -> int:
    from reachavoid.semantics_table import semantics_table

    sc = _scenario(args)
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
            line += "  " + " -> ".join(f"{a}/{d}" for a, d in r["evasion"][:8])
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
    from reachavoid import viz
    from reachavoid.report import atomic_write
    from reachavoid.simulate import simulate
    from reachavoid.synthesis import synthesize
    from reachavoid.verify import check

    base = _scenario(args)
    out = Path(args.out) if args.out else Path("build") / base.name
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for k, run in enumerate(_runs(args, base)):
        try:
            sc = base.with_options(**run.get("options", {}))
        except SpecError as exc:
            raise exc.located(args.spec) from None
        res = synthesize(sc)
        check(res)
        policy = run["policy"] or ("straight" if res.realizable else "counter")
        traj = simulate(res, policy=policy, attacker_path=run.get("attacker_path"), seed=args.seed)
        part = res.spec.abstraction.partition
        png = out / f"{run['name']}.png"
        viz.plot_trajectory(traj, part, sc, path=png)
        files = [png]
        if k == 0:
            gif = out / f"{run['name']}.gif"
            viz.animate_trajectory(traj, part, gif, scenario=sc)
            files.append(gif)
        data = {"name": run["name"], "realizable": res.realizable, "semantics": sc.semantics(),
                **traj.to_json(), "files": [str(p) for p in files]}
        atomic_write(out / f"{run['name']}.json", json.dumps(data, indent=2) + "\n")
        results.append(data)
    if args.json:
        _print_json(results if len(results) > 1 else results[0])
        return 0
    for r in results:
        ms = sorted(r["step_solve_ms"])
        med = ms[len(ms) // 2] if ms else 0.0
        print(f"{r['name']}: {r['policy']} attacker {' -> '.join(r['attacker_cells'])}")
        print(f"  defender {' -> '.join(r['defender_cells'])}; outcome {r['outcome']}, "
              f"plan violations {r['plan_violations']}, median controller step {med:.1f} ms")
        print("  semantics: " + ", ".join(f"{k}={v}" for k, v in r["semantics"].items()))
        print(f"  files: {', '.join(r['files'])}")
    return 0


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="reachavoid", description="Symbolic motion planning for the reach-avoid game.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    g = sub.add_parser("games", help="the matrix games of eq. (7) and the decision table (17)")
    g.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    g.add_argument("--defender", help="defender cell of the game to print")
    g.add_argument("--attacker", help="attacker cell of the game to print")
    g.add_argument("--json", action="store_true", help="print the game as JSON")
    g.add_argument("--mixed", action="store_true", help="also the mixed-strategy value (LP)")
    g.add_argument("--table", metavar="CSV", help="write the whole decision table to CSV")
    _semantic_options(g)
    g.set_defaults(func=_cmd_games)

    y = sub.add_parser("synth", help="synthesize the defender's strategy (GR(1), omega on CUDD)")
    y.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    y.add_argument("--out", metavar="DIR", help="output folder (default build/<spec name>)")
    y.add_argument("--json", action="store_true", help="print summary.json")
    y.add_argument("--engine", choices=("fixpoint", "omega"), default="fixpoint",
                   help="dedicated fixpoints (default) or omega's generic GR(1) solver")
    y.add_argument("--quiet", action="store_true", help="no progress line")
    _semantic_options(y)
    y.set_defaults(func=_cmd_synth)

    m = sub.add_parser("matrix", help="who wins under every objective, defender moves, stay, capture")
    m.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    m.add_argument("--json", action="store_true")
    _semantic_options(m)
    m.set_defaults(func=_cmd_matrix)

    from reachavoid.simulate import ATTACKER_POLICIES

    s = sub.add_parser("simulate", help="closed-loop continuous simulation (cvxpy controllers)")
    s.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    s.add_argument("--attacker-path", metavar="P11,P12,...", help="a scripted attacker path")
    s.add_argument("--attacker-policy", choices=ATTACKER_POLICIES, help="an attacker policy")
    s.add_argument("--seed", type=int, default=0, help="seed of the random policy")
    s.add_argument("--out", metavar="DIR", help="output folder (default build/<spec name>)")
    s.add_argument("--json", action="store_true", help="print the trajectory summary as JSON")
    _semantic_options(s)
    s.set_defaults(func=_cmd_simulate)

    from reachavoid.sweep.command import add_parser as add_sweep  # dask only inside the command

    add_sweep(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input)."""
    try:
        args = _parser().parse_args(argv)
        return int(args.func(args))
    except SpecError as exc:
        print(f"reachavoid: error: {exc}", file=sys.stderr)
        return 2
    except ReachAvoidError as exc:
        print(f"reachavoid: internal error ({type(exc).__name__}): {exc}", file=sys.stderr)
        return 3
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("reachavoid: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
