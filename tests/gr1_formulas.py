"""Random GR(1) formulas for the cross-checks, written twice: for reachavoid and for gr1c/gr1py.

A formula is a tree over oracle cell indices (nothing here reads reachavoid's
parser): ``("in", player, primed, cells)``, ``("cap", primed)``,
``("eq", attacker primed, defender primed)``, ``("not", x)``, ``(op, x, y)``.
:func:`ours` renders it in the scenario syntax (cell names, sometimes a named
region), :func:`gr1c` in gr1c's over ``a, d[, k]``, :func:`value` evaluates it on
one state pair. :func:`extra_for_gr1py` builds :func:`gr1py_oracle.emit_spec`'s
``extra`` argument, with the states where the attacker is blocked computed here
from the round of docs/SEMANTICS.md.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from gr1py_oracle import _adjacent, _and, _equal, _member, _not, _or

OPS = ("and", "or", "imp")


@dataclass
class Extra:
    """Formulas per side and kind: ``(side, kind) -> list of trees``; regions by name."""

    trees: dict
    regions: dict  # name -> frozenset of cell indices


def _atom(rng: random.Random, n: int, names: set, regions: dict) -> tuple:
    choice = rng.random()
    players = sorted(p for p, pr in names)
    if choice < 0.15 and ("a", False) in names and ("d", False) in names:
        return ("cap", False)
    if choice < 0.22 and ("a", True) in names and ("d", True) in names:
        return ("cap", True)
    if choice < 0.3 and len(players) == 2:
        pa = rng.choice([pr for p, pr in names if p == "a"])
        pd = rng.choice([pr for p, pr in names if p == "d"])
        return ("eq", pa, pd)
    player, primed = rng.choice(sorted(names))
    if regions and rng.random() < 0.3:
        return ("in", player, primed, rng.choice(sorted(regions)))
    cells = frozenset(rng.sample(range(n), rng.randint(1, max(1, n // 3))))
    return ("in", player, primed, cells)


def random_tree(rng: random.Random, n: int, names: set, regions: dict, depth: int = 2) -> tuple:
    if depth == 0 or rng.random() < 0.35:
        t = _atom(rng, n, names, regions)
        return ("not", t) if rng.random() < 0.3 else t
    return (rng.choice(OPS), random_tree(rng, n, names, regions, depth - 1),
            random_tree(rng, n, names, regions, depth - 1))


def _names(side: str, kind: str) -> set:
    now = {("a", False), ("d", False)}
    if kind == "init":
        return {("a", False)} if side == "assumptions" else now
    if kind == "liveness":
        return now
    return now | ({("a", True)} if side == "assumptions" else {("a", True), ("d", True)})


def random_extra(rng: random.Random, n: int) -> Extra:
    """0-2 assumptions and 1-3 guarantees of random kinds, maybe with a region."""
    regions = {}
    if rng.random() < 0.5:
        regions["zone"] = frozenset(rng.sample(range(n), rng.randint(1, max(1, n // 2))))
    trees: dict = {}
    for side, count in (("assumptions", rng.randint(0, 2)), ("guarantees", rng.randint(1, 3))):
        for _ in range(count):
            kind = rng.choice(("init", "safety", "liveness", "liveness"))
            trees.setdefault((side, kind), []).append(random_tree(rng, n, _names(side, kind), regions))
    return Extra(trees, regions)


def ours(t: tuple, cell_names) -> str:
    op = t[0]
    if op == "in":
        who = ("attacker" if t[1] == "a" else "defender") + ("'" if t[2] else "")
        if isinstance(t[3], str):
            return f"{who} in {t[3]}"
        cells = sorted(cell_names[c] for c in t[3])
        return f"{who} = {cells[0]}" if len(cells) == 1 else f"{who} in {{{', '.join(cells)}}}"
    if op == "cap":
        return "captured'" if t[1] else "captured"
    if op == "eq":
        return f"attacker{chr(39) * t[1]} = defender{chr(39) * t[2]}"
    if op == "not":
        return f"!({ours(t[1], cell_names)})"
    sym = {"and": "&", "or": "|", "imp": "->"}[op]
    return f"({ours(t[1], cell_names)} {sym} {ours(t[2], cell_names)})"


def scenario_fields(extra: Extra, cell_names) -> dict:
    """``assumptions``, ``guarantees`` and ``regions`` for :class:`reachavoid.Scenario`."""
    prefix = {"init": "", "safety": "[] ", "liveness": "[]<> "}
    out: dict = {"assumptions": [], "guarantees": []}
    for (side, kind), trees in sorted(extra.trees.items()):
        out[side] += [prefix[kind] + ours(t, cell_names) for t in trees]
    out = {k: tuple(v) for k, v in out.items()}
    out["regions"] = {k: tuple(sorted(cell_names[c] for c in v)) for k, v in extra.regions.items()}
    return out


def gr1c(t: tuple, n: int, swap: bool, regions: dict) -> str:
    cells = list(range(n))
    op = t[0]
    if op == "in":
        cs = regions[t[3]] if isinstance(t[3], str) else t[3]
        return _member(t[1] + "'" * t[2], cs)
    if op == "cap":
        if swap:
            return "k'" if t[1] else "k"
        return _equal("a'", "d'", cells) if t[1] else _equal("a", "d", cells)
    if op == "eq":
        return _equal("a" + "'" * t[1], "d" + "'" * t[2], cells)
    if op == "not":
        return _not(gr1c(t[1], n, swap, regions))
    x, y = gr1c(t[1], n, swap, regions), gr1c(t[2], n, swap, regions)
    return {"and": _and([x, y]), "or": _or([x, y]), "imp": f"({x} -> {y})"}[op]


def value(t: tuple, st: dict, regions: dict) -> bool:
    """``t`` on one state pair ``st``: keys ``a, d, k, a', d', k'``."""
    op = t[0]
    if op == "in":
        cs = regions[t[3]] if isinstance(t[3], str) else t[3]
        return st[t[1] + "'" * t[2]] in cs
    if op == "cap":
        return bool(st["k'" if t[1] else "k"])
    if op == "eq":
        return st["a" + "'" * t[1]] == st["d" + "'" * t[2]]
    if op == "not":
        return not value(t[1], st, regions)
    x, y = value(t[1], st, regions), value(t[2], st, regions)
    return {"and": x and y, "or": x or y, "imp": (not x) or y}[op]


