"""Partition and abstraction: adjacency from shared facets, centres, TuLiP transition systems."""

from __future__ import annotations

import itertools
import json
import random

import numpy as np
import pytest
from scenarios import random_bricks, shifted_rectangles

from reachavoid import Arena, GridArena, Scenario, SpecError, load_spec
from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.grid.model.partition import build_partition, partition_of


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


@pytest.mark.parametrize("stay", [False, True])
def test_moves_when_no_cell_has_a_facet_neighbour(stay: bool) -> None:
    """Two free cells touching at a corner only (found by make fuzz): with 8 neighbours each
    moves to the other (docs/SEMANTICS.md, "Arena"), whatever column the contacts sit in."""
    sc = Scenario(arena=GridArena(2, 2, obstacles=("P12", "P21")), target="P22", attacker="P11",
                  defender="P22", neighbours=8, stay=stay)
    ab = build_abstraction(sc)
    names = ab.partition.names
    for cell, other in (("P11", "P22"), ("P22", "P11")):
        row = [names[x] for x in ab.moves[ab.partition.cell(cell)] if x >= 0]
        assert row == [other, cell] if stay else row == [other]
    assert [names[x] for x in ab.game_moves[ab.partition.cell("P11")] if x >= 0] == ["P22"]
    four = build_abstraction(sc.with_options(neighbours=4))
    assert [[names[x] for x in r if x >= 0] for r in four.moves] == ([["P11"], ["P22"]] if stay else [[], []])


# -- thin cells, coordinates far from the origin, tiny arenas, degenerate cells


def _rect_adjacency(polygons: dict) -> tuple[dict, dict]:
    """Facet and corner neighbours of axis-parallel rectangles, from their coordinates."""
    box = {n: (min(x for x, _ in p), max(x for x, _ in p), min(y for _, y in p), max(y for _, y in p))
           for n, p in polygons.items()}
    facet: dict[str, set] = {n: set() for n in box}
    corner: dict[str, set] = {n: set() for n in box}
    for a, b in itertools.combinations(box, 2):
        (ax0, ax1, ay0, ay1), (bx0, bx1, by0, by1) = box[a], box[b]
        ox, oy = min(ax1, bx1) - max(ax0, bx0), min(ay1, by1) - max(ay0, by0)
        if ox < 0 or oy < 0:
            continue
        bucket = facet if (ox > 0) != (oy > 0) else corner  # the generator's cuts are exact floats
        bucket[a].add(b)
        bucket[b].add(a)
    return facet, corner


def _check_rectangles(polygons: dict) -> None:
    part = partition_of(Arena.from_polygons(polygons))
    facet, corner = _rect_adjacency(polygons)
    for k, name in enumerate(part.names):
        assert {tuple(p) for p in part.vertices[k]} == set(polygons[name]), name  # all 4 corners kept
        assert {part.names[x] for x in part.neighbours(k)} == facet[name], name
        assert {part.names[x] for x in part.corner[k] if x >= 0} == corner[name], name
        a, b = part.hrep(k)
        assert np.all(a @ part.centres[k] < b), name  # the centre strictly inside


def test_thin_cell_far_from_the_origin_keeps_its_corners() -> None:
    """The draw seed=1254, shift=1234.5678, scale=0.37 of test_games: cell R0_2 is 0.0052 x 0.29
    near (1235.57, 1234.57); an absolute collinearity tolerance once dropped all its vertices."""
    polygons = shifted_rectangles(random.Random(1254), 1234.5678, 0.37)
    (x0, y0), (x1, _), (_, y1), _ = polygons["R0_2"]
    assert 0.005 < x1 - x0 < 0.0055 and 0.29 < y1 - y0 < 0.3  # the case it claims to be
    _check_rectangles(polygons)


@pytest.mark.parametrize("shift, scale", [(0.0, 1e-8), (0.0, 1e-6), (0.1, 0.37), (1234.5678, 0.37), (1234.5678, 1e-3),
                                          (1e6, 1e-3), (1e6, 1.0), (-5e4, 3e-2)])
