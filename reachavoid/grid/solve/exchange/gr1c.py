"""gr1c's input format (``.spc``), which gr1py reads too.

``ENV: a [0,M];`` and ``SYS: d [0,N-1]`` (plus ``k`` for swap capture); each
part is one section, a conjunction of ``[](...)`` (transitions) or ``[]<>(...)``
(recurrence) terms. gr1c compares a variable with a number only, so ``a = d``
is written as a disjunction over the cells. gr1c's default initial semantics,
``ALL_ENV_EXIST_SYS_INIT``, is the tool's realizability.
"""

from __future__ import annotations

from reachavoid.grid.solve.exchange.formula import Syntax
from reachavoid.grid.solve.exchange.game import ExportGame
from reachavoid.grid.solve.exchange.text import header, parts

__all__ = ["write_gr1c"]

_SECTIONS = (("ENVINIT", "env_init", ""), ("ENVTRANS", "env_trans", "[]"), ("ENVGOAL", "env_live", "[]<>"),
             ("SYSINIT", "sys_init", ""), ("SYSTRANS", "sys_trans", "[]"), ("SYSGOAL", "sys_live", "[]<>"))


def write_gr1c(game: ExportGame) -> str:
    """The game as a gr1c spec."""
    syn = Syntax(name=lambda v, p: v + ("'" if p else ""), true="True", false="False",
                 compare_variables=False, domains=(("a", game.a_size), ("d", game.d_size)))
    rendered = parts(game, syn)
    out = [f"# {line}" for line in header(game, "gr1c")]
    out.append(f"ENV: a [0,{game.a_size - 1}];")
    out.append(f"SYS: d [0,{game.d_size - 1}]" + (" k;" if game.swap else ";"))
    for section, part, op in _SECTIONS:
        terms = rendered[part]
        if op:
            body = "\n  & ".join(f"{op}{t}" for t in terms)
        else:
            body = " & ".join(terms)
        out.append(f"{section}: {body};")
    return "\n".join(out) + "\n"