def _blocked(extra: Extra, arena, target: int, swap: bool, neighbours: int, stay: bool) -> list:
    """States (a, d, k) where every attacker move of the round violates the safety assumptions."""
    safe = extra.trees.get(("assumptions", "safety"), [])
    n = len(arena.centres)
    out = []
    for a in range(n):
        for d in range(n):
            for k in ((False, True) if swap else (a == d,)):
                frozen = k or a == target
                moves = {a} if frozen else _adjacent(arena, neighbours, a) | ({a} if stay else set())
                st = {"a": a, "d": d, "k": k}
                if moves and not any(all(value(t, {**st, "a'": m}, extra.regions) for t in safe)
                                     for m in moves):
                    out.append((a, d, k))
    return out


def extra_for_gr1py(extra: Extra, arena, target: int, capture: str, neighbours: int, stay: bool) -> dict:
    """The ``extra`` argument of :func:`gr1py_oracle.emit_spec`."""
    n = len(arena.centres)
    swap = capture == "swap"

    def conj(side: str, kind: str) -> str:
        return _and([gr1c(t, n, swap, extra.regions) for t in extra.trees.get((side, kind), [])])

    out: dict = {
        "env_init": conj("assumptions", "init"), "env_safe": conj("assumptions", "safety"),
        "sys_init": conj("guarantees", "init"), "sys_safe": conj("guarantees", "safety"),
        "env_goals": [gr1c(t, n, swap, extra.regions) for t in extra.trees.get(("assumptions", "liveness"), [])],
        "sys_goals": [gr1c(t, n, swap, extra.regions) for t in extra.trees.get(("guarantees", "liveness"), [])],
    }
    cells = list(range(n))
    states = []
    for a, d, k in _blocked(extra, arena, target, swap, neighbours, stay):
        parts = [f"(a = {a})", f"(d = {d})"] + ([("k" if k else "(!k)")] if swap else [])
        states.append(_and(parts))
    out["blocked"] = _or(states)
    del cells
    return out
