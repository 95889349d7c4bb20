"""Two attackers against two defenders on a 6x6 room with a shelf (P34).

The attackers start two cells above and below the target (P46); defender 1
starts next to it, defender 2 far away in the corner. ``reachavoid synth
specs/teams_2v2.py`` computes

- the exact value: how many attackers score under optimal play, over all
  38^2 x 35^2 joint states. It is 0: defender 1 stands on the target and
  captures whoever steps onto it;
- the assignment bound from the 1v1 and 2v1 tables. It is 1: defender 1 beats
  each attacker alone, defender 2 beats none, and a matching uses each
  defender once.

The bound is valid but not tight: one defender can guard the target against
everybody, and the matching cannot see that.
"""

from reachavoid import GridArena, Scenario

scenario = Scenario(
    arena=GridArena(rows=6, cols=6, obstacles=("P34",)),
    target="P46",
    attackers=("P26", "P66"),
    defenders=("P45", "P11"),
    neighbours=4,
    stay=True,
    capture="same-cell",
    objective="reach-avoid",
    defender_moves="free",
)
expected_value = 0  # the analysis above; tests/test_teams_attackers.py checks it
expected_bound = 1

