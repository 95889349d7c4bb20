"""An explicit solver of the k-defender finite game, written from docs/SEMANTICS.md alone.

Inputs are plain lists (no bit sets): attacker cells, defender cells, PostA as a
list of successor lists, one PostD list per defender, one terminal relation per
defender (pairs (A, D) with certain capture or the guard certificate) and the
touch set. Imports nothing from reachavoid.
"""

from __future__ import annotations

import itertools

import numpy as np


def solve_explicit(n, attacker, defender, post_a, post_d, terminal, touch):
    """W = nu X. G | (S & CPre(X)) over states (A, D1, ..., Dk) as a bool array (n,) * (k + 1).

    G: (A, Di) terminal for some i; S: A not in touch; CPre(X): some choice of Di' in
    post_d[i][Di] for every i such that X(A', D1'..Dk') for every A' in post_a[A].
    Only states with A an attacker cell and every Di a defender cell exist.
    """
    k = len(post_d)
    shape = (n,) * (k + 1)
    valid = np.zeros(shape, bool)
    g = np.zeros(shape, bool)
    for st in itertools.product(range(n), repeat=k + 1):
        a, ds = st[0], st[1:]
        if attacker[a] and all(defender[d] for d in ds):
            valid[st] = True
            g[st] = any((a, d) in terminal[i] for i, d in enumerate(ds))
    x = valid.copy()
    while True:
        nxt = np.zeros(shape, bool)
        for st in zip(*np.nonzero(x)):
            a, ds = st[0], st[1:]
            if g[st]:
                nxt[st] = True
                continue
            if touch[a]:
                continue
            succ = [c for c in post_a[a] if attacker[c]]
            z = x[succ].all(axis=0) if succ else np.ones((n,) * k, bool)
            nxt[st] = bool(z[np.ix_(*[post_d[i][d] for i, d in enumerate(ds)])].any())
        if np.array_equal(nxt, x):
            return x
        x = nxt
