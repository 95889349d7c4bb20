"""The security relations of an open grid as BDDs, built by blocks of the variable order.

A BDD node of the integer encoding (:mod:`reachavoid.grid.solve.encoding`) below the top
``L`` levels stands for a box of pairs: the attacker's and the defender's row
and column each fixed in their high bits, so each ranges over an aligned
interval. This walks the levels from the top and keeps only the boxes that are
not constant: a box wholly off the grid is 0, and a box of the grid whose
attacker cells avoid the target and its neighbours and whose displacements all
lie in one cone of the rule (:mod:`reachavoid.grid.model.opengrid`, proved there) is that
cone's direction. Interval bounds of the displacements decide this for the whole
box. The boxes left at the last ``LEAF_VARS`` levels are truth tables, filled
pair by pair (:meth:`reachavoid.grid.model.opengrid.OpenGrid.masks`) and reduced together
(:meth:`reachavoid.common.bddops.TableBuilder.build_words`); the levels above are then
joined bottom-up, one ``ite`` per distinct pair of children.

The result is, relation for relation, the BDD that
:meth:`reachavoid.grid.solve.encoding.Encoding.pairs_blockwise` builds from the dense rows
(a BDD is canonical): only the work differs, about the pairs of the band rather
than all ``N^2``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachavoid.common.bddops import TableBuilder, few_unique
from reachavoid.grid.model.opengrid import OpenGrid, cone

__all__ = ["security_bdds", "direction_bdds", "LEAF_VARS"]

#: Variables of the truth tables at the bottom (boxes of ``2**LEAF_VARS`` pairs).
LEAF_VARS = 8
#: Leaf boxes filled per numpy pass.
_CHUNK = 1 << 14


def _levels(enc) -> list[tuple[int, int, str]]:
    """``(coordinate, bit, variable)`` of the unprimed a, d bits from the top; coordinates
    0..3 are the attacker's row and column, the defender's row and column."""
    out = []
    cb = enc.col_bits
    for p, base in (("a", 0), ("d", 2)):
        for i, b in enumerate(enc.bits[p]):
            col, k = (base, i - cb) if i >= cb else (base + 1, i)
            out.append((enc.bdd.level_of_var(b), col, k, b))
    out.sort()
    return [(col, k, b) for _, col, k, b in out]


def _sizes(levels: list, at: int) -> np.ndarray:
    """Side of a box at level ``at`` in each coordinate."""
    size = np.ones(4, dtype=np.int64)
    for col, _, _ in levels[at:]:
        size[col] *= 2
    return size


def _classify(og: OpenGrid, lo: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Per box (corners ``lo``, sides ``size``): its direction bits when constant, else -1."""
    h, w = og.h, og.w
    (ar0, ac0, dr0, dc0), (sar, sac, sdr, sdc) = lo.T.astype(np.int64), size.tolist()
    ar1, ac1, dr1, dc1 = ar0 + sar - 1, ac0 + sac - 1, dr0 + sdr - 1, dc0 + sdc - 1
    outside = (ar0 >= h) | (ac0 >= w) | (dr0 >= h) | (dc0 >= w)
    inside = (ar1 < h) & (ac1 < w) & (dr1 < h) & (dc1 < w)
    gap = np.maximum(0, np.maximum(ar0 - og.t[0], og.t[0] - ar1)) + np.maximum(0, np.maximum(ac0 - og.t[1], og.t[1] - ac1))
    ok = inside & (gap >= 2)  # the attacker cells avoid the target and its neighbours
    rlo, rhi, clo, chi = dr0 - ar1, dr1 - ar0, dc0 - ac1, dc1 - ac0
    absr, absc = np.maximum(np.abs(rlo), np.abs(rhi)), np.maximum(np.abs(clo), np.abs(chi))
    zr, zc = (rlo <= 0) & (rhi >= 0), (clo <= 0) & (chi >= 0)
    code = np.full(lo.shape[0], -1, dtype=np.int16)
    code[ok & (rlo >= absc + 2) & ~((rlo == 2) & zc)] = 1 << 1  # N (the cone rule on every pair)
    code[ok & (-rhi >= absc + 2) & ~((rhi == -2) & zc)] = 1 << 3  # S
    code[ok & (clo >= absr + 2) & ~((clo == 2) & zr)] = 1 << 2  # W
    code[ok & (-chi >= absr + 2) & ~((chi == -2) & zr)] = 1 << 0  # E
    code[outside] = 0
    return code


