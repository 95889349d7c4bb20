"""User-written GR(1) formulas: ``Scenario(assumptions=..., guarantees=..., regions=...)``.

A formula is a string in omega's syntax over the players' cells, named
regions and the capture flag, in one of the three GR(1) forms:

- an initial condition: a state formula, ``defender in {P11, P12}``;
- a safety formula ``[] f``: ``f`` relates the current state and the next one
  (primed names: ``attacker'``, ``defender'``, ``captured'``);
- a liveness formula ``[]<> f``: ``f`` is a state formula.

Atoms: ``attacker = P23``, ``attacker != P23`` (or ``#``), ``defender in {P11, P44}``
(or ``\\in``), ``attacker in corridor`` (a region of ``regions=``),
``attacker = defender``, ``captured``, ``TRUE``, ``FALSE``; operators ``!``/``~``,
``&``/``/\\``, ``|``/``\\/``, ``->``/``=>``, ``<->``/``<=>`` and parentheses.

Assumptions constrain the attacker (the environment): their initial
conditions name the attacker only, and their safety formulas may not name the
defender's next cell (``defender'``, ``captured'``). :func:`parse` checks all of
this and raises a :class:`reachavoid.common.errors.SpecError` that names the field
(``assumptions[1]``) and the offending token; cell names are checked against the
arena by :func:`check_cells`. :func:`compile_formula` gives the formula's BDD over
an encoding, :func:`holds` evaluates it on numpy arrays of states.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachavoid.common.errors import SpecError

__all__ = ["Regions", "Formula", "parse", "parse_all", "check_cells", "compile_formula", "holds",
           "KINDS", "PLAYERS", "scenario_formulas",
           "Compiled", "compile_scenario"]

KINDS = ("init", "safety", "liveness")
PLAYERS = {"attacker": "a", "defender": "d"}
_TOKEN = re.compile(r"\s*(\[\]<>|\[\]|<->|<=>|->|=>|/\\|\\/|\\in|!=|[()\{\},!~&|=#']|[A-Za-z_][A-Za-z0-9_]*|\S)")
_NOT, _AND, _OR, _IMP, _IFF = ("!", "~"), ("&", "/\\"), ("|", "\\/"), ("->", "=>"), ("<->", "<=>")
_KEYWORDS = {"TRUE": True, "FALSE": False, "True": True, "False": False}


class Regions(Mapping):
    """Named sets of cells (``regions={"corridor": ("P21", "P22")}``), immutable and hashable."""

    def __init__(self, value: Any = None) -> None:
        if value is None:
            value = {}
        if not isinstance(value, Mapping):
            raise SpecError(f"must be a mapping of region names to cell names, got {value!r}", field="regions")
        items = []
        for name, cells in value.items():
            if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
                raise SpecError(f"region names must be identifiers, got {name!r}", field="regions")
            if name in PLAYERS or name in _KEYWORDS or name in ("captured", "in"):
                raise SpecError(f"{name!r} is a reserved word, not a region name", field="regions")
            cells = (cells,) if isinstance(cells, str) else cells
            try:
                cells = tuple(sorted(set(cells)))
            except TypeError:
                raise SpecError(f"region {name}: give a collection of cell names, got {cells!r}",
                                field="regions") from None
            if not cells or not all(isinstance(c, str) for c in cells):
                raise SpecError(f"region {name}: give a non-empty collection of cell names", field="regions")
            items.append((name, cells))
        self._items = tuple(sorted(items))

    def __getitem__(self, key: str) -> tuple[str, ...]:
        return dict(self._items)[key]

    def __iter__(self) -> Iterator[str]:
        return iter(name for name, _ in self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(self._items)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Mapping) and dict(self._items) == {k: tuple(v) for k, v in other.items()}

    def __repr__(self) -> str:
        return f"Regions({dict(self._items)!r})"


@dataclass(frozen=True)
class Formula:
    """A parsed formula: its ``kind`` (init, safety, liveness), syntax tree, source text and field.

    Trees are tuples: ``("const", bool)``, ``("in", player, primed, cells)``,
    ``("eq", player, primed, player, primed)``, ``("captured", primed)``,
    ``("not", x)``, and ``(op, x, y)`` for ``op`` in and, or, imp, iff.
    """

    kind: str
    tree: tuple
    text: str
    field: str

    def names(self) -> set[tuple[str, bool]]:
        """The (player, primed) pairs the formula reads; ``captured`` reads both players."""
        out: set[tuple[str, bool]] = set()

        def walk(t: tuple) -> None:
            if t[0] == "in":
                out.add((t[1], t[2]))
            elif t[0] == "eq":
                out.update({(t[1], t[2]), (t[3], t[4])})
            elif t[0] == "captured":
                out.update({("a", t[1]), ("d", t[1])})
            elif t[0] != "const":
                for sub in t[1:]:
                    walk(sub)

        walk(self.tree)
        return out

    def cells(self) -> set[str]:
        out: set[str] = set()

        def walk(t: tuple) -> None:
            if t[0] == "in":
                out.update(t[3])
            elif t[0] in ("not", "and", "or", "imp", "iff"):
                for sub in t[1:]:
                    walk(sub)

        walk(self.tree)
        return out


class _Parser:
    """Recursive descent over the tokens of one formula; errors name the token and its column."""

    def __init__(self, text: str, regions: Mapping, fieldname: str) -> None:
        self.text, self.regions, self.field = text, regions, fieldname
        self.toks = [(m.group(1), m.start(1)) for m in _TOKEN.finditer(text)]
        self.i = 0

    def fail(self, what: str) -> SpecError:
        if self.i < len(self.toks):
            tok, col = self.toks[self.i]
            where = f"at {tok!r} (column {col + 1})"
        else:
            where = "at the end"
        return SpecError(f"{what} {where} in {self.text!r}", field=self.field)

    def peek(self) -> str | None:
        return self.toks[self.i][0] if self.i < len(self.toks) else None

    def take(self, *want: str) -> bool:
        if self.peek() in want:
            self.i += 1
            return True
        return False

    def binary(self, ops: tuple, name: str, sub) -> tuple:
        left = sub()
        while self.take(*ops):
            left = (name, left, sub())
        return left

    def iff(self) -> tuple:
        return self.binary(_IFF, "iff", self.imp)

    def imp(self) -> tuple:
        left = self.binary(_OR, "or", self.conj)
        return ("imp", left, self.imp()) if self.take(*_IMP) else left

    def conj(self) -> tuple:
        return self.binary(_AND, "and", self.neg)

    def neg(self) -> tuple:
        if self.take(*_NOT):
            return ("not", self.neg())
        return self.atom()

    def prime(self) -> bool:
        return self.take("'")

    def atom(self) -> tuple:
        tok = self.peek()
        if self.take("("):
            inner = self.iff()
            if not self.take(")"):
                raise self.fail("expected ')'")
            return inner
        if tok in _KEYWORDS:
            self.i += 1
            return ("const", _KEYWORDS[tok])
        if tok == "captured":
            self.i += 1
            return ("captured", self.prime())
        if tok in PLAYERS:
            self.i += 1
            return self.relation(PLAYERS[tok], self.prime())
        if tok in ("[]", "[]<>"):
            raise self.fail("a temporal operator may only stand first, once")
        raise self.fail("expected attacker, defender, captured, TRUE, FALSE, '!' or '('")

    def relation(self, player: str, primed: bool) -> tuple:
        if self.take("=", "!=", "#"):
            neg = self.toks[self.i - 1][0] != "="
            tok = self.peek()
            if tok in PLAYERS:
                self.i += 1
                out: tuple = ("eq", player, primed, PLAYERS[tok], self.prime())
            elif tok in self.regions:
                raise self.fail(f"{tok} is a region: write '{'attacker' if player == 'a' else 'defender'} in {tok}'")
            elif tok is not None and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", tok) and tok not in _KEYWORDS:
                self.i += 1
                out = ("in", player, primed, frozenset({tok}))
            else:
                raise self.fail("expected a cell name or a player")
            return ("not", out) if neg else out
        if self.take("in", "\\in"):
            return ("in", player, primed, self.cell_set())
        raise self.fail("expected '=', '!=', 'in' after a player")

    def cell_set(self) -> frozenset:
        tok = self.peek()
        if tok in self.regions:
            self.i += 1
            return frozenset(self.regions[tok])
        if not self.take("{"):
            raise self.fail(f"expected '{{cells}}' or a region ({', '.join(self.regions) or 'none defined'})")
        cells = []
        while True:
            tok = self.peek()
            if tok is None or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", tok) or tok in _KEYWORDS:
                raise self.fail("expected a cell name")
            cells.append(tok)
            self.i += 1
            if self.take("}"):
                return frozenset(cells)
            if not self.take(","):
                raise self.fail("expected ',' or '}'")


def parse(text: Any, regions: Mapping, fieldname: str, side: str) -> Formula:
    """Parse one formula of ``side`` ("assumptions" or "guarantees"); see the module docstring."""
    if not isinstance(text, str):
        raise SpecError(f"must be a formula string, got {text!r}", field=fieldname)
    p = _Parser(text, regions, fieldname)
    kind = "liveness" if p.take("[]<>") else "safety" if p.take("[]") else "init"
    if p.peek() is None:
        raise p.fail("empty formula")
    tree = p.iff()
    if p.peek() is not None:
        raise p.fail("unexpected token")
    f = Formula(kind, tree, text, fieldname)
    _check_names(f, side)
    return f


def _check_names(f: Formula, side: str) -> None:
    names = f.names()
    primed = sorted(("attacker" if p == "a" else "defender") + "'" for p, pr in names if pr)
    if primed and f.kind != "safety":
        what = "an initial condition" if f.kind == "init" else "a liveness formula"
        raise SpecError(f"{primed[0]} in {what} of {f.text!r}: only a safety formula '[] ...' "
                        "may name the next state", field=f.field)
    if side != "assumptions":
        return
    if f.kind == "init" and any(p == "d" for p, _ in names):
        raise SpecError(f"an initial assumption may name the attacker only, not the defender or captured, "
                        f"in {f.text!r} (put it in guarantees)", field=f.field)
    if f.kind == "safety" and ("d", True) in names:
        raise SpecError(f"an assumption may not name the defender's next cell (defender' or captured') "
                        f"in {f.text!r}: the attacker moves first", field=f.field)


def parse_all(values: Any, regions: Mapping, side: str) -> tuple[Formula, ...]:
    """Parse the ``assumptions`` or ``guarantees`` field (a tuple of strings)."""
    if isinstance(values, str):
        values = (values,)
    if not isinstance(values, (tuple, list)):
        raise SpecError(f"must be a tuple of formula strings, got {values!r}", field=side)
    return tuple(parse(v, regions, f"{side}[{i}]", side) for i, v in enumerate(values))


def check_cells(formulas: tuple[Formula, ...], part: Any) -> None:
    """Every cell a formula names is a free cell of the partition (else a SpecError naming it)."""
    for f in formulas:
        for name in sorted(f.cells()):
            try:
                part.cell(name, f.field)
            except SpecError as exc:
                raise SpecError(f"{exc.detail} (in {f.text!r})", field=f.field) from None


def compile_formula(f: Formula, enc: Any, part: Any, captured: tuple) -> Any:
    """The BDD of ``f`` over ``enc``; ``captured`` is (unprimed, primed) BDDs of the capture flag."""
    bdd = enc.bdd

    def go(t: tuple) -> Any:
        op = t[0]
        if op == "const":
            return bdd.true if t[1] else bdd.false
        if op == "in":
            mask = np.zeros(part.size, dtype=bool)
            mask[[part.cell(c, f.field) for c in t[3]]] = True
            return enc.in_set(t[1], mask, t[2])
        if op == "eq":
            return _equal(enc, t[1:])
        if op == "captured":
            return captured[1] if t[1] else captured[0]
        if op == "not":
            return ~go(t[1])
        x, y = go(t[1]), go(t[2])
        return {"and": x & y, "or": x | y, "imp": ~x | y, "iff": bdd.apply("<=>", x, y)}[op]

    return go(f.tree)


def _equal(enc: Any, args: tuple) -> Any:
    p1, r1, p2, r2 = args
    if p1 == p2:
        if r1 == r2:
            return enc.bdd.true
        return enc.stay(p1)  # x' = x
    pa, pd = (r1, r2) if p1 == "a" else (r2, r1)
    return enc.equal(pa, pd)


def holds(f: Formula, part: Any, values: Mapping[tuple[str, bool], np.ndarray],
          captured: Mapping[bool, np.ndarray]) -> np.ndarray:
    """Evaluate ``f`` on arrays of cells: ``values[(player, primed)]``, ``captured[primed]``."""
    def go(t: tuple) -> np.ndarray:
        op = t[0]
        if op == "const":
            return np.full(len(next(iter(captured.values()))), t[1])
        if op == "in":
            mask = np.zeros(part.size, dtype=bool)
            mask[[part.cell(c, f.field) for c in t[3]]] = True
            return mask[values[(t[1], t[2])]]
        if op == "eq":
            return values[(t[1], t[2])] == values[(t[3], t[4])]
        if op == "captured":
            return np.asarray(captured[t[1]], dtype=bool)
        if op == "not":
            return ~go(t[1])
        x, y = go(t[1]), go(t[2])
        return {"and": x & y, "or": x | y, "imp": ~x | y, "iff": x == y}[op]

    return go(f.tree)


def scenario_formulas(sc: Any) -> tuple[Formula, ...]:
    """The parsed assumptions, then guarantees, of a scenario (already validated by it)."""
    return (parse_all(sc.assumptions, sc.regions, "assumptions")
            + parse_all(sc.guarantees, sc.regions, "guarantees"))


@dataclass(frozen=True, eq=False)
class Compiled:
    """The BDDs of a scenario's formulas, by side and kind (conjunctions; goal lists)."""

    env_init: Any
    env_safe: Any
    env_live: tuple
    sys_init: Any
    sys_safe: Any
    sys_live: tuple
    formulas: tuple


def compile_scenario(sc: Any, enc: Any, part: Any, captured: tuple) -> Compiled:
    """Compile every formula of ``sc``; ``captured`` = (BDD of captured, BDD of captured')."""
    bdd = enc.bdd
    acc = {(s, k): bdd.true for s in ("assumptions", "guarantees") for k in ("init", "safety")}
    live: dict[str, list] = {"assumptions": [], "guarantees": []}
    forms = scenario_formulas(sc)
    for f in forms:
        side = f.field.split("[")[0]
        u = compile_formula(f, enc, part, captured)
        if f.kind == "liveness":
            live[side].append(u)
        else:
            acc[(side, f.kind)] &= u
    return Compiled(acc[("assumptions", "init")], acc[("assumptions", "safety")], tuple(live["assumptions"]),
                    acc[("guarantees", "init")], acc[("guarantees", "safety")], tuple(live["guarantees"]), forms)
