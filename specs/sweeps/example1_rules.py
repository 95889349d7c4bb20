"""A small parameter study: Example 1's game-guided defender under every stay, capture rule and objective.

Its 12 cases are the game-guided rows of ``reachavoid matrix specs/example1.py``, each
run as its own Dask task (docs/sweeps.md):

    reachavoid sweep specs/sweeps/example1_rules.py --workers 2
"""

from reachavoid import GridArena, Scenario

base = Scenario(arena=GridArena(rows=3, cols=3), target="P23", attacker="P11", defender="P31",
                game_stay=False, defender_moves="game")

grid = {
    "stay": [True, False],
    "capture": ["same-cell", "swap"],
    "objective": ["reach-avoid", "paper", "capture"],
}
