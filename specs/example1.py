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
