"""A Python module that builds TuLiP's ``GRSpec`` of the game.

The module defines ``spec``, a ``tulip.spec.GRSpec`` over the integers ``a``
(environment), ``d`` (system) and, for swap capture, the Boolean ``k``, with the
semantics set as :func:`reachavoid.grid.solve.spectext.to_grspec` sets them:
``moore = False`` (Mealy), ``plus_one = False``, ``qinit = '\\A \\E'``. The
formulas are the exporter's (:mod:`reachavoid.grid.solve.exchange.game`), in TuLiP's syntax.
"""

from __future__ import annotations

from reachavoid.grid.solve.exchange.formula import Syntax
from reachavoid.grid.solve.exchange.game import ExportGame
from reachavoid.grid.solve.exchange.text import PARTS, header, parts

__all__ = ["write_tulip"]

_FIELDS = dict(zip(PARTS, ("env_init", "sys_init", "env_safety", "sys_safety", "env_prog", "sys_prog")))


def write_tulip(game: ExportGame) -> str:
    """The game as a Python module defining ``spec`` (a TuLiP GRSpec)."""
    syn = Syntax(name=lambda v, p: v + ("'" if p else ""), true="TRUE", false="FALSE")
    rendered = parts(game, syn)
    sys_vars = {"d": (0, game.d_size - 1), **({"k": "boolean"} if game.swap else {})}
    out = ['"""' + "\n".join(header(game, "TuLiP (tulip.spec.GRSpec)")) + '\n"""', "",
           "from tulip.spec import GRSpec", ""]
    for part in PARTS:
        out.append(f"{part.upper()} = [")
        out += [f"    {f!r}," for f in rendered[part]]
        out.append("]")
    args = ", ".join(f"{_FIELDS[p]}={p.upper()}" for p in PARTS)
    out += ["", f"spec = GRSpec(env_vars={{'a': (0, {game.a_size - 1})}}, sys_vars={sys_vars!r}, {args})",
            "spec.moore = False", "spec.plus_one = False", "spec.qinit = '\\\\A \\\\E'"]
    return "\n".join(out) + "\n"