def _descend(og: OpenGrid, levels: list, leaf: int) -> tuple[list[np.ndarray], np.ndarray]:
    """Codes of the boxes of every level down to ``leaf`` (children of open boxes in pairs,
    bit 0 first), and the corners of the open boxes at ``leaf``."""
    corners = np.zeros((1, 4), dtype=np.int32)
    codes = []
    for at in range(leaf + 1):
        code = _classify(og, corners, _sizes(levels, at))
        codes.append(code)
        corners = corners[code < 0]
        if at == leaf:
            break
        col, k, _ = levels[at]
        kids = np.repeat(corners, 2, axis=0)
        kids[1::2, col] += 1 << k
        corners = kids
    return codes, corners


class _Leaves:
    """Fills the truth tables of leaf boxes: the cone rule by one lookup per pair in a table of
    displacements, the band by :class:`reachavoid.grid.model.opengrid.Band`, the boxes near the
    target by :attr:`reachavoid.grid.model.opengrid.OpenGrid.special`, 0 off the grid."""

    BAND = 255

    def __init__(self, og: OpenGrid, levels: list, leaf: int) -> None:
        self.og = og
        m = self.m = len(levels) - leaf
        x = np.arange(1 << m)
        self.offs = np.zeros((4, 1 << m), dtype=np.int64)
        for j, (col, k, _) in enumerate(levels[leaf:]):
            self.offs[col] += ((x >> (m - 1 - j)) & 1) << k
        self.size = _sizes(levels, leaf)
        span_r = 1 << sum(1 for col, _, _ in levels if col == 0)  # |d_r - a_r| < 2**(row bits)
        span_c = 1 << sum(1 for col, _, _ in levels if col == 1)
        self.span = (span_r, span_c)
        dr, dc = np.meshgrid(np.arange(-span_r, span_r + 1), np.arange(-span_c, span_c + 1), indexing="ij")
        tab = cone(dr, dc)
        inband = (tab == 0) & ((dr != 0) | (dc != 0)) & (np.abs(dr) < og.h) & (np.abs(dc) < og.w)
        tab[inband] = self.BAND
        self.table = tab.reshape(-1)
        self.width = 2 * span_c + 1
        self.local = ((self.offs[2] - self.offs[0]) * self.width + (self.offs[3] - self.offs[1])).astype(np.int32)
        band = og.band
        band_base = np.zeros(tab.shape, dtype=np.int64)  # the band's index offsets by this table's index
        band_base[inband] = band.base[dr[inband] + og.h - 1, dc[inband] + og.w - 1]
        self.band_base = band_base.reshape(-1)
        self.a_local = self.offs[0] * og.w + self.offs[1]

    def fill(self, b: np.ndarray) -> np.ndarray:
        """Direction bits ``(len(b), 2**m)`` of the leaf boxes with corners ``b``."""
        og = self.og
        b = b.astype(np.int64)
        base = (b[:, 2] - b[:, 0] + self.span[0]) * self.width + (b[:, 3] - b[:, 1] + self.span[1])
        x = base.astype(np.int32)[:, None] + self.local[None, :]
        mask = self.table.take(x)
        edge = (b[:, 0] + self.size[0] > og.h) | (b[:, 1] + self.size[1] > og.w) | \
            (b[:, 2] + self.size[2] > og.h) | (b[:, 3] + self.size[3] > og.w)
        if edge.any():  # boxes reaching off the grid: 0 there
            e = np.flatnonzero(edge)
            lim = (og.h, og.w, og.h, og.w)
            off = np.zeros((e.size, self.local.size), dtype=bool)
            for i in range(4):
                off |= b[e, i : i + 1] + self.offs[i][None, :] >= lim[i]
            sub = mask[e]
            sub[off] = 0
            mask[e] = sub
        p = np.flatnonzero(mask == self.BAND)
        if p.size:
            at_box, at_entry = p >> self.m, p & ((1 << self.m) - 1)
            a_at = (b[:, 0] * og.w + b[:, 1])[at_box] + self.a_local[at_entry]
            mask.reshape(-1)[p] = og.band.vals[self.band_base.take(x.reshape(-1)[p]) + a_at]
        self._near(b, mask)
        return mask

    def _near(self, b: np.ndarray, mask: np.ndarray) -> None:
        """Pairs whose attacker is next to the target: the special rows (the target itself: 0)."""
        og = self.og
        tr, tc = og.t
        gap = np.maximum(0, np.maximum(b[:, 0] - tr, tr - (b[:, 0] + self.size[0] - 1))) + \
            np.maximum(0, np.maximum(b[:, 1] - tc, tc - (b[:, 1] + self.size[1] - 1)))
        e = np.flatnonzero(gap <= 1)
        if e.size == 0:
            return
        c = [b[e, k : k + 1] + self.offs[k][None, :] for k in range(4)]
        near = (np.abs(c[0] - tr) + np.abs(c[1] - tc) <= 1) & (c[0] < og.h) & (c[1] < og.w) & \
            (c[2] < og.h) & (c[3] < og.w)
        i, j = np.nonzero(near)
        a = og.cell_of[c[0][i, j], c[1][i, j]]
        d = og.cell_of[c[2][i, j], c[3][i, j]]
        vals = np.zeros(i.size, dtype=np.uint8)
        for cell, row in og.special.items():
            sel = a == cell
            vals[sel] = row[d[sel]]
        mask[e[i], j] = vals


