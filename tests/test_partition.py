"""Partition and abstraction: adjacency from shared facets, centres, TuLiP transition systems."""

from __future__ import annotations

import random

import numpy as np
import pytest
from scenarios import random_bricks

from reachavoid import GridArena, Scenario, load_spec
from reachavoid.abstraction import build_abstraction
from reachavoid.partition import build_partition


@pytest.mark.parametrize("seed", range(20))
def test_brick_adjacency_matches_coordinates(seed: int) -> None:
    sc, arena, names = random_bricks(random.Random(seed))
    part = build_partition(sc)
    for i, name in enumerate(names):
        k = part.cell(name)
        assert {part.names[x] for x in part.neighbours(k)} == {names[j] for j in arena.facet[i]}
        corners = {part.names[x] for x in part.corner[k] if x >= 0}
        assert corners == {names[j] for j in arena.corner[i]}


def test_hexagon_rings() -> None:
    part = build_partition(load_spec("specs/hexagon.py"))
    nb = {part.names[k]: {part.names[x] for x in part.neighbours(k)} for k in range(part.size)}
    assert nb["H"] == {"I1", "I2", "I3", "I4", "I5", "I6"}
    assert nb["I1"] == {"H", "I2", "I6", "O1"}
    assert nb["O1"] == {"I1", "O2"}  # O6 is an obstacle
    corner = {part.names[x] for x in part.corner[part.cell("I1")] if x >= 0}
    assert corner == {"O2"}  # and O6, removed
    # Chebyshev centres lie inside their cells
    for k in range(part.size):
        a, b = part.hrep(k)
        assert np.all(a @ part.centres[k] <= b + 1e-9)


def test_grid_centres_and_names() -> None:
    part = build_partition(load_spec("specs/example1.py"))
    assert part.names == ("P11", "P12", "P13", "P21", "P22", "P23", "P31", "P32", "P33")
    np.testing.assert_allclose(part.centres[part.cell("P23")], [3, -2])
    assert part.polytope(part.cell("P11")).chebXc == pytest.approx([1, -1])


def test_tulip_transition_systems() -> None:
    sc = Scenario(arena=GridArena(3, 3, obstacles=("P22",)), target="P23", attacker="P11",
                  defender={"P31", "P33"}, stay=False)
    ab = build_abstraction(sc)
    fts = ab.defender_fts
    assert set(fts.states) == set(build_partition(sc).names)
    assert fts.states["P31"]["ap"] == {"d31"}
    assert set(fts.states.initial) == {"P31", "P33"}
    assert {e[1] for e in fts.transitions.find({"P21"})} == {"P11", "P31"}  # no stay, no P22
    att = ab.attacker_fts
    assert att.states["P11"]["ap"] == {"a11"}
    assert set(att.states.initial) == {"P11"}


def test_moves_order_and_stay() -> None:
    ab = build_abstraction(load_spec("specs/example1.py"))
    names = ab.partition.names
    row = [names[x] for x in ab.moves[ab.partition.cell("P22")] if x >= 0]
    assert row == ["P23", "P12", "P21", "P32", "P22"]  # Right, Up, Left, Down, stay
    grow = [names[x] for x in ab.game_moves[ab.partition.cell("P22")] if x >= 0]
    assert grow == ["P23", "P12", "P21", "P32"]
