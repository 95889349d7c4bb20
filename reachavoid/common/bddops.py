"""BDD helpers over ``dd.cudd``: build from numpy truth tables, evaluate on arrays.

These let the relations of the game be built from the vectorized tables of
earlier stages without one BDD operation per pair of cells, and let explicit
checks evaluate a BDD on millions of assignments at numpy speed.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["few_unique", "require_cudd", "bit_names", "from_table", "TableBuilder", "dump_json", "evaluate", "int_table_bits", "gc_paused"]

#: Up to this many assignments, :func:`evaluate` restricts the BDD in CUDD once per
#: assignment (about 12 us each) instead of dumping its whole graph to arrays
#: (about 0.4 ms for a 250-node BDD, growing with the BDD): single queries stay cheap.
_FEW = 16


def require_cudd(bdd) -> None:
    """Fail loudly unless ``bdd`` is a CUDD manager (``dd.cudd``): 70x faster than autoref."""
    if type(bdd).__module__ != "dd.cudd":
        raise ImportError(
            f"the BDD manager is {type(bdd).__module__}.{type(bdd).__name__}, not dd.cudd; "
            "install dd with its CUDD backend (the dd 0.6.0 wheels ship it)"
        )


@contextmanager
def gc_paused(bdd) -> Iterator[None]:
    """CUDD's garbage collection off for a loop of many small products, restored after.

    Each collection also clears CUDD's computed table; over the 509 predecessors
    of a 256x256 safety fixpoint, pausing it cuts their time by 25% (measured)
    for 2.4x the peak node count (351k nodes, 29 MB). Dead nodes are collected
    at the next collection after the loop.
    """
    was = bdd.configure()["garbage_collection"]
    bdd.configure(garbage_collection=False)
    try:
        yield
    finally:
        bdd.configure(garbage_collection=was)


def bit_names(aut, names: Sequence[str]) -> list[str]:
    """The BDD bits of an omega automaton's variables: an integer's bit names, a Boolean's own name."""
    out: list[str] = []
    for v in names:
        info = aut.vars[v]
        out += list(info["bitnames"]) if info["type"] == "int" else [v]
    return out


def int_table_bits(bitnames: Sequence[str]) -> list[str]:
    """Axis variables of an integer-indexed table reshaped to ``(2,) * width``.

    omega's bit names are little-endian (``x_0`` is the least significant bit);
    ``table.reshape((2,) * w)`` puts the most significant bit on axis 0.
    """
    return list(reversed(bitnames))


def from_table(bdd, axis_vars: Sequence[str], table: np.ndarray):
    """The BDD of a Boolean function given as a truth table with one axis per variable.

    Parameters
    ----------
    axis_vars
        ``axis_vars[j]`` is the BDD variable of axis ``j`` of ``table``.
    table
        Boolean array of shape ``(2,) * len(axis_vars)``.
    """
    table = np.asarray(table, dtype=bool)
    if table.shape != (2,) * len(axis_vars):
        raise ValueError(f"table shape {table.shape} does not match {len(axis_vars)} variables")
    if not axis_vars:
        return bdd.true if bool(table) else bdd.false
    builder = TableBuilder(bdd, axis_vars)
    return builder.build(builder.level_order(table))


