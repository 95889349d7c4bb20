"""Test-side readers of the exported specs: each format back to a gr1c spec for gr1py, and slugs.

Written here, independently of :mod:`reachavoid.grid.solve.exchange`: the slugs, Spectra
and TuLiP texts are parsed from their own sections and declarations, their
tokens mapped to gr1c's (``TRUE`` -> ``True``, ``next(x)`` -> ``x'``), and a
comparison of two variables (which gr1c cannot write) expanded into a case
split over the values both take. gr1py then solves the gr1c text with its own
parser and its own fixpoints. :func:`slugs_realizable` runs slugs' compiler
and slugs on a structured file where both are found.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

_COMPARE = re.compile(r"\((\w+)('?) = ([A-Za-z_]\w*)('?)\)")
_SECTIONS = ("ENVINIT", "ENVTRANS", "ENVGOAL", "SYSINIT", "SYSTRANS", "SYSGOAL")


def _expand(formula: str, sizes: dict[str, int]) -> str:
    """``(x = y)`` between two variables as ``((x = 0) & (y = 0)) | ...`` over common values."""
    def case(m: re.Match) -> str:
        x, xp, y, yp = m.group(1), m.group(2), m.group(3), m.group(4)
        common = range(min(sizes[x], sizes[y]))
        return "(" + " | ".join(f"(({x}{xp} = {v}) & ({y}{yp} = {v}))" for v in common) + ")"

    return _COMPARE.sub(case, formula)


def _gr1c(env: list[tuple[str, int]], sys_: list[tuple[str, int]], parts: dict[str, list[str]]) -> str:
    """A gr1c spec from variables ``(name, size)`` (size 0: Boolean) and each section's formulas."""
    sizes = {n: s for n, s in env + sys_}

    def decl(vs: list[tuple[str, int]]) -> str:
        return " ".join(n if s == 0 else f"{n} [0,{s - 1}]" for n, s in vs)

    lines = [f"ENV: {decl(env)};", f"SYS: {decl(sys_)};"]
    for sec in _SECTIONS:
        fs = [_expand(f, sizes) for f in parts.get(sec, [])]
        op = "[]" if sec.endswith("TRANS") else "[]<>" if sec.endswith("GOAL") else ""
        body = " & ".join(f"{op}({f})" for f in fs) if op else " & ".join(f"({f})" for f in fs)
        lines.append(f"{sec}: {body};")
    return "\n".join(lines) + "\n"


def _tokens(f: str) -> str:
    return re.sub(r"\bTRUE\b", "True", re.sub(r"\bFALSE\b", "False", f))


def gr1c_from_slugs(text: str) -> str:
    """A structured slugs file as a gr1c spec."""
    names = {"[ENV_INIT]": "ENVINIT", "[SYS_INIT]": "SYSINIT", "[ENV_TRANS]": "ENVTRANS",
             "[SYS_TRANS]": "SYSTRANS", "[ENV_LIVENESS]": "ENVGOAL", "[SYS_LIVENESS]": "SYSGOAL"}
    env: list[tuple[str, int]] = []
    sys_: list[tuple[str, int]] = []
    parts: dict[str, list[str]] = {}
    section = ""
    for line in text.splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        if s.startswith("["):
            section = s
            continue
        if section in ("[INPUT]", "[OUTPUT]"):
            name, _, rng = s.partition(":")
            size = int(rng.split("...")[1]) + 1 if rng else 0
            (env if section == "[INPUT]" else sys_).append((name, size))
        else:
            parts.setdefault(names[section], []).append(_tokens(s))
    return _gr1c(env, sys_, parts)


def gr1c_from_spectra(text: str) -> str:
    """A Spectra spec (of the exporter's form) as a gr1c spec."""
    kinds = {"asm ini": "ENVINIT", "gar ini": "SYSINIT", "asm alw": "ENVTRANS", "gar alw": "SYSTRANS",
             "asm alwEv": "ENVGOAL", "gar alwEv": "SYSGOAL"}
    env: list[tuple[str, int]] = []
    sys_: list[tuple[str, int]] = []
    parts: dict[str, list[str]] = {}
    for line in text.splitlines():
        s = line.strip()
        if m := re.fullmatch(r"(env|sys) (?:Int\(0\.\.(\d+)\)|boolean) (\w+);", s):
            (env if m.group(1) == "env" else sys_).append((m.group(3), int(m.group(2)) + 1 if m.group(2) else 0))
        elif m := re.fullmatch(r"(asm|gar) (ini|alw|alwEv) (.*);", s):
            f = re.sub(r"next\((\w+)\)", r"\1'", m.group(3))
            f = re.sub(r"\btrue\b", "True", re.sub(r"\bfalse\b", "False", f))
            parts.setdefault(kinds[f"{m.group(1)} {m.group(2)}"], []).append(f)
        elif s and not s.startswith("//") and not s.startswith("spec "):
            raise ValueError(f"unexpected Spectra line {s!r}")
    return _gr1c(env, sys_, parts)


