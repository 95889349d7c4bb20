"""Text forms of the specification: the paper's notation (``spec.txt``) and TuLiP's GRSpec.

The formulas are generated from the abstraction's move arrays and the decision
table, so the paper's typos cannot recur: (11) for P33 lists ``◯a32`` and (18)
for P33 says ``◯d33``; (17) is the table itself, grouped per defender cell.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import numpy as np

from reachavoid.common.errors import SizeLimitError
from reachavoid.grid.model.abstraction import proposition
from reachavoid.grid.solve.spec import GR1Spec

__all__ = ["spec_text", "to_grspec", "TEXT_LIMIT"]

#: Largest arena whose formulas are written out cell by cell.
TEXT_LIMIT = 400

AND, OR, NOT, NEXT, EVENTUALLY, ALWAYS, IMPLIES = "∧", "∨", "¬", "◯", "♦", "□", "→"


def _disj(items: list[str]) -> str:
    return items[0] if len(items) == 1 else "(" + f" {OR} ".join(items) + ")"


def _cells(row: np.ndarray) -> list[int]:
    return [int(x) for x in row if x >= 0]


def _stay_first(c: int, dests: list[int]) -> list[int]:
    return ([c] if c in dests else []) + sorted(x for x in dests if x != c)


def _one_hot(props: list[str], k: int) -> str:
    return f" {AND} ".join(p if i == k else f"{NOT}{p}" for i, p in enumerate(props))


def _mutex(props: list[str]) -> str:
    rows = [f"({_one_hot([f'{NEXT}{p}' for p in props], k)})" for k in range(len(props))]
    return "[" + f"\n   {OR} ".join(rows) + "]"


def _game_rows(spec: GR1Spec, A: list[str], D: list[str]) -> list[str]:
    """Eq. (17): per defender cell, the attackers' cells grouped by the security moves they leave."""
    ab, games = spec.abstraction, spec.games
    assert games is not None
    n, t, gm = ab.partition.size, ab.target, ab.game_moves
    rows = []
    for d in range(n):
        groups: dict[tuple[int, ...], list[int]] = defaultdict(list)
        row = games.security_rows(np.array([d]))[0].tolist()  # one row, not one query per pair
        cells = [(r, int(c)) for r, c in enumerate(gm[d]) if c >= 0]
        for a in range(n):
            if a != d and a != t:  # a game is played (games.is_terminal)
                groups[tuple(c for r, c in cells if row[a] >> r & 1)].append(a)
        for moves, atts in groups.items():
            lhs = f"({D[d]} {AND} {_disj([A[a] for a in atts])})"
            rhs = _disj([NEXT + D[x] for x in moves]) if moves else "False"
            rows.append(f"({lhs} {IMPLIES} {rhs})")
    return rows


def spec_text(spec: GR1Spec) -> str:
    """Every piece of eq. (6) in the paper's notation, numbered as in the paper."""
    ab = spec.abstraction
    sc = ab.scenario
    part = ab.partition
    n = part.size
    if n > TEXT_LIMIT:
        raise SizeLimitError(f"{n} cells: formulas are written out up to {TEXT_LIMIT} cells")
    A = [proposition("a", x) for x in part.names]
    D = [proposition("d", x) for x in part.names]
    out: list[str] = []
    put = out.append
    put(f"Specification of {sc.name}: phi = phi_a {IMPLIES} phi_d   (eqs. (5), (6))")
    put(
        f"objective={sc.objective}, defender_moves={sc.defender_moves}, stay={sc.stay}, "
        f"game_stay={sc.game_stay}, capture={sc.capture}, neighbours={sc.neighbours}, "
        f"encoding={sc.encoding}"
    )
    put("The attacker moves first; the defender reacts to its new cell (Mealy). docs/SEMANTICS.md.")
    if spec.encoding.name == "integer":
        put("BDD variables: one integer per player (a, d); the propositions below are a = P, d = P.")
    put("")
    out += _attacker_text(ab, A)
    out += _defender_text(spec, A, D)
    return "\n".join(out) + "\n"