def few_unique(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(keys, return_inverse=True)`` for a 1-D array, in ``O(n log u)`` when its
    ``u`` distinct values are few: the values of a sample, then of what the sample missed."""
    keys = np.asarray(keys).reshape(-1)
    if keys.size < 1 << 16:
        uniq, inv = np.unique(keys, return_inverse=True)
        return uniq, inv.reshape(-1)
    uniq = np.unique(keys[:: keys.size >> 12])
    pos = np.minimum(np.searchsorted(uniq, keys), uniq.size - 1)
    missed = uniq[pos] != keys
    if missed.any():
        uniq = np.union1d(uniq, np.unique(keys[missed]))
        pos = np.searchsorted(uniq, keys)
    return uniq, pos


def _dedupe_words(words: np.ndarray, full: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``(distinct words, index of each word among them)``; None when all words are 0 or all
    ``full`` (every entry true). Most words of a relation's table are constant: those are
    numbered without sorting.
    """
    zero, ones = words == 0, words == np.uint64(full)
    const = zero | ones
    if const.all() and (zero.all() or ones.all()):
        return None
    ids = np.where(ones, 1, 0).astype(np.int64)
    rest = ~const
    if not rest.any():
        return np.array([0, full], dtype=np.uint64), ids
    uniq, inv = few_unique(words[rest])
    ids[rest] = 2 + inv
    return np.r_[np.array([0, full], dtype=np.uint64), uniq], ids


#: Variables at the bottom of a table packed into one 64-bit word (2**6 entries).
_WORD_VARS = 6


class TableBuilder:
    """Truth tables over one list of axis variables to BDDs, many tables sharing work.

    :meth:`level_order` flattens a table (of any dtype) so that the BDD's
    variable order runs from the slowest to the fastest index; :meth:`build`
    reduces a flat Boolean table bottom-up: the last six variables are packed
    into 64-bit words (one numpy pass), each distinct word becomes a BDD once
    (memoized across tables), then one level at a time the pairs of children
    are deduplicated with numpy and one ``ite`` is made per distinct pair.
    """

    def __init__(self, bdd, axis_vars: Sequence[str]):
        self.bdd = bdd
        self.order = np.argsort([bdd.level_of_var(v) for v in axis_vars], kind="stable")
        self.names = [axis_vars[i] for i in self.order]
        self._words: dict[tuple[int, int], object] = {}

    def level_order(self, table: np.ndarray) -> np.ndarray:
        """``table`` (shape ``(2,) * len(axis_vars)``) flattened in the BDD's variable order."""
        return np.transpose(table, self.order).reshape(-1)

    def _word(self, word: int, m: int):
        """BDD of the 2**m-entry word over the last m variables (bit j = entry j)."""
        if word == 0:
            return self.bdd.false
        if word == (1 << (1 << m)) - 1:
            return self.bdd.true
        key = (m, word)
        hit = self._words.get(key)
        if hit is None:
            half = 1 << (m - 1)
            lo = self._word(word & ((1 << half) - 1), m - 1)
            hi = self._word(word >> half, m - 1)
            var = self.bdd.var(self.names[len(self.names) - m])
            hit = lo if lo == hi else self.bdd.ite(var, hi, lo)
            self._words[key] = hit
        return hit

    def build_words(self, words: np.ndarray) -> tuple[list, np.ndarray]:
        """Many tables at once, each given as its ``2**(len(names) - 6)`` packed 64-bit words
        (``np.packbits(table, bitorder="little")``, in :meth:`level_order`), one table a row.

        Returns ``(nodes, ids)``: row i's BDD is ``nodes[ids[i]]``; ``nodes[0]`` is FALSE and
        ``nodes[1]`` TRUE, and the nodes are shared between the rows (as in :meth:`build`).
        """
        bdd = self.bdd
        if len(self.names) < _WORD_VARS or words.shape[1] != 1 << (len(self.names) - _WORD_VARS):
            raise ValueError(f"{words.shape[1]} words per table for {len(self.names)} variables")
        found = _dedupe_words(words.reshape(-1), (1 << 64) - 1)
        if found is None:
            return [bdd.false, bdd.true], np.full(words.shape[0], 1 if words.size and words.flat[0] else 0)
        uniq, ids = found
        nodes = [self._word(int(w), _WORD_VARS) for w in uniq.tolist()]
        ids = ids.reshape(words.shape)
        for v in reversed(self.names[: len(self.names) - _WORD_VARS]):
            lo, hi = ids[:, 0::2], ids[:, 1::2]
            diff = lo != hi
            if diff.any():
                width = len(nodes)
                uniq, inv = few_unique(lo[diff] * width + hi[diff])
                var = bdd.var(v)
                nodes.extend(bdd.ite(var, nodes[k % width], nodes[k // width]) for k in uniq.tolist())
                lo = lo.copy()
                lo[diff] = width + inv
            ids = lo
        return nodes, ids[:, 0]

    def build(self, flat: np.ndarray):
        """The BDD of a flat Boolean table in :meth:`level_order`."""
        bdd = self.bdd
        names = self.names
        flat = np.asarray(flat)  # any dtype: nonzero is true
        if flat.size != 1 << len(names):
            raise ValueError(f"{flat.size} entries for {len(names)} variables")
        m = min(_WORD_VARS, len(names))
        if m == _WORD_VARS:
            words = np.packbits(flat, bitorder="little").view("<u8")
        else:  # fewer than six variables: one small word
            words = np.array([int(((flat != 0).astype(np.uint64) << np.arange(flat.size, dtype=np.uint64)).sum())])
        found = _dedupe_words(words, (1 << (1 << m)) - 1)
        if found is None:  # one constant
            return bdd.true if words[0] else bdd.false
        uniq, ids = found
        nodes = [self._word(int(w), m) for w in uniq.tolist()]
        for v in reversed(names[: len(names) - m]):
            pair = ids.reshape(-1, 2)
            lo, hi = pair[:, 0], pair[:, 1]
            diff = lo != hi
            if diff.any():
                width = len(nodes)
                key = lo[diff] * width + hi[diff]
                uniq, inv = np.unique(key, return_inverse=True)
                var = bdd.var(v)
                nodes.extend(bdd.ite(var, nodes[k % width], nodes[k // width]) for k in uniq.tolist())
                lo = lo.copy()
                lo[diff] = width + inv
            ids = lo
        return nodes[int(ids[0])]


#: The last graphs dumped by :func:`evaluate`, keyed by (manager, node); each entry
#: holds its node, so the node (and its number) stays alive while cached. Only one
#: manager's graphs are kept: a query on another manager empties the cache.
_DUMPS: dict[tuple[int, int], tuple] = {}
_DUMPS_KEPT = 32


def _dumped(bdd, u) -> tuple:
    """``u``'s graph as arrays (variables, then low/high successors and complement bits)."""
    key = (id(bdd), int(u) & ~1)
    hit = _DUMPS.get(key)
    if hit is not None:
        return hit[1]
    one = int(bdd.true)
    index: dict[int, int] = {}
    var: list[str] = []
    low: list[int] = []
    high: list[int] = []
    top = u if not u.negated else ~u
    stack = [top]
    while stack:
        f = stack.pop()
        k = int(f)
        if k in index or k == one:
            continue
        index[k] = len(var)
        var.append(f.var)
        lo, hi = f.low, f.high
        low.append(int(lo))
        high.append(int(hi))
        for c in (lo, hi):
            r = ~c if c.negated else c
            if int(r) != one and int(r) not in index:
                stack.append(r)
    names = sorted(set(var))
    col_of = {v: k for k, v in enumerate(names)}
    index[one] = len(var)  # terminal

    def compact(ptrs: list[int]) -> tuple[np.ndarray, np.ndarray]:
        p = np.asarray(ptrs, dtype=np.int64)
        reg = np.array([index[x & ~1] for x in ptrs], dtype=np.int64)
        return reg, (p & 1).astype(bool)

    lo_n, lo_c = compact(low)
    hi_n, hi_c = compact(high)
    vcol = np.array([col_of[v] for v in var], dtype=np.int64)
    out = (names, vcol, lo_n, lo_c, hi_n, hi_c, index[int(u) & ~1], len(var))
    if len(_DUMPS) >= _DUMPS_KEPT or any(k[0] != key[0] for k in _DUMPS):
        _DUMPS.clear()
    _DUMPS[key] = (top, out)
    return out


def evaluate(bdd, u, columns: Mapping[str, np.ndarray]) -> np.ndarray:
    """Evaluate ``u`` on many assignments at once.

    ``columns`` maps every variable in the support of ``u`` to a Boolean array;
    all arrays have one length M. Returns a Boolean array of length M.
    Walks CUDD's graph (complemented else-edges) from arrays dumped once.
    """
    one = int(bdd.true)
    lengths = {len(c) for c in columns.values()}
    m = lengths.pop() if lengths else 1
    if int(u) & ~1 == one:
        return np.full(m, not u.negated)
    if m <= _FEW:
        return _evaluate_few(bdd, u, columns, m)
    names, vcol, lo_n, lo_c, hi_n, hi_c, root, terminal = _dumped(bdd, u)
    missing = [v for v in names if v not in columns]
    if missing:
        raise KeyError(f"no values given for BDD variables {missing}")
    data = np.stack([np.asarray(columns[v], dtype=bool) for v in names])
    cur = np.full(m, root, dtype=np.int64)
    parity = np.full(m, bool(int(u) & 1))
    rows = np.arange(m)
    live = cur != terminal
    while live.any():
        idx = np.nonzero(live)[0]
        nd = cur[idx]
        bit = data[vcol[nd], rows[idx]]
        cur[idx] = np.where(bit, hi_n[nd], lo_n[nd])
        parity[idx] ^= np.where(bit, hi_c[nd], lo_c[nd])
        live[idx] = cur[idx] != terminal
    return ~parity


def _evaluate_few(bdd, u, columns: Mapping[str, np.ndarray], m: int) -> np.ndarray:
    """:func:`evaluate` for a few assignments: one CUDD restriction (``let``) per assignment."""
    support = bdd.support(u)
    missing = sorted(v for v in support if v not in columns)
    if missing:
        raise KeyError(f"no values given for BDD variables {missing}")
    cols = {v: np.asarray(columns[v], dtype=bool) for v in support}
    out = np.zeros(m, dtype=bool)
    for i in range(m):
        r = bdd.let({v: bool(c[i]) for v, c in cols.items()}, u)
        out[i] = r == bdd.true
    return out


def dump_json(bdd, path, roots: Mapping[str, object]) -> None:
    """Write ``roots`` to ``path`` in dd's JSON format (``bdd.dump(path, roots, filetype="json")``).

    The same file, byte for byte, as ``dd._copy.dump_json`` writes (post-order,
    low before high, a node numbered by its regular pointer and written once),
    with the visited nodes kept in a dict instead of dd's on-disk ``shelve``
    (which took 1 s for the 80,000 nodes of a 64x64 strategy) and an explicit
    stack instead of recursion.
    """
    true, false = bdd.true, bdd.false

    def token(u):
        if u == true:
            return '"T"'
        if u == false:
            return '"F"'
        return None

    def signed(u) -> int:
        k = int(~u if u.negated else u)
        return -k if u.negated else k

    done: set[int] = set()
    lines: list[str] = []

    def dump(root) -> None:
        if token(root) is not None or int(~root if root.negated else root) in done:
            return
        stack: list[list] = [[root, None, None]]
        while stack:
            frame = stack[-1]
            u = frame[0]
            for slot, child in ((1, u.low), (2, u.high)):
                if frame[slot] is None:
                    t = token(child)
                    if t is None and int(~child if child.negated else child) not in done:
                        stack.append([child, None, None])
                        break
                    frame[slot] = t if t is not None else signed(child)
            else:
                k = int(~u if u.negated else u)
                lines.append(f',\n"{k}": [{u.level}, {frame[1]}, {frame[2]}]')
                done.add(k)
                stack.pop()
                if stack:
                    parent = stack[-1]
                    parent[1 if parent[1] is None else 2] = signed(u)

    level = {var: bdd.level_of_var(var) for var in bdd.vars}
    head = '{' + f'\n"level_of_var": {json.dumps(level)},\n"roots": {json.dumps({k: signed(u) for k, u in roots.items()})}'
    for u in roots.values():
        dump(u)
    with open(path, "w") as fh:
        fh.write(head + "".join(lines) + "\n}\n")


def load_json(path: Path, bdd) -> dict[str, Any]:
    """dd's JSON load (``BDD.load``) with an in-memory cache instead of its ``shelve`` folder.

    ``BDD.load`` keeps the nodes it has read in a ``shelve`` database in the
    folder ``__shelve__`` of the *working directory*: two commands run at once
    from one folder collide on it (``File exists: '__shelve__'``). dd's own
    reader takes any mapping for that; here it gets a dict.
    """
    from dd import _copy

    with open(path) as fd:
        roots = _copy._load_json(fd, bdd, False, {})
    if not isinstance(roots, dict):
        raise ValueError("the BDD file holds a list of roots, not named ones")
    return roots
