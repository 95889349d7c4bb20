"""``--set FIELD=VALUE``: change fields of a loaded spec from the command line.

One override is ``FIELD=VALUE``: ``FIELD`` is a field of the spec's scenario
(:class:`reachavoid.grid.model.scenario.Scenario`, grid and polygon cells and grid teams;
:class:`reachavoid.continuous.ContinuousScenario`, one robot or a team), or
``FIELD.SUB`` for a field of a nested one (``arena.rows``). ``VALUE`` is a
Python literal (:func:`ast.literal_eval`: numbers, ``True``, ``None``, tuples,
lists, quoted strings); a field that takes strings (``objective=capture``,
``target=P33``) also takes the bare word. The new scenario is built with
:func:`dataclasses.replace`, so its ``__post_init__`` validates every value
exactly as it validates the spec file's own. Any error is one
:class:`~reachavoid.common.errors.SpecError` naming the field and what would be valid.

This module imports only the standard library and :mod:`reachavoid.common.errors`
(building the command line's parser loads nothing else).
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
from collections.abc import Sequence
from typing import Any

from reachavoid.common.errors import SpecError

__all__ = ["add_set_option", "parse_overrides", "apply_overrides", "overrides_json", "record", "SOURCE"]

#: The ``source`` of the errors about ``--set``.
SOURCE = "--set"
#: Fields no override may change: the name is the spec file's.
_FIXED = frozenset({"name"})


def add_set_option(p: argparse.ArgumentParser) -> None:
    """Add the repeatable ``--set FIELD=VALUE`` to a subcommand's parser."""
    p.add_argument("--set", dest="set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a field of the spec, e.g. --set defender_speed=1.2 (repeatable; "
                        "VALUE is a Python literal, strings may be bare; docs/scenarios.md)")


def _fields(obj: Any) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(obj) if f.name not in _FIXED}


def _takes_strings(f: dataclasses.Field, current: Any) -> bool:
    """Whether a bare word is a string for this field: declared ``str``, or holding strings now."""
    if "str" in str(f.type):
        return True
    if isinstance(current, str):
        return True
    return isinstance(current, tuple) and bool(current) and all(isinstance(v, str) for v in current)


def _value(text: str, path: str, f: dataclasses.Field, current: Any, source: str) -> Any:
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        if _takes_strings(f, current) and text.strip():
            return text
        raise SpecError(f"{text!r} is not a Python literal (a number, True/False, None, a tuple or list, "
                        "or a quoted string)", source=source, field=path) from None


def _lookup(scenario: Any, path: str, source: str) -> tuple[list[str], dataclasses.Field, Any]:
    """The field ``path`` (``name`` or ``name.sub``) of the scenario: its parts, Field and current value."""
    parts = path.split(".")
    obj: Any = scenario
    for depth, part in enumerate(parts):
        known = _fields(obj) if dataclasses.is_dataclass(obj) else {}
        if part not in known:
            where = ".".join(parts[:depth])
            kind = type(obj).__name__
            valid = ", ".join(sorted(known)) or "(none: it is not a dataclass)"
            raise SpecError(f"unknown field {path!r} of {kind}{' ' + where if where else ''}; valid: {valid}",
                            source=source)
        f, obj = known[part], getattr(obj, part)
    return parts, f, obj


def parse_overrides(scenario: Any, pairs: Sequence[str], source: str = SOURCE) -> dict[str, Any]:
    """``{"FIELD": value}`` from ``["FIELD=VALUE", ...]`` for this scenario (values parsed, not validated)."""
    out: dict[str, Any] = {}
    for text in pairs:
        path, eq, raw = text.partition("=")
        path = path.strip()
        if not eq or not path:
            raise SpecError(f"needs FIELD=VALUE, got {text!r}", source=source)
        if path in out:
            raise SpecError(f"{path} is set twice", source=source, field=path)
        _, f, current = _lookup(scenario, path, source)
        out[path] = _value(raw.strip(), path, f, current, source)
    return out


def _replace(obj: Any, changes: dict[str, Any]) -> Any:
    """``dataclasses.replace`` with nested ``a.b`` keys (inner objects are replaced first)."""
    top: dict[str, Any] = {}
    inner: dict[str, dict[str, Any]] = {}
    for path, v in changes.items():
        head, _, rest = path.partition(".")
        if rest:
            inner.setdefault(head, {})[rest] = v
        else:
            top[head] = v
    for head, sub in inner.items():
        top[head] = _replace(top.get(head, getattr(obj, head)), sub)
    return dataclasses.replace(obj, **top)


def apply_overrides(scenario: Any, pairs: Sequence[str], source: str = SOURCE) -> Any:
    """The scenario with the ``FIELD=VALUE`` overrides ``pairs``, validated like the spec's own fields.

    A grid :class:`~reachavoid.grid.model.scenario.Scenario` also gets its cells checked again
    (target and initial cells must name cells of the arena). No pairs: the scenario itself.
    """
    if not pairs:
        return scenario
    changes = parse_overrides(scenario, pairs, source)
    try:
        new = _replace(scenario, changes)
    except SpecError as exc:
        raise SpecError(exc.detail, source=source, field=exc.field or ", ".join(changes)) from None
    except (TypeError, ValueError, AttributeError, IndexError) as exc:
        raise SpecError(f"invalid value ({type(exc).__name__}: {exc})", source=source,
                        field=", ".join(changes)) from None
    from reachavoid.grid.model.scenario import Scenario

    if isinstance(new, Scenario):
        from reachavoid.grid.model.partition import build_partition

        try:
            build_partition(new)
        except SpecError as exc:
            raise SpecError(exc.detail, source=source, field=exc.field) from None
    return new


def overrides_json(scenario: Any, pairs: Sequence[str]) -> dict[str, Any]:
    """The overrides as summary.json records them: ``{"FIELD": value}``, read from the overridden
    ``scenario`` (the values as validated, e.g. ``1`` for a speed becomes ``1.0``)."""
    out = {}
    for text in pairs:
        path = text.partition("=")[0].strip()
        v: Any = scenario
        for part in path.split("."):
            v = getattr(v, part)
        out[path] = _jsonable(v)
    return out


def record(args: argparse.Namespace, st: Any) -> None:
    """Have the staged folder ``st`` record the command's overrides (``args.overrides``, set by the
    command line's loader) in its summary.json, when there are any."""
    if getattr(args, "overrides", None):
        st.summary_extra["overrides"] = args.overrides


def _jsonable(v: Any) -> Any:
    if isinstance(v, (tuple, list)):
        return [_jsonable(x) for x in v]
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return repr(v)
