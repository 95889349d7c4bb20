"""What the commands share: the grid semantics options, the scenario with the command line's overrides, JSON printing, the progress line."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from reachavoid.cli.limits import add_limit_options
from reachavoid.common.errors import SpecError
from reachavoid.grid.model.scenario import OPTIONS, Scenario
from reachavoid.specfile import load_spec


class LazyChoices(Sequence[str]):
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


def semantic_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("semantics (override the spec file; see docs/SEMANTICS.md)")
    for opt in ("objective", "capture", "encoding"):
        g.add_argument(f"--{opt}", choices=OPTIONS[opt])
    g.add_argument("--defender-moves", dest="defender_moves", choices=OPTIONS["defender_moves"])
    g.add_argument("--neighbours", type=int, choices=OPTIONS["neighbours"])
    g.add_argument("--stay", action=argparse.BooleanOptionalAction, default=None)
    g.add_argument("--game-stay", dest="game_stay", action=argparse.BooleanOptionalAction, default=None)
    add_limit_options(p)


def grid_scenario(args: argparse.Namespace, loaded: Any = None) -> Scenario:
    from reachavoid.estimate.resources import parse_size, require_memory, require_time

    limit = parse_size(args.max_memory) if getattr(args, "max_memory", None) else None
    sc = loaded if loaded is not None else load(args, limit)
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
        from reachavoid.common import progress

        progress.expect(require_time(sc, getattr(args, "max_time", None), source=args.spec, engine=engine))
    return sc


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2)
    sys.stdout.write("\n")


def progress_printer(quiet: bool):
    """A progress printer for long fixpoints (:mod:`reachavoid.common.progress`: stderr, terminals only)."""
    if quiet or not sys.stderr.isatty():
        return None
    from reachavoid.common import progress

    def show(kind: str, iteration: int, nodes: int, elapsed: float) -> None:
        progress.tick(f"{kind} fixpoint: iteration {iteration}, {nodes} BDD nodes")

    return show


def out_path(args: argparse.Namespace, name: str) -> Path:
    """``--out``, else ``build/<spec name>``."""
    return Path(args.out) if args.out else Path("build") / name


#: The command-line flags that set a scenario field: ``--set`` must not set the same field.
_FLAG_FIELDS = (*OPTIONS, "resolution", "tau", "cells_per_period")


def load(args: argparse.Namespace, limit: int | None) -> Any:
    """The spec's scenario with the ``--set`` overrides (:mod:`reachavoid.overrides`); records them
    as ``args.overrides`` for summary.json."""
    from reachavoid.overrides import SOURCE, apply_overrides, overrides_json

    pairs = getattr(args, "set", None) or []
    for text in pairs:
        path = text.partition("=")[0].strip()
        if path in _FLAG_FIELDS and getattr(args, path, None) is not None:
            raise SpecError(f"give --set {path}=... or --{path.replace('_', '-')}, not both", source=SOURCE,
                            field=path)
    sc = apply_overrides(load_spec(args.spec, max_memory=limit), pairs)
    args.overrides = overrides_json(sc, pairs)
    return sc