def tulip_module(text: str) -> Any:
    """Run the exported module; its ``spec`` (a TuLiP GRSpec)."""
    scope: dict[str, Any] = {}
    exec(compile(text, "<exported tulip module>", "exec"), scope)
    return scope["spec"]


def gr1c_from_grspec(g: Any) -> str:
    """A TuLiP GRSpec (integer and Boolean variables) as a gr1c spec."""
    def vs(d: dict) -> list[tuple[str, int]]:
        return [(n, 0 if t == "boolean" else t[1] + 1) for n, t in d.items()]

    parts = {"ENVINIT": g.env_init, "SYSINIT": g.sys_init, "ENVTRANS": g.env_safety,
             "SYSTRANS": g.sys_safety, "ENVGOAL": g.env_prog, "SYSGOAL": g.sys_prog}
    return _gr1c(vs(g.env_vars), vs(g.sys_vars), {k: [_tokens(f) for f in v] for k, v in parts.items()})


def solve_gr1c(text: str) -> tuple[bool, set[tuple[int, ...]]]:
    """gr1py's realizability and winning states (tuples in declaration order) of a gr1c spec."""
    from gr1py import solve as gsolve
    from gr1py import tstruct
    from gr1py.form import gr1c, util

    try:
        from gr1py_oracle import _cached_eval
    except ImportError:  # pragma: no cover - run from the repository root
        from tests.gr1py_oracle import _cached_eval
    ast = gr1c.parse(text)
    assert ast is not None, "gr1py could not parse the spec"
    symtab, exprtab = util.gen_expr(ast)
    exprtab = util.fill_empty(exprtab)
    with _cached_eval(tstruct), _cached_eval(gsolve):
        tsys = tstruct.ts_from_expr(symtab, exprtab)
        assert all(tsys.envtrans.values()), "the environment can deadlock (gr1py mishandles it)"
        win = gsolve.get_winning_set(tsys)
        realizable = gsolve.get_initial_states(win, tsys, exprtab) is not None
    return realizable, set(win)


def winning_pairs(win: set[tuple[int, ...]], n: int, swap: bool) -> set[tuple[int, int]]:
    """Pairs ``(a, d)`` of cells whose state with ``k = (a == d)`` is winning."""
    return {(a, d) for a in range(n) for d in range(n) if ((a, d, int(a == d)) if swap else (a, d)) in win}


def slugs_tools() -> tuple[str, Path] | None:
    """slugs (``$SLUGS`` or on PATH) and its structured compiler, or None when not both are found."""
    slugs = os.environ.get("SLUGS") or shutil.which("slugs")
    if not slugs:
        return None
    compiler = os.environ.get("SLUGS_COMPILER")
    path = Path(compiler) if compiler else Path(slugs).resolve().parent.parent / "tools" / "StructuredSlugsParser" / "compiler.py"
    return (slugs, path) if path.is_file() else None


def slugs_compile(structured: str, tmp: Path, tools: tuple[str, Path]) -> str:
    """slugs' compiler output (plain slugs input) for a structured file."""
    src = tmp / "game.structuredslugs"
    src.write_text(structured)
    out = subprocess.run([sys.executable, str(tools[1]), str(src)], capture_output=True, text=True, check=True)
    return out.stdout


def slugs_realizable(plain: str, tmp: Path, tools: tuple[str, Path]) -> bool:
    """slugs' verdict (realizability only: no strategy option) on a plain slugs file."""
    src = tmp / "game.slugsin"
    src.write_text(plain)
    out = subprocess.run([tools[0], str(src)], capture_output=True, text=True, check=True)
    text = out.stdout + out.stderr
    assert "RESULT: Specification is" in text, text
    return "RESULT: Specification is realizable" in text
