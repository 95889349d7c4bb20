"""A 6x6 floor with two shelves (obstacle cells) between the attacker and the target.

Swap capture: the robots also meet when they exchange cells through a shared facet.
"""

from reachavoid import GridArena, Scenario

scenario = Scenario(
    arena=GridArena(rows=6, cols=6, obstacles=("P23", "P33", "P43", "P35", "P45")),
    target="P26",
    attacker="P51",
    defender="P36",
    neighbours=4,
    stay=True,
    capture="swap",
    objective="reach-avoid",
    defender_moves="free",
)

expected_realizable = True  # confirmed by the independent oracle in tests/test_specs.py

