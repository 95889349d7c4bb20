"""Example 1 of the paper (Shamgah, Karimoddini, Homaifar), Fig. 2.

A 3x3 grid, target P23, attacker starting in P11, defender in P31, moves to the
4 neighbours. The matrix games use moves *without* stay (the 2x2 table of
section 3.1), while the attacker's transitions (11) and the defender's include
staying put, as formula (11) writes them: ``stay=True, game_stay=False``.
The objective is the paper's own: eventually capture, (20).
"""

from reachavoid import GridArena, Scenario

scenario = Scenario(
    arena=GridArena(rows=3, cols=3),
    target="P23",
    attacker="P11",
    defender="P31",
    neighbours=4,
    stay=True,
    game_stay=False,
    capture="same-cell",
    objective="paper",
    defender_moves="game",
    encoding="integer",
)

# What `make simulate SPEC=example1` reproduces: Fig. 4 (a) and (b), the paper's two
# attacker paths. The paper's objective with the game-guided defender (17) is
# unrealizable under our semantics (see docs/grid-game.md), so the figures use the closest
# semantics in which the defender wins: the same games, without stay in the
# transitions either, and the reach-avoid objective.
figures = [
    {"name": "fig4a", "attacker_path": ["P11", "P12", "P22", "P32", "P33"],
     "options": {"objective": "reach-avoid", "stay": False}},
    {"name": "fig4b", "attacker_path": ["P11", "P21", "P31", "P21", "P22"],
     "options": {"objective": "reach-avoid", "stay": False}},
]

expected_realizable = False  # confirmed by the independent oracle in tests/test_specs.py
