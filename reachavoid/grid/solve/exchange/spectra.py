"""Spectra's language (``.spectra``).

``env Int(0..M) a;``, ``sys Int(0..N-1) d;`` (and ``sys boolean k;``); an
initial condition is ``asm ini`` / ``gar ini``, a transition ``asm alw`` /
``gar alw`` with ``next(x)`` for the next value, a recurrence ``asm alwEv`` /
``gar alwEv``. Two variables are compared by a case split over the cells, so
that no formula depends on how Spectra types ``Int`` ranges of different
bounds. Spectra's realizability for initial states is ``\\A \\E``, the tool's.
No Spectra tool is installed here: the tests translate this text back to gr1c
and solve it with gr1py, which checks the formulas, not Spectra's parser.
"""

from __future__ import annotations

import re

from reachavoid.grid.solve.exchange.formula import Syntax
from reachavoid.grid.solve.exchange.game import ExportGame
from reachavoid.grid.solve.exchange.text import header, parts

__all__ = ["write_spectra"]

_KINDS = (("asm ini", "env_init"), ("gar ini", "sys_init"), ("asm alw", "env_trans"),
          ("gar alw", "sys_trans"), ("asm alwEv", "env_live"), ("gar alwEv", "sys_live"))


def write_spectra(game: ExportGame) -> str:
    """The game as a Spectra spec."""
    syn = Syntax(name=lambda v, p: f"next({v})" if p else v, true="true", false="false",
                 compare_variables=False, domains=(("a", game.a_size), ("d", game.d_size)))
    rendered = parts(game, syn)
    name = re.sub(r"\W", "_", game.scenario.name or "game")
    name = name if name[:1].isalpha() else "G" + name
    out = [f"// {line}" for line in header(game, "Spectra")]
    out += [f"spec {name}", "", f"env Int(0..{game.a_size - 1}) a;", f"sys Int(0..{game.d_size - 1}) d;"]
    if game.swap:
        out.append("sys boolean k;")
    for kind, part in _KINDS:
        out += [""] + [f"{kind} {f};" for f in rendered[part]]
    return "\n".join(out) + "\n"
