"""Shared pieces of the exporters: the header comment and a game's parts rendered in one syntax."""

from __future__ import annotations

from reachavoid.grid.solve.exchange.formula import Syntax, render
from reachavoid.grid.solve.exchange.game import ExportGame

__all__ = ["header", "parts", "PARTS"]

#: The six parts of a GR(1) game, in the order the exporters write them.
PARTS = ("env_init", "sys_init", "env_trans", "sys_trans", "env_live", "sys_live")


def header(game: ExportGame, tool: str) -> list[str]:
    """Comment lines (without the comment marker) naming the game, its options and its encoding."""
    sc = game.scenario
    names = ", ".join(f"{i}={n}" for i, n in enumerate(game.names))
    lines = [
        f"{sc.name}: the grid game of reachavoid (docs/SEMANTICS.md) for {tool}, written by 'reachavoid export'",
        f"objective={sc.objective} defender_moves={sc.defender_moves} stay={sc.stay} "
        f"game_stay={sc.game_stay} capture={sc.capture} neighbours={sc.neighbours}",
        "a: attacker (environment), d: defender (system), cell indices; the defender reads a' (Mealy);",
        "realizable means: every allowed initial a has some allowed initial d that wins.",
        f"target: {game.target}={game.names[game.target]}",
    ]
    if game.swap:
        lines.append("k: the capture flag (swap capture)")
    if game.sink is not None:
        lines.append(f"a = {game.sink}: the sink, where a stuck attacker goes (the defender wins)")
    lines.append(f"cells: {names}")
    return lines


def parts(game: ExportGame, syn: Syntax) -> dict[str, list[str]]:
    """Each part of the game as rendered formulas, one conjunct per entry."""
    return {p: [render(f, syn) for f in getattr(game, p)] for p in PARTS}
