"""The sweep file: a base scenario and the cases to run, expanded and validated.

A sweep file is plain Python that binds

- ``base``: a scenario of a kind in :data:`reachavoid.sweep.kinds.KINDS`;
- ``grid`` (optional): a dict from field name to a list of values; the
  cases are every combination (the Cartesian product, in the dict's order);
- ``cases`` (optional): an iterable of dicts from field name to value;
- ``query`` (optional, for kinds that take it, e.g. the robots' game): start
  pairs ``[xa, ya, xd, yd]``; every case reports how many are certified wins.

At least one of ``grid`` and ``cases`` is given. With both, every case of
``cases`` is combined with every point of ``grid`` (they may not share a field).
Values are JSON scalars (bool, int, float, str, None) or lists of them (a set
or tuple is read as a sorted list or a list), so that every case has a
canonical text and a key: the first 16 hex digits of the SHA-256 of the base
scenario's ``repr`` and the case's canonical JSON. Changing the base changes
every key, so a rerun into the same folder never mixes results of another base.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reachavoid.common.errors import SpecError
from reachavoid.specfile import load_module
from reachavoid.sweep.kinds import Kind, kind_of, resolve, type_names

__all__ = ["Case", "Sweep", "load_sweep", "expand", "MAX_CASES"]

#: Largest number of cases one sweep file may expand to.
MAX_CASES = 1_000_000


@dataclass(frozen=True)
class Case:
    """One case: its key, its position in the sweep and its field values."""

    key: str
    index: int
    values: tuple[tuple[str, Any], ...]

    def as_dict(self) -> dict[str, Any]:
        return dict(self.values)

    def label(self) -> str:
        return ", ".join(f"{k}={json.dumps(v)}" for k, v in self.values) or "(base)"


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep file: where it came from, its base, kind, swept fields and cases."""

    source: str
    name: str
    base: Any
    kind: Kind
    fields: tuple[str, ...]
    cases: tuple[Case, ...]
    query: tuple[tuple[float, float, float, float], ...] = ()

    def options(self) -> dict[str, Any]:
        """The keyword arguments of the kind's ``run`` besides the scenario."""
        return {"query": self.query} if self.query else {}

    def scenario(self, case: Case) -> Any:
        """The scenario of one case (validated when the sweep was loaded)."""
        return resolve(self.kind.apply)(self.base, case.as_dict())


def _canonical(value: Any, field: str) -> Any:
    """A JSON-ready copy of a case value; :class:`SpecError` if it has none."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise SpecError(f"must be a finite number, got {value!r}", field=field)
        return value
    if isinstance(value, (set, frozenset)):
        items = [_canonical(v, field) for v in value]
        try:
            return sorted(items)
        except TypeError:
            raise SpecError(f"a set must hold values of one type, got {value!r}", field=field) from None
    if isinstance(value, (list, tuple)):
        return [_canonical(v, field) for v in value]
    raise SpecError(
        f"values must be numbers, strings, booleans, None or lists of them, got {type(value).__name__}",
        field=field,
    )


def _grid(grid: Any) -> list[dict[str, Any]]:
    if not isinstance(grid, Mapping) or not grid:
        raise SpecError("must be a non-empty dict from field name to a list of values", field="grid")
    axes = []
    for name, values in grid.items():
        if not isinstance(name, str) or not name:
            raise SpecError(f"field names must be non-empty strings, got {name!r}", field="grid")
        if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
            raise SpecError(f"must be a list of values, got {values!r}", field=f"grid.{name}")
        vals = [_canonical(v, f"grid.{name}") for v in values]
        if not vals:
            raise SpecError("needs at least one value", field=f"grid.{name}")
        if len({json.dumps(v) for v in vals}) < len(vals):
            raise SpecError("a value is listed twice", field=f"grid.{name}")
        axes.append([(name, v) for v in vals])
    size = math.prod(len(a) for a in axes)
    if size > MAX_CASES:
        raise SpecError(f"expands to {size} cases; at most {MAX_CASES}", field="grid")
    return [dict(point) for point in itertools.product(*axes)]


def _cases(cases: Any) -> list[dict[str, Any]]:
    if isinstance(cases, (str, bytes, Mapping)) or not isinstance(cases, Iterable):
        raise SpecError("must be an iterable of dicts from field name to value", field="cases")
    out = []
    for i, case in enumerate(itertools.islice(cases, MAX_CASES + 1)):
        if i == MAX_CASES:
            raise SpecError(f"more than {MAX_CASES} cases", field="cases")
        if not isinstance(case, Mapping) or not all(isinstance(k, str) and k for k in case):
            raise SpecError(f"must be a dict from field name to value, got {case!r}", field=f"cases[{i}]")
        out.append({k: _canonical(v, f"cases[{i}].{k}") for k, v in case.items()})
    if not out:
        raise SpecError("needs at least one case", field="cases")
    return out


def expand(grid: Any = None, cases: Any = None) -> list[tuple[str, dict[str, Any]]]:
    """The cases of a sweep as ``(where, values)``; ``where`` names the entry for messages."""
    listed = _cases(cases) if cases is not None else [{}]
    points = _grid(grid) if grid is not None else [{}]
    if len(listed) * len(points) > MAX_CASES:
        raise SpecError(f"cases x grid is {len(listed) * len(points)} cases; at most {MAX_CASES}",
                        field="grid")
    shared = set(points[0]) & set().union(*listed)
    if shared:
        raise SpecError(f"{', '.join(sorted(shared))} in both grid and cases; give each field once",
                        field="grid")
    out = []
    for i, case in enumerate(listed):
        for point in points:
            where = f"cases[{i}]" if cases is not None else "grid"
            out.append((where, {**case, **point}))
    return out


def _key(fingerprint: str, values: Mapping[str, Any]) -> str:
    text = json.dumps({"base": fingerprint, "case": values}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _check(base: Any, kind: Kind, where: str, values: dict[str, Any], in_grid: set[str]) -> None:
    """Apply one case to the base; a :class:`SpecError` names the sweep file's entry and field."""
    try:
        resolve(kind.apply)(base, values)
    except SpecError as exc:
        label = ", ".join(f"{k}={json.dumps(v)}" for k, v in values.items())
        bad = exc.field or ""
        key = next((k for k in values if bad == k or k.startswith(bad + ".") or bad.startswith(k + ".")), None)
        if key is None:  # a field of the base that this case makes invalid
            detail = f"case {label}: field '{bad}' of the base: {exc.detail}" if bad else f"case {label}: {exc.detail}"
            raise SpecError(detail, field=where) from None
        field = f"grid.{key}" if key in in_grid else f"{where}.{key}"
        raise SpecError(f"case {label}: {exc.detail}", field=field) from None