def _leaf_words(og: OpenGrid, levels: list, leaf: int, boxes: np.ndarray, count: int) -> list[np.ndarray]:
    """Packed truth tables (words per box) of the ``count`` direction relations on the leaf boxes."""
    m = len(levels) - leaf
    fill = _Leaves(og, levels, leaf)
    words = [np.empty((boxes.shape[0], 1 << (m - 6)), dtype=np.uint64) for _ in range(count)]
    for s in range(0, boxes.shape[0], _CHUNK):
        b = boxes[s : s + _CHUNK]
        mask = fill.fill(b)
        for j in range(count):
            bits = mask & np.uint8(1 << j)  # packbits: nonzero is 1
            words[j][s : s + b.shape[0]] = np.packbits(bits, axis=1, bitorder="little").view("<u8")
    return words


def _assemble(bdd, levels: list, codes: list[np.ndarray], nodes: list, ids: np.ndarray, j: int) -> Any:
    """Relation ``j`` from the leaf BDDs up: one ``ite`` per distinct pair of children per level."""
    last = codes[-1]
    vals = ((last >> j) & 1).astype(np.int64)
    vals[last < 0] = ids
    for at in reversed(range(len(codes) - 1)):
        lo, hi = vals[0::2], vals[1::2]
        diff = lo != hi
        res = lo.copy()
        if diff.any():
            width = len(nodes)
            uniq, inv = few_unique(lo[diff] * width + hi[diff])
            var = bdd.var(levels[at][2])
            nodes.extend(bdd.ite(var, nodes[k % width], nodes[k // width]) for k in uniq.tolist())
            res[diff] = width + inv
        code = codes[at]
        vals = ((code >> j) & 1).astype(np.int64)
        vals[code < 0] = res
    return nodes[int(vals[0])]


def direction_bdds(og: OpenGrid, enc) -> tuple | None:
    """BDDs over unprimed (d, a) of "step k is a security move" for the steps of
    :data:`reachavoid.grid.model.opengrid.STEPS` (E, N, W, S, and the zero step with ``game_stay``);
    None when the order has fewer than ``LEAF_VARS`` levels (the dense path is as good)."""
    levels = _levels(enc)
    if len(levels) < LEAF_VARS:
        return None
    leaf = len(levels) - LEAF_VARS
    codes, boxes = _descend(og, levels, leaf)
    count = 5 if og.stay else 4
    words = _leaf_words(og, levels, leaf, boxes, count)
    builder = TableBuilder(enc.bdd, [v for _, _, v in levels[leaf:]])
    out = []
    for j in range(count):
        nodes, ids = builder.build_words(words[j])
        out.append(_assemble(enc.bdd, levels, codes, list(nodes), ids, j))
    return tuple(out)


def security_bdds(og: OpenGrid, enc, slots: int) -> tuple | None:
    """``Sec_r(d, a)`` for every game move slot r, as ``reachavoid.grid.solve.spec`` uses them (None: see
    :func:`direction_bdds`)."""
    dirs = direction_bdds(og, enc)
    if dirs is None:
        return None
    out = []
    for r in range(slots):
        u = enc.bdd.false
        for k, rel in enumerate(dirs):
            where = og.dir_of_slot[:, r] == k
            if rel != enc.bdd.false and where.any():
                u |= rel & enc.in_set("d", where)
        out.append(u)
    return tuple(out)
