"""Box distances of the continuous abstraction against brute force (hypothesis)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point
from shapely.geometry import box as sbox

from reachavoid.continuous.model.geometry import (
    dmax_box_box,
    dmax_box_point,
    dmax_to_box,
    dmin_box_box,
    dmin_box_point,
)

coord = st.floats(-5, 5, allow_nan=False, allow_infinity=False)


@st.composite
def boxes(draw):
    x0, y0 = draw(coord), draw(coord)
    return np.array([x0, y0, x0 + draw(st.floats(0.01, 3)), y0 + draw(st.floats(0.01, 3))])


@settings(max_examples=150, deadline=None)
@given(boxes(), boxes(), coord, coord)
def test_box_distances_match_shapely_and_sampling(p, q, cx, cy) -> None:
    sp, sq = sbox(*p), sbox(*q)
    assert np.isclose(dmin_box_box(p, q), sp.distance(sq), atol=1e-9)
    assert np.isclose(dmin_box_point(p, (cx, cy)), sp.distance(Point(cx, cy)), atol=1e-9)
    corners = [(p[i], p[j]) for i in (0, 2) for j in (1, 3)]
    qcorners = [(q[i], q[j]) for i in (0, 2) for j in (1, 3)]
    assert np.isclose(dmax_box_box(p, q), max(np.hypot(a - c, b - d) for a, b in corners for c, d in qcorners))
    assert np.isclose(dmax_box_point(p, (cx, cy)), max(np.hypot(a - cx, b - cy) for a, b in corners))
    worst = dmax_to_box(p, q)  # the worst start point of a move into q
    assert np.isclose(worst, max(sq.distance(Point(c)) for c in corners), atol=1e-9)
    rng = np.random.default_rng(0)
    for x in rng.uniform(p[:2], p[2:], (40, 2)):  # no interior point is worse than a vertex
        assert sq.distance(Point(x)) <= worst + 1e-9