def load_sweep(path: str | Path) -> Sweep:
    """Load, expand and validate a sweep file; every problem is a :class:`SpecError`."""
    src = str(path)
    ns = load_module(path)
    base = ns.get("base")
    kind = kind_of(base)
    if kind is None:
        raise SpecError(f"the file must bind `base` to a scenario ({type_names()}), "
                        f"got {type(base).__name__}", source=src, field="base")
    if ns.get("grid") is None and ns.get("cases") is None:
        raise SpecError("the file must bind `grid` (dict: field -> list of values) or `cases` "
                        "(iterable of dicts)", source=src, field="grid")
    try:
        expanded = expand(ns.get("grid"), ns.get("cases"))
        in_grid = set(ns["grid"]) if isinstance(ns.get("grid"), Mapping) else set()
        query = _query(ns.get("query"), kind)
        fingerprint = repr(_unnamed(base)) + (json.dumps(query) if query else "")
        cases: list[Case] = []
        seen: dict[str, int] = {}
        for index, (where, values) in enumerate(expanded):
            _check(base, kind, where, values, in_grid)
            key = _key(fingerprint, values)
            if key in seen:
                raise SpecError(f"case {index} repeats case {seen[key]} ({Case(key, index, tuple(values.items())).label()})",
                                field=where)
            seen[key] = index
            cases.append(Case(key, index, tuple(values.items())))
    except SpecError as exc:
        raise exc.located(src) from None
    fields = tuple(dict.fromkeys(k for c in cases for k, _ in c.values))
    return Sweep(src, Path(path).stem, base, kind, fields, tuple(cases), query)


def _query(value: Any, kind: Kind) -> tuple[tuple[float, float, float, float], ...]:
    """The optional ``query``: start pairs (xa, ya, xd, yd) certified in every case."""
    if value is None:
        return ()
    if not kind.query:
        raise SpecError(f"the {kind.name} game has no start-pair query; remove it", field="query")
    try:
        rows = [tuple(float(x) for x in row) for row in value]
    except (TypeError, ValueError):
        raise SpecError("must be a list of start pairs [xa, ya, xd, yd] of numbers", field="query") from None
    if not rows or any(len(r) != 4 or not all(math.isfinite(x) for x in r) for r in rows):
        raise SpecError("must be a non-empty list of start pairs [xa, ya, xd, yd] of finite numbers",
                        field="query")
    if len(rows) > MAX_CASES:
        raise SpecError(f"at most {MAX_CASES} start pairs", field="query")
    return tuple(rows)  # type: ignore[arg-type]


def _unnamed(base: Any) -> Any:
    """The base without its display name, so that renaming a file keeps the keys."""
    from dataclasses import is_dataclass, replace

    if is_dataclass(base) and not isinstance(base, type) and hasattr(base, "name"):
        return replace(base, name="base")
    return base
