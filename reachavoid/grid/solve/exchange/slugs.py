"""slugs' structured format (``.structuredslugs``), and the variable order slugs reads.

Sections ``[INPUT]`` (``a:0...M``), ``[OUTPUT]`` (``d:0...N-1``, and ``k``),
``[ENV_INIT]``, ``[SYS_INIT]``, ``[ENV_TRANS]``, ``[SYS_TRANS]``,
``[ENV_LIVENESS]``, ``[SYS_LIVENESS]``, one conjunct a line. slugs'
``tools/StructuredSlugsParser/compiler.py`` turns it into slugs' own input: each
integer becomes its bits ``a@0.0.M``, ``a@1``, ... (least significant first)
with range constraints, and the formulas Polish notation over them. slugs
realizability is ``\\A \\E`` (every ``ENV_INIT`` input has a ``SYS_INIT`` output
that wins), with a Mealy system (``SYS_TRANS`` reads the primed inputs).

Variable order. slugs allocates one BDD variable (and its primed copy) per line
of ``[INPUT]`` and ``[OUTPUT]`` in file order, and its plain format lets these
sections repeat; the structured format does not control the order (the compiler
prints every input bit, least significant first, then every output bit). So the
structured file cannot interleave ``a`` and ``d``; :func:`interleave_compiled`
reorders a compiled file's declarations to ``a`` and ``d`` interleaved, most
significant bit first, by repeating the sections. slugs also reorders its BDD
variables dynamically (CUDD sifting), so this is only the starting order.
"""

from __future__ import annotations

import re

from reachavoid.grid.solve.exchange.formula import Syntax
from reachavoid.grid.solve.exchange.game import ExportGame
from reachavoid.grid.solve.exchange.text import header, parts

__all__ = ["write_slugs", "interleave_compiled"]

_SECTIONS = (("[ENV_INIT]", "env_init"), ("[SYS_INIT]", "sys_init"), ("[ENV_TRANS]", "env_trans"),
             ("[SYS_TRANS]", "sys_trans"), ("[ENV_LIVENESS]", "env_live"), ("[SYS_LIVENESS]", "sys_live"))


def write_slugs(game: ExportGame) -> str:
    """The game in slugs' structured format."""
    syn = Syntax(name=lambda v, p: v + ("'" if p else ""), true="TRUE", false="FALSE")
    rendered = parts(game, syn)
    out = [f"# {line}" for line in header(game, "slugs (structured; compile with compiler.py)")]
    out += ["[INPUT]", f"a:0...{game.a_size - 1}", "", "[OUTPUT]", f"d:0...{game.d_size - 1}"]
    if game.swap:
        out.append("k")
    for section, part in _SECTIONS:
        out += ["", section, *rendered[part]]
    return "\n".join(out) + "\n"


def _bit(name: str) -> tuple[str, int]:
    m = re.fullmatch(r"(\w+)@(\d+)(\.\d+\.\d+)?", name)
    return (m.group(1), int(m.group(2))) if m else (name, -1)


def interleave_compiled(text: str) -> str:
    """A compiled (plain) slugs file with its declarations interleaved, most significant bit first.

    Bit ``i`` of every integer is declared before bit ``i - 1``; at equal bits
    the inputs come first; plain Booleans come last. Each declaration is its own
    ``[INPUT]`` or ``[OUTPUT]`` section (slugs reads repeated sections), so only
    the order of the BDD variables changes, never a formula.
    """
    decl: list[tuple[str, str]] = []
    rest: list[str] = []
    section = ""
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("["):
            section = s
        if section in ("[INPUT]", "[OUTPUT]"):
            if s and not s.startswith("[") and not s.startswith("#"):
                decl.append((section, s))
        else:
            rest.append(line)
    def key(sn: tuple[str, str]) -> tuple[int, int, bool]:
        b = _bit(sn[1])[1]
        return (0, -b, sn[0] != "[INPUT]") if b >= 0 else (1, 0, sn[0] != "[INPUT]")

    order = sorted(decl, key=key)
    head = [x for sn in order for x in sn]
    return "\n".join(head + [""] + rest) + "\n"
