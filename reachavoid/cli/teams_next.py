"""``reachavoid next DIR ...`` on a team's saved strategy (grid or continuous).

- Grid, one attacker: ``--attacker A --defender D1,D2,... --attacker-to A'`` (cell names,
  defenders in the spec's order) answers the defenders' joint move.
- Grid, several attackers: ``--attacker A1,A2,... --defender D1,... --attacker-to A1',...``;
  an attacker out of the game is ``captured`` (or ``out``) or ``scored``.
- Continuous: ``--attacker-at X,Y --defender-at X1,Y1,X2,Y2,... [--time T] [--state S]``
  answers every defender's command for the period, the verdict and the mode; ``--state``
  passes back the previous answer's state (as for one defender).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from reachavoid.common.errors import SpecError

__all__ = ["is_team", "next_team"]

_CLI = "<command line>"


def is_team(strat: Any) -> bool:
    """Whether a loaded strategy is a team's."""
    return getattr(strat, "meta", {}).get("game") in ("team", "continuous-team")


def next_team(args: argparse.Namespace, strat: Any) -> int:
    """Answer one query (module docstring)."""
    try:
        if strat.meta["game"] == "continuous-team":
            return _continuous(args, strat)
        return _grid(args, strat)
    except SpecError as exc:
        if exc.source is None:
            raise exc.located(str(args.dir)) from None
        raise


def _print(data: dict[str, Any]) -> None:
    json.dump(data, sys.stdout, indent=2)
    sys.stdout.write("\n")


def _grid(args: argparse.Namespace, strat: Any) -> int:
    from reachavoid.cli.continuous_next import grid_args

    grid_args(args)
    ans = strat.query(args.attacker, args.defender, args.attacker_to)
    if args.json:
        _print(ans)
        return 0
    if "defenders_to" in ans and "attackers" in ans:  # several attackers
        print(f"defenders {','.join(ans['defenders'])} -> {','.join(ans['defenders_to'])} (attackers "
              f"{','.join(ans['attackers'])} -> {','.join(ans['attackers_to'])}; after the round: "
              f"{','.join(ans['attackers_after'])}; " + (f"at most {ans['value']} score)" if "value" in ans else
                                                         f"at most {ans['bound']} score from the starts)"))
        return 0
    end = " (captured)" if ans["captured"] else (" (game over)" if ans["game_over"] else "")
    print(f"defenders {','.join(ans['defenders'])} -> {','.join(ans['defenders_to'])}{end} "
          f"(attacker {ans['attacker']} -> {ans['attacker_to']})")
    return 0


def _numbers(text: str | None, n: int, flag: str, hint: str = "") -> list[float]:
    if text is None:
        raise SpecError(f"a continuous team strategy needs {flag} ({n} numbers{hint})", source=_CLI)
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise SpecError(f"{flag} needs {n} numbers separated by commas{hint}, got {text!r}", source=_CLI)
    return vals


def _continuous(args: argparse.Namespace, strat: Any) -> int:
    from reachavoid.cli.continuous_next import read_state

    for flag in ("attacker", "defender", "attacker_to"):
        if getattr(args, flag, None) is not None:
            raise SpecError(f"--{flag.replace('_', '-')} names a grid cell; a continuous team strategy takes "
                            "--attacker-at X,Y --defender-at X1,Y1,X2,Y2,...", source=_CLI)
    k = strat.k
    xa, ya = _numbers(args.attacker_at, 2, "--attacker-at")
    ds = _numbers(args.defender_at, 2 * k, "--defender-at", f": X,Y for each of the {k} defenders")
    if not math.isfinite(args.time):
        raise SpecError(f"--time must be a finite number, got {args.time!r}", source=_CLI)
    cmd = strat.next(xa, ya, [(ds[2 * i], ds[2 * i + 1]) for i in range(k)], t=args.time,
                     state=read_state(args.state))
    data = cmd.to_json()
    if args.json:
        _print(data)
        return 0
    print(f"{cmd.mode} (verdict {cmd.verdict}, margin {cmd.margin:.6g})")
    for i, d in enumerate(data["defenders"]):
        vx, vy = d["velocity"]
        print(f"  defender {i + 1}: {d['mode']}: velocity ({vx:.6g}, {vy:.6g}) until t = {d['velocity_until']:.6g}, "
              f"at ({d['end'][0]:.6g}, {d['end'][1]:.6g}) by t = {d['until']:.6g}")
    print("state: " + json.dumps(data["state"]))
    return 0
