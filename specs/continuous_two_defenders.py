"""Two defenders against one attacker: a wall with one gap, a pincer of the certification.

The attacker starts in the south-west corner and must pass the gap x in [4, 6] of
the wall y in [5, 5.6] to reach the target above it. One defender waits west of the
gap, one east of it; any defender captures (docs/SEMANTICS.md, "Several defenders
in the continuous game"). Together they are certified; neither is certified alone
from its own start (tests/test_continuous_team.py solves each alone with the same
period), so the joint game, not one defender's, decides this start.
"""

from reachavoid import ContinuousScenario

scenario = ContinuousScenario(
    domain=(0.0, 0.0, 10.0, 10.0),
    obstacles=[[(0, 5), (4, 5), (4, 5.6), (0, 5.6)], [(6, 5), (10, 5), (10, 5.6), (6, 5.6)]],
    target=(5.0, 8.5), target_radius=0.2,
    attacker_speed=1.0, defender_speed=1.0, capture_radius=1.0,
    attacker=(0.85, 0.45), defenders=((2.85, 4.5), (7.4, 3.1)),
    resolution=16, cells_per_period=2.0,
)

#: What the tests confirm: the start is a certified defender win (and neither defender alone is certified).
expected_defender_wins = True
