"""An independent explicit-state solver for the discrete reach-avoid game.

This module is the test-suite's oracle against the symbolic (BDD/omega) engine of
``reachavoid``. It is written from ``docs/SEMANTICS.md`` alone and deliberately
imports nothing from ``reachavoid``: its whole value is independence.

Everything is explicit and plain: the matrix games of eq. (7) are computed with
loops and :func:`math.hypot`, the game graph is enumerated state by state, and the
game is solved with textbook attractor algorithms (and, for cross-checking, with a
naive fixpoint iteration, :func:`solve_naive`).

Game graph
----------
A state is ``(a, d, k)``. Captured states (``k`` true) are absorbing and winning
for the defender under every objective (they are never on the target), so they
are collapsed into one winning sink ``CAPTURED``; the remaining states are the
non-captured pairs ``(a, d)`` with ``a != d`` and ``k = False``.

From a non-captured state ``s`` the round of SEMANTICS.md is one of

* *absorbing on target* (step 2, ``on_target(s)`` and objective not ``paper``):
  the only successor is ``s`` itself; the defender has lost;
* *attacker stuck* (step 3, no ``a'``): the defender wins from ``s``;
* *defender stuck* (step 4, the allowed set of ``d'`` is empty while the attacker
  can move): the defender loses from ``s``;
* otherwise a two-stage move: the attacker picks ``a'``, then the defender, seeing
  ``a'``, picks ``d'`` from its allowed set (which depends on ``s`` only); the
  successor is ``CAPTURED`` when ``k'`` holds (step 5), else ``(a', d')``.

Objectives (defender = system): ``reach-avoid`` is the safety game "never
``on_target``" (greatest fixpoint; the initial state itself must be safe),
``paper`` is the reachability game "eventually captured" (attractor), ``capture``
is "eventually captured while never ``on_target``" (attractor inside the safe
set).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

__all__ = [
    "OracleArena",
    "OracleMatrixGame",
    "OracleResult",
    "grid_arena",
    "graph_distances",
    "moves",
    "game_moves",
    "matrix_game",
    "solve",
    "solve_naive",
]

#: Relative tolerance for ties between a row minimum and the maximin (SEMANTICS.md).
REL_TOL = 1e-9

_NEIGHBOURS = (4, 8)
_CAPTURES = ("same-cell", "swap")
_OBJECTIVES = ("reach-avoid", "paper", "capture")
_DEFENDER_MOVES = ("game", "free")


@dataclass(frozen=True)
class OracleArena:
    """Free cells ``0..N-1`` of an arena and their adjacency.

    Attributes
    ----------
    centres
        ``centres[i]`` is the centre ``(x, y)`` of free cell ``i``.
    facet
        ``facet[i]`` is the set of cells sharing a facet with cell ``i``.
    corner
        ``corner[i]`` is the set of cells touching cell ``i`` at a corner only
        (used with ``neighbours=8``).
    """

    centres: tuple[tuple[float, float], ...]
    facet: tuple[frozenset[int], ...]
    corner: tuple[frozenset[int], ...]

    def __post_init__(self) -> None:
        n = len(self.centres)
        if len(self.facet) != n or len(self.corner) != n:
            raise ValueError("centres, facet and corner must have one entry per cell")
        for name in ("facet", "corner"):
            for i, nbrs in enumerate(getattr(self, name)):
                for j in nbrs:
                    if not 0 <= j < n or j == i:
                        raise ValueError(f"{name}[{i}] holds an invalid cell {j}")
                    if i not in getattr(self, name)[j]:
                        raise ValueError(f"{name} is not symmetric at ({i}, {j})")

    @property
    def n(self) -> int:
        """The number of free cells."""
        return len(self.centres)


@dataclass(frozen=True)
class OracleMatrixGame:
    """The matrix game of eq. (7) at the pair ``(d, a)``.

    Attributes
    ----------
    rows
        Defender destinations ``G_def(d)``, ascending.
    cols
        Attacker destinations ``G_att(a)``, ascending.
    values
        ``values[r][c]`` is the payoff of defender row ``rows[r]`` against
        attacker column ``cols[c]``.
    maximin, minimax
        ``max_rows min_cols`` and ``min_cols max_rows`` (``-inf`` / ``+inf``
        conventions for empty rows / columns: no rows gives ``maximin = -inf``,
        no columns gives row minima ``+inf``).
    security
        Rows whose minimum equals the maximin within :data:`REL_TOL`.
    saddle
        Whether ``maximin == minimax`` (within :data:`REL_TOL`).
    """

    rows: tuple[int, ...]
    cols: tuple[int, ...]
    values: tuple[tuple[float, ...], ...]
    maximin: float
    minimax: float
    security: frozenset[int]
    saddle: bool


@dataclass(frozen=True)
class OracleResult:
    """The solution of one game.

    Attributes
    ----------
    winning
        Pairs ``(a, d)`` whose state ``(a, d, a == d)`` is in the defender's
        winning set.
    realizable
        For every ``a0`` in ``A0`` some ``d0`` in ``D0`` has ``(a0, d0)`` winning.
    security
        ``(d, a) -> `` security destinations of the defender in the matrix game
        at ``(d, a)``, for every non-terminal pair (``a != d`` and ``a != t``).
    """

    winning: frozenset[tuple[int, int]]
    realizable: bool
    security: dict[tuple[int, int], frozenset[int]]


# ---------------------------------------------------------------------------
# Arenas
# ---------------------------------------------------------------------------


def _cell_name(i: int, j: int, rows: int, cols: int) -> str:
    """The name ``P{i}{j}`` (1-based), ``P{i}_{j}`` when a side has 10 or more cells."""
    return f"P{i}_{j}" if max(rows, cols) >= 10 else f"P{i}{j}"


def grid_arena(
    rows: int, cols: int, obstacles: Iterable[str] = ()
) -> tuple[OracleArena, tuple[str, ...]]:
    """A ``rows`` x ``cols`` grid of unit squares.

    Parameters
    ----------
    rows, cols
        Grid size.
    obstacles
        Names (``P{i}{j}``, 1-based) of cells that are removed.

    Returns
    -------
    arena, names
        Free cells are numbered row-major, skipping obstacles; ``names[c]`` is the
        name of free cell ``c``. Cell ``(i, j)`` (1-based row from the top, column
        from the left) is centred at ``(j, -i)``; facet neighbours are the
        4-neighbours, corner neighbours the diagonal ones.
    """
    blocked = set(obstacles)
    all_names = {
        _cell_name(i, j, rows, cols) for i in range(1, rows + 1) for j in range(1, cols + 1)
    }
    unknown = blocked - all_names
    if unknown:
        raise ValueError(f"unknown obstacle cells: {sorted(unknown)}")
    index: dict[tuple[int, int], int] = {}
    names: list[str] = []
    centres: list[tuple[float, float]] = []
    for i in range(1, rows + 1):
        for j in range(1, cols + 1):
            name = _cell_name(i, j, rows, cols)
            if name in blocked:
                continue
            index[(i, j)] = len(names)
            names.append(name)
            centres.append((float(j), float(-i)))
    facet: list[frozenset[int]] = []
    corner: list[frozenset[int]] = []
    for (i, j), _c in index.items():
        f = [index[p] for p in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)) if p in index]
        k = [
            index[p]
            for p in ((i - 1, j - 1), (i - 1, j + 1), (i + 1, j - 1), (i + 1, j + 1))
            if p in index
        ]
        facet.append(frozenset(f))
        corner.append(frozenset(k))
    return OracleArena(tuple(centres), tuple(facet), tuple(corner)), tuple(names)


def _adjacent(arena: OracleArena, neighbours: int, c: int) -> frozenset[int]:
    """Cells adjacent to ``c``: facet neighbours, plus corner ones for ``neighbours=8``."""
    if neighbours == 8:
        return arena.facet[c] | arena.corner[c]
    return arena.facet[c]


def graph_distances(arena: OracleArena, neighbours: int, source: int) -> dict[int, int]:
    """Breadth-first graph distances from ``source``.

    Parameters
    ----------
    arena
        The arena.
    neighbours
        4 (facet adjacency) or 8 (facet and corner adjacency).
    source
        The start cell.

    Returns
    -------
    dict
        ``cell -> number of moves`` for every cell reachable from ``source``
        (``source`` itself at distance 0).
    """
    _check_choice("neighbours", neighbours, _NEIGHBOURS)
    dist = {source: 0}
    queue = deque([source])
    while queue:
        c = queue.popleft()
        for nb in sorted(_adjacent(arena, neighbours, c)):
            if nb not in dist:
                dist[nb] = dist[c] + 1
                queue.append(nb)
    return dist


def moves(arena: OracleArena, c: int, *, neighbours: int = 4, stay: bool = True) -> frozenset[int]:
    """The move set ``M(c)``: adjacent cells, plus ``c`` itself when ``stay``."""
    result = set(_adjacent(arena, neighbours, c))
    if stay:
        result.add(c)
    return frozenset(result)


def game_moves(
    arena: OracleArena, c: int, *, neighbours: int = 4, game_stay: bool = False
) -> frozenset[int]:
    """The matrix-game move set ``G(c)``: adjacent cells, plus ``c`` when ``game_stay``."""
    result = set(_adjacent(arena, neighbours, c))
    if game_stay:
        result.add(c)
    return frozenset(result)


# ---------------------------------------------------------------------------
# Matrix games, eq. (7)
# ---------------------------------------------------------------------------


def _same(x: float, y: float) -> bool:
    """Equality within the relative tolerance; ``inf == inf`` is a tie."""
    if x == y:
        return True
    return math.isclose(x, y, rel_tol=REL_TOL, abs_tol=0.0)


def _payoff(arena: OracleArena, target: int, d_next: int, a_next: int) -> float:
    """Entry of eq. (7) for defender destination ``d_next``, attacker ``a_next``."""
    if a_next == d_next:
        return math.inf
    if a_next == target:
        return 0.0
    xa, ya = arena.centres[a_next]
    xt, yt = arena.centres[target]
    xd, yd = arena.centres[d_next]
    return math.hypot(xa - xt, ya - yt) / math.hypot(xa - xd, ya - yd)


def matrix_game(
    arena: OracleArena,
    target: int,
    d: int,
    a: int,
    *,
    neighbours: int = 4,
    game_stay: bool = False,
) -> OracleMatrixGame:
    """The matrix game of eq. (7) at the (non-terminal) pair ``(d, a)``.

    Parameters
    ----------
    arena
        The arena.
    target
        The target cell ``t``.
    d, a
        Current defender and attacker cells (``a != d``, ``a != t``).
    neighbours, game_stay
        Options defining ``G(c)``.

    Returns
    -------
    OracleMatrixGame
        Rows ``G_def(d)``, columns ``G_att(a)``, both ascending.
    """
    if a == d or a == target:
        raise ValueError(f"the matrix game is not defined at terminal pair (d={d}, a={a})")
    rows = tuple(sorted(game_moves(arena, d, neighbours=neighbours, game_stay=game_stay)))
    cols = tuple(sorted(game_moves(arena, a, neighbours=neighbours, game_stay=game_stay)))
    values = tuple(tuple(_payoff(arena, target, r, c) for c in cols) for r in rows)

    row_min: list[float] = []
    for r in range(len(rows)):
        m = math.inf  # a game with no columns has row minima +inf
        for c in range(len(cols)):
            if values[r][c] < m:
                m = values[r][c]
        row_min.append(m)
    maximin = -math.inf
    for m in row_min:
        if m > maximin:
            maximin = m
    minimax = math.inf
    for c in range(len(cols)):
        col_max = -math.inf
        for r in range(len(rows)):
            if values[r][c] > col_max:
                col_max = values[r][c]
        if col_max < minimax:
            minimax = col_max
    security = frozenset(rows[r] for r in range(len(rows)) if _same(row_min[r], maximin))
    return OracleMatrixGame(
        rows=rows,
        cols=cols,
        values=values,
        maximin=maximin,
        minimax=minimax,
        security=security,
        saddle=_same(maximin, minimax),
    )


# ---------------------------------------------------------------------------
# The game graph
# ---------------------------------------------------------------------------

#: Kinds of non-captured states.
_ABSORBING_ON_TARGET = "absorbing-on-target"
_ATTACKER_STUCK = "attacker-stuck"
_DEFENDER_STUCK = "defender-stuck"
_MOVE = "move"

#: The collapsed absorbing captured sink.
CAPTURED = (-1, -1)


@dataclass(frozen=True)
class _Graph:
    """The explicit game graph over non-captured pairs.

    ``kind[s]`` is one of the four kinds above; for kind ``_MOVE``,
    ``branches[s]`` is one entry per attacker choice ``a'``: the set of
    successors the defender can pick (``CAPTURED`` or a non-captured pair).
    """

    states: tuple[tuple[int, int], ...]
    kind: dict[tuple[int, int], str]
    branches: dict[tuple[int, int], tuple[frozenset[tuple[int, int]], ...]]
    on_target: frozenset[tuple[int, int]]
    security: dict[tuple[int, int], frozenset[int]]


def _check_choice(name: str, value: object, allowed: Sequence[object]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {list(allowed)}, got {value!r}")


def _validate(
    arena: OracleArena,
    target: int,
    attacker_init: Iterable[int],
    defender_init: Iterable[int],
    neighbours: int,
    stay: bool,
    game_stay: bool,
    capture: str,
    objective: str,
    defender_moves: str,
) -> tuple[frozenset[int], frozenset[int]]:
    _check_choice("neighbours", neighbours, _NEIGHBOURS)
    _check_choice("capture", capture, _CAPTURES)
    _check_choice("objective", objective, _OBJECTIVES)
    _check_choice("defender_moves", defender_moves, _DEFENDER_MOVES)
    if game_stay and not stay:
        raise ValueError("game_stay=True requires stay=True")
    n = arena.n
    if not 0 <= target < n:
        raise ValueError(f"target {target} is not a free cell")
    a0 = frozenset(attacker_init)
    d0 = frozenset(defender_init)
    for name, cells in (("attacker_init", a0), ("defender_init", d0)):
        if not cells:
            raise ValueError(f"{name} must be non-empty")
        if any(not 0 <= c < n for c in cells):
            raise ValueError(f"{name} holds a cell that is not free: {sorted(cells)}")
    return a0, d0


def _build_graph(
    arena: OracleArena,
    target: int,
    *,
    neighbours: int,
    stay: bool,
    game_stay: bool,
    capture: str,
    objective: str,
    defender_moves: str,
) -> _Graph:
    n = arena.n
    move_sets = [moves(arena, c, neighbours=neighbours, stay=stay) for c in range(n)]

    security: dict[tuple[int, int], frozenset[int]] = {}
    for d in range(n):
        for a in range(n):
            if a != d and a != target:
                game = matrix_game(arena, target, d, a, neighbours=neighbours, game_stay=game_stay)
                security[(d, a)] = game.security

    states: list[tuple[int, int]] = []
    kind: dict[tuple[int, int], str] = {}
    branches: dict[tuple[int, int], tuple[frozenset[tuple[int, int]], ...]] = {}
    on_target_states: set[tuple[int, int]] = set()
    for a in range(n):
        for d in range(n):
            if a == d:
                continue  # captured (k = True): collapsed into CAPTURED
            s = (a, d)
            states.append(s)
            on_target = a == target  # k is False here
            if on_target:
                on_target_states.add(s)
            # Step 2.
            if on_target and objective != "paper":
                kind[s] = _ABSORBING_ON_TARGET
                continue
            # Step 3.
            if on_target:
                attacker_choices = [a]  # eq. (12): the attacker stays on the target
            else:
                attacker_choices = sorted(move_sets[a])
            if not attacker_choices:
                kind[s] = _ATTACKER_STUCK
                continue
            # Step 4 (the allowed set depends on the current pair only).
            if defender_moves == "free" or on_target:
                allowed = sorted(move_sets[d])
            else:
                allowed = sorted(security[(d, a)])
            if not allowed:
                kind[s] = _DEFENDER_STUCK
                continue
            # Step 5.
            per_choice: list[frozenset[tuple[int, int]]] = []
            for a_next in attacker_choices:
                succ: set[tuple[int, int]] = set()
                for d_next in allowed:
                    k_next = a_next == d_next
                    if capture == "swap" and a_next == d and d_next == a:
                        k_next = True
                    succ.add(CAPTURED if k_next else (a_next, d_next))
                per_choice.append(frozenset(succ))
            kind[s] = _MOVE
            branches[s] = tuple(per_choice)
    return _Graph(
        states=tuple(states),
        kind=kind,
        branches=branches,
        on_target=frozenset(on_target_states),
        security=security,
    )


# ---------------------------------------------------------------------------
# Solvers
# ---------------------------------------------------------------------------


def _attacker_attractor(graph: _Graph) -> set[tuple[int, int]]:
    """States from which the attacker forces an on-target state (or a stuck defender).

    Two-stage arena: attacker nodes are the states, defender nodes are the pairs
    ``(s, i)`` (``i``-th attacker choice at ``s``). A defender node falls when all
    its successors have fallen (``CAPTURED`` never falls); a state falls when one
    of its defender nodes falls.
    """
    lost: set[tuple[int, int]] = set()
    queue: deque[tuple[int, int]] = deque()
    remaining: dict[tuple[tuple[int, int], int], int] = {}
    preds: dict[tuple[int, int], list[tuple[tuple[int, int], int]]] = {}
    for s in graph.states:
        k = graph.kind[s]
        if k in (_ABSORBING_ON_TARGET, _DEFENDER_STUCK):
            lost.add(s)
            queue.append(s)
        elif k == _MOVE:
            for i, succ in enumerate(graph.branches[s]):
                remaining[(s, i)] = len(succ)
                for t in succ:
                    if t != CAPTURED:
                        preds.setdefault(t, []).append((s, i))
        # _ATTACKER_STUCK: the defender wins; never lost.
    while queue:
        t = queue.popleft()
        for node in preds.get(t, ()):
            remaining[node] -= 1
            if remaining[node] == 0:
                s = node[0]
                if s not in lost:
                    lost.add(s)
                    queue.append(s)
    return lost


def _defender_attractor(graph: _Graph, *, safe_only: bool) -> set[tuple[int, int]]:
    """States from which the defender forces ``CAPTURED``.

    A defender node ``(s, i)`` is won as soon as one successor is ``CAPTURED`` or
    won; a state is won when all its defender nodes are won (at once when the
    attacker is stuck). With ``safe_only``, on-target states never win (they are
    absorbing anyway unless the objective is ``paper``).
    """
    won: set[tuple[int, int]] = set()
    queue: deque[tuple[int, int]] = deque()
    remaining: dict[tuple[int, int], int] = {}
    preds: dict[tuple[int, int], list[tuple[tuple[int, int], int]]] = {}
    node_won: set[tuple[tuple[int, int], int]] = set()

    def win_node(node: tuple[tuple[int, int], int]) -> None:
        if node in node_won:
            return
        node_won.add(node)
        s = node[0]
        remaining[s] -= 1
        if remaining[s] == 0 and s not in won:
            won.add(s)
            queue.append(s)

    for s in graph.states:
        if safe_only and s in graph.on_target:
            continue
        k = graph.kind[s]
        if k == _ATTACKER_STUCK:
            won.add(s)
            queue.append(s)
        elif k == _MOVE:
            remaining[s] = len(graph.branches[s])
            for i, succ in enumerate(graph.branches[s]):
                for t in succ:
                    if t != CAPTURED:
                        preds.setdefault(t, []).append((s, i))
    for s in graph.states:
        if s in remaining:
            for i, succ in enumerate(graph.branches[s]):
                if CAPTURED in succ:
                    win_node((s, i))
    while queue:
        t = queue.popleft()
        for node in preds.get(t, ()):
            if node[0] in remaining:
                win_node(node)
    return won


def _result(
    graph: _Graph,
    n: int,
    won_states: set[tuple[int, int]],
    a0: frozenset[int],
    d0: frozenset[int],
) -> OracleResult:
    winning = {(c, c) for c in range(n)}  # captured states are always winning
    winning |= won_states
    realizable = all(any((a, d) in winning for d in d0) for a in a0)
    return OracleResult(
        winning=frozenset(winning), realizable=realizable, security=dict(graph.security)
    )


def solve(
    arena: OracleArena,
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
) -> OracleResult:
    """Solve the discrete game of SEMANTICS.md explicitly.

    Parameters
    ----------
    arena
        The arena (free cells ``0..N-1``).
    target
        The target cell ``t``.
    attacker_init, defender_init
        The non-empty initial sets ``A0`` and ``D0``.
    neighbours, stay, game_stay, capture, objective, defender_moves
        The semantic options of SEMANTICS.md.

    Returns
    -------
    OracleResult
        The winning pairs, realizability and the security moves.
    """
    a0, d0 = _validate(
        arena,
        target,
        attacker_init,
        defender_init,
        neighbours,
        stay,
        game_stay,
        capture,
        objective,
        defender_moves,
    )
    graph = _build_graph(
        arena,
        target,
        neighbours=neighbours,
        stay=stay,
        game_stay=game_stay,
        capture=capture,
        objective=objective,
        defender_moves=defender_moves,
    )
    if objective == "reach-avoid":
        lost = _attacker_attractor(graph)
        won = {s for s in graph.states if s not in lost}
    else:
        won = _defender_attractor(graph, safe_only=objective == "capture")
    return _result(graph, arena.n, won, a0, d0)


def solve_naive(
    arena: OracleArena,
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
) -> OracleResult:
    """The same as :func:`solve`, by naive fixpoint iteration (for cross-checks).

    ``reach-avoid``: ``Z = gfp Z. safe & CPre(Z)``; ``paper``: ``Y = lfp Y.
    CPre(Y)``; ``capture``: ``Y = lfp Y. safe & CPre(Y)``, where ``CPre(X)`` holds
    at ``s`` when the attacker is stuck, or the defender is not stuck and for
    every ``a'`` some allowed ``d'`` leads to ``CAPTURED`` or into ``X``.
    """
    a0, d0 = _validate(
        arena,
        target,
        attacker_init,
        defender_init,
        neighbours,
        stay,
        game_stay,
        capture,
        objective,
        defender_moves,
    )
    graph = _build_graph(
        arena,
        target,
        neighbours=neighbours,
        stay=stay,
        game_stay=game_stay,
        capture=capture,
        objective=objective,
        defender_moves=defender_moves,
    )

    def cpre(x: set[tuple[int, int]], s: tuple[int, int]) -> bool:
        k = graph.kind[s]
        if k == _ATTACKER_STUCK:
            return True
        if k == _MOVE:
            return all(any(t == CAPTURED or t in x for t in succ) for succ in graph.branches[s])
        if k == _ABSORBING_ON_TARGET:
            return s in x
        return False  # defender stuck

    def safe(s: tuple[int, int]) -> bool:
        return s not in graph.on_target

    if objective == "reach-avoid":
        z = {s for s in graph.states if safe(s)}
        while True:
            new = {s for s in z if safe(s) and cpre(z, s)}
            if new == z:
                break
            z = new
        won = z
    else:
        y: set[tuple[int, int]] = set()
        while True:
            new = {s for s in graph.states if (objective == "paper" or safe(s)) and cpre(y, s)}
            if new == y:
                break
            y = new
        won = y
    return _result(graph, arena.n, won, a0, d0)
