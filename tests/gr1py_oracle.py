"""A second, independent oracle: the game of SEMANTICS.md as a gr1c spec, solved by gr1py.

The game is written declaratively, rule by rule, as a GR(1) specification in the
gr1c input format and handed to ``gr1py`` (an enumerative GR(1) solver). Nothing
is shared with :mod:`tests.oracle` (or with ``reachavoid``) except the arena data:
the matrix games are recomputed here, and the game graph is never built by hand,
gr1py derives it from the formulas.

Variables
---------
``a`` (environment = attacker), integer ``[0, N]``: free cells ``0..N-1`` plus a
*sink* value ``N`` (see deadlocks below). ``d`` (system = defender), integer
``[0, N-1]``. With ``capture="swap"`` a system boolean ``k`` is the capture flag;
with ``same-cell`` the flag is not a variable, ``k`` is the formula ``a = d``.
The gr1c grammar only compares a variable with a number, so ``a = d`` is written
``(a=0 & d=0) | (a=1 & d=1) | ...``, and the move relations are disjunctions over
cells.

How gr1py's semantics were mapped (read from ``gr1py/solve.py`` and
``gr1py/tstruct.py``, version 0.3.1)
-----------------------------------------------------------------------------
* **Mealy system.** ``forallexists_pre`` quantifies: for every next value of the
  environment variables allowed by ENVTRANS, there is a system successor (an edge
  satisfying SYSTRANS, whose environment part is that value). SYSTRANS may mention
  ``a'``: the defender sees ``a'`` before choosing ``d'`` -- as in step 4.
* **Initial states.** gr1py supports only ``ALL_ENV_EXIST_SYS_INIT``: for every
  assignment of the environment variables satisfying ENVINIT there must be a
  winning state with that environment part satisfying SYSINIT. That is exactly
  TuLiP's ``'\\A \\E'``, i.e. SEMANTICS.md's realizability, with
  ``ENVINIT = a in A0`` and ``SYSINIT = d in D0`` (``& k <-> a = d`` for swap,
  ``& !on_target`` for the safety objectives: the initial state must be safe).
* **Winning set.** ``get_winning_set`` returns the states (tuples in the order
  ``a, d[, k]``) of the GR(1) winning set; we report the pairs ``(a, d)`` with
  ``a < N`` whose state with ``k = (a == d)`` is winning.
* **Environment deadlock.** gr1py's ``forallexists_pre`` mis-handles a state with
  no environment successor (a loop variable is read before assignment), so the
  spec never lets the environment deadlock: a stuck attacker (step 3) moves to the
  sink ``a = N``; on that round the defender just stays (step 3 comes before
  step 4, so this holds even when it has no allowed move), and at the sink both
  players stay forever and the defender's goal holds. This realises "the defender
  wins from s".
* **System deadlock.** A state with no SYSTRANS edge for some legal ``a'`` is
  losing (not in any ``forallexists_pre``): that is step 4's stuck defender.
* **Goals.** ``reach-avoid``: no goal (``[]<>True``), safety ``!on_target`` in
  SYSTRANS (on the next state) and SYSINIT. ``paper``: ``[]<>(k | a = N)``; as
  captured and sink states are absorbing, ``[]<>`` equals ``<>`` here.
  ``capture``: both. No environment goal (eq. (14)).
* **Speed.** SYSTRANS also carries the environment's move relation (a conjunct
  ``a' legal``). gr1py only ever looks at edges whose ``a'`` satisfies ENVTRANS, so
  this changes nothing but the size of gr1py's graph. gr1py's ``ts_from_expr``
  calls ``eval`` on the formula *string* for every pair of states, recompiling it
  each time; :func:`solve_gr1py` temporarily installs, in ``gr1py.tstruct`` only,
  an ``eval`` that caches compiled code. The loops and the semantics are gr1py's
  own. gr1py enumerates all pairs of states, so keep arenas to ~16 cells.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

__all__ = ["Gr1pyResult", "emit_spec", "solve_gr1py"]


class _Arena(Protocol):
    centres: tuple[tuple[float, float], ...]
    facet: tuple[frozenset[int], ...]
    corner: tuple[frozenset[int], ...]


@dataclass(frozen=True)
class Gr1pyResult:
    """What gr1py says about one game.

    Attributes
    ----------
    realizable
        gr1py's realizability (``ALL_ENV_EXIST_SYS_INIT``).
    winning
        Pairs ``(a, d)`` of free cells whose state ``(a, d, a == d)`` is in
        gr1py's winning set.
    spec
        The gr1c spec that was solved.
    """

    realizable: bool
    winning: frozenset[tuple[int, int]]
    spec: str


# ---------------------------------------------------------------------------
# The arena and the matrix games (recomputed here on purpose)
# ---------------------------------------------------------------------------


def _adjacent(arena: _Arena, neighbours: int, c: int) -> set[int]:
    out = set(arena.facet[c])
    if neighbours == 8:
        out |= arena.corner[c]
    return out


def _security(
    arena: _Arena, target: int, d: int, a: int, neighbours: int, game_stay: bool
) -> set[int]:
    """Security rows of the matrix game of eq. (7) at ``(d, a)``."""
    rows = _adjacent(arena, neighbours, d) | ({d} if game_stay else set())
    cols = _adjacent(arena, neighbours, a) | ({a} if game_stay else set())
    xt, yt = arena.centres[target]

    def entry(dn: int, an: int) -> float:
        if an == dn:
            return math.inf
        if an == target:
            return 0.0
        (xa, ya), (xd, yd) = arena.centres[an], arena.centres[dn]
        return math.dist((xa, ya), (xt, yt)) / math.dist((xa, ya), (xd, yd))

    row_min = {r: min((entry(r, c) for c in cols), default=math.inf) for r in rows}
    if not row_min:
        return set()
    best = max(row_min.values())
    return {r for r, v in row_min.items() if v == best or math.isclose(v, best, rel_tol=1e-9)}


# ---------------------------------------------------------------------------
# Formula helpers (gr1c syntax, fully parenthesised)
# ---------------------------------------------------------------------------

TRUE = "True"
FALSE = "False"


def _or(parts: Iterable[str]) -> str:
    parts = list(parts)
    return "(" + " | ".join(parts) + ")" if parts else FALSE


def _and(parts: Iterable[str]) -> str:
    parts = list(parts)
    return "(" + " & ".join(parts) + ")" if parts else TRUE


def _not(f: str) -> str:
    return f"(!{f})"


def _implies(p: str, q: str) -> str:
    return f"({p} -> {q})"


def _iff(p: str, q: str) -> str:
    return f"({p} <-> {q})"


def _is(var: str, value: int) -> str:
    return f"({var} = {value})"


def _member(var: str, values: Iterable[int]) -> str:
    return _or(_is(var, v) for v in sorted(values))


def _equal(x: str, y: str, values: Sequence[int]) -> str:
    """``x = y`` over a common domain (gr1c compares variables with numbers only)."""
    return _or(_and([_is(x, v), _is(y, v)]) for v in values)


def _relation(x: str, y: str, rel: dict[int, Iterable[int]]) -> str:
    """``y in rel[x]`` as a case split over the value of ``x``."""
    return _or(_and([_is(x, v), _member(y, rel[v])]) for v in sorted(rel))


# ---------------------------------------------------------------------------
# The spec
# ---------------------------------------------------------------------------


def emit_spec(
    arena: _Arena,
    target: int,
    attacker_init: Iterable[int],
    defender_init: Iterable[int],
    *,
    neighbours: int = 4,
    stay: bool = True,
    game_stay: bool = False,
    capture: str = "same-cell",
    objective: str = "reach-avoid",
    defender_moves: str = "game",
    extra: dict | None = None,
) -> str:
    """The game of SEMANTICS.md as a gr1c spec (see the module docstring).

    ``extra`` (optional) adds user formulas, as gr1c strings over ``a, d[, k]``:
    ``env_init``, ``env_safe``, ``sys_init``, ``sys_safe`` (one formula each),
    ``env_goals``, ``sys_goals`` (lists), and ``blocked``: the states where every
    move the round allows the attacker violates ``env_safe``. There the attacker
    moves to the sink (it is stuck: the defender wins, as for a cell without
    moves); the sink also satisfies every defender goal and safety formula.

    Parameters
    ----------
    arena, target, attacker_init, defender_init
        As for :func:`tests.oracle.solve`.
    neighbours, stay, game_stay, capture, objective, defender_moves
        The semantic options.

    Returns
    -------
    str
        The spec text.
    """
    if game_stay and not stay:
        raise ValueError("game_stay=True requires stay=True")
    if capture not in ("same-cell", "swap"):
        raise ValueError(f"bad capture {capture!r}")
    if objective not in ("reach-avoid", "paper", "capture"):
        raise ValueError(f"bad objective {objective!r}")
    if defender_moves not in ("game", "free"):
        raise ValueError(f"bad defender_moves {defender_moves!r}")
    n = len(arena.centres)
    cells = list(range(n))
    sink = n
    swap = capture == "swap"
    move = {c: _adjacent(arena, neighbours, c) | ({c} if stay else set()) for c in cells}

    # Current-state and next-state predicates.
    a_eq_d = _equal("a", "d", cells)
    a_eq_d_next = _equal("a'", "d'", cells)
    cap = "k" if swap else a_eq_d
    cap_next = "k'" if swap else a_eq_d_next
    at_sink = _is("a", sink)
    on_target = _and([_is("a", target), _not(cap)])
    on_target_next = _and([_is("a'", target), _not(cap_next)])
    a_stays = _equal("a", "a'", cells + [sink])
    d_stays = _equal("d", "d'", cells)
    can_move = _member("a", [c for c in cells if move[c]])
    # The round is "live" when neither step 1 nor step 2 (nor the sink) applies.
    live = _and([_not(cap), _not(at_sink)] + ([] if objective == "paper" else [_not(on_target)]))

    # Environment (attacker): steps 1-3.
    ex = extra or {}
    free_a = _not(ex["blocked"]) if "blocked" in ex else TRUE
    env_trans = [
        _implies(_and([free_a, _or([cap, at_sink, on_target])]), a_stays),
        _implies(
            _and([free_a, live, _not(on_target), can_move]),
            _relation("a", "a'", {c: move[c] for c in cells}),
        ),
        _implies(_or([_and([live, _not(on_target), _not(can_move)]), _not(free_a)]), _is("a'", sink)),
    ]
    off = _or([at_sink, _is("a'", sink)])
    if "env_safe" in ex:
        env_trans.append(_or([off, ex["env_safe"]]))

    # System (defender): step 4.
    if defender_moves == "free":
        allowed = _relation("d", "d'", {c: move[c] for c in cells})
    else:
        cases = []
        for dv in cells:
            per_a = []
            for av in cells:
                if av != dv and av != target:
                    sec = _security(arena, target, dv, av, neighbours, game_stay)
                    per_a.append(_and([_is("a", av), _member("d'", sec)]))
            cases.append(_and([_is("d", dv), _or(per_a)]))
        allowed = _or(cases)
    to_sink = _is("a'", sink)
    sys_trans = [
        _implies(_or([cap, at_sink]), d_stays),
        # Step 3 before step 4: a stuck attacker (a' = sink) wins the game for the
        # defender even when the defender has no allowed move; it just stays.
        _implies(to_sink, d_stays),
        _implies(_and([live, _not(on_target), _not(to_sink)]), allowed),
    ]
    if objective == "paper":
        # eq. (12): the attacker stays on the target, the defender moves freely.
        sys_trans.append(
            _implies(_and([live, on_target, _not(to_sink)]), _relation("d", "d'", {c: move[c] for c in cells}))
        )
    else:
        sys_trans.append(_implies(on_target, d_stays))  # step 2, absorbing
    # Step 5.
    if swap:
        swapped = _and([_equal("a'", "d", cells), _equal("d'", "a", cells)])
        sys_trans.append(_implies(cap, "k'"))
        sys_trans.append(_implies(_not(cap), _iff("k'", _or([a_eq_d_next, swapped]))))
    # Safety.
    if objective in ("reach-avoid", "capture"):
        sys_trans.append(_not(on_target_next))
    if "sys_safe" in ex:
        sys_trans.append(_or([off, ex["sys_safe"]]))
    # Only edges with a legal a' matter to gr1py (speed, see the module docstring).
    sys_trans.extend(env_trans)

    env_init = _and([_member("a", attacker_init), ex.get("env_init", TRUE)])
    sys_init_parts = [_member("d", defender_init), ex.get("sys_init", TRUE)]
    if swap:
        sys_init_parts.append(_iff("k", a_eq_d))
    if objective in ("reach-avoid", "capture"):
        sys_init_parts.append(_not(on_target))
    sys_goals = [] if objective == "reach-avoid" else [_or([cap, at_sink])]
    sys_goals += [_or([g, at_sink]) for g in ex.get("sys_goals", ())]
    env_goals = list(ex.get("env_goals", ()))

    lines = [
        f"ENV: a [0,{sink}];",
        f"SYS: d [0,{n - 1}]" + (" k;" if swap else ";"),
        f"ENVINIT: {env_init};",
        "ENVTRANS: " + " & ".join(f"[]{f}" for f in env_trans) + ";",
        "ENVGOAL: " + " & ".join(f"[]<>{g}" for g in env_goals) + ";",
        f"SYSINIT: {_and(sys_init_parts)};",
        "SYSTRANS: " + " & ".join(f"[]{f}" for f in sys_trans) + ";",
        "SYSGOAL: " + " & ".join(f"[]<>{g}" for g in sys_goals) + ";",
    ]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------
# Solving with gr1py
# ---------------------------------------------------------------------------


@contextlib.contextmanager
def _cached_eval(module: Any) -> Iterator[None]:
    """Give ``module`` a global ``eval`` that compiles each formula string once."""
    cache: dict[str, Any] = {}
    builtin_eval: Callable[..., Any] = eval

    def eval_cached(source: Any, globals_: Any = None, locals_: Any = None) -> Any:
        if isinstance(source, str):
            code = cache.get(source)
            if code is None:
                code = cache[source] = compile(source, "<gr1py formula>", "eval")
            source = code
        return builtin_eval(source, globals_, locals_)

    had = "eval" in vars(module)
    old = vars(module).get("eval")
    module.eval = eval_cached
    try:
        yield
    finally:
        if had:
            module.eval = old
        else:
            del module.eval


def solve_gr1py(
    arena: _Arena,
    target: int,
    attacker_init: Iterable[int],
    defender_init: Iterable[int],
    *,
    neighbours: int = 4,
    stay: bool = True,
    game_stay: bool = False,
    capture: str = "same-cell",
    objective: str = "reach-avoid",
    defender_moves: str = "game",
    extra: dict | None = None,
) -> Gr1pyResult:
    """Emit the gr1c spec of the game and solve it with gr1py.

    Parameters
    ----------
    arena, target, attacker_init, defender_init
        As for :func:`tests.oracle.solve`.
    neighbours, stay, game_stay, capture, objective, defender_moves
        The semantic options.

    Returns
    -------
    Gr1pyResult
        Realizability and winning pairs according to gr1py.
    """
    from gr1py import solve as gsolve
    from gr1py import tstruct
    from gr1py.form import gr1c, util

    a0 = frozenset(attacker_init)
    d0 = frozenset(defender_init)
    if not a0 or not d0:
        raise ValueError("initial sets must be non-empty")
    spec = emit_spec(
        arena,
        target,
        a0,
        d0,
        neighbours=neighbours,
        stay=stay,
        game_stay=game_stay,
        capture=capture,
        objective=objective,
        defender_moves=defender_moves,
        extra=extra,
    )
    ast = gr1c.parse(spec)
    if ast is None:
        raise ValueError("gr1py could not parse the emitted spec")
    symtab, exprtab = util.gen_expr(ast)
    exprtab = util.fill_empty(exprtab)
    names = [v["name"] for v in symtab]
    if names[:2] != ["a", "d"]:
        raise AssertionError(f"unexpected gr1py variable order {names}")
    with _cached_eval(tstruct), _cached_eval(gsolve):
        tsys = tstruct.ts_from_expr(symtab, exprtab)
        if not all(tsys.envtrans.values()):
            raise AssertionError("the spec lets the environment deadlock (see module docstring)")
        win = gsolve.get_winning_set(tsys)
        realizable = gsolve.get_initial_states(win, tsys, exprtab) is not None

    n = len(arena.centres)
    swap = capture == "swap"
    winning = set()
    for a in range(n):
        for d in range(n):
            state = (a, d, int(a == d)) if swap else (a, d)
            if state in win:
                winning.add((a, d))
    return Gr1pyResult(realizable=realizable, winning=frozenset(winning), spec=spec)
