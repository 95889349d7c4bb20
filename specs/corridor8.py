"""A larger grid: 8x8, target in the top right corner region, groups of initial cells.

The attacker may start anywhere in the left column's top half; the defender
chooses its start among three cells near the target.
"""

from reachavoid import GridArena, Scenario

scenario = Scenario(
    arena=GridArena(rows=8, cols=8),
    target="P28",
    attacker={"P11", "P21", "P31", "P41"},
    defender={"P37", "P27", "P18"},
    neighbours=4,
    stay=True,
    capture="same-cell",
    objective="reach-avoid",
    defender_moves="free",
)

expected_realizable = True  # confirmed by the independent oracle in tests/test_specs.py
