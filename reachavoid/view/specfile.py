"""The spec files the viewer writes: Python with literal values only.

:func:`spec_text` writes ``scenario = Scenario(...)`` (or ``ContinuousScenario(...)``)
with every field that differs from its default as a Python literal (numbers,
strings, booleans, None, tuples), each checked to read back equal with
:func:`ast.literal_eval`; nothing is executed to write or check it. The viewer
never loads a file: the spec it starts from is the one named on the command line.
"""

from __future__ import annotations

import ast
import re
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

from reachavoid.view.common import RequestError

__all__ = ["NAME", "spec_text", "write_spec"]

#: A saved spec's name: a Python identifier (the file is ``<name>.py``).
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,63}$")


def _literal(v: Any, where: str) -> str:
    text = repr(v)
    if ast.literal_eval(text) != v:  # a value whose repr is not the literal of itself
        raise RequestError(f"the value of {where} has no Python literal: {text[:60]}", field=where)
    return text


def _default(f: Any) -> Any:
    return f.default if f.default is not MISSING else MISSING


def _arguments(obj: Any, skip: tuple[str, ...] = ()) -> list[str]:
    """``name=literal`` for the dataclass fields of ``obj`` that differ from their defaults."""
    out = []
    for f in fields(obj):
        v = getattr(obj, f.name)
        if hasattr(v, "items") and not isinstance(v, dict):  # e.g. Scenario.regions, a frozen mapping
            v = dict(v.items())
        if f.name in skip or v == _default(f) or (not v and _default(f) is None):
            continue
        out.append(f"{f.name}={_literal(v, f.name)}")
    return out


def spec_text(sc: Any, origin: str) -> str:
    """The Python source of a spec file that defines ``sc`` (module docstring)."""
    from reachavoid.continuous.model.scenario import ContinuousScenario
    from reachavoid.grid.model.scenario import GridArena

    head = f'"""Written by `reachavoid view` (started from {origin}); literal values only."""\n\n'
    if isinstance(sc, ContinuousScenario):
        args = _arguments(sc, skip=("name",))
        body = "from reachavoid import ContinuousScenario\n\nscenario = ContinuousScenario(\n"
    else:
        kind = "GridArena" if isinstance(sc.arena, GridArena) else "PolygonArena"
        arena = f"{kind}({', '.join(_arguments(sc.arena))})"
        args = [f"arena={arena}", *_arguments(sc, skip=("name", "arena"))]
        body = f"from reachavoid import {kind}, Scenario\n\nscenario = Scenario(\n"
    return head + body + "".join(f"    {a},\n" for a in args) + ")\n"


def write_spec(sc: Any, folder: Path, name: Any, origin: str, written: set[Path]) -> Path:
    """Write ``<folder>/<name>.py``; refuse a name that is not an identifier or a file not written here."""
    from reachavoid.common.staging import atomic_file

    if not isinstance(name, str) or not NAME.match(name):
        raise RequestError(f"must be a Python identifier of up to 64 characters (the file is <name>.py), "
                           f"got {name!r}", field="name")
    path = (folder / f"{name}.py").resolve()
    if path.exists() and path not in written:
        raise RequestError(f"{path} exists and was not written by this viewer: choose another name",
                           field="name")
    text = spec_text(sc, origin)
    atomic_file(path, lambda tmp: tmp.write_text(text))
    written.add(path)
    return path