def test_rectangles_at_any_shift_and_scale(shift: float, scale: float) -> None:
    for seed in range(30):
        _check_rectangles(shifted_rectangles(random.Random(seed), shift, scale))


DEGENERATE = {
    "collinear": ([(0, 0), (1, 0), (2, 0)], "no area"),
    "collinear_back": ([(0, 0), (1, 0), (2, 0), (1, 0)], "no area"),
    "sliver": ([(0, 0), (1, 0), (1, 1e-13), (0, 1e-13)], "2 distinct vertices"),
    "two_points": ([(0, 0), (0, 0), (1, 1)], "2 distinct vertices"),
    "one_point": ([(1, 1), (1, 1), (1, 1)], "1 distinct vertex"),
    "star": ([(0, 0), (2, 1), (0, 1), (2, 0), (1, 2)], "not convex"),
    "spike": ([(0, 0), (1, 0), (1, 1), (3, 1), (1, 1), (0, 1)], "not convex"),
}


@pytest.mark.parametrize("case", sorted(DEGENERATE))
def test_degenerate_cell_is_refused_by_name(case: str) -> None:
    pts, needle = DEGENERATE[case]
    arena = Arena.from_polygons({"Bad": pts, "B": [(5, 5), (6, 5), (6, 6), (5, 6)]})
    with pytest.raises(SpecError) as info:
        partition_of(arena)
    assert info.value.field == "arena"
    msg = str(info.value)
    assert "cell Bad " in msg and needle in msg and "\n" not in msg


def _polygon_spec(tmp_path, polygons: dict, target: str, attacker: str, defender: str):
    spec = tmp_path / "cells.py"
    spec.write_text(
        "from reachavoid import Arena, Scenario\n"
        f"scenario = Scenario(arena=Arena.from_polygons({polygons!r}), target={target!r}, "
        f"attacker={attacker!r}, defender={defender!r}, objective='reach-avoid')\n"
    )
    return spec


def test_cli_synth_on_a_thin_cell(tmp_path, capsys) -> None:
    from reachavoid.cli import main

    polygons = shifted_rectangles(random.Random(1254), 1234.5678, 0.37)
    spec = _polygon_spec(tmp_path, polygons, "R0_2", "R2_0", "R0_0")
    out = tmp_path / "out"
    assert main(["synth", str(spec), "--no-figures", "--quiet", "--json", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary == json.loads((out / "summary.json").read_text())
    assert isinstance(summary["realizable"], bool) and summary["check"]


def test_cli_synth_refuses_a_degenerate_cell(tmp_path, capsys) -> None:
    from reachavoid.cli import main

    polygons = {"A": [(0, 0), (1, 0), (1, 1), (0, 1)], "Flat": [(1, 0), (2, 0), (3, 0)]}
    spec = _polygon_spec(tmp_path, polygons, "A", "A", "A")
    out = tmp_path / "out"
    assert main(["synth", str(spec), "--no-figures", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("reachavoid: error: ")
    assert str(spec) in err[0] and "field 'arena'" in err[0] and "cell Flat has no area" in err[0]
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("rows, cols", [(3, 4), (12, 10)])
def test_grid_cells_are_found_by_name_with_obstacles(rows: int, cols: int) -> None:
    """Grid names resolve by arithmetic, in both spellings; obstacles and strangers are refused."""
    rng = random.Random(rows * cols)
    long = max(rows, cols) >= 10
    names = [f"P{i}_{j}" if long else f"P{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1)]
    obstacles = tuple(rng.sample(names, len(names) // 5))
    part = partition_of(GridArena(rows, cols, obstacles=obstacles))
    for k, name in enumerate(part.names):
        assert part.cell(name) == k
        i, j = (int(x) for x in name[1:].split("_")) if long else (int(name[1]), int(name[2]))
        if i < 10 and j < 10:
            assert part.cell(f"P{i}_{j}" if not long else f"P{i}{j}") == k
    for name in obstacles:
        with pytest.raises(SpecError, match="is an obstacle"):
            part.cell(name)
    for name in ("P0_1", f"P{rows + 1}_1", "Q11", "P1_"):
        with pytest.raises(SpecError, match="unknown cell"):
            part.cell(name)
