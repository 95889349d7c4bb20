"""``reachavoid simulate SPEC``: closed-loop plays with the synthesized defender and continuous control."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from reachavoid.cli.shared import (
    LazyChoices,
    grid_scenario,
    load,
    out_path,
    print_json,
    semantic_options,
)
from reachavoid.common.errors import SpecError
from reachavoid.grid.model.scenario import Scenario


def run(args: argparse.Namespace) -> int:
    from reachavoid.continuous.model.scenario import ContinuousScenario
    from reachavoid.estimate.resources import parse_size

    loaded = load(args, parse_size(args.max_memory) if args.max_memory else None)
    if isinstance(loaded, ContinuousScenario):
        from reachavoid.cli.continuous import checked as continuous_module

        return int(continuous_module(args, loaded).simulate(args, loaded))
    return _simulate_grid(args, loaded)


def _simulate_grid(args: argparse.Namespace, loaded: Scenario) -> int:
    from reachavoid.common.staging import output_folder
    from reachavoid.grid.control.simulate import ATTACKER_POLICIES

    if args.attacker_policy and args.attacker_policy not in ATTACKER_POLICIES:
        raise SpecError(f"--attacker-policy {args.attacker_policy} is for continuous specs; a grid spec takes "
                        f"one of {', '.join(ATTACKER_POLICIES)}", source="<command line>", field="--attacker-policy")
    base = grid_scenario(args, loaded)
    if base.assumptions or base.guarantees:
        raise SpecError("simulate plays the built-in objectives only; this scenario has its own assumptions or "
                        "guarantees (solve it with reachavoid synth)", source=args.spec, field="guarantees")
    if base.defenders is not None or base.attackers is not None:  # several robots: reachavoid.teams
        from reachavoid.cli.teams_simulate import simulate_grid_team

        return simulate_grid_team(args, base)
    runs = _runs(args, base)
    with output_folder(out_path(args, base.name)) as st:
        results = [_simulate_run(args, base, run, st.dir, gif=args.gif and k == 0) for k, run in enumerate(runs)]
    if args.json:
        print_json(results if len(results) > 1 else results[0])
        return 0
    from reachavoid.grid.report.screen import simulate_lines

    for r in results:
        print("\n".join(simulate_lines(r, st.out)))
    return 0


def _runs(args: argparse.Namespace, sc: Scenario) -> list[dict[str, Any]]:
    """What to simulate: the command line's path or policy, else the spec's ``figures``."""
    from reachavoid.specfile import load_module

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


def _simulate_run(args: argparse.Namespace, base: Scenario, run: dict[str, Any], folder: Path,
                  gif: bool) -> dict[str, Any]:
    """Solve, check and play one run; write ``<name>.png`` (and ``.gif``) and ``<name>.json``."""
    from reachavoid import viz
    from reachavoid.common.staging import atomic_write
    from reachavoid.grid.check.verify import check
    from reachavoid.grid.control.simulate import simulate
    from reachavoid.grid.solve.synthesis import synthesize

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


def add(sub: Any) -> None:
    from reachavoid.cli.continuous_options import add_options

    s = sub.add_parser("simulate", help="closed-loop continuous simulation (cvxpy controllers)")
    s.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    s.add_argument("--attacker-path", metavar="P11,P12,...", help="a scripted attacker path")
    s.add_argument("--attacker-policy", choices=LazyChoices(("reachavoid.grid.control.simulate", "ATTACKER_POLICIES"),
                                                                 ("reachavoid.continuous.control.policies", "ATTACKERS")),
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
    semantic_options(s)
    add_options(s)
    s.set_defaults(func=run)
