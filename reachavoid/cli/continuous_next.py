"""``reachavoid next DIR --attacker-at X,Y --defender-at X,Y`` on a continuous strategy folder.

The answer is the defender's command for the period starting at ``--time`` (default 0):
its mode, the first leg's velocity and until when, the end point and its deadline, the
current pair's verdict and margin, and the state to pass back with ``--state`` at the
next sampling instant (:mod:`reachavoid.continuous.control.strategy`). Without ``--state`` the
positions are the start of a play. ``--state`` takes the JSON text of the previous
answer's ``state`` object, or a file holding it or the whole previous ``--json`` answer.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from reachavoid.common.errors import SpecError

__all__ = ["add_options", "is_continuous", "grid_args", "next_command", "read_state"]

_CLI = "<command line>"


def add_options(p: argparse.ArgumentParser) -> None:
    """The continuous strategy's options of ``reachavoid next``."""
    g = p.add_argument_group("robots' game (a continuous synth folder)")
    g.add_argument("--attacker-at", dest="attacker_at", metavar="X,Y", help="the attacker's position now")
    g.add_argument("--defender-at", dest="defender_at", metavar="X,Y",
                   help="the defender's position now (a team: X1,Y1,X2,Y2,... in the spec's order)")
    g.add_argument("--time", type=float, default=0.0, metavar="T",
                   help="the sampling instant k*tau (default 0): the command's times start there")
    g.add_argument("--state", metavar="JSON|FILE",
                   help="the previous answer's state (JSON text, or a file with it or the whole --json "
                        "answer); omit at the start of a play")


def is_continuous(strat: Any) -> bool:
    """Whether a loaded strategy is the robots' game's."""
    return getattr(strat, "meta", {}).get("game") == "continuous"


def grid_args(args: argparse.Namespace) -> None:
    """A grid strategy takes --attacker, --defender, --attacker-to and none of the continuous options."""
    for flag in ("attacker_at", "defender_at", "state"):
        if getattr(args, flag, None) is not None:
            raise SpecError(f"--{flag.replace('_', '-')} is for a continuous strategy; this one is a grid "
                            "game's (give --attacker, --defender, --attacker-to)", source=_CLI)
    missing = [f"--{k.replace('_', '-')}" for k in ("attacker", "defender", "attacker_to")
               if getattr(args, k, None) is None]
    if missing:
        raise SpecError(f"a grid strategy needs {', '.join(missing)} (cell names)", source=_CLI)


def _point(text: str | None, flag: str) -> tuple[float, float]:
    import math

    if text is None:
        raise SpecError(f"a continuous strategy needs {flag} X,Y", source=_CLI)
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise SpecError(f"{flag} needs X,Y (two numbers), got {text!r}", source=_CLI) from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise SpecError(f"{flag} needs two finite numbers, got {text!r}", source=_CLI)
    return x, y


def read_state(text: str | None) -> Any:
    """The state object of ``--state`` (None when absent or ``null``)."""
    if text is None:
        return None
    src = _CLI
    if not text.lstrip().startswith(("{", "null")):
        src = text
        try:
            text = Path(text).read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise SpecError(f"cannot read the state file: {getattr(exc, 'strerror', None) or exc}",
                            source=src, field="--state") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SpecError(f"not JSON: {exc}", source=src, field="--state") from None
    if isinstance(data, dict) and "state" in data and "mode" in data:  # a whole previous answer
        data = data["state"]
    return data


def next_command(args: argparse.Namespace, strat: Any) -> int:
    """Answer one continuous query (module docstring)."""
    for flag in ("attacker", "defender", "attacker_to"):
        if getattr(args, flag, None) is not None:
            raise SpecError(f"--{flag.replace('_', '-')} names a grid cell; a continuous strategy takes "
                            "--attacker-at X,Y --defender-at X,Y", source=_CLI)
    (xa, ya), (xd, yd) = _point(args.attacker_at, "--attacker-at"), _point(args.defender_at, "--defender-at")
    import math

    if not math.isfinite(args.time):
        raise SpecError(f"--time must be a finite number, got {args.time!r}", source=_CLI)
    state = read_state(args.state)
    try:
        cmd = strat.next(xa, ya, xd, yd, t=args.time, state=state)
    except SpecError as exc:
        raise exc.located(str(args.dir)) from None
    data = cmd.to_json()
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    vx, vy = data["velocity"]
    what = f"into cell {cmd.cell}" if cmd.mode == "move" else ""
    print(f"{cmd.mode} {what}: velocity ({vx:.6g}, {vy:.6g}) until t = {data['velocity_until']:.6g}, "
          f"at ({cmd.end[0]:.6g}, {cmd.end[1]:.6g}) by t = {data['until']:.6g} "
          f"(verdict {cmd.verdict}, margin {cmd.margin:.6g})".replace(" :", ":"))
    print("state: " + json.dumps(data["state"]))
    return 0