def _attacker_text(ab: Any, A: list[str]) -> list[str]:
    """(8), (11)-(14): the attacker's pieces, in the paper's notation."""
    sc, n, t = ab.scenario, ab.partition.size, ab.target
    out: list[str] = []
    put = out.append
    put("== Attacker (environment) ==")
    starts_a = ab.initial("attacker")
    put("(8)  phi_i^a = " + f" {OR} ".join(f"({_one_hot(A, k)})" for k in starts_a))
    rows = []
    for c in range(n):
        dests = _stay_first(c, _cells(ab.moves[c]))
        rows.append(f"({A[c]} {IMPLIES} {_disj([NEXT + A[x] for x in dests])})" if dests else f"({NOT}{A[c]})")
    put("(11) phi_t,p^a = [" + f"\n   {AND} ".join(rows) + "]")
    put("     (applies while the game goes on: not captured, attacker not on the target)")
    put(f"(12) phi_t,win^a = ({A[t]} {IMPLIES} {NEXT}{A[t]})")
    cap = "the capture flag k" if sc.capture == "swap" else "any (a_P ∧ d_P)"
    put(f"     and after a capture ({cap}) the attacker stays: capture ends the game")
    put(f"(13) phi_r^a = {_mutex(A)}")
    put(f"(14) phi_g^a = {EVENTUALLY}True")
    put("")
    return out


def _defender_text(spec: GR1Spec, A: list[str], D: list[str]) -> list[str]:
    """(15), (17)-(20) and the safety goal: the defender's pieces, in the paper's notation."""
    ab = spec.abstraction
    sc, n, t = ab.scenario, ab.partition.size, ab.target
    out: list[str] = []
    put = out.append
    put("== Defender (system) ==")
    starts_d = ab.initial("defender")
    put("(15) phi_i^d = " + f" {OR} ".join(f"({_one_hot(D, k)})" for k in starts_d))
    if sc.defender_moves == "game" and spec.games is not None:
        rows = _game_rows(spec, A, D)
        put("(17) phi_t,p^d = [" + f"\n   {AND} ".join(rows) + "]")
        put(f"     (generated from the {spec.games.n_games} matrix games; with the attacker on the")
        put("      target the defender has its ordinary moves, as (17) leaves them unconstrained)")
    else:
        rows = []
        for c in range(n):
            dests = _stay_first(c, _cells(ab.moves[c]))
            rows.append(f"({D[c]} {IMPLIES} {_disj([NEXT + D[x] for x in dests])})")
        put("(17) phi_t,p^d = [" + f"\n   {AND} ".join(rows) + "]   (defender_moves=free: every legal move)")
    rows = [f"(({D[c]} {AND} {A[c]}) {IMPLIES} {NEXT}{D[c]})" for c in range(n)]
    put("(18) phi_t,win^d = [" + f"\n   {AND} ".join(rows) + "]")
    if sc.capture == "swap":
        put("     swap capture: k' <-> (a' = d' ∨ (a' = d ∧ d' = a)); once k holds both stay")
    if sc.objective != "paper":
        put("     with the attacker on the target uncaptured the game is over and the defender stays")
    put(f"(19) phi_r^d = {_mutex(D)}")
    capture_f = f" {OR} ".join(f"({A[c]} {AND} {D[c]})" for c in range(n))
    if sc.capture == "swap":
        capture_f = "k"
    if sc.objective in ("paper", "capture"):
        put(f"(20) phi_g^d = {EVENTUALLY}[{capture_f}]")
    else:
        put(f"(20) phi_g^d = {ALWAYS}{EVENTUALLY}True   (objective reach-avoid: no liveness)")
    if sc.objective in ("reach-avoid", "capture"):
        caught = "k" if sc.capture == "swap" else D[t]
        put(f"safety: {ALWAYS}{NOT}({A[t]} {AND} {NOT}{caught})   (never the attacker on the target uncaptured)")
    return out


