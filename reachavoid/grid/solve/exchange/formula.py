"""A small formula tree for the exported specs, and one renderer per tool's syntax.

Formulas are tuples (built by the helpers below, never by hand):

- ``("in", var, primed, cells)``: the variable's value is one of ``cells``;
- ``("same", x, x_primed, y, y_primed)``: two integer variables are equal;
- ``("bool", var, primed)``: a Boolean variable;
- ``("and", parts)``, ``("or", parts)``, ``("not", f)``, ``("imp", f, g)``,
  ``("iff", f, g)``, ``("true",)``, ``("false",)``.

:class:`Syntax` says how one tool writes each of them; :func:`render` prints a
formula fully parenthesized, so no tool's operator precedence matters. A set of
values is written as maximal runs of consecutive values: a run of one or two
values as equalities, a longer run as ``lo <= v & v <= hi`` (every target tool
compares an integer variable with a constant). Where a tool cannot compare two
variables, ``same`` is a case split over the values both can take.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

__all__ = ["Syntax", "render", "is_in", "same", "flag", "conj", "disj", "neg", "implies", "iff",
           "TRUE", "FALSE", "runs"]

Formula = tuple
TRUE: Formula = ("true",)
FALSE: Formula = ("false",)


def is_in(var: str, cells: Iterable[int], primed: bool = False) -> Formula:
    """``var`` (or ``var'``) takes one of the values ``cells`` (FALSE for none)."""
    values = tuple(sorted({int(c) for c in cells}))
    return ("in", var, primed, values) if values else FALSE


def same(x: str, y: str, x_primed: bool = False, y_primed: bool = False) -> Formula:
    """The integer variables ``x`` and ``y`` (each maybe primed) are equal."""
    return ("same", x, x_primed, y, y_primed)


def flag(var: str, primed: bool = False) -> Formula:
    """A Boolean variable."""
    return ("bool", var, primed)


def conj(parts: Iterable[Formula]) -> Formula:
    """Conjunction (TRUE parts dropped; FALSE if any part is FALSE)."""
    kept = [p for p in parts if p != TRUE]
    if FALSE in kept:
        return FALSE
    return TRUE if not kept else kept[0] if len(kept) == 1 else ("and", tuple(kept))


def disj(parts: Iterable[Formula]) -> Formula:
    """Disjunction (FALSE parts dropped; TRUE if any part is TRUE)."""
    kept = [p for p in parts if p != FALSE]
    if TRUE in kept:
        return TRUE
    return FALSE if not kept else kept[0] if len(kept) == 1 else ("or", tuple(kept))


def neg(f: Formula) -> Formula:
    """Negation."""
    return FALSE if f == TRUE else TRUE if f == FALSE else ("not", f)


def implies(f: Formula, g: Formula) -> Formula:
    """Implication."""
    return ("imp", f, g)


def iff(f: Formula, g: Formula) -> Formula:
    """Equivalence."""
    return ("iff", f, g)


def runs(values: Sequence[int]) -> list[tuple[int, int]]:
    """Maximal runs ``(lo, hi)`` of consecutive values in a sorted sequence."""
    out: list[tuple[int, int]] = []
    for v in values:
        if out and v == out[-1][1] + 1:
            out[-1] = (out[-1][0], v)
        else:
            out.append((v, v))
    return out


@dataclass(frozen=True)
class Syntax:
    """How one tool writes formulas.

    Attributes
    ----------
    name
        ``name(var, primed)``: the variable's token (``a'``, ``next(a)``).
    true, false, neg, conj, disj, implies, iff
        The tokens (``neg`` is prefixed, the binary ones go between operands).
    compare_variables
        Whether ``x = y`` between two variables is allowed; else a case split
        over ``domains`` is written.
    domains
        ``(variable, number of values)`` of each integer variable, whose values
        are ``0 .. number - 1`` (for the case split).
    """

    name: Callable[[str, bool], str]
    true: str
    false: str
    neg: str = "!"
    conj: str = "&"
    disj: str = "|"
    implies: str = "->"
    iff: str = "<->"
    compare_variables: bool = True
    domains: tuple[tuple[str, int], ...] = ()


def _in(syn: Syntax, var: str, primed: bool, values: Sequence[int]) -> str:
    v = syn.name(var, primed)
    parts = []
    for lo, hi in runs(values):
        if hi - lo >= 2:
            parts.append(f"(({v} >= {lo}) {syn.conj} ({v} <= {hi}))")
        else:
            parts.extend(f"({v} = {x})" for x in range(lo, hi + 1))
    return parts[0] if len(parts) == 1 else "(" + f" {syn.disj} ".join(parts) + ")"


def _same(syn: Syntax, f: Formula) -> str:
    _, x, xp, y, yp = f
    if syn.compare_variables:
        return f"({syn.name(x, xp)} = {syn.name(y, yp)})"
    dom = dict(syn.domains)
    common = range(min(dom[x], dom[y]))
    return render(disj(conj([is_in(x, [v], xp), is_in(y, [v], yp)]) for v in common), syn)


def render(f: Formula, syn: Syntax) -> str:
    """The formula in the tool's syntax, fully parenthesized."""
    op = f[0]
    if op == "in":
        return _in(syn, f[1], f[2], f[3])
    if op == "same":
        return _same(syn, f)
    if op == "bool":
        return syn.name(f[1], f[2])
    if op in ("true", "false"):
        return syn.true if op == "true" else syn.false
    if op == "not":
        return f"{syn.neg}({render(f[1], syn)})"
    if op in ("and", "or"):
        glue = f" {syn.conj if op == 'and' else syn.disj} "
        return "(" + glue.join(render(p, syn) for p in f[1]) + ")"
    tok = syn.implies if op == "imp" else syn.iff
    return f"({render(f[1], syn)} {tok} {render(f[2], syn)})"
