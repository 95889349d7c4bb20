"""A non-grid arena: a convex hexagon in rings, 13 convex cells.

The centre ``H`` is a hexagon of radius 1; around it an inner ring ``I1..I6`` and
an outer ring ``O1..O6`` of trapezoids (radii 1-2 and 2-3). Cell ``Ik`` touches
``O(k-1)`` and ``O(k+1)`` at a corner only; with ``neighbours=8`` those would be
moves too, but the continuous controller drives robots through facets only, so
this scenario keeps 4-neighbour (facet) moves. Centres are the cells' Chebyshev centres. ``O6`` is an obstacle.
"""

import math

from reachavoid import Arena, Scenario


def ring_point(radius: float, k: int) -> tuple[float, float]:
    angle = math.pi / 3 * k
    return (radius * math.cos(angle), radius * math.sin(angle))


polygons = {"H": [ring_point(1, k) for k in range(6)]}
for k in range(6):
    polygons[f"I{k + 1}"] = [ring_point(1, k), ring_point(2, k), ring_point(2, k + 1), ring_point(1, k + 1)]
    polygons[f"O{k + 1}"] = [ring_point(2, k), ring_point(3, k), ring_point(3, k + 1), ring_point(2, k + 1)]

scenario = Scenario(
    arena=Arena.from_polygons(polygons, obstacles={"O6"}),
    target="O1",
    attacker={"O4", "O3"},
    defender={"H", "I1"},
    neighbours=4,
    stay=True,
    capture="same-cell",
    objective="reach-avoid",
    defender_moves="game",
)

# The game-guided defender (17) chases the attacker instead of guarding the target and
# loses here; with defender_moves="free" it wins (see `reachavoid matrix specs/hexagon.py`).
expected_realizable = False  # confirmed by the independent oracle in tests/test_specs.py