def to_grspec(spec: GR1Spec, limit: int = 64):
    """The same game as a TuLiP ``spec.GRSpec`` over integers (small arenas; for interchange).

    Variables: ``a`` (environment) and ``d`` (system) range over cell indices;
    ``k`` (system, Boolean) is the swap-capture flag. Semantics set explicitly:
    ``moore=False``, ``plus_one=False``, ``qinit='\\A \\E'``.
    """
    from tulip import spec as tspec

    ab = spec.abstraction
    sc = ab.scenario
    n = ab.partition.size
    if n > limit:
        raise SizeLimitError(f"{n} cells: GRSpec strings are emitted up to {limit} cells")
    t = ab.target
    swap = sc.capture == "swap"

    def one_of(var: str, cells: list[int]) -> str:
        return "(" + " | ".join(f"({var} = {c})" for c in cells) + ")" if cells else "FALSE"

    cap = "k" if swap else "(" + " | ".join(f"(a = {c} & d = {c})" for c in range(n)) + ")"
    capp = "k'" if swap else "(" + " | ".join(f"(a' = {c} & d' = {c})" for c in range(n)) + ")"
    env_safety = []
    for c in range(n):
        env_safety.append(f"((a = {c}) & !{cap} & !(a = {t})) -> {one_of(chr(97) + chr(39), _cells(ab.moves[c]))}")
    env_safety.append(f"({cap} | (a = {t})) -> (a' = a)")
    stop = f"({cap} | (a = {t}))" if sc.objective != "paper" else cap
    sys_safety = _grspec_moves(spec, stop, one_of)
    sys_safety.append(f"{stop} -> (d' = d)")
    if swap:
        sys_safety.append("k -> k'")
        sys_safety.append(f"(!{stop}) -> (k' <-> ((a' = d') | ((a' = d) & (d' = a))))")
    sys_init = [one_of("d", ab.initial("defender"))]
    if swap:
        sys_init.append("k <-> (a = d)")
    if sc.objective in ("reach-avoid", "capture"):
        sys_safety.append(f"!((a' = {t}) & !{capp})")
        sys_init.append(f"!((a = {t}) & !{cap})")
    sys_prog = [cap] if sc.objective in ("paper", "capture") else []
    env_vars = {"a": (0, n - 1)}
    sys_vars: dict = {"d": (0, n - 1)}
    if swap:
        sys_vars["k"] = "boolean"
    g = tspec.GRSpec(
        env_vars=env_vars,
        sys_vars=sys_vars,
        env_init=[one_of("a", ab.initial("attacker"))],
        sys_init=sys_init,
        env_safety=env_safety,
        sys_safety=sys_safety,
        env_prog=[],
        sys_prog=sys_prog,
    )
    g.moore = False
    g.plus_one = False
    g.qinit = "\\A \\E"
    return g


def _grspec_moves(spec: GR1Spec, stop: str, one_of: Any) -> list[str]:
    """The defender's moves of :func:`to_grspec` while the game goes on: (17) or free moves."""
    ab = spec.abstraction
    sc, n, t, games = ab.scenario, ab.partition.size, ab.target, spec.games
    sys_safety = []
    for d in range(n):
        if sc.defender_moves == "game" and games is not None:
            for a in range(n):
                if a == t or a == d:
                    continue
                sys_safety.append(f"((d = {d}) & (a = {a}) & !{stop}) -> {one_of(chr(100) + chr(39), games.security_cells(d, a))}")
            sys_safety.append(f"((d = {d}) & (a = {t}) & !{stop}) -> {one_of(chr(100) + chr(39), _cells(ab.moves[d]))}")
        else:
            sys_safety.append(f"((d = {d}) & !{stop}) -> {one_of(chr(100) + chr(39), _cells(ab.moves[d]))}")
    return sys_safety
